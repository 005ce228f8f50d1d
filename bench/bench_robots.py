"""Robot simulation and dynamics, dobkit against MuJoCo and Pinocchio.

(a) The two-link DOB tracking loop (sections 4.1-4.3, no feedforward model: the Remark of
    section 4.4), RK4 at 1 kHz for 10 s: `dobkit.robots.simulate` (Rust) against a MuJoCo RK4
    `mj_step` loop running the same control law written in numpy, and against `mj_step` alone
    with a constant control (the simulator's own floor). The two runs are checked to agree.
(b) Nanoseconds per step of (a) beside a flop-count floor.
(c) RNEA, the mass matrix and the joint-torque regressor of a 7-DOF chain, one call at a time
    from Python: dobkit `SerialChain.inverse_dynamics` / `.mass_matrix` / `.regressor`
    against Pinocchio's `rnea` / `crba` / `computeJointTorqueRegressor` (the model built from
    the same table; results and inertial parameters checked to agree).
(d) 1000 closed-loop runs of the two-link arm (1 s each) by `dobkit.robots.simulate_batch` on
    1 and on 2 threads.
(e) A Monte Carlo batch of 10,000 two-link runs in SIMD lanes against the single-run path;
    (e') the same for a 7-DOF chain. (f) The adaptive controller's step against the DOB's.

    python -m pip install ".[bench]"
    python bench/bench_robots.py [loop dynamics batch lanes lanes_chain adaptive]
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import pinocchio as pin

from dobkit.mujoco import load
from dobkit.robots import (
    AdaptivePassivityController,
    DobTrackingController,
    SerialChain,
    Trajectory,
    TwoLinkArm,
    simulate,
    simulate_batch,
)

ARM = TwoLinkArm(m=(1.3, 0.8), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
C, A, W, PHI = (0.2, -0.4), (0.5, 0.3), (2.0, 3.0), (0.0, 0.5)
TRAJ = Trajectory.sinusoid(C, A, W, PHI)
MBAR, TAU, ZETA, LAM = np.array([0.5, 0.1]), np.array([0.01, 0.02]), 0.9, np.array([20.0, 25.0])


def controller(dt):
    return DobTrackingController(mbar=MBAR, tau=TAU, zeta=ZETA, lam=LAM, trajectory=TRAJ, dt=dt)


def mujoco_loop(model, data, dt, steps):
    """The DOB law of sections 4.1-4.3 in numpy (designed on the ZOH-sampled nominal plant), in a
    MuJoCo RK4 loop.
    """
    c, a, w, phi = (np.array(v) for v in (C, A, W, PHI))
    decay = np.expm1(-dt / TAU)
    kv = -MBAR * decay / dt  # the sampled DOB's velocity gain (-> Mbar / tau as dt -> 0)
    q0 = c + a * np.sin(phi)
    qd0 = a * w * np.cos(phi)
    data.qpos[:], data.qvel[:] = q0, qd0
    x_f = kv * qd0
    q_out = np.empty((2, steps))
    for k in range(steps):
        t = k * dt
        th = w * t + phi
        q, qd = data.qpos, data.qvel
        q_out[:, k] = q
        u_a = -a * w * w * np.sin(th) - 2 * ZETA * LAM * (qd - a * w * np.cos(th)) \
            - LAM * LAM * (q - c - a * np.sin(th))  # fmt: skip
        d_hat = kv * qd - x_f
        data.ctrl[:] = MBAR * u_a - d_hat
        x_f = x_f - decay * MBAR * u_a
        mujoco.mj_step(model, data)
    return q_out


def closed_loop(dt=1e-3, t_final=10.0):
    steps = round(t_final / dt)
    model, data = load(ARM, timestep=dt)

    def bare():
        data.qpos[:], data.qvel[:], data.ctrl[:] = 0.0, 0.0, 0.1
        for _ in range(steps):
            mujoco.mj_step(model, data)

    # interleaved rounds (10 dobkit runs, one MuJoCo loop, one bare mj_step loop each): a slow
    # spell of this shared VM then hits all alike. The best of 60 short runs favours the short
    # one, so the medians are printed beside the best times.
    times = {"ours": [], "mj": [], "bare": []}
    for _ in range(6):
        for _ in range(10):
            t0 = time.perf_counter()
            run = simulate(ARM, controller(dt), t_final=t_final, dt=dt)
            times["ours"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        q_mj = mujoco_loop(model, data, dt, steps)
        times["mj"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        bare()
        times["bare"].append(time.perf_counter() - t0)
    dev = float(np.max(np.abs(run["q"] - q_mj)))
    t_ours, t_mj, t_step = (min(times[k]) for k in ("ours", "mj", "bare"))
    m_ours, m_mj, m_step = (float(np.median(times[k])) for k in ("ours", "mj", "bare"))
    ns = t_ours / steps * 1e9
    # floor: per RK4 stage the closed-form forward dynamics (M, C qd + G, a 2x2 solve with one
    # division: ~35 flops) after two sincos (~30 flops each in libm's kernel polynomials); two
    # more sincos for the trajectory, ~50 flops of RK4 combinations, ~40 for the law and the
    # DOB: ~530 flops per step, ~90 ns at 2 flops per cycle and ~3 GHz. A hand-fused version of
    # this loop (every constant inlined, no outputs) measured 86-92 ns on this VM.
    print(f"(a) two-link DOB tracking loop, RK4, {steps} steps at dt = {dt:g}")
    print(f"  dobkit robots.simulate (Rust)    {t_ours * 1e3:8.2f} ms   1.0   ({ns:.0f} ns/step)")
    print(f"  MuJoCo mj_step loop + numpy law  {t_mj * 1e3:8.1f} ms   {t_mj / t_ours:.0f}x slower"
          f"   (max |q_dobkit - q_mujoco| {dev:.1e} rad)")  # fmt: skip
    print(
        f"  MuJoCo mj_step alone             {t_step * 1e3:8.1f} ms   {t_step / t_ours:.1f}x slower"
    )
    print(
        f"  medians: dobkit {m_ours * 1e3:.2f} ms, MuJoCo loop {m_mj * 1e3:.1f} ms "
        f"({m_mj / m_ours:.0f}x), mj_step alone {m_step * 1e3:.1f} ms ({m_step / m_ours:.1f}x)"
    )
    print(f"(b) {ns:.0f} ns/step against a floor of ~90 ns (see the comment in the script)")


def chain7(seed=0):
    rng = np.random.default_rng(seed)
    axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
    pos = np.column_stack([rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.05, 0.05, 7),
                           rng.uniform(0.1, 0.3, 7)])  # fmt: skip
    rot = []
    for _ in range(7):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        ang = rng.uniform(-0.5, 0.5)
        rot.append(np.eye(3) + np.sin(ang) * kx + (1 - np.cos(ang)) * kx @ kx)
    inertia = np.array([np.diag(rng.uniform(0.03, 0.05, 3)) for _ in range(7)])
    return SerialChain(pos, np.array(rot), axes, rng.uniform(0.5, 3.0, 7),
                       rng.uniform(-0.05, 0.1, (7, 3)), inertia,
                       joint_pos=rng.uniform(-0.02, 0.02, (7, 3)))  # fmt: skip


def pinocchio_model(chain):
    """The same chain in Pinocchio: joint frames at the joint points, axes unaligned."""
    model = pin.Model()
    model.gravity.linear = np.array(chain.gravity_vector)
    parent, prev_jp = 0, np.zeros(3)
    for i in range(chain.n_joints):
        jp = chain.joint_pos[i]
        placement = pin.SE3(chain.rot[i], chain.pos[i] - prev_jp + chain.rot[i] @ jp)
        jid = model.addJoint(parent, pin.JointModelRevoluteUnaligned(chain.axis[i]), placement,
                             f"j{i}")  # fmt: skip
        inertia = pin.Inertia(chain.mass[i], chain.com[i] - jp, chain.inertia[i])
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent, prev_jp = jid, jp
    return model


def dynamics(n=20000):
    chain = chain7()
    model = pinocchio_model(chain)
    data = model.createData()
    rng = np.random.default_rng(1)
    q, v, a = (rng.uniform(-1, 1, 7) for _ in range(3))
    dev_m = np.max(np.abs(pin.crba(model, data, q) - chain.mass_matrix(q)))
    dev_t = np.max(np.abs(pin.rnea(model, data, q, v, a) - chain.inverse_dynamics(q, v, a)))
    y_pin = pin.computeJointTorqueRegressor(model, data, q, v, a)
    dev_y = np.max(np.abs(y_pin - chain.regressor(q, v, v, a))) / np.abs(y_pin).max()
    theta_pin = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, 8)])
    dev_p = np.max(np.abs(theta_pin - chain.parameters()))

    calls = {
        "rnea": lambda: chain.inverse_dynamics(q, v, a),
        "pin_rnea": lambda: pin.rnea(model, data, q, v, a),
        "m": lambda: chain.mass_matrix(q),
        "pin_m": lambda: pin.crba(model, data, q),
        "y": lambda: chain.regressor(q, v, v, a),
        "pin_y": lambda: pin.computeJointTorqueRegressor(model, data, q, v, a),
        "y_r": lambda: chain.regressor(q, v, 0.5 * v, a),
    }
    # each in turn, 8 rounds of n/4 calls, best round (a slow spell hits all four alike)
    per_call = {k: np.inf for k in calls}
    for _ in range(8):
        for k, f in calls.items():
            t0 = time.perf_counter()
            for _ in range(n // 4):
                f()
            per_call[k] = min(per_call[k], (time.perf_counter() - t0) / (n // 4) * 1e6)
    t_rnea, t_pin_rnea, t_m, t_pin_m, t_y, t_pin_y, t_y_r = per_call.values()
    print("(c) 7-DOF chain, one call from Python (agreement: M "
          f"{dev_m:.1e}, RNEA {dev_t:.1e}, regressor {dev_y:.1e} relative, "
          f"theta {dev_p:.1e})")  # fmt: skip
    print(f"  inverse dynamics: dobkit {t_rnea:.2f} us, Pinocchio rnea {t_pin_rnea:.2f} us "
          f"-> ratio {t_rnea / t_pin_rnea:.2f}")  # fmt: skip
    print(f"  mass matrix:      dobkit {t_m:.2f} us, Pinocchio crba {t_pin_m:.2f} us "
          f"-> ratio {t_m / t_pin_m:.2f}")  # fmt: skip
    print(f"  regressor:        dobkit {t_y:.2f} us, Pinocchio computeJointTorqueRegressor "
          f"{t_pin_y:.2f} us -> ratio {t_y / t_pin_y:.2f}; with qd_r != qd (polarised, "
          f"Slotine-Li) {t_y_r:.2f} us")  # fmt: skip


def batch(n=1000, dt=1e-3):
    ctls = [DobTrackingController(mbar=MBAR, tau=TAU * s, zeta=ZETA, lam=LAM, trajectory=TRAJ,
                                  dt=dt) for s in np.linspace(0.5, 2.0, n)]  # fmt: skip
    print(f"(d) batch of {n} two-link runs, 1000 steps each")
    cases = (("all five signals", None, False), ("tracking errors only", ("e",), False),
             ("all five, into reused arrays (out=)", None, True))  # fmt: skip
    for label, signals, reuse in cases:
        # alternating 1- and 2-thread runs, best of each: a slow spell of this shared VM's
        # second vCPU then hits both alike
        times, out = {1: [], 2: []}, {}
        for th in (1, 2):  # untimed first call: the arrays that out= then reuses
            out[th] = simulate_batch(ARM, ctls, t_final=1.0, dt=dt, threads=th, signals=signals)
        for _ in range(11):
            for th in (1, 2):
                arrays = {k: v for k, v in out[th].items() if k != "t"} if reuse else None
                out[th] = None  # freed before the clock starts (unless reused)
                t0 = time.perf_counter()
                out[th] = simulate_batch(ARM, ctls, t_final=1.0, dt=dt, threads=th,
                                         signals=signals, out=arrays)  # fmt: skip
                times[th].append(time.perf_counter() - t0)
        (t1, b1), (t2, b2) = ((min(times[th]), out[th]) for th in (1, 2))
        same = all(np.array_equal(b1[k], b2[k]) for k in b1)
        print(f"  {label}: 1 thread {t1 * 1e3:6.1f} ms, 2 threads {t2 * 1e3:6.1f} ms, "
              f"speed-up {t1 / t2:.2f}x, identical results: {same}")  # fmt: skip


def lanes(n=10_000, singles=500, dt=1e-3):
    """(e) The Monte Carlo batch in SIMD lanes against the single-run path, one thread."""
    rng = np.random.default_rng(7)
    ctls = [DobTrackingController(mbar=MBAR, tau=TAU * s, zeta=ZETA, lam=LAM, trajectory=TRAJ,
                                  dt=dt) for s in rng.uniform(0.5, 2.0, n)]  # fmt: skip
    arms = [TwoLinkArm(m=(1.3, 0.8 + p), l=(0.6, 0.45), lc=(0.3, 0.2), inertia=(0.04, 0.02))
            for p in rng.uniform(0.0, 0.5, n)]  # fmt: skip
    opts = dict(t_final=1.0, dt=dt, signals=("e",))
    steps = 1000
    batch = simulate_batch(arms, ctls, threads=1, **opts)  # untimed: its arrays for out=
    times = {"batch": [], "out": [], "single": []}
    for _ in range(5):
        t0 = time.perf_counter()
        fresh = simulate_batch(arms, ctls, threads=1, **opts)
        times["batch"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate_batch(arms, ctls, threads=1, out=batch, **opts)
        times["out"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        pairs = zip(arms[:singles], ctls[:singles], strict=True)
        singles_e = [simulate(a, c, **opts)["e"] for a, c in pairs]
        times["single"].append(time.perf_counter() - t0)
    same = all(np.array_equal(fresh["e"][i], e) for i, e in enumerate(singles_e))
    ns = {k: min(v) / ((n if k != "single" else singles) * steps) * 1e9 for k, v in times.items()}
    print(f"(e) {n} two-link runs of {steps} steps, tracking errors only, one thread "
          f"(batch identical to the single runs: {same})")  # fmt: skip
    print(f"  single-run path: {ns['single']:.1f} ns/step; batch: {ns['batch']:.1f} ns/run-step "
          f"({ns['single'] / ns['batch']:.2f}x), into reused arrays (out=): {ns['out']:.1f} "
          f"({ns['single'] / ns['out']:.2f}x)")  # fmt: skip


def lanes_chain(n=400, singles=40, dt=1e-3):
    """(e') The same for the 7-DOF chain: a payload study, the DOB with the nominal model."""
    chain = chain7()
    theta = chain.parameters()
    rng = np.random.default_rng(8)
    arms = [chain.from_parameters(np.concatenate([theta[:60], s * theta[60:]]))
            for s in rng.uniform(1.0, 2.0, n)]  # fmt: skip
    w = [0.9, 1.3, 1.7, 2.2, 2.7, 3.1, 3.6]
    traj = Trajectory.sinusoid(np.zeros(7), 0.3 * np.ones(7), w, np.linspace(0, 2, 7))
    mbar = 0.2 * np.diag(chain.mass_matrix(np.zeros(7)))
    dob = DobTrackingController(mbar=mbar, tau=0.01, zeta=0.9, lam=20.0, trajectory=traj,
                                model=chain, dt=dt)  # fmt: skip
    opts = dict(t_final=1.0, dt=dt, signals=("e",))
    steps = 1000
    times = {"batch": [], "single": []}
    for _ in range(3):
        t0 = time.perf_counter()
        batch = simulate_batch(arms, dob, threads=1, **opts)
        times["batch"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        singles_e = [simulate(a, dob, **opts)["e"] for a in arms[:singles]]
        times["single"].append(time.perf_counter() - t0)
    same = all(np.array_equal(batch["e"][i], e) for i, e in enumerate(singles_e))
    us = {k: min(v) / ((n if k == "batch" else singles) * steps) * 1e6 for k, v in times.items()}
    print(f"(e') {n} 7-DOF chain runs of {steps} steps (DOB with the nominal model, payload "
          f"1-2x), tracking errors only, one thread (batch identical to the single runs: "
          f"{same})")  # fmt: skip
    print(f"  single-run path: {us['single']:.2f} us/step; batch: {us['batch']:.2f} "
          f"us/run-step ({us['single'] / us['batch']:.2f}x)")  # fmt: skip


def adaptive(seconds=2.0, dt=1e-3):
    """(f) The adaptive controller's closed loop per step against the DOB controller's."""
    chain = chain7()
    theta = chain.parameters()
    guess = chain.from_parameters(theta * np.repeat(np.where(np.arange(7) % 2, 0.7, 1.3), 10))
    w = [0.9, 1.3, 1.7, 2.2, 2.7, 3.1, 3.6]
    traj = Trajectory.sinusoid(np.zeros(7), 0.6 * np.ones(7), w, np.linspace(0, 2, 7))
    two = TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    rows = []
    for name, robot, model, tr, mbar in (
        ("7-DOF chain", chain, guess, traj, 0.2 * np.diag(chain.mass_matrix(np.zeros(7)))),
        ("two-link arm", two, two.to_chain().from_parameters(0.7 * two.to_chain().parameters()),
         TRAJ, MBAR),
    ):  # fmt: skip
        adapt = AdaptivePassivityController(model=model, lam=10.0, K_d=20.0, Gamma=5.0,
                                            trajectory=tr, dt=dt)  # fmt: skip
        dob = DobTrackingController(mbar=mbar, tau=0.01, zeta=0.9, lam=20.0, trajectory=tr,
                                    model=model, dt=dt)  # fmt: skip
        best = {"adaptive": np.inf, "dob": np.inf}
        for _ in range(5):
            for k, c in (("adaptive", adapt), ("dob", dob)):
                t0 = time.perf_counter()
                simulate(robot, c, t_final=seconds, dt=dt, signals=("e",))
                best[k] = min(best[k], time.perf_counter() - t0)
        steps = round(seconds / dt)
        us = {k: v / steps * 1e6 for k, v in best.items()}
        rows.append((name, us["adaptive"], us["dob"]))
    print("(f) closed loop per step, RK4 at 1 kHz, the controller's model 30 % off")
    for name, a, d in rows:
        print(f"  {name}: adaptive {a:.2f} us/step, DOB (same model as feedforward) {d:.2f} "
              f"us/step -> ratio {a / d:.2f}")  # fmt: skip


if __name__ == "__main__":
    import sys

    parts = {"loop": closed_loop, "dynamics": dynamics, "batch": batch, "lanes": lanes,
             "lanes_chain": lanes_chain, "adaptive": adaptive}  # fmt: skip
    for name in sys.argv[1:] or parts:
        parts[name]()
