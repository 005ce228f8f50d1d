"""Report section: the feedback form of the DOB (section 2.5, eqs. 24-30)."""

from __future__ import annotations

from pathlib import Path

import dobkit
from dobkit.report._common import (
    MASS,
    TAUS,
    Section,
    _eq24,
    _eq29,
    _feedback_block,
    _save,
)


def feedback_form_section(out_dir: Path) -> Section:
    """Eqs. (24)-(30): the DOB of a moving mass in feedback form, over tau = 1e-5 .. 1e2."""
    m = MASS
    rows = []
    worst = 0.0
    for tau in TAUS:
        Q1, Pn1 = _eq24(tau, m)
        K1 = _feedback_block(Q1, Pn1)
        e26 = K1.coefficient_error(dobkit.tf([m / tau], [1.0]))
        H = (Pn1**-1 * Q1 * (1 - Q1) ** -1 * Pn1).feedback().minreal()  # eq. (27), P = P_n
        e27 = H.coefficient_error(Q1)
        Q2, Pn2 = _eq29(tau, m)
        K2 = _feedback_block(Q2, Pn2)
        e30 = K2.coefficient_error(dobkit.tf([2 * m * tau, m], [tau**3, 2 * tau**2]))
        worst = max(worst, e26, e27, e30)
        rows.append(
            f"| {tau:g} | {K1.num[0] / K1.den[0]:.6g} | {m / tau:.6g} | {e26:.1e} | {e27:.1e} "
            f"| {e30:.1e} | {K2.relative_degree} |"
        )
    ok = worst <= 1e-12

    figures: list[str] = []
    try:
        from dobkit.plotting import bode_plot

        tau = 1e-3
        Q1, Pn1 = _eq24(tau, m)
        Q2, Pn2 = _eq29(tau, m)
        fig = bode_plot(
            {
                "Q, eq. (24)": Q1,
                "1 - Q, eq. (24)": 1 - Q1,
                "Q, eq. (29)": Q2,
                "1 - Q, eq. (29)": 1 - Q2,
            },
            title=f"DOB filters of section 2.5, tau = {tau:g} s",
        )
        _save(fig, out_dir / "bode_eq24_eq29.png", figures)
        fig = bode_plot(
            {
                "(1-Q)^-1 Q Pn^-1, eq. (26)": _feedback_block(Q1, Pn1),
                "(1-Q)^-1 Q Pn^-1, eq. (30)": _feedback_block(Q2, Pn2),
            },
            title=f"Feedback-form controllers (Fig. 4), m = {m:g} kg, tau = {tau:g} s",
        )
        _save(fig, out_dir / "bode_eq26_eq30.png", figures)
    except ImportError:
        pass

    header = (
        "| tau [s] | eq. 26 gain | m/tau | eq. 26 rel. error | eq. 27 rel. error "
        "| eq. 30 rel. error | rel. degree of eq. 30 |"
    )
    body = f"""\
A moving mass with velocity output, P_n = 1/(m s) (eq. 23), and the simplest DOB filter
Q = 1/(tau s + 1) (eq. 24); and the position output P_n = 1/(m s^2) (eq. 28) with the
third-order Q of eq. (29). The feedback-form block (1 - Q)^-1 Q P_n^-1 of Fig. 4 is computed
by plain transfer-function algebra followed by one `minreal()` (powers of s cancel exactly,
the rest by a verified gcd), and compared coefficient by coefficient (normalised) with the
paper's closed forms: the static gain m/tau (eq. 26) and the lead-lag
m (2 tau s + 1)/(tau^3 s + 2 tau^2) (eq. 30). Eq. (27): the inner loop of Fig. 4 with P = P_n
is Q itself. m = {m:g} kg.

{header}
| --- | --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Worst relative coefficient error over the sweep: {worst:.1e} (limit 1e-12):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"eqs. 26, 27, 30 over tau = {TAUS[0]:g} .. {TAUS[-1]:g} s: worst relative error "
        f"{worst:.1e} ({'pass' if ok else 'FAIL'})"
    ]
    return Section("Feedback form of the DOB (section 2.5, eqs. 24-30)", body, figures, summary, ok)
