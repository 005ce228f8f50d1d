"""A Monte Carlo batch of DOB loops on Dask against the local batch (scaling on one machine).

Batch: N loops of Fig. 2 (plant 1/(m s^2) with m drawn in [0.35, 0.65], nominal m = 0.5, PD
400 + 40 s/(1e-3 s + 1), Q of eq. (18) with n_i = 1, rho_q = 3 at 200 rad/s), each with
tanh-smoothed Coulomb friction and a load step, 1 s at 1 kHz by RK4, recording the error e.

- local: ``dobkit.simulate_batch`` on 1 and on all threads (rayon) in this process;
- dask: the same call with ``client=`` on a ``LocalCluster`` of 1 and of 2 worker processes
  (1 thread each), default chunks (four per worker), the trajectories gathered to this
  process, or (``gather=False``) kept on the workers with only ``max |e|`` per run gathered,
  as a Monte Carlo study would.

Every Dask result is checked bit for bit against the local batch. The figures are per-run
times and the ratios between them. On a machine with more cores the cluster's share grows
with workers; the fixed cost of a cluster call (scheduling, pickling the loops, gathering)
is what the small batch shows.

    python -m pip install ".[bench]"
    python bench/bench_dask.py [N] [seconds per run]
    python bench/bench_dask.py robots [N]
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from distributed import Client, LocalCluster

import dobkit
from dobkit import signals as sg

#: The time grid (1 kHz); its length is the second argument, in seconds.
T = np.linspace(0.0, 1.0, 1001)


def loops(n: int) -> list[dobkit.Loop]:
    rng = np.random.default_rng(1)
    P_n = dobkit.tf([1.0], [0.5, 0.0, 0.0])
    Q = dobkit.design_q(P_n, integrators=1, relative_degree=3, cutoff=200.0)
    C = dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
    return [
        dobkit.Loop(dobkit.tf([1.0], [m, 0.0, 0.0]), nominal=P_n, dob=Q, controller=C)
        for m in rng.uniform(0.35, 0.65, n)
    ]


def run(batch, **kw):
    return dobkit.simulate_batch(
        batch,
        T,
        r=sg.sine(0.01, omega=6.0),
        d=[sg.step(0.2, t0=0.5), sg.Friction(coulomb=0.3, smoothing=1e-3)],
        method="rk4",
        signals=("e",),
        **kw,
    )


def best(f, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(n: int) -> None:
    batch = loops(n)
    cores = os.cpu_count() or 1
    print(f"{n} loops, {T[-1]:g} s at 1 kHz (RK4, friction), {cores} cores\n")
    t1, ref = best(lambda: run(batch, threads=1))
    tall, out = best(lambda: run(batch))
    assert np.array_equal(out.e, ref.e)
    rows = [("local, 1 thread", t1), (f"local, {cores} threads", tall)]
    for workers in (1, 2):
        with (
            LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as cl,
            Client(cl) as client,
        ):
            run(batch[:4], client=client, threads=1)  # warm the workers (imports)
            td, out = best(lambda c=client: run(batch, client=c, threads=1))
            assert np.array_equal(out.e, ref.e), "Dask result differs from the local batch"
            rows.append((f"dask, {workers} worker{'s' * (workers > 1)} x 1 thread", td))
            # a Monte Carlo keeps the trajectories on the workers and gathers a statistic
            peak = np.abs(ref.e).max(axis=1)

            def reduced(c=client):
                kept = run(batch, client=c, threads=1, gather=False)
                return np.abs(kept.e).max(axis=1).compute()

            tr, out = best(reduced)
            assert np.array_equal(out, peak)
            rows.append(
                (f"dask, {workers} worker{'s' * (workers > 1)}, max abs(e) on the workers", tr)
            )
    print("| batch | time [s] | us per run-step | speed-up over local 1 thread |")
    print("| --- | --- | --- | --- |")
    for name, tt in rows:
        per = tt / (n * T.size) * 1e6
        print(f"| {name} | {tt:.3f} | {per:.3f} | {t1 / tt:.2f} |")
    print("\nevery Dask result equals the local batch bit for bit")


def robots_main(n: int) -> None:
    """The same comparison for a robot Monte Carlo of n two-link arms.

    Payloads in [0, 1] kg on link 2, the DOB controller of section 4, 2 s at 1 kHz, errors
    only.
    """
    from dobkit import robots

    rng = np.random.default_rng(2)
    arms = [
        robots.TwoLinkArm(m=(1.0, 1.0 + p), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        for p in rng.uniform(0.0, 1.0, n)
    ]
    traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.5, 0.3], w=[2.0, 3.0])
    dob = robots.DobTrackingController(
        mbar=[0.2, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    )

    def go(**kw):
        return robots.simulate_batch(arms, dob, t_final=2.0, dt=1e-3, signals=("e",), **kw)

    steps = n * 2000
    print(f"{n} two-link robot runs, 2 s at 1 kHz (RK4, DOB controller), errors only\n")
    t1, ref = best(lambda: go(threads=1))
    tall, out = best(lambda: go())
    assert np.array_equal(out.e, ref.e)
    rows = [("local, 1 thread", t1), ("local, all threads", tall)]
    for workers in (1, 2):
        with (
            LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as cl,
            Client(cl) as client,
        ):
            go(client=client, threads=1)  # warm the workers
            td, out = best(lambda c=client: go(client=c, threads=1))
            assert np.array_equal(out.e, ref.e), "Dask result differs from the local batch"
            rows.append((f"dask, {workers} worker{'s' * (workers > 1)} x 1 thread", td))
    print("| batch | time [s] | ns per run-step | speed-up over local 1 thread |")
    print("| --- | --- | --- | --- |")
    for name, tt in rows:
        print(f"| {name} | {tt:.3f} | {tt / steps * 1e9:.0f} | {t1 / tt:.2f} |")
    print("\nevery Dask result equals the local batch bit for bit")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "robots":
        robots_main(int(sys.argv[2]) if len(sys.argv) > 2 else 2000)
        sys.exit(0)
    if len(sys.argv) > 2:
        T = np.linspace(0.0, float(sys.argv[2]), round(float(sys.argv[2]) * 1000) + 1)
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
