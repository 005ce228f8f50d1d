"""Report section: optimal Q (section 2.4, step 5), chosen with an exact certificate."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import dobkit
from dobkit.report._common import MASS, Section, _line_figure


def _peaks(q: Any) -> tuple[float, float]:
    return dobkit.peak_gain(q)[0], dobkit.peak_gain(q.one_minus_q())[0]


def _studies() -> dict[str, Any]:
    """Binomial and Butterworth Qs against optimal ones on the mass 1/(m s^2)."""
    from dobkit import signals as sg

    m = MASS
    s = dobkit.tf("s")
    P = 1 / (m * s**2)
    out: dict[str, Any] = {"P": P}
    # 1. at the binomial's own rejection (40 rad/s) and roll-off (4000 rad/s): smaller peaks
    table = []
    for n_i in (2, 3):
        qb = dobkit.design_q(P, cutoff=400.0, integrators=n_i)
        rej, ro = abs(qb.one_minus_q()(40j)), abs(qb(4000j))
        qw = dobkit.design_q(P, cutoff=400.0, integrators=n_i, prototype="butterworth")
        qo, rep = dobkit.optimal_q(P, integrators=n_i, rejection=(40.0, rej), roll_off=(4000.0, ro))
        for name, q in (("binomial", qb), ("Butterworth", qw), ("optimal", qo)):
            table.append(
                (n_i, name, *_peaks(q), abs(q.one_minus_q()(40j)), abs(q(4000j)), rep.certified)
            )
        out.setdefault("min_peaks", {})[n_i] = (qb, qo, rep)
    out["table"] = table
    # 2. the best rejection at 40 rad/s with the binomial's peaks (rounded up to 3 decimals:
    # exactly the binomial's would leave it alone on the boundary) and roll-off (n_i = 3)
    qb, _, _ = out["min_peaks"][3]
    pq, po = (np.ceil(1e3 * v) / 1e3 for v in _peaks(qb))
    qr, rr = dobkit.optimal_q(
        P,
        integrators=3,
        objective="max_rejection",
        at=40.0,
        roll_off=(4000.0, abs(qb(4000j))),
        q_peak=pq,
        one_minus_peak=po,
        slowest_pole=100.0,
    )
    out["max_rejection"] = (qr, rr, abs(qb.one_minus_q()(40j)))
    # 3. robust stability against a compliant mode at 1500 rad/s (fitted weight): the highest
    # binomial cutoff with ||W Q|| < 1, against the best rejection under the same weight
    wr, zr = 1500.0, 0.05
    w = np.logspace(0, 4, 300)
    measured = 1 / (m * (1j * w) ** 2) * wr**2 / ((1j * w) ** 2 + 2 * zr * wr * 1j * w + wr**2)
    W = dobkit.fit_weight((w, measured), P, order=2)

    def wq(c: float) -> float:
        return dobkit.peak_gain(W * dobkit.design_q(P, cutoff=c, integrators=3))[0]

    lo, hi = 10.0, 400.0
    for _ in range(60):
        mid = float(np.sqrt(lo * hi))
        lo, hi = (mid, hi) if wq(mid) < 1 else (lo, mid)
    qbw = dobkit.design_q(P, cutoff=lo, integrators=3)
    pq, po = (np.ceil(1e3 * v) / 1e3 for v in _peaks(qbw))
    qow, rw = dobkit.optimal_q(
        P,
        integrators=3,
        objective="max_rejection",
        at=40.0,
        weight=W,
        q_peak=pq,
        one_minus_peak=po,
        slowest_pole=lo / 2,
    )
    out["robust"] = {
        "cutoff": lo,
        "binomial": qbw,
        "binomial_rej": abs(qbw.one_minus_q()(40j)),
        "optimal": qow,
        "report": rw,
        "W": W,
    }
    # 4. Coulomb friction while tracking a 1 Hz sine: the friction part of the error (RMS)
    wc, zeta = 40.0, 0.7
    C = dobkit.pid(m * wc**2, 0.0, 2 * zeta * m * wc, tau_f=1e-3)
    t = np.linspace(0.0, 2.0, 20001)
    r, fric = sg.sine(0.02, omega=2 * np.pi), sg.Friction(coulomb=1.0)
    rms = {}
    for name, q in (
        ("binomial, 400 rad/s", qb),
        ("optimal, min_peaks", out["min_peaks"][3][1]),
        ("optimal, max_rejection", qr),
        ("binomial, 176 rad/s (robust)", qbw),
        ("optimal, robust", qow),
    ):
        lp = dobkit.Loop(P, dob=q, controller=C)
        e = lp.simulate(t, r, fric, method="rk4").signal("e") - lp.simulate(t, r).signal("e")
        rms[name] = float(np.sqrt(np.mean(e[t >= 1.0] ** 2)))
    out["friction"] = rms
    # 5. the same design sampled: ZOH at 10 kHz, designed in delta
    qb3, _, rep3 = out["min_peaks"][3]
    zoh = dobkit.c2d(P, 1e-4, "zoh")
    qd, rd = dobkit.optimal_q(
        zoh,
        integrators=3,
        rejection=(40.0, abs(qb3.one_minus_q()(40j))),
        roll_off=(4000.0, abs(qb3(4000j))),
    )
    out["discrete"] = (qd, rd, rep3.objective)
    return out


def optimal_section(out_dir: Path) -> Section:
    """Optimal Q against the prototypes: peaks, rejection, robustness, friction, sampled."""
    st = _studies()
    figures: list[str] = []
    qb, qo, _ = st["min_peaks"][3]
    w = np.logspace(0, 4.5, 600)
    mag = lambda g: np.abs(g.frequency_response(w))  # noqa: E731
    _line_figure(
        out_dir / "optimal_q.png",
        figures,
        [
            (w, mag(qb), "|Q| binomial, 400 rad/s (n_i = 3)"),
            (w, mag(qb.one_minus_q()), "|1 - Q| binomial"),
            (w, mag(qo), "|Q| optimal (same rejection and roll-off)"),
            (w, mag(qo.one_minus_q()), "|1 - Q| optimal"),
        ],
        xlabel="omega [rad/s]",
        ylabel="magnitude",
        logy=True,
        logx=True,
    )
    rows = [
        f"  | {n} | {name} | {a:.4f} | {b:.4f} | {c:.3g} | {d:.3g} |"
        for n, name, a, b, c, d, _ in st["table"]
    ]
    _, rr, rej_b = st["max_rejection"]
    rb = st["robust"]
    rw = rb["report"]
    fr = st["friction"]
    fr_rows = [f"  | {k} | {v:.3e} |" for k, v in fr.items()]
    qd, rd, cont = st["discrete"]
    lowered = {
        n: (st["min_peaks"][n][2].objective, max(_peaks(st["min_peaks"][n][0]))) for n in (2, 3)
    }
    ok = (
        all(r[-1] for r in st["table"])
        and all(o <= b * (1 + 1e-5) for o, b in lowered.values())
        and lowered[3][0] < 0.95 * lowered[3][1]
        and rr.certified
        and rr.objective < rej_b
        and rw.certified
        and rw.objective < rb["binomial_rej"]
        and rd.certified
        and abs(rd.objective - cont) / cont < 0.05
    )
    body = f"""\
