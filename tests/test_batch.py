"""Batches beyond one call: the error policy, chunks with progress, and a Dask cluster.

Every result is compared with the plain local batch (or single runs) bit for bit: a chunk or
a worker runs each run with the same sequential code.
"""

from __future__ import annotations

import numpy as np
import pytest
from distributed import Client, LocalCluster

import dobkit
from dobkit import robots

T = np.linspace(0.0, 0.2, 201)


def _loops():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    good = dobkit.Loop(P, dob=Q, controller=C)
    # a stiff true plant (a 1e7 rad/s mode) that fixed-step RK4 at 1 ms refuses
    stiff = dobkit.Loop(dobkit.tf([1.0], [1e-7, 1.0, 0.0]), nominal=P, dob=Q, controller=C)
    return good, stiff


def _arm():
    return robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))


def _pd(gain=1.0):
    traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    return robots.PdController(kp=[100.0 * gain, 50.0 * gain], kd=[20.0, 10.0], trajectory=traj)


def test_loop_batch_error_policy():
    good, stiff = _loops()
    loops = [good, stiff, good, good]
    d = [0.5, 1.0, 1.5, 2.0]
    with pytest.raises(dobkit.NumericalError, match=r"^run 1: rk4"):
        dobkit.simulate_batch(loops, T, r=1.0, per_run={"d": d}, method="rk4")
    b = dobkit.simulate_batch(loops, T, r=1.0, per_run={"d": d}, method="rk4", on_error="nan")
    assert b.failed == [1]
    assert b.status[1].startswith("NumericalError: rk4: h max|lambda|")
    assert list(b.status[[0, 2, 3]]) == ["ok"] * 3
    for name in b.signals:
        assert np.isnan(b.signals[name][1]).all()
    for i in (0, 2, 3):
        one = good.simulate(T, r=1.0, d=d[i], method="rk4")
        np.testing.assert_array_equal(b.y[i], one.y)
    with pytest.raises(dobkit.InvalidValueError, match="on_error must be 'raise' or 'nan'"):
        dobkit.simulate_batch(good, T, on_error="skip")


def test_robot_batch_error_policy():
    ctls = [_pd(), _pd(1e7), _pd()]  # the middle one diverges in a few steps
    with pytest.raises(dobkit.NumericalError, match=r"^run 1: the simulation diverged"):
        robots.simulate_batch(_arm(), ctls, t_final=0.2, dt=1e-3)
    b = robots.simulate_batch(_arm(), ctls, t_final=0.2, dt=1e-3, on_error="nan")
    assert b.failed == [1] and b.status[1].startswith("NumericalError: the simulation diverged")
    assert np.isnan(b.q[1]).all() and np.isnan(b.tau[1]).all()
    np.testing.assert_array_equal(b.q[2], robots.simulate(_arm(), _pd(), t_final=0.2, dt=1e-3).q)
    # into caller-owned arrays too
    again = robots.simulate_batch(_arm(), ctls, t_final=0.2, dt=1e-3, on_error="nan", out=b)
    assert again.failed == [1] and np.isnan(again.q[1]).all()


def test_chunks_with_progress_are_the_batch():
    good, _ = _loops()
    d = list(np.linspace(0.0, 1.0, 10))
    whole = dobkit.simulate_batch(good, T, per_run={"d": d})
    seen = []
    chunked = dobkit.simulate_batch(
        good, T, per_run={"d": d}, chunk_size=3, progress=lambda done, n: seen.append((done, n))
    )
    assert seen == [(3, 10), (6, 10), (9, 10), (10, 10)]
    for name in whole.signals:
        np.testing.assert_array_equal(chunked.signals[name], whole.signals[name])
    bar = dobkit.simulate_batch(good, T, per_run={"d": d}, chunk_size=4, progress=True)  # tqdm
    np.testing.assert_array_equal(bar.y, whole.y)
    with pytest.raises(TypeError, match="progress"):
        dobkit.simulate_batch(good, T, progress="yes")
    with pytest.raises(dobkit.InvalidValueError, match="chunk_size"):
        dobkit.simulate_batch(good, T, chunk_size=0)
    with pytest.raises(dobkit.InvalidValueError, match="client="):
        dobkit.simulate_batch(good, T, gather=False)


@pytest.fixture(scope="module")
def client():
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as c,
    ):
        yield c


