"""Type aliases of dobkit's public signatures (used by the stubs and the Python modules)."""

from __future__ import annotations

from typing import Protocol, TypeAlias

import numpy.typing as npt

from dobkit._core import StateSpace, TransferFunction

__all__ = ["ControlLTI", "JointValues", "Operand", "SystemLike"]


class ControlLTI(Protocol):
    """What dobkit reads of a python-control SISO ``TransferFunction`` or ``StateSpace``."""

    ninputs: int
    noutputs: int
    dt: float | bool | None


#: Anything dobkit accepts where a system is expected: a dobkit transfer function or state
#: space, a python-control one, a ``(num, den)`` pair of descending coefficients, a gain.
SystemLike: TypeAlias = (
    TransferFunction | StateSpace | ControlLTI | tuple[npt.ArrayLike, npt.ArrayLike] | float
)

#: One value per joint, or one value for every joint.
JointValues: TypeAlias = npt.ArrayLike

#: The other operand of transfer-function arithmetic: a transfer function or a gain.
Operand: TypeAlias = TransferFunction | float | ControlLTI