Section 2.4, step 5 leaves the filter coefficients to the designer: `||Q||` and `||1 - Q||`
should stay small. `dobkit.optimal_q` chooses them. The structure of eqs. (18)-(22) fixes
`n_i`, `rho_q` and `N_u`; the denominator of Q is optimised and the numerator follows by eq.
(21), so `1 - Q` keeps `s^n_i` exactly. On a frequency grid every requirement is
`|A| <= b |F|` with `A`, `F` linear in the coefficients. Replacing `|F|` by its tangent at the
current `F` makes each step a second-order cone program (clarabel) whose solution meets every
gridded requirement and does not worsen the objective. The result is then checked with exact
peak gains, not with the grid (docs/optimal.md). Plant: `1/({MASS:g} s^2)`.

- **Smaller peaks at the same rejection and roll-off.** Each optimal Q has the binomial's
  `|1 - Q(j 40)|` and `|Q(j 4000)|` (cutoff 400 rad/s) as bounds, and minimises
  `max(||Q||, ||1 - Q||)`:

  | n_i | Q | `||Q||` | `||1 - Q||` | `|1 - Q(j 40)|` | `|Q(j 4000)|` |
  | --- | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

  For `n_i = 2` the binomial is already optimal for its own bounds: the optimiser returns it,
  to the 1e-6 margin it keeps on each bound. For `n_i = 3` it lowers the peak from
  {lowered[3][1]:.4f} to {lowered[3][0]:.4f}. The two peaks come out equal, as a minimax
  optimum should. Both bounds are active.
- **Better rejection at the same peaks and roll-off** (`n_i = 3`,
  `objective="max_rejection"`, the binomial's peaks rounded up to 3 decimals,
  `slowest_pole=100`): `|1 - Q(j 40)|` = {rr.objective:.4g}, against the binomial's
  {rej_b:.4g}. Without `slowest_pole` the optimiser finds a slow pole-zero pair: it lowers
  `|1 - Q|` at every frequency above it while the estimate settles ever more slowly.
  dobkit refuses that run-away with a message, rather than returning it.
- **Robust stability against a compliant mode** at 1500 rad/s (`zeta = 0.05`): `fit_weight`
  bounds the measured multiplicative error. The highest binomial cutoff with
  `||W Q|| < 1` is {rb["cutoff"]:.4g} rad/s, with `|1 - Q(j 40)|` = {rb["binomial_rej"]:.4g}.
  Under the same weight and peaks, the optimal Q reaches {rw.objective:.4g}
  (`||W Q||` = {next(c.value for c in rw.checks if c.kind == "weight"):.6f}, exact).
- **Friction** (Coulomb, 1 N, tracking a 1 Hz sine with the PD of the time-domain section;
  RMS of the friction part of the error after 1 s):

  | Q | RMS error [m] |
  | --- | --- |
{chr(10).join(fr_rows)}

  A better `|1 - Q|` at 40 rad/s does not buy a smaller friction error. The friction's
  harmonics reach up to the DOB bandwidth, and there the optimal designs give up rejection
  for their lower peaks or for their gain at the one frequency. What the friction error
  depends on is `|1 - Q|` over that whole band.
- **Sampled.** The `n_i = 3` design redone for the ZOH nominal at 10 kHz (delta operator; the
  sampling zero makes `n_u = 1`, order {qd.order}): peaks {rd.objective:.4f}, against
  {cont:.4f} in continuous time. Certified: {rd.certified}.

Every result is certified: each requirement holds when it is evaluated exactly, at a stationary
point of the iteration. Checks: the optimal peaks are at most the binomial's, and at least 5 %
lower for `n_i = 3`; the rejection
is better than the binomial's at the same peaks, both without and with the weight; the
sampled design is within 5 % of the continuous one. **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"optimal Q: n_i = 3 peaks {lowered[3][1]:.3f} -> {lowered[3][0]:.3f} at equal rejection "
        f"and roll-off, rejection {rej_b:.3g} -> {rr.objective:.3g} at equal peaks "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("Optimal Q filters (section 2.4, step 5)", body, figures, summary, ok)