def test_dask_loop_batch_is_bit_identical(client):
    good, stiff = _loops()
    loops = [good] * 7 + [stiff] + [good] * 4
    d = [dobkit.signals.step(a, t0=0.05) for a in np.linspace(0.1, 1.2, 12)]
    local = dobkit.simulate_batch(loops, T, r=1.0, per_run={"d": d}, method="rk4", on_error="nan")
    seen = []
    remote = dobkit.simulate_batch(
        loops,
        T,
        r=1.0,
        per_run={"d": d},
        method="rk4",
        on_error="nan",
        client=client,
        progress=lambda done, n: seen.append(done),
    )
    assert len(client.scheduler_info()["workers"]) == 2
    assert seen[-1] == 12 and len(seen) == 6  # chunks of ceil(12 runs / (4 x 2 workers)) = 2
    assert list(remote.status) == list(local.status) and remote.failed == [7]
    for name in local.signals:
        np.testing.assert_array_equal(remote.signals[name], local.signals[name])
    kept = dobkit.simulate_batch(
        loops, T, r=1.0, per_run={"d": d}, method="rk4", on_error="nan", client=client,
        gather=False,
    )  # fmt: skip
    import dask.array as da

    assert isinstance(kept.y, da.Array) and kept.y.shape == local.y.shape
    np.testing.assert_array_equal(kept.y.compute(), local.y)
    with pytest.raises(dobkit.NumericalError, match="rk4"):
        dobkit.simulate_batch(loops, T, r=1.0, method="rk4", client=client)


def test_dask_robot_batch_is_bit_identical(client):
    arms = [
        robots.TwoLinkArm(m=(1.0, m2), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
        for m2 in np.linspace(0.5, 2.0, 6)
    ]
    local = robots.simulate_batch(arms, _pd(), t_final=0.2, dt=1e-3)
    remote = robots.simulate_batch(arms, _pd(), t_final=0.2, dt=1e-3, client=client, chunk_size=2)
    for name in local.signals:
        np.testing.assert_array_equal(remote.signals[name], local.signals[name])
    with pytest.raises(dobkit.InvalidValueError, match="out="):
        robots.simulate_batch(arms, _pd(), t_final=0.2, dt=1e-3, client=client, out=local)


def test_loops_that_differ_in_delay_keep_their_delay():
    good, _ = _loops()
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
    C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    slow = dobkit.Loop(P, dob=Q, controller=C, delay=5e-3)
    loops = [good, slow, slow, good]
    whole = dobkit.simulate_batch(loops, T, r=1.0)
    chunked = dobkit.simulate_batch(loops, T, r=1.0, chunk_size=1)
    for i, lp in enumerate(loops):
        one = lp.simulate(T, r=1.0)
        np.testing.assert_array_equal(whole.y[i], one.y)
        np.testing.assert_array_equal(chunked.y[i], one.y)


def test_chunked_errors_name_the_run_of_the_batch():
    good, stiff = _loops()
    loops = [good] * 7 + [stiff] + [good] * 2
    for size in (None, 3):
        with pytest.raises(dobkit.NumericalError, match=r"^run 7: rk4"):
            dobkit.simulate_batch(loops, T, r=1.0, method="rk4", chunk_size=size)
    ctls = [_pd()] * 5 + [_pd(1e7)]
    with pytest.raises(dobkit.NumericalError, match=r"^run 5: the simulation diverged"):
        robots.simulate_batch(_arm(), ctls, t_final=0.1, dt=1e-3, chunk_size=2)
    # an input that does not fit names its run too
    d = [np.zeros(T.size)] * 4 + [np.zeros(3)]
    with pytest.raises(dobkit.DimensionError, match=r"^run 4: "):
        dobkit.simulate_batch(good, T, per_run={"d": d}, chunk_size=2)


def test_robot_batch_out_is_written_in_place_chunk_by_chunk():
    ctls = [_pd(), _pd(1e7), _pd(), _pd()]
    plain = robots.simulate_batch(_arm(), ctls, t_final=0.1, dt=1e-3, on_error="nan")
    out = {k: np.full_like(v, 7.0) for k, v in plain.signals.items()}
    again = robots.simulate_batch(
        _arm(), ctls, t_final=0.1, dt=1e-3, on_error="nan", out=out, chunk_size=3
    )
    assert again.failed == [1]
    for k in plain.signals:
        assert again.signals[k] is out[k]  # the caller's memory
        np.testing.assert_array_equal(out[k], plain.signals[k])  # NaN where run 1 failed
    with pytest.raises(dobkit.DimensionError):
        robots.simulate_batch([], [], t_final=0.1, dt=1e-3)


def test_robot_results_are_read_only_mappings():
    run = robots.simulate(_arm(), _pd(), t_final=0.05, dt=1e-3)
    copy = run.copy()
    assert isinstance(copy, dict) and sorted(copy) == sorted(run)
    copy["e_deg"] = np.degrees(run.e)  # derived signals go into the copy
    with pytest.raises(TypeError, match="read-only"):
        run["e_deg"] = np.degrees(run.e)
    with pytest.raises(AttributeError, match="read-only and has no 'update'"):
        run.update({})
