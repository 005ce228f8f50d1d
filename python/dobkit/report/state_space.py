"""Report section: order-preserving state space <-> transfer function."""

from __future__ import annotations

from pathlib import Path

import dobkit
from dobkit.report._common import (
    MASS,
    TAUS,
    Section,
    _eq29,
)


def state_space_section(out_dir: Path) -> Section:
    """Eqs. (34)-(38) realisation of the eq. (29) Q and its exact ZOH discretisation."""
    rows = []
    worst_dc = 0.0
    worst_rt = 0.0
    for tau in TAUS:
        Q, _ = _eq29(tau, MASS)
        S = Q.to_ss("observer")  # eqs. (34)-(38)
        worst_rt = max(worst_rt, S.to_tf().coefficient_error(Q))
        for ratio in (0.01, 0.1, 1.0):
            Qd = dobkit.c2d(S, ratio * tau, "zoh")
            err = abs(Qd.dcgain() - 1.0)
            worst_dc = max(worst_dc, err)
            rows.append(f"| {tau:g} | {ratio * tau:g} | {S.nstates} | {err:.1e} |")
    ok = worst_dc <= 1e-12 and worst_rt <= 1e-15
    body = f"""\
Q of eq. (29) realised in the observer canonical form of eqs. (34)-(38) (`to_ss("observer")`),
read back exactly (worst coefficient error of the round trip {worst_rt:.1e}), and discretised by
exact zero-order hold (matrix exponential of the augmented [A B; 0 0] Ts, balanced). The
discrete DC gain C (I - Phi)^-1 Gamma must stay 1: a z-polynomial of the same filter loses it.

| tau [s] | Ts [s] | states | abs(DC gain - 1) |
| --- | --- | --- | --- |
{chr(10).join(rows)}

Worst: {worst_dc:.1e} (limit 1e-12): **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"eq. (29) Q in observer form, ZOH over Ts/tau = 0.01 .. 1: DC gain error {worst_dc:.1e} "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("State space and exact discretisation (eqs. 34-38)", body, [], summary, ok)
