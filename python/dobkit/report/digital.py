"""Report section: the digital DOB (the discrete eqs. 18-22, delay, sampled loops, C code)."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

import dobkit
from dobkit.report._common import MASS, Section, _line_figure


def _slope(g: Any, f1: float = 1.0, f2: float = 10.0) -> tuple[float, float]:
    """``|g|`` at ``f1`` Hz and its log-log slope between ``f1`` and ``f2`` Hz."""
    a, b = np.abs(g.frequency_response(2 * np.pi * np.array([f1, f2])))
    return float(a), float(np.log10(b / a) / np.log10(f2 / f1))


def _structure(ts: float = 1e-5, hz: float = 1e3) -> dict[str, Any]:
    """Continuous Q, per-block ZOH of it, and the structure-keeping discrete Q (1/(m s^2))."""
    pc = dobkit.tf([1.0], [MASS, 0.0, 0.0])
    rows = []
    for n_i in (2, 3, 4):
        qc = dobkit.design_q(pc, cutoff=2 * np.pi * hz, integrators=n_i)
        cont, _ = _slope(qc.one_minus_q())
        block, block_slope = _slope(1 - dobkit.c2d(dobkit.tf(qc), ts))
        kept, kept_slope = _slope(dobkit.c2d(qc, ts).one_minus_q())
        rows.append((n_i, qc.order, block_slope, block / cont, kept_slope, kept / cont))
    # the internal model of section 2.3: Q(1) = 1, or not (Q evaluated at z = 1)
    q10 = dobkit.design_q(pc, cutoff=2 * np.pi * hz, integrators=9)
    dc = {
        f"per-block {m}": float(abs(dobkit.c2d(dobkit.tf(q10), ts, m).to_z()(1.0)))
        for m in ("zoh", "tustin")
    }
    dc["c2d(q), delta form"] = float(abs(dobkit.c2d(q10, ts)(1.0)))
    return {"rows": rows, "dc": dc, "order10": q10.order}


def _servo(ts: float) -> tuple[Any, Any, Any]:
    """The sampled servo: 1/(m s^2), its ZOH image, a discrete PD at 40 rad/s."""
    pc = dobkit.tf([1.0], [MASS, 0.0, 0.0])
    wc, zeta = 40.0, 0.7
    kp, kd = MASS * wc**2, 2 * zeta * MASS * wc
    c = dobkit.tf([kp + kd / ts, -kd / ts], [1.0, 0.0], ts)  # kp + kd (z - 1)/(Ts z)
    return pc, dobkit.c2d(pc, ts), c


def _stable(p: Any, c: Any, cutoff: float, delay: int, designed: bool) -> bool:
    """Internal stability of the sampled loop with a ``delay``-sample computation delay.

    ``designed``: Q is designed with the delay (``delay=d``) and the true mass is 50 % above
    the nominal; otherwise Q ignores the delay and the plant is the nominal.
    """
    q = dobkit.design_q(p, cutoff=cutoff, integrators=2, delay=delay if designed else 0)
    plant = dobkit.c2d(dobkit.tf([1.0], [1.5 * MASS, 0.0, 0.0]), p.dt) if designed else p
    true = plant * dobkit.tf([1.0], [1.0] + [0.0] * delay, p.dt)
    return dobkit.DefDesign(p, q, c).is_internally_stable(true)


def _limit(p: Any, c: Any, delay: int, designed: bool) -> float:
    """The largest cutoff (rad/s, to 0.5 %) with an internally stable loop."""
    lo, hi = 10.0, 0.9 * np.pi / p.dt
    if not _stable(p, c, lo, delay, designed):
        return float("nan")
    if _stable(p, c, hi, delay, designed):
        return hi
    while hi / lo > 1.005:
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if _stable(p, c, mid, delay, designed) else (lo, mid)
    return float(lo)


def _delay_limits(ts: float = 1e-4) -> dict[int, tuple[float, float]]:
    _, p, c = _servo(ts)
    return {d: (_limit(p, c, d, False), _limit(p, c, d, True)) for d in (0, 1, 2, 4)}


def _friction_run(ts: float = 1e-4) -> dict[str, Any]:
    """The sampled servo tracking a 1 Hz sine against Coulomb friction, one sample of delay."""
    from dobkit import signals as sg

    pc, p, c = _servo(ts)
    q = dobkit.design_q(p, cutoff=2 * np.pi * 100, integrators=2, delay=1)
    t = np.arange(0.0, 3.0 + ts / 20, ts / 10)
    r, fric = sg.sine(0.02, omega=2 * np.pi), sg.Friction(coulomb=1.0)
    out: dict[str, Any] = {"t": t}
    for name, lp in (
        ("pd", dobkit.Loop(pc, controller=c, delay=ts)),
        ("dob", dobkit.Loop(pc, dob=q, controller=c, delay=ts)),
    ):
        e = lp.simulate(t, r, fric, method="rk4").signal("e") - lp.simulate(t, r).signal("e")
        out[name] = e
    keep = t >= 1.0
    out["rms"] = {k: float(np.sqrt(np.mean(out[k][keep] ** 2))) for k in ("pd", "dob")}
    code = dobkit.codegen.to_c(q, name="servo_dob")
    out["code_lines"] = code.source.count("\n")
    y, u = np.sin(np.arange(2000) * 0.01), np.cos(np.arange(2000) * 0.013)
    out["estimate"] = dobkit.codegen.estimate(q, y, u)
    return out


def digital_section(out_dir: Path) -> Section:
    """The digital DOB: structure-keeping discrete Q, delay limit, sampled servo, C code."""
    st, limits, fr = _structure(), _delay_limits(), _friction_run()
    rows = [
        f"  | {n_i} ({n}) | {bs:.3f} | {br:.2e} | {ks:.3f} | {kr:.3f} |"
        for n_i, n, bs, br, ks, kr in st["rows"]
    ]
    nyq = 0.9 * np.pi / 1e-4

    def hz(w: float) -> str:
        return (
            ">= 4500 Hz (searched up to 0.9 Nyquist)" if w >= nyq else f"{w / (2 * np.pi):.0f} Hz"
        )

    lim_rows = [f"  | {d} | {hz(a)} | {hz(b)} |" for d, (a, b) in limits.items()]
    rms = fr["rms"]
    kept_ok = all(abs(ks - n_i) < 0.01 and bs < n_i - 0.5 for n_i, _, bs, _, ks, _ in st["rows"])
    lims = [a for a, _ in limits.values()]
    ok = (
        kept_ok
        and st["dc"]["c2d(q), delta form"] == 1.0
        and all(x > y for x, y in itertools.pairwise(lims))
        and rms["dob"] < rms["pd"] / 3
    )
    figures: list[str] = []
    _line_figure(
        out_dir / "digital_friction.png",
        figures,
        [(fr["t"], 1e6 * fr[k], lab) for k, lab in (("pd", "PD"), ("dob", "PD + digital DOB"))],
        xlabel="t [s]",
        ylabel="friction part of e [um]",
    )
    body = f"""\
