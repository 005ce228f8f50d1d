"""Time-domain simulation of the DOB loop of Fig. 2, dobkit vs python-control and scipy.

Loop: plant 1/(m s^2) (m = 0.5), PD controller 400 + 40 s/(1e-3 s + 1), Q of eq. (18) with
n_i = 1, rho_q = 3 (third order), cutoff 200 rad/s; six states in all.

(a) LTI, 1e6 steps of 1e-5 s, a sine reference. dobkit `Loop.simulate` (exact discretisation of
    the whole loop; first-order hold to match python-control, which interpolates inputs
    linearly) recording y, against `control.forced_response` and `scipy.signal.lsim` on the
    same closed loop built by `control.interconnect`, and `scipy.signal.lfilter` on the
    ZOH-discretised closed-loop transfer function (a C loop over a difference equation: the
    floor of what any stepping can cost).
(b) With Coulomb friction (tanh-smoothed, v_s = 1e-3) and actuator saturation (|u| <= 20):
    10 s at 1 kHz. dobkit RK4 (2 substeps, inputs linear between samples) against
    `control.input_output_response` on the same interconnection with a nonlinear plant block
    (solve_ivp, RK45, rtol 1e-8; about 5 minutes).
(c) A batch of 1000 such nonlinear loops (cutoffs 100..400 rad/s), 1 s each at 1 kHz:
    `dobkit.simulate_batch` on 1 and on 2 threads.

    python -m pip install ".[bench]"
    python bench/bench_simulation.py
"""

from __future__ import annotations

import time

import control as ct
import numpy as np
import scipy.signal

import dobkit
from dobkit import signals as sg

M = 0.5
P = dobkit.tf([1.0], [M, 0.0, 0.0])
C = dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
FC, VS, LIMIT = 0.5, 1e-3, 20.0


