"""Report section: DOB robot tracking control (section 4)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dobkit.report._common import Section, _line_figure


def robot_section(out_dir: Path) -> Section:
    """Section 4: the DOB tracking controller of a two-link arm and its passivity equivalent."""
    from dobkit.robots import (
        ComputedTorqueController,
        DobTrackingController,
        SerialChain,
        Sinusoid,
        Trajectory,
        TwoLinkArm,
        equivalent_passivity,
        simulate,
    )

    true = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
    model = TwoLinkArm(m=(1.1, 0.9), l=(0.6, 0.45), lc=(0.28, 0.22), inertia=(0.05, 0.02))
    traj = Sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0), phi=(0.0, 0.5))
    dt = 1e-3
    friction: dict[str, Any] = {"coulomb": (0.5, 0.3), "viscous": (0.2, 0.1)}
    rows = []
    results = {}

    def two_link_dob(tau: tuple[float, float], mdl: Any) -> DobTrackingController:
        """The report's DOB tracking controller of the two-link arm (sections 4.1-4.3)."""
        return DobTrackingController(
            mbar=(0.5, 0.1), tau=tau, zeta=0.9, lam=(20.0, 25.0), trajectory=traj, model=mdl, dt=dt
        )

    for label, tau, mdl in (
        ("DOB, tau = 10/20 ms, model feedforward", (0.01, 0.02), model),
        ("DOB, tau = 10/20 ms, no feedforward (Remark, 4.4)", (0.01, 0.02), None),
        ("slow DOB, tau = 2 s (almost no rejection)", (2.0, 2.0), model),
    ):
        ctl = two_link_dob(tau, mdl)
        run = simulate(true, ctl, t_final=4.0, dt=dt, **friction)
        rms = float(np.sqrt(np.mean(run["e"][:, 1000:] ** 2)))
        results[label] = run
        rows.append(f"| {label} | {rms:.3e} | {float(np.abs(run['tau']).max()):.3g} |")
    ct = ComputedTorqueController(zeta=0.9, lam=(20.0, 25.0), trajectory=traj, model=model)
    ct_run = simulate(true, ct, t_final=4.0, dt=dt, **friction)
    ct_rms = float(np.sqrt(np.mean(ct_run["e"][:, 1000:] ** 2)))
    results["computed torque, same model, no DOB"] = ct_run
    rows.append(
        f"| computed torque, same model, no DOB | {ct_rms:.3e} | "
        f"{float(np.abs(ct_run['tau']).max()):.3g} |"
    )
    dob_rms = float(
        np.sqrt(np.mean(results["DOB, tau = 10/20 ms, model feedforward"]["e"][:, 1000:] ** 2))
    )

    # a 7-DOF chain: 20 % mass and inertia error, Coulomb + viscous friction on every joint
    def chain(scale: float) -> SerialChain:
        axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
        mass = np.linspace(3.0, 0.6, 7) * scale
        return SerialChain(
            np.tile([0.0, 0.0, 0.2], (7, 1)), np.tile(np.eye(3), (7, 1, 1)), axes, mass,
            np.tile([0.02, 0.0, 0.1], (7, 1)),
            np.array([np.diag([0.04, 0.035, 0.02]) * mi for mi in mass]),
        )  # fmt: skip

    true7, model7 = chain(1.0), chain(0.8)
    traj7 = Trajectory.sinusoid(c=np.linspace(-0.3, 0.3, 7), a=0.3, w=np.linspace(1.0, 2.5, 7))
    fr7: dict[str, Any] = {"coulomb": 0.3, "viscous": 0.1}
    runs7 = {
        "DOB (tau = 5 ms)": simulate(true7, DobTrackingController(
            mbar=0.05, tau=0.005, zeta=0.9, lam=15.0, trajectory=traj7, model=model7, dt=dt),
            t_final=4.0, dt=dt, **fr7),
        "computed torque": simulate(true7, ComputedTorqueController(
            zeta=0.9, lam=15.0, trajectory=traj7, model=model7), t_final=4.0, dt=dt, **fr7),
    }  # fmt: skip
    rms7 = {k: float(np.sqrt(np.mean(r["e"][:, 1000:] ** 2))) for k, r in runs7.items()}
    # Section 4.4: equivalence of the torques along a closed-loop run
    ctl = two_link_dob((0.01, 0.02), model)
    run = results["DOB, tau = 10/20 ms, model feedforward"]
    q0, qd0, _ = traj(0.0)
    ctl.reset(q0, qd0)
    pas = equivalent_passivity(ctl)
    worst = 0.0
    for k in range(run["t"].size):
        q, qd = run["q"][:, k], run["qd"][:, k]
        a, b = ctl.step(k * dt, q, qd), pas.step(k * dt, q, qd)
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0))))
    cut2, cut7 = ct_rms / dob_rms, rms7["computed torque"] / rms7["DOB (tau = 5 ms)"]
    # the sampled loop's fast mode mu = lambda_max(M(q)^-1 K dt) along the motion (stable < 2)
    qs = [traj(t)[0] for t in np.linspace(0.0, 4.0, 201)]

    def mu_max(tau: tuple[float, float]) -> float:
        c = two_link_dob(tau, model)
        return max(c.fast_mode_gain(true, q) or 0.0 for q in qs)

    mu_used = mu_max((0.01, 0.02))
    tau_min = next(t for t in np.geomspace(dt, 10 * dt, 81) if mu_max((t, t)) < 2.0)
    ok = worst <= 1e-9 and cut2 >= 10 and cut7 >= 10 and mu_used < 2.0
    figures: list[str] = []
    _line_figure(
        out_dir / "robot_tracking.png",
        figures,
        [(r["t"], np.abs(r["e"][0]) + 1e-12, label) for label, r in results.items()],
        xlabel="t [s]",
        ylabel="|e_1| [rad]",
        logy=True,
        legend_size=7,
    )
    body = f"""\
A planar two-link arm (true masses 1.3/0.8 kg) tracks a sinusoid with the DOB controller of
sections 4.1-4.3: P_n = 1/(Mbar s), Q = 1/(tau s + 1) per joint (eq. 67), the feedforward of
eq. (66) from an estimated model with 15-25 % parameter errors, and the tracking law of eq. (71)
(Z = 0.9, Lambda = 20/25 rad/s), against Coulomb + viscous friction (0.5/0.3 N m, 0.2/0.1
N m s). Simulated in Rust: RK4 at 1 kHz with the torque held per step, 4 s.

| controller | RMS tracking error after 1 s [rad] | max abs torque [N m] |
| --- | --- | --- |
{chr(10).join(rows)}

With the same model and tracking law, the DOB cuts computed torque's error {cut2:.0f}x. On a
7-DOF serial chain (`SerialChain`, recursive Newton-Euler / composite rigid bodies, 20 % mass
and inertia error, 0.3 N m Coulomb + 0.1 N m s viscous friction per joint, Lambda = 15 rad/s):
RMS error {rms7["DOB (tau = 5 ms)"]:.3e} rad with the DOB (Mbar = 0.05, tau = 5 ms) against
{rms7["computed torque"]:.3e} rad with computed torque: {cut7:.0f}x (issue target: 10x).

Section 4.4: the passivity controller of eq. (70) built by `equivalent_passivity`
(sampled: K_v = Mbar (1 - e^(-dt/tau))/dt, which is eq. 69's Mbar/tau as dt -> 0, and a
forward-Euler qd_r; the DOB is designed on the ZOH-sampled nominal plant)
gives the same torques along the run: worst relative difference {worst:.1e} (limit 1e-9).
Sampling limit (derived here, not in the paper): over one sample the held torque's `-c qd`
and the law's `-M_ff 2 Z Lambda qd` (M_ff = M_hat with a model, Mbar without) multiply the
velocity error by `I - dt M(q)^-1 D`, D = diag(c) + M_ff 2 Z Lambda, so the sampled loop needs
`mu = max |lambda(dt M^-1 D)| < 2` (`fast_mode_gain`). For the controller above mu <= {mu_used:.2f}
along the motion. With equal tau on both joints mu < 2 needs tau >= {tau_min * 1e3:.1f} ms
(mbar = 0.1 exceeds M_22 = 0.052, and the joints are coupled) although `dt <= tau` allows 1 ms;
mu freezes q, and in simulation the loop is clean only from about mu <= 1.75.
Checks (equivalence to 1e-9, DOB 10x below computed torque on both robots, mu < 2):
**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"robots: DOB = passivity to {worst:.1e}; DOB vs computed torque {cut2:.0f}x (2-link), "
        f"{cut7:.0f}x (7-DOF); sampled fast mode mu <= {mu_used:.2f} < 2 "
        f"({'pass' if ok else 'FAIL'})"
    ]
    return Section("DOB robot tracking control (section 4)", body, figures, summary, ok)
