"""Report section: the DOB loop in the time domain (Fig. 2, section 2.3)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import dobkit
from dobkit.report._common import MASS, Section, _line_figure


def _time_domain_runs() -> dict[str, Any]:
    """The direct-drive examples of the time-domain section (shared with the notebook's story)."""
    from dobkit import signals as sg

    m = MASS
    P = dobkit.tf([1.0], [m, 0.0, 0.0])
    wc, zeta = 40.0, 0.7
    C = dobkit.pid(m * wc**2, 0.0, 2 * zeta * m * wc, tau_f=1e-3)
    Q = dobkit.design_q(P, cutoff=400.0, integrators=1)
    pd, dob = dobkit.Loop(P, controller=C), dobkit.Loop(P, dob=Q, controller=C)
    out: dict[str, Any] = {"P": P, "C": C, "Q": Q, "pd": pd, "dob": dob}
    # Coulomb friction while tracking a 1 Hz sine: the friction part of the error
    t = np.linspace(0.0, 4.0, 40001)
    r, fc = sg.sine(0.02, omega=2 * np.pi), 1.0
    fric = sg.Friction(coulomb=fc)
    errs = {}
    for name, lp in (("pd", pd), ("dob", dob)):
        e = lp.simulate(t, r, fric, method="rk4").signal("e") - lp.simulate(t, r).signal("e")
        errs[name] = e
    keep = t >= 1.0
    rms = {k: float(np.sqrt(np.mean(v[keep] ** 2))) for k, v in errs.items()}
    k = np.arange(1, 4000, 2)
    amp = 4 * fc / (np.pi * k) / np.sqrt(2)  # RMS of each harmonic of fc sign(sin)
    pred = {
        name: float(np.sqrt(np.sum(np.abs(
            lp.transfer_functions()["H_dy"].frequency_response(2 * np.pi * k) * amp) ** 2)))
        for name, lp in (("pd", pd), ("dob", dob))
    }  # fmt: skip
    out.update(t=t, friction_errors=errs, friction_rms=rms, friction_pred=pred)
    # cogging at constant velocity: a pure tone at w = 2 pi v / period
    v, period, a_cog = 0.02, 4e-3, 0.05
    tc = np.linspace(0.0, 3.0, 30001)
    cog = sg.Cogging(amplitude=a_cog, period=period)
    amps = {}
    for name, lp in (("pd", pd), ("dob", dob)):
        e = lp.simulate(tc, sg.ramp(v), cog, method="rk4").signal("e") - lp.simulate(
            tc, sg.ramp(v)
        ).signal("e")
        amps[name] = float(np.max(np.abs(e[tc >= 2.0])))
    w_cog = 2 * np.pi * v / period
    out.update(cogging_amp=amps, w_cog=w_cog, one_minus_q=float(abs(Q.one_minus_q()(1j * w_cog))))
    # DEF vs UIDO, continuous vs sampled, noise in the command
    U = dobkit.Uido(P, integrators=1, cutoff=400.0)
    tu = np.linspace(0.0, 0.5, 50001)
    du = sg.step(2.0, t0=0.2)
    yu = dobkit.Loop(P, dob=U, controller=C).simulate(tu, d=du).signal("y")
    yd = dobkit.Loop(P, dob=U.to_def(), controller=C).simulate(tu, d=du).signal("y")
    out["uido_def"] = float(np.max(np.abs(yu - yd)) / np.max(np.abs(yd)))
    yc = dob.simulate(tu, d=du).signal("y")
    peak = float(np.max(np.abs(yc)))
    out["sampled"] = {
        (ts, how): float(
            np.max(np.abs(dob.simulate(tu, d=du, dt=ts, discretization=how).signal("y") - yc))
        )
        / peak
        for ts in (1e-3, 1e-4, 1e-5)
        for how in ("zoh", "tustin")
    }
    xi = sg.noise(1e-6, bandwidth=2e4, seed=7)
    tn = np.linspace(0.0, 1.0, 100001)
    out["noise_u_std"] = {name: float(np.std(lp.simulate(tn, xi=xi).signal("u")[tn > 0.2]))
                          for name, lp in (("pd", pd), ("dob", dob))}  # fmt: skip
    return out


def time_domain_section(out_dir: Path) -> Section:
    """The DOB loop of Fig. 2 in time: friction, cogging, UIDO vs DEF, sampled data, noise."""
    res = _time_domain_runs()
    rms, pred = res["friction_rms"], res["friction_pred"]
    measured, predicted = rms["dob"] / rms["pd"], pred["dob"] / pred["pd"]
    cog = res["cogging_amp"]
    cog_ratio, omq = cog["dob"] / cog["pd"], res["one_minus_q"]
    samp, noise = res["sampled"], res["noise_u_std"]
    zoh_vs_tustin = samp[(1e-4, "zoh")] / samp[(1e-4, "tustin")]
    samp_rows = [
        f"  | {ts:g} s | {samp[(ts, 'zoh')]:.2e} | {samp[(ts, 'tustin')]:.2e} |"
        for ts in (1e-3, 1e-4, 1e-5)
    ]
    ok = (
        abs(measured / predicted - 1) < 1e-2
        and abs(cog_ratio / omq - 1) < 2e-2
        and res["uido_def"] < 1e-9
        and samp[(1e-5, "zoh")] < samp[(1e-4, "zoh")] / 7
    )
    figures: list[str] = []
    names = {"pd": "PD", "dob": "PD + DOB"}
    _line_figure(
        out_dir / "time_domain_friction.png",
        figures,
        [(res["t"], 1e6 * e, names[n]) for n, e in res["friction_errors"].items()],
        xlabel="t [s]",
        ylabel="friction part of e [um]",
    )
    body = f"""\
A direct-drive moving mass P = 1/(m s^2), m = {MASS:g} kg, with a PD controller (40 rad/s,
zeta = 0.7, derivative filter 1 ms) and a DOB with the binomial Q of eq. (18) (n_i = 1,
cutoff 400 rad/s), simulated by `dobkit.Loop` in Rust (exact discretisation for LTI runs, RK4 at
10 kHz with the nonlinear elements).

- **Coulomb friction** (1 N, exact sign) while tracking a 1 Hz sine: RMS of the friction part
  of the error {rms["pd"]:.3e} m with PD, {rms["dob"]:.3e} m with the DOB: a factor
  {1 / measured:.1f}. Eq. (16) predicts the ratio from |H_dy(j w)| = |P S_c (1 - Q)| over the odd
  harmonics of the square-wave friction force: {predicted:.5f} against {measured:.5f} simulated.
- **Cogging** (0.05 N, 4 mm pitch) at 20 mm/s, a tone at {res["w_cog"]:.1f} rad/s: steady-state
  error amplitude {cog["pd"]:.3e} m with PD, {cog["dob"]:.3e} m with the DOB; ratio
  {cog_ratio:.5f} against |1 - Q(j w)| = {omq:.5f} (P = P_n, so H_dy,DOB / H_dy,PD = 1 - Q).
- **UIDO = DEF** in time (section 3.3): the loop with `Uido(P, integrators=1, cutoff=400)`
  and with its `to_def()` give the same y to {res["uido_def"]:.1e} (relative).
- **Sampled data**: controller and DOB discretised and run every Ts, plant continuous; the
  deviation from the continuous loop after a 2 N load step, relative to its peak:

  | Ts | zoh | tustin |
  | --- | --- | --- |
{chr(10).join(samp_rows)}

  Both are first order in Ts (the held command lags half a sample whatever the discretisation),
  but zoh is {zoh_vs_tustin:.0f}x worse at Ts = 1e-4 s: it treats the sampled y as held, and the
  DOB filter Q P_n^-1 = m s^2 Q at 400 rad/s differentiates it twice. A 1 kHz drive is too slow
  for this cutoff either way.
- **Measurement noise** (1 um RMS, band-limited to 2e4 rad/s): standard deviation of the command
  u {noise["pd"]:.3g} N with PD, {noise["dob"]:.3g} N with the DOB (the price of eq. 17's T).

Checks (friction ratio to 1 %, cogging ratio to 2 %, UIDO = DEF to 1e-9, zoh deviation down
7x or more from Ts = 1e-4 to 1e-5):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"time domain: friction error cut {1 / measured:.1f}x (predicted {1 / predicted:.1f}x), "
        f"cogging {cog_ratio:.4f} vs |1-Q| {omq:.4f} ({'pass' if ok else 'FAIL'})"
    ]
    return Section(
        "The DOB loop in the time domain (Fig. 2, section 2.3)", body, figures, summary, ok
    )
