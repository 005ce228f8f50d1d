"""Report section: robust design (section 2.4, step 6) with proofs, not grid samples."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

import dobkit
from dobkit.report._common import Section, _line_figure


def _do_dat() -> dict[str, Any]:
    """The DO-DAT interval example: verdicts over tau and the stable cutoff interval."""
    pn = dobkit.tf([1.0, 1.0, 5.0], [1.0, 3.0, 3.0, 1.0])
    c = dobkit.tf([1.0], [1.0, 1.0])
    fam = dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=[1.0, 3.0, 3.0, 1.0])
    rows = []
    for tau in (0.1, 0.3, 0.5, 2.0):
        v = dobkit.robust_stability(fam, dobkit.tf([1.0], [tau, 1.0]), c, nominal=pn)
        rows.append((tau, v))
    intervals = dobkit.stable_cutoffs(pn, fam, np.logspace(-1, 2, 13), controller=c)
    return {"rows": rows, "intervals": intervals}


def _grid_miss() -> dict[str, Any]:
    """A grid's false pass: J(q2) = 2.55 + 2.5 cos q2 on a 9-point q2 grid."""
    s = dobkit.tf("s")
    jn = 1.02
    c = jn * (400.0 + 60.0 * s) / (1e-4 * s + 1)
    design = dobkit.design_def(1 / (jn * s**2), cutoff=1e4, integrators=3, controller=c)

    def inertia(q2: float) -> float:
        return 2.55 + 2.5 * math.cos(q2)

    grid = np.linspace(-3.0, 3.4, 9)
    grid_worst = min(design.loop_margin(1 / (inertia(q) * s**2)) for q in grid)
    at_zero = design.loop_margin(1 / (inertia(0.0) * s**2))
    fam = dobkit.PlantFamily.interval(num=[1.0], den=[(0.05, 5.05), 0.0, 0.0])
    v = dobkit.robust_stability(fam, design.Q, c)
    fast = dobkit.fast_polynomial(design.Q, fam)
    return {"grid": grid_worst, "zero": at_zero, "verdict": v, "fast": fast, "jn": jn}


def _delay_margins() -> dict[str, Any]:
    """Exact delay margins of ``P = P_n = 1/s``, ``Q = 1/(tau s + 1)`` against pi tau / 2."""
    taus = np.logspace(-4, 0, 9)
    got = []
    for tau in taus:
        q = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0]), cutoff=1 / tau, integrators=1)
        got.append(dobkit.Loop(dobkit.tf([1.0], [1.0, 0.0]), dob=q).margins().delay)
    err = max(abs(g - math.pi * t / 2) / (math.pi * t / 2) for g, t in zip(got, taus, strict=True))
    return {"taus": taus, "delays": np.array(got), "err": err}


def _measured() -> dict[str, Any]:
    """A two-mass stage "measured": 5 noisy FRFs on a swept-sine grid, a rigid nominal."""
    rng = np.random.default_rng(7)
    s = dobkit.tf("s")
    w = np.sort(10 ** rng.uniform(-1, 3.5, 4000))
    m1, k, c = 0.8, 4e4, 2.0
    data = []
    for m2 in (0.24, 0.27, 0.3, 0.33, 0.36):
        P = (m2 * s**2 + c * s + k) / (s**2 * (m1 * m2 * s**2 + (m1 + m2) * (c * s + k)))
        h = P.frequency_response(w)
        noise = (1 + 0.01 * rng.standard_normal(w.size)) * np.exp(
            1j * np.deg2rad(0.5) * rng.standard_normal(w.size)
        )
        data.append((w, h * noise))
    pn = 1 / (1.1 * s**2)
    ctl = (40 + 12 * s) / (0.002 * s + 1)
    W = dobkit.fit_weight(data, pn, order=2)
    env = dobkit.multiplicative_uncertainty(data, pn).max(axis=0)
    wmag = np.abs(W.frequency_response(w))
    rows = []
    for cutoff in (5.0, 20.0, 60.0, 200.0, 1000.0):
        q = dobkit.design_q(pn, cutoff=cutoff, integrators=2)
        a = dobkit.frd_analysis(data, q, ctl)
        nyq = dobkit.nyquist_stability(data, q, ctl, integrators=2)
        T = dobkit.DefDesign(pn, q, ctl).closed_loop()["T"]
        wt = float(np.max(wmag * np.abs(T.frequency_response(w))))
        rows.append((cutoff, float(a.robust[:, 0].max()), wt, all(v.stable for v in nyq)))
    return {"w": w, "env": env, "W": W, "wmag": wmag, "rows": rows}


