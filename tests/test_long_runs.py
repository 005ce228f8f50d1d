"""Long runs: Ctrl-C stops them promptly with no worker thread left, outputs beyond memory are
a MemoryError (not an abort), and a controller reset while a run is going is harmless.
"""

from __future__ import annotations

import pytest

import dobkit

from helpers import controllers, run_isolated, two_link


def test_reset_while_a_run_is_going_is_fine():
    import threading

    traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    ctl = controllers(traj)[0]
    errors = []

    def run():
        try:
            dobkit.robots.simulate(two_link(), ctl, t_final=100.0, dt=1e-3)
        except BaseException as exc:
            errors.append(exc)

    th = threading.Thread(target=run)
    th.start()
    resets = 0
    while th.is_alive() or resets == 0:
        ctl.reset([0.0, 0.0], [0.0, 0.0])  # raised RuntimeError("Already borrowed") before
        resets += 1
    th.join()
    assert not errors


CTRL_C = """
import os, signal, threading, time
# Ctrl-C as a terminal's Python has it: a child inherits an ignored SIGINT from its parent, and
# one pytest-xdist run of the test command had all four cases run to the end uninterrupted
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import dobkit
P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=200.0),
                   controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
arm = dobkit.robots.TwoLinkArm(m=(1.0, 0.8), l=(0.5, 0.4), lc=(0.25, 0.2), inertia=(0.02, 0.01))
traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
ctl = dobkit.robots.DobTrackingController(mbar=(0.3, 0.1), tau=0.01, zeta=0.9, lam=20.0,
                                          trajectory=traj, dt=1e-3)
t = np.arange(0, 3e7) * 1e-5
sent = []
def fire():
    sent.append(time.perf_counter())
    os.kill(os.getpid(), signal.SIGINT)
timer = threading.Timer(0.5, fire)
timer.start()
try:
    {call}
    print("finished")
except KeyboardInterrupt:
    latency = time.perf_counter() - sent[0]
    timer.join()  # the timer thread may still be returning from os.kill
    print("interrupted", latency, threading.active_count())
"""


CALLS = {
    "Loop.simulate": 'loop.simulate(t, r=1.0, signals=("y",), method="rk4")',
    "simulate_batch": 'dobkit.simulate_batch([loop] * 8, t[:5_000_000], r=1.0, signals=("y",))',
    "robots.simulate": 'dobkit.robots.simulate(arm, ctl, t_final=3e4, dt=1e-3, signals=("e",))',
    "robots.simulate_batch": "dobkit.robots.simulate_batch([arm] * 8, [ctl] * 8, t_final=3e3, "
    'dt=1e-3, signals=("e",))',
}


@pytest.mark.parametrize("name", CALLS)
def test_ctrl_c_stops_a_long_run_promptly(name):
    # each of these runs for 10-60 s; Ctrl-C after 0.5 s must end it within 2 s (a few ms on an
    # idle machine; the bound leaves room for pytest's other workers on the same cores), with no
    # worker thread left (the Timer thread has ended by then: one thread)
    proc = run_isolated(CTRL_C.replace("{call}", CALLS[name]), timeout=120.0)
    assert proc.returncode == 0, proc.stderr[-2000:]
    words = proc.stdout.split()
    assert words[0] == "interrupted", proc.stdout
    assert float(words[1]) < 2.0, proc.stdout
    assert words[2] == "1", proc.stdout


def test_outputs_beyond_memory_are_a_memory_error_not_an_abort():
    # 5e7 points under a 3 GB address-space limit aborted the process (SIGABRT) before
    proc = run_isolated(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
        import numpy as np
        import dobkit
        P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
        loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=200.0),
                           controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
        try:
            t = np.arange(0, 5e7) * 1e-5
            loop.simulate(t, r=1.0)
            print("finished")
        except MemoryError as e:
            print("MemoryError", e)
    """,
        timeout=120.0,
    )
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout.startswith("MemoryError"), proc.stdout
