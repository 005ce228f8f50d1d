"""Stability figures of a DOB loop from :func:`~dobkit.dob_loop`.

Shared by the design checks (:mod:`dobkit.def_design`) and the robust verdicts
(:mod:`dobkit.robust`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dobkit._core import TransferFunction


def _max_real(tf: TransferFunction) -> float:
    """The stability figure of ``tf``'s poles: max Re (continuous) or max |z| (discrete)."""
    poles = tf.poles()
    if tf.dt is not None:
        return float(np.max(np.abs(poles))) if poles.size else 0.0
    return float(np.max(poles.real)) if poles.size else -np.inf


def _char(loop: dict[str, Any]) -> TransferFunction:
    """``1 / Delta`` of a loop from :func:`~dobkit.dob_loop` (in delta when sampled)."""
    if loop["dt"] is None:
        return TransferFunction([1.0], loop["char_poly"])
    return TransferFunction([1.0], loop["char_poly"], loop["dt"], var="delta")


def _stability_degree(loop: dict[str, Any]) -> float:
    """The loop's stability degree: ``-max Re`` of its characteristic roots (``1 - max |z|``).

    The roots are dobkit's, in the plane of the loop (z for a sampled one).
    """
    cp = _char(loop)
    return -_max_real(cp) if cp.dt is None else 1.0 - _max_real(cp)
