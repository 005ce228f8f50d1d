"""Report section: section 4.4's extensions.

Eq. (73), the regressor and the adaptive controller, continuous-time controllers, and Monte
Carlo batches in SIMD lanes.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from dobkit.report._common import Section, _line_figure

if TYPE_CHECKING:
    from dobkit.robots import SerialChain


def _seven_dof() -> tuple[SerialChain, SerialChain]:
    """A 7-DOF chain with tilted frames and full inertias, and a model 30 % off."""
    from dobkit.robots import SerialChain

    rng = np.random.default_rng(0)
    axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
    pos = np.column_stack([rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.05, 0.05, 7),
                           rng.uniform(0.1, 0.3, 7)])  # fmt: skip
    rot = []
    for _ in range(7):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        a = rng.uniform(-0.5, 0.5)
        rot.append(np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx)
    inertia = np.array([np.diag(rng.uniform(0.03, 0.05, 3)) for _ in range(7)])
    chain = SerialChain(pos, np.array(rot), axes, rng.uniform(0.5, 3.0, 7),
                        rng.uniform(-0.05, 0.1, (7, 3)), inertia,
                        joint_pos=rng.uniform(-0.02, 0.02, (7, 3)))  # fmt: skip
    scale = np.repeat(np.where(np.arange(7) % 2 == 0, 1.3, 0.7), 10)
    return chain, chain.from_parameters(scale * chain.parameters())


def robots_extended_section(out_dir: Path) -> Section:
    """Eq. (73), the regressor, the Slotine-Li controller, continuous time and SIMD batches."""
    import dobkit
    from dobkit.robots import (
        AdaptivePassivityController,
        ComputedTorqueController,
        DobTrackingController,
        Trajectory,
        TwoLinkArm,
        simulate,
        simulate_batch,
    )

    dt = 1e-3
    arm = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
    traj = Trajectory.sinusoid(c=(0.2, -0.4), a=(0.5, 0.3), w=(2.0, 3.0), phi=(0.0, 0.5))

    # eq. (73): integral action in the law, computed torque holding a point against a load
    kp, kd, ki = 400.0, 40.0, 2000.0
    f1 = dobkit.tf([-1.0, 0.0], [kd, kp, ki])  # F1^-1 = -(kp + kd s + ki/s)
    hold = Trajectory.sinusoid(c=(0.2, -0.4), a=(0.0, 0.0), w=(1.0, 1.0))
    load, lam = np.array([1.0, -0.5]), np.array([20.0, 25.0])
    e71 = simulate(arm, ComputedTorqueController(1.0, lam, hold, model=arm), t_final=8.0, dt=dt,
                   constant=load).e[:, -1]  # fmt: skip
    e73 = simulate(arm, ComputedTorqueController(F1=f1, trajectory=hold, model=arm, dt=dt),
                   t_final=8.0, dt=dt, constant=load).e[:, -1]  # fmt: skip
    want = np.zeros(2)
    for _ in range(60):  # e = -Lambda^-2 M(q_d + e)^-1 d, a fixed point
        want = -np.linalg.solve(arm.mass_matrix(np.array([0.2, -0.4]) + want), load) / lam**2
    closed_71 = float(np.abs(e71 - want).max() / np.abs(want).max())
    # eq. (71) written as eq. (73): the same run
    dob71 = DobTrackingController((0.5, 0.1), (0.01, 0.02), 0.9, lam, traj, dt=dt)
    f71 = [dobkit.tf([-1.0], [2 * 0.9 * lam[i], lam[i] ** 2]) for i in range(2)]
    dob73 = DobTrackingController((0.5, 0.1), (0.01, 0.02), F1=f71, trajectory=traj, dt=dt)
    same = float(np.abs(simulate(arm, dob71, t_final=2.0, dt=dt).q
                        - simulate(arm, dob73, t_final=2.0, dt=dt).q).max())  # fmt: skip

    # the regressor on the 7-DOF chain: Y theta against the inverse dynamics
    chain, guess = _seven_dof()
    theta = chain.parameters()
    rng = np.random.default_rng(1)
    q, qd, qd_r, qdd_r = (rng.uniform(-1, 1, 7) for _ in range(4))
    y = chain.regressor(q, qd, qd_r, qdd_r)
    ref = chain.mass_matrix(q) @ qdd_r + chain.coriolis_matrix(q, qd) @ qd_r + chain.gravity(q)
    y_err = float(np.abs(y @ theta - ref).max() / np.abs(ref).max())

    # Slotine-Li against the DOB on the same model error, 60 s
    w = np.array([0.9, 1.3, 1.7, 2.2, 2.7, 3.1, 3.6])
    traj7 = Trajectory.sinusoid(c=np.zeros(7), a=0.6 * np.ones(7), w=w, phi=np.linspace(0, 2, 7))
    adaptive = AdaptivePassivityController(model=guess, lam=10.0, K_d=20.0, Gamma=5.0,
                                           trajectory=traj7, dt=dt)  # fmt: skip
    mbar7 = 0.2 * np.diag(chain.mass_matrix(np.zeros(7)))
    dob7 = DobTrackingController(mbar7, 0.01, 0.9, 20.0, traj7, model=guess, dt=dt)
    fixed = AdaptivePassivityController(model=guess, lam=10.0, K_d=20.0, Gamma=1e-12,
                                        trajectory=traj7, dt=dt)  # fmt: skip
    runs = {name: simulate(chain, c, t_final=60.0, dt=dt, signals=("e",))
            for name, c in (("adaptive (Slotine-Li)", adaptive), ("DOB (section 4)", dob7),
                            ("passivity, no adaptation", fixed))}  # fmt: skip
    late = {k: float(np.abs(r.e[:, -5000:]).max()) for k, r in runs.items()}

    def torque_error(th: np.ndarray) -> float:
        worst = 0.0
        for t in np.linspace(60.0, 67.0, 100):
            qq, vv, aa = traj7(t)
            learnt_tau = chain.regressor(qq, vv, vv, aa) @ th
            worst = max(worst, float(np.abs(learnt_tau - chain.inverse_dynamics(qq, vv, aa)).max()))
        return worst

    learnt = torque_error(runs["adaptive (Slotine-Li)"].controller.theta_hat)
    start = torque_error(guess.parameters())
    cont = simulate(chain, adaptive, t_final=60.0, dt=dt, signals=("e",), control="continuous")
    learnt_cont = torque_error(cont.controller.theta_hat)
    # a constant load the adaptive law does not model, two-link arm with friction
    chain2 = arm.to_chain()
    guess2 = chain2.from_parameters(0.7 * chain2.parameters())
    a2 = AdaptivePassivityController(model=guess2, lam=10.0, K_d=5.0, Gamma=2.0,
                                     trajectory=traj, dt=dt)  # fmt: skip
    d2 = DobTrackingController((0.1, 0.05), 0.01, 1.0, 20.0, traj, model=guess2, dt=dt)

    def late2(c: object, d: list[float]) -> float:
        run = simulate(arm, c, t_final=20.0, dt=dt, constant=d, coulomb=(0.3, 0.2))
        return float(np.abs(run.e[:, -2000:]).max())

    loads = {n: (late2(c, [0.0, 0.0]), late2(c, [2.0, -1.0])) for n, c in
             (("adaptive", a2), ("DOB", d2))}  # fmt: skip

    # continuous time: the DOB with the exact model follows eq. (72); sampling is O(dt)
    zeta, lam0 = 0.7, 20.0
    e0 = np.array([0.05, -0.03])
    q0, v0, _ = traj(0.0)
    wd = lam0 * np.sqrt(1 - zeta**2)

    def e_closed(t: np.ndarray) -> np.ndarray:
        env = np.exp(-zeta * lam0 * t) * (np.cos(wd * t) + zeta * lam0 / wd * np.sin(wd * t))
        return e0[:, None] * env

    def sampled_error(step: float, control: str) -> float:
        c = DobTrackingController((0.5, 0.1), (0.01, 0.02), zeta, lam0, traj, model=arm, dt=step)
        r = simulate(arm, c, t_final=0.4, dt=step, q0=q0 + e0, qd0=v0, signals=("e",),
                     control=control)  # fmt: skip
        return float(np.abs(r.e - e_closed(r.t)).max())

    cont_err = sampled_error(1e-3, "continuous")
    order = [(h, sampled_error(h, "sampled")) for h in (4e-3, 2e-3, 1e-3)]

    # a Monte Carlo batch: 2000 payloads in SIMD lanes against the same runs one by one
    n = 2000
    arms = [TwoLinkArm(m=(1.3, 0.8 + 0.5 * k / n), l=(0.6, 0.45), lc=(0.3, 0.2),
                       inertia=(0.04, 0.02)) for k in range(n)]  # fmt: skip
    dobs = [DobTrackingController((0.5, 0.1), (0.01, 0.02), 0.9, lam, traj, dt=dt)] * n
    t0 = time.perf_counter()
    batch = simulate_batch(arms, dobs, t_final=1.0, dt=dt, threads=1, signals=("e",))
    t_batch = (time.perf_counter() - t0) / (n * 1000) * 1e9
    t0 = time.perf_counter()
    singles = [simulate(a, dobs[0], t_final=1.0, dt=dt, signals=("e",)).e for a in arms[:200]]
    t_single = (time.perf_counter() - t0) / (200 * 1000) * 1e9
    errors = batch.signals["e"]
    identical = all(np.array_equal(errors[i], e) for i, e in enumerate(singles))
    # and the 7-DOF chain: 48 hand payloads (1-2x) under the DOB with the nominal model
    chain7, _ = _seven_dof()
    theta = chain7.parameters()
    chains = [chain7.from_parameters(np.concatenate([theta[:60], s * theta[60:]]))
              for s in np.linspace(1.0, 2.0, 48)]  # fmt: skip
    traj7 = Trajectory.sinusoid(np.zeros(7), 0.3, np.linspace(0.9, 3.6, 7), np.linspace(0, 2, 7))
    dob7 = DobTrackingController(0.2 * np.diag(chain7.mass_matrix(np.zeros(7))), 0.01, 0.9,
                                 20.0, traj7, model=chain7, dt=dt)  # fmt: skip
    t0 = time.perf_counter()
    batch7 = simulate_batch(chains, dob7, t_final=1.0, dt=dt, threads=1, signals=("e",))
    t_batch7 = (time.perf_counter() - t0) / (48 * 1000) * 1e6
    t0 = time.perf_counter()
    singles7 = [simulate(c, dob7, t_final=1.0, dt=dt, signals=("e",)).e for c in chains[:8]]
    t_single7 = (time.perf_counter() - t0) / (8 * 1000) * 1e6
    identical = identical and all(
        np.array_equal(batch7.signals["e"][i], e) for i, e in enumerate(singles7)
    )

    ratios = [order[i][1] / order[i + 1][1] for i in range(2)]
    ok = (
        closed_71 < 1e-9
        and float(np.abs(e73).max()) < 1e-9 * float(np.abs(want).max())
        and same < 1e-12
        and y_err < 1e-13
        and late["adaptive (Slotine-Li)"] < late["passivity, no adaptation"] / 50
        and learnt < 0.15 * start
        and abs(loads["DOB"][1] - loads["DOB"][0]) < 0.02 * loads["DOB"][0]
        and cont_err < 1e-9
        and all(1.8 < r < 2.2 for r in ratios)
        and identical
    )
    figures: list[str] = []
    _line_figure(
        out_dir / "robot_adaptive.png",
        figures,
        [(r.t, np.abs(r.e).max(axis=0) + 1e-12, name) for name, r in runs.items()],
        xlabel="t [s]",
        ylabel="max_i |e_i| [rad]",
        logy=True,
        legend_size=7,
    )
    order_rows = "\n".join(f"| {h * 1e3:.0f} ms | {err:.3e} |" for h, err in order)
    body = f"""\