def best(f, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def interconnect(q, nonlinear=False):
    def block(g, i, o):
        return ct.tf(list(g.num), list(g.den), inputs=i, outputs=o)

    if nonlinear:
        # states (position, velocity); u_p = sat(u) + d - Fc tanh(v / v_s)
        def f(t, x, u, params):
            up = np.clip(u[0], -LIMIT, LIMIT) + u[1] - FC * np.tanh(x[1] / VS)
            return [x[1], up / M]

        plant = ct.nlsys(f, lambda t, x, u, params: [x[0], np.clip(u[0], -LIMIT, LIMIT)],
                         inputs=["u", "d"], outputs=["y", "uo"], states=2)  # fmt: skip
        q_in = "uo"
    else:
        plant = ct.summing_junction(["u", "d"], "up")
        q_in = "u"
    parts = [
        block(C, "e", "ua"),
        block(q, q_in, "qu"),
        block(q.QPn_inv(P), "ym", "qpy"),
        ct.summing_junction(["y", "xi"], "ym"),
        ct.summing_junction(["r", "-ym"], "e"),
        ct.summing_junction(["ua", "-qpy", "qu"], "u"),
    ]
    if nonlinear:
        parts.append(plant)
    else:
        parts += [plant, block(P, "up", "y")]
    return ct.interconnect(parts, inputs=["r", "d", "xi"], outputs=["y"])


def lti(n_steps=1_000_000):
    q = dobkit.design_q(P, cutoff=200.0, integrators=1, relative_degree=3)
    loop = dobkit.Loop(P, dob=q, controller=C)
    t = np.linspace(0.0, n_steps * 1e-5, n_steps + 1)
    r = np.sin(10.0 * t)
    sys = interconnect(q)
    t_ours, ours = best(lambda: loop.simulate(t, r, hold="foh", signals=("y",)).y)
    t_all, _ = best(lambda: loop.simulate(t, r, hold="foh"))
    u = np.vstack([r, 0 * t, 0 * t])
    t_ct, ref = best(lambda: ct.forced_response(sys, t, u).outputs, repeat=1)
    abcd = (sys.A, sys.B[:, :1], sys.C, sys.D[:, :1])
    t_lsim, lsim = best(lambda: scipy.signal.lsim(abcd, r, t)[1], repeat=1)
    num, den = scipy.signal.ss2tf(*abcd)
    bd, ad = scipy.signal.cont2discrete((num, den), 1e-5, method="zoh")[:2]
    t_lf, _ = best(lambda: scipy.signal.lfilter(bd.ravel(), ad, r))
    dev = np.max(np.abs(ours - ref)) / np.max(np.abs(ref))
    dev_lsim = np.max(np.abs(lsim - ref)) / np.max(np.abs(ref))
    print(f"(a) LTI loop, {n_steps:.0e} steps, {loop.nstates} states")
    print(f"  dobkit Loop.simulate (y)        {t_ours * 1e3:9.1f} ms   1.0")
    print(f"  dobkit Loop.simulate (7 signals) {t_all * 1e3:8.1f} ms   {t_all / t_ours:.2f}x")
    print(f"  control.forced_response         {t_ct * 1e3:9.1f} ms   {t_ct / t_ours:.0f}x slower"
          f"  (max rel. deviation from dobkit {dev:.1e})")  # fmt: skip
    print(f"  scipy.signal.lsim               {t_lsim * 1e3:9.1f} ms   "
          f"{t_lsim / t_ours:.0f}x slower"
          f"  (deviation from forced_response {dev_lsim:.1e})")  # fmt: skip
    print(f"  scipy.signal.lfilter (floor)    {t_lf * 1e3:9.1f} ms   {t_lf / t_ours:.2f}x")
    return t_ct / t_ours


def nonlinear(t_final=10.0):
    q = dobkit.design_q(P, cutoff=200.0, integrators=1, relative_degree=3)
    loop = dobkit.Loop(P, dob=q, controller=C)
    t = np.linspace(0.0, t_final, round(1000 * t_final) + 1)
    r = sg.sine(0.05, omega=2 * np.pi)
    d = (sg.Friction(coulomb=FC, smoothing=VS), sg.step(1.0, t0=5.0))
    run = lambda: loop.simulate(t, r, d, saturation=LIMIT, method="rk4", substeps=2,  # noqa: E731
                                hold="foh")  # fmt: skip
    t_ours, ours = best(run)
    sys = interconnect(q, nonlinear=True)
    u = np.vstack([r(t), sg.step(1.0, t0=5.0)(t), 0 * t])
    t_ct, ref = best(
        lambda: ct.input_output_response(
            sys, t, u, solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-12, "max_step": 1e-3}
        ),
        repeat=1,
    )
    dev = np.max(np.abs(ours.y - ref.outputs)) / np.max(np.abs(ref.outputs))
    print(f"(b) friction + saturation, {t_final:g} s at 1 kHz")
    print(f"  dobkit Loop.simulate (rk4)       {t_ours * 1e3:8.2f} ms   1.0")
    print(f"  control.input_output_response    {t_ct * 1e3:8.0f} ms   {t_ct / t_ours:.0f}x slower"
          f"  (max rel. deviation in y {dev:.1e})")  # fmt: skip
    return t_ct / t_ours


def batch(n=1000):
    loops = [dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=w, integrators=1, relative_degree=3),
                         controller=C) for w in np.linspace(100.0, 400.0, n)]  # fmt: skip
    t = np.linspace(0.0, 1.0, 1001)
    opts = dict(r=sg.sine(0.05, omega=2 * np.pi), d=(sg.Friction(coulomb=FC, smoothing=VS),),
                saturation=LIMIT, method="rk4", substeps=2, signals=("y",))  # fmt: skip
    t1, b1 = best(lambda: dobkit.simulate_batch(loops, t, threads=1, **opts))
    t2, b2 = best(lambda: dobkit.simulate_batch(loops, t, threads=2, **opts))
    same = np.array_equal(b1.y, b2.y)
    print(f"(c) batch of {n} nonlinear loops, 1000 steps each")
    print(f"  1 thread  {t1 * 1e3:8.1f} ms")
    print(f"  2 threads {t2 * 1e3:8.1f} ms   speed-up {t1 / t2:.2f}x   identical results: {same}")
    return t1 / t2


if __name__ == "__main__":
    lti()
    batch()
    nonlinear()