def robust_section(out_dir: Path) -> Section:
    """Robust stability over plant families, Shim & Jo's limit and exact delay margins."""
    dd, gm, dm, ms = _do_dat(), _grid_miss(), _delay_margins(), _measured()
    rows = [
        f"  | {tau:g} | {'stable' if v.stable else 'unstable'} | {v.margin:.4f} | "
        f"{v.critical['num[1]']:.4f} | {v.omega:.4g} |"
        for tau, v in dd["rows"]
    ]
    (lo, hi), *_ = dd["intervals"]
    v, fast = gm["verdict"], gm["fast"]
    figures: list[str] = []
    _line_figure(
        out_dir / "robust_delay_margin.png",
        figures,
        [
            (dm["taus"], dm["delays"], "delay margin (exact)"),
            (dm["taus"], math.pi * dm["taus"] / 2, "pi tau / 2"),
        ],
        xlabel="tau [s]",
        ylabel="delay margin [s]",
        logy=True,
    )
    _line_figure(
        out_dir / "robust_weight.png",
        figures,
        [
            (ms["w"], ms["env"], "max |P / P_n - 1| over 5 measurements"),
            (ms["w"], ms["wmag"], "|W(j w)|, fitted (order 2)"),
        ],
        xlabel="omega [rad/s]",
        ylabel="multiplicative uncertainty",
        logy=True,
    )
    frd_rows = [
        f"  | {c:g} | {r:.3g} | {wt:.3g} | {'stable' if n else 'unstable'} |"
        for c, r, wt, n in ms["rows"]
    ]
    bounded = bool(np.all(ms["wmag"] >= ms["env"]))
    consistent = all(n for _, r, _, n in ms["rows"] if r < 1)
    small_gain = [c for c, r, _, _ in ms["rows"] if r < 1]
    ok = (
        bounded
        and consistent
        and bool(small_gain)
        and [r[1].stable for r in dd["rows"]] == [False, True, True, False]
        and len(dd["intervals"]) == 1
        and gm["grid"] > 0 > gm["zero"]
        and not v.stable
        and fast.limits is not None
        and fast.hurwitz
        and abs(fast.limits[0] - 0.2) < 1e-9
        and dm["err"] < 1e-9
    )
    body = f"""\
Section 2.4 asks for stability against model error. A parameter grid is not a verdict:
dobkit decides it for a whole family of plants. The loop's characteristic polynomial is linear
in the plant's coefficients (`Delta = F_1 D_p + F_2 N_p`), so for interval or affine
coefficients its value set at each frequency is a polygon. The family is stable iff the centre
is and no edge of the polygon passes through 0 at any frequency: zero exclusion, or the edge
theorem. The crossing frequencies are polynomial roots, so no frequency grid is involved
(docs/robust.md). The margin is the smallest scaling of the parameter box about its centre that
reaches a member on the stability boundary.

- **DO-DAT interval example.** `C = 1/(s + 1)`, `P_n = (s^2 + s + 5)/(s + 1)^3`,
  `P = (s^2 + beta s + 5)/(s + 1)^3` with `beta` in `[-0.2, 2]`, and `Q = 1/(tau s + 1)`:

  | tau | verdict | margin | critical beta | at omega [rad/s] |
  | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

  `stable_cutoffs` locates the stable cutoffs to 1e-6: `{lo:.6f} < 1/tau < {hi:.6f}` rad/s.
  The grid of 13 cutoffs only seeds the search. Members with `beta < 0` have right-half-plane
  zeros, which a fast DOB destabilises.
- **A grid's false pass.** Take `J(q2) = 2.55 + 2.5 cos q2`, a DOB designed for
  `J_n = {gm["jn"]}` (`n_i = 3`, cutoff 1e4 rad/s) and a PD. On 9 grid points of `q2` in
  `[-3, 3.4]` the worst loop
  margin is {gm["grid"]:.4g} (a pass). At `q2 = 0` it is {gm["zero"]:.4g}: unstable. As an
  interval family in `J`, `[0.05, 5.05]`, dobkit proves the instability. The margin is
  {v.margin:.4f}, reached at `J = {v.critical["den[0]"]:.4g}`.
- **Shim & Jo's limit.** At high Q bandwidth the loop's fast dynamics are
  `p_f = (D_q - N_q) + gamma N_q`, with `gamma = J_n / J`. For this Q, `p_f` is Hurwitz iff
  `gamma > {fast.limits[0]:.6g}`, i.e. `J < {gm["jn"] / fast.limits[0]:.4g}` (Routh gives 1/5). The
  family's `gamma` spans [{fast.gamma[0]:.4g}, {fast.gamma[1]:.4g}], so `p_f` is
  {"Hurwitz for every member" if fast.hurwitz else "not Hurwitz for every member"}. At the
  finite cutoff 1e4 rad/s the boundary is already at `J = {v.critical["den[0]"]:.4g}`
  (`gamma = {gm["jn"] / v.critical["den[0]"]:.4g}`): the fast polynomial is the limit, and the
  proof at the actual cutoff is what decides.
- **A measured plant.** A two-mass stage (resonance near 430 rad/s) is measured five
  times, as FRFs with 1 % / 0.5 degree noise on a non-uniform grid of 4000 points. The nominal
  is rigid, `P_n = 1/(1.1 s^2)`, with a PD (`(40 + 12 s)/(0.002 s + 1)`) and a binomial Q
  (`n_i = 2`). `fit_weight` gives a
  stable, minimum-phase `W` of order 2 that bounds the measured `|P / P_n - 1|` at every point
  ({"yes" if bounded else "NO"}; figure). Per cutoff, the worst `|Delta T|` on the data, the
  same check with the fitted weight, and Nyquist on all five measurements:

  | cutoff [rad/s] | max `|Delta T|` (data) | max `|W T|` | Nyquist |
  | --- | --- | --- | --- |
{chr(10).join(frd_rows)}

  The small-gain check passes up to a cutoff of {max(small_gain, default=0):g} rad/s. It is
  sufficient, not necessary: where it passes, Nyquist agrees, and Nyquist on the data is the
  verdict beyond it.
- **Delay margins.** `P = P_n = 1/s`, `Q = 1/(tau s + 1)`: `Loop.margins().delay` equals
  `pi tau / 2` to {dm["err"]:.1e} relative, for tau from 1e-4 to 1 s. The margins come from
  exact crossing polynomials.

Checks: the fitted weight bounds the data, Nyquist agrees wherever the small-gain check
passes, the verdicts over tau are as a dense grid gives them, there is one stable cutoff
interval, the 9-point grid passes while `q2 = 0` fails, the proof says unstable, the limit
ratio is 1/5, and the delay margins are exact.
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"robust design: DO-DAT stable for {lo:.3f} < 1/tau < {hi:.3f}, grid false pass "
        f"caught (margin {v.margin:.3f}), Shim-Jo gamma > {fast.limits[0]:.3g} "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("Robust design over plant families (section 2.4)", body, figures, summary, ok)