**Eq. (73), the general linear law** `u_a = F1^-1(s) e + F2^-1(s) q_d`, for the DOB, passivity
and computed-torque controllers (`F1=`, `F2=`; F2 defaults to 1/s^2). Derived condition (the
paper's "strictly proper and stable" is not met by eq. (71) itself, whose F2 = 1/s^2): with
F1^-1 = n1/d1 the roots of s^2 d1 - n1 must be in the open left half plane; it is what the
passivity bound on e needs too. Eq. (71) written as eq. (73) gives the same run to {same:.1e} rad.
A law with integral action, F1^-1 = -(kp + kd s + ki/s), holding a point against a load with
computed torque (no DOB): eq. (71) settles at e = -Lambda^-2 M^-1 d (closed form, matched to
{closed_71:.1e}), eq. (73) at |e| = {float(np.abs(e73).max()):.1e} rad.

**Regressor** `Y(q, qd, qd_r, qdd_r)`, 7 x 70 on a 7-DOF chain: `Y theta` against M qdd_r + C qd_r
+ G from their own algorithms: {y_err:.1e} relative.

**Slotine-Li adaptive passivity controller** (`AdaptivePassivityController`) on the 7-DOF chain,
every link's parameters 30 % off, 60 s of sinusoids at seven frequencies (RK4 at 1 kHz), beside
the DOB controller of section 4 with the same wrong model as its feedforward:

| controller | max abs error, last 5 s [rad] |
| --- | --- |
{chr(10).join(f"| {k} | {v:.2e} |" for k, v in late.items())}

The learnt torque `Y theta_hat` is within {learnt:.2f} N m of the true one along the motion
(the initial guess: {start:.2f} N m; torques up to about 55 N m); the controller run in continuous
time gets to {learnt_cont:.2f} N m. On the two-link arm with friction, a constant load of
(2, -1) N m moves the DOB's late error from {loads["DOB"][0]:.3e} to {loads["DOB"][1]:.3e} rad (it
estimates the load: the check) and the adaptive controller's from {loads["adaptive"][0]:.3e} to
{loads["adaptive"][1]:.3e} rad: the load is outside its model and enters its parameter update,
which here happens to absorb it in the gravity terms (on a lighter arm, in the tests, its error
grows by a third).

