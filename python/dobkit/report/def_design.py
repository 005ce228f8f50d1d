"""Report section: the DEF design procedure (section 2.4, eqs. 18-22)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import dobkit
from dobkit.report._common import (
    MASS,
    Section,
    _fmt,
    _save,
)


def def_design_section(out_dir: Path) -> Section:
    """Section 2.4: Q design (eqs. 18, 21, 22) and checks for three plants (one NMP)."""
    s = dobkit.tf("s")
    m = MASS
    cases: list[tuple[str, Any, dict[str, Any], Any]] = [
        ("moving mass 1/(m s), Q of eq. 24", 1 / (m * s), dict(cutoff=1e3), 500.0 * (1 + 20 / s)),
        (
            "positioning stage 1/(m s^2), Q of eq. 29",
            1 / (m * s**2),
            dict(cutoff=1e3, integrators=2, prototype="butterworth"),
            2e4 * (s / 20 + 1) / (s / 2000 + 1),
        ),
        (
            "non-minimum-phase (1 - s)/((s + 1)(s + 2))",
            dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0]),
            dict(cutoff=0.3, integrators=1),
            dobkit.tf([0.3, 0.2], [1.0, 0.0]),
        ),
    ]
    blocks = []
    ok = True
    summary = []
    figures: list[str] = []
    for title, plant, kw, controller in cases:
        D = dobkit.design_def(plant, controller=controller, **kw)
        Q = D.Q
        checks = D.checks()
        structural = [c for c in checks if not c.name.startswith(("||", "peak separation"))]
        ok &= all(c.passed for c in structural)
        lines = [
            f"### {title}",
            "",
            f"`{Q!r}`: f = {_fmt(Q.f)}, g = {_fmt(Q.g)}, N_u = {_fmt(Q.N_u)} (descending)",
            "",
        ]
        lines += [f"- {c}" for c in checks]
        blocks.append("\n".join(lines))
        n_fail = sum(not c.passed for c in checks)
        summary.append(
            f"{title}: n_q = {Q.order}, {len(checks) - n_fail}/{len(checks)} checks pass"
        )
    try:
        title, plant, kw, controller = cases[2]
        fig = dobkit.design_def(plant, controller=controller, **kw).plot()
        _save(fig, out_dir / "def_nonminimum_phase.png", figures)
    except ImportError:
        pass
    body = (
        "The design procedure of section 2.4 on built-in examples: `design_def` designs Q "
        "(eq. 22 order, eq. 21 numerator with the plant's unstable zeros in N_u) and reports "
        "the named checks. Structural checks (relative degree, stability of Q and Q P_n^-1, "
        "exact integrators, internal stability) must pass; the peak and separation checks are "
        "design feedback against the default 6 dB limits (a non-minimum-phase plant pays for "
        "its RHP zero in peaking, the waterbed of section 2.2).\n\n"
        + "\n\n".join(blocks)
        + f"\n\nStructural checks: **{'pass' if ok else 'FAIL'}**.\n"
    )
    return Section("DEF design procedure (section 2.4, eqs. 18-22)", body, figures, summary, ok)
