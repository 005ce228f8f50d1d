"""The other direction of section 3.3: a DEF that is a UIDO (sections 3.4.1-3.4.2)."""

from __future__ import annotations

from typing import Any

from dobkit._args import require
from dobkit._core import InvalidValueError, QFilter, Uido
from dobkit.interop import as_tf

__all__ = ["equivalent_uido"]


def equivalent_uido(q: QFilter, plant: Any) -> Uido:
    """The UIDO that implements the DEF filter ``q`` for the nominal ``plant``, if one exists.

    A DEF is a UIDO exactly when its Q has the UIDO's structure (eqs. 59-61): relative degree
    ``rho_q = rho_p + 1`` (section 3.4.1), ``N_u = N`` (every plant zero in Q's numerator,
    section 3.4.2) and hence order ``n_q = n_p + n_i``. The UIDO then has the generator
    ``1/s^n_i`` and Q's poles as observer poles.

    Raises
    ------
    InvalidValueError
        Naming the condition that fails.
    """
    require(q, QFilter, "q (a QFilter from design_q)")
    P = as_tf(plant)
    n_p = P.den.size - 1
    n_n = P.num.size - 1
    rho_p = n_p - n_n
    if q.rel_degree != rho_p + 1:
        raise InvalidValueError(
            f"no equivalent UIDO: rho_q = {q.rel_degree}, but a UIDO always has "
            f"rho_q = rho_p + 1 = {rho_p + 1} (section 3.4.1)"
        )
    if q.n_u != n_n:
        raise InvalidValueError(
            f"no equivalent UIDO: N_u has degree {q.n_u}, but a UIDO always has N_u = N of "
            f"degree {n_n} (section 3.4.2)"
        )
    U = Uido(P, disturbance=q.integrators, poles=q.design_poles)
    if U.Q.coefficient_error(q) > 1e-9:
        raise InvalidValueError(
            "no equivalent UIDO: q was designed for another plant (Q_UIDO differs from q by "
            f"{U.Q.coefficient_error(q):.2e})"
        )
    return U