**Continuous-time controllers** (`control="continuous"`): the DOB with the exact model, started
off the trajectory, keeps e_v = 0, so the error is the closed-form solution of eq. (72): matched
to {cont_err:.1e} rad. The sampled controller converges to it at O(dt):

| dt | max abs error against eq. (72) [rad] |
| --- | --- |
{order_rows}

(ratios {ratios[0]:.2f}, {ratios[1]:.2f}.)

**Monte Carlo batch in SIMD lanes**: {n} payloads, 1 s each, tracking errors only, one thread:
{t_batch:.0f} ns per run-step against {t_single:.0f} ns per step one run at a time. The 7-DOF
chain, 48 hand payloads (1-2x) under the DOB with the nominal model: {t_batch7:.2f} us per
run-step against {t_single7:.2f} us ({t_single7 / t_batch7:.1f}x; eight chains per group of
lanes, each its own parameters). Every batch is its single runs bit for bit: {identical}.

Checks: **{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"robots II: eq. (73) integral action e = {float(np.abs(e73).max()):.0e}; regressor "
        f"{y_err:.0e}; adaptive {late['adaptive (Slotine-Li)']:.1e} rad vs "
        f"{late['passivity, no adaptation']:.1e} unadapted; O(dt) ratios {ratios[0]:.2f}, "
        f"{ratios[1]:.2f}; SIMD batch {t_single / t_batch:.1f}x ({'pass' if ok else 'FAIL'})"
    ]
    return Section("Robots: eq. (73), adaptive control, continuous time, SIMD batches",
                   body, figures, summary, ok)  # fmt: skip
