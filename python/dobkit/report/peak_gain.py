"""Report section: exact peak gains of Q and 1 - Q (section 2.4, step 5)."""

from __future__ import annotations

from pathlib import Path

import dobkit
from dobkit.report._common import MASS, TAUS, Section, _eq24, _eq29


def peak_gain_section(out_dir: Path) -> Section:
    """Section 2.4, step 5: ||Q||inf and ||1 - Q||inf of the eq. (24) and eq. (29) filters."""
    rows = []
    spread = 0.0
    for name, make in (("eq. 24", _eq24), ("eq. 29", _eq29)):
        peaks = []
        for tau in TAUS:
            Q, _ = make(tau, MASS)
            pq, wq = dobkit.peak_gain(Q)
            ps, ws = dobkit.peak_gain(1 - Q)
            peaks.append((pq, ps))
            rows.append(
                f"| {name} | {tau:g} | {pq:.15g} | {wq * tau:.6g} | {ps:.15g} | {ws * tau:.6g} |"
            )
        # Q(tau s) depends on tau only through the frequency scale: the peaks must not move.
        ref = peaks[0]
        spread = max(
            spread, *(max(abs(a - ref[0]) / ref[0], abs(b - ref[1]) / ref[1]) for a, b in peaks)
        )
    ok = spread <= 1e-12
    header = "| filter | tau [s] | max abs Q | omega tau | max abs(1 - Q) | omega tau |"
    body = f"""\
The design checks of section 2.4 (step 5) need the exact peaks of Q and 1 - Q. dobkit takes
them from the stationary points of |G(jw)|^2 as a rational function of w^2 and evaluates |G|
there, so narrow peaks cannot be missed and small tau is no problem (`omega tau = inf` means the
supremum is approached as w -> inf). Since Q(s) is a function of tau s, the peak values must be
identical over the sweep and the peak frequencies must scale as 1/tau.

{header}
| --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

Largest relative spread of the peak values over tau = {TAUS[0]:g} .. {TAUS[-1]:g} s:
{spread:.1e} (limit 1e-12): **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"peak gains of Q, 1 - Q (eqs. 24, 29): scale spread {spread:.1e} "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("Peak gains of Q and 1 - Q (section 2.4, step 5)", body, [], summary, ok)