A drive runs the DOB in discrete time, a sample or two late. dobkit designs Q for the discrete
nominal directly: the eq. (18)-(22) algebra in the delta operator `delta = (z - 1)/Ts`
(docs/digital.md). So `1 - Q` keeps `(z - 1)^n_i` and `Q(1) = 1` exactly, the ZOH sampling zeros
on or outside the unit circle go into `N_u`, and a computation delay `z^-d` enters the nominal.

- **Structure.** `P_n = 1/(m s^2)`, binomial Q at 1 kHz, `Ts = 1e-5`. The slope of `|1 - Q|`
  between 1 and 10 Hz, and `|1 - Q|` at 1 Hz relative to the continuous design:

  | n_i (order) | per-block ZOH: slope | per-block: at 1 Hz | `c2d(q)`: slope | `c2d(q)`: at 1 Hz |
  | --- | --- | --- | --- | --- |
{chr(10).join(rows)}

  The internal model of section 2.3 needs `Q(1) = 1`. For an order-{st["order10"]} Q, `Q(1)`
  evaluated from per-block z coefficients is {st["dc"]["per-block zoh"]:.4f} (ZOH) and
  {st["dc"]["per-block tustin"]:.4f} (Tustin). `c2d(q)` gives
  {st["dc"]["c2d(q), delta form"]:.17g}, held exactly in delta.
- **The delay's bandwidth limit.** The sampled servo (`Ts = 1e-4`, discrete PD at 40 rad/s, Q
  with n_i = 2) has a largest Q cutoff for which the whole loop stays internally stable, from
  its characteristic polynomial in z. The loop has a computation delay of d samples:

  | d | Q ignores the delay, `P = P_n` | `delay=d` in the design, true mass +50 % |
  | --- | --- | --- |
{chr(10).join(lim_rows)}

  An unmodelled delay of d samples caps the cutoff near `1/d` of its undelayed value. With
  `z^-d` in the nominal (`design_q(..., delay=d)`), the nominal loop separates
  (`Delta = F N_s Delta_c`) and stays stable to the search bound. The limit then comes from
  model error, here a 50 % heavier mass.
- **Sampled servo with friction and one sample of delay.** The plant is continuous, and the
  discrete PD and the discrete Q (100 Hz, designed with `delay=1`) run every 0.1 ms. It tracks
  a 1 Hz sine against 1 N of Coulomb friction. The RMS friction error is {rms["pd"]:.3e} m with
  PD and {rms["dob"]:.3e} m with the DOB, a factor {rms["pd"] / rms["dob"]:.1f}.
- **Code for the drive.** `dobkit.codegen.to_c(q)` writes that DOB as C99 in
  {fr["code_lines"]} lines: `servo_dob_step(&s, y, u_prev)` returns `d_hat`, in the delta form,
  with no allocation and no libm. Notebook 05 compiles it and checks it against
  `dobkit.codegen.estimate`.

Checks: the `c2d(q)` slopes are `n_i` within 0.01, the per-block slopes are below
`n_i - 0.5`, `Q(1) = 1` exactly, the delay limit falls with `d`, and the DOB cuts the
friction error by 3x or more.
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"digital DOB: 1 - Q keeps n_i (slopes {', '.join(f'{r[4]:.2f}' for r in st['rows'])}), "
        f"delay limit {limits[0][0] / (2 * np.pi):.0f} -> {limits[4][0] / (2 * np.pi):.0f} Hz, "
        f"friction error cut {rms['pd'] / rms['dob']:.1f}x ({'pass' if ok else 'FAIL'})"
    ]
    return Section("The digital DOB (eqs. 18-22 in discrete time)", body, figures, summary, ok)
