"""Shared test helpers: exact conversions to sympy and python-control, random systems."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import sympy as sp

import dobkit

s_sym = sp.Symbol("s")


def to_sympy(g: dobkit.TransferFunction) -> sp.Expr:
    """The rational function with the exact binary values of dobkit's coefficients."""
    num = sum(sp.Rational(float(c)) * s_sym**k for k, c in enumerate(g.num[::-1]))
    den = sum(sp.Rational(float(c)) * s_sym**k for k, c in enumerate(g.den[::-1]))
    return num / den


def sympy_poly(coeffs_desc) -> sp.Expr:
    return sum(sp.Integer(int(c)) * s_sym**k for k, c in enumerate(list(coeffs_desc)[::-1]))


def stable_poly(rng: np.random.Generator, order: int, lo: float = 0.2, hi: float = 10.0):
    """Descending coefficients of a stable real polynomial with roots of magnitude lo..hi."""
    roots: list[complex] = []
    while len(roots) < order:
        if order - len(roots) >= 2 and rng.random() < 0.5:
            r = rng.uniform(lo, hi)
            ang = rng.uniform(0.1, 1.4)
            z = -r * np.cos(ang) + 1j * r * np.sin(ang)
            roots += [z, z.conjugate()]
        else:
            roots.append(-rng.uniform(lo, hi))
    return np.real(np.poly(roots)), roots


def planar_chain() -> dobkit.robots.SerialChain:
    """A small two-joint chain (z axes, links along x) for argument checks."""
    return dobkit.robots.SerialChain(
        pos=np.zeros((2, 3)),
        rot=np.array([np.eye(3)] * 2),
        axis=np.array([[0.0, 0.0, 1.0]] * 2),
        mass=[1.0, 1.0],
        com=np.array([[0.2, 0.0, 0.0]] * 2),
        inertia=np.array([np.eye(3) * 0.01] * 2),
    )


def dob_shadowed_by_passivity(robot, trajectory, dob, *, steps: int, dt: float):
    """Section 4.4 in a MuJoCo loop: ``dob`` drives ``robot`` (its MJCF model) from the
    trajectory's start, and the controller of ``equivalent_passivity(dob)`` is stepped on the
    same states. Returns that controller and the worst relative torque difference.
    """
    import mujoco

    from dobkit.mujoco import load

    model, data = load(robot, timestep=dt)
    q0, qd0, _ = trajectory(0.0)
    data.qpos[:], data.qvel[:] = q0, qd0
    dob.reset(q0, qd0)
    pas = dobkit.robots.equivalent_passivity(dob)
    worst = 0.0
    for k in range(steps):
        mujoco.mj_forward(model, data)
        q, qd = data.qpos.copy(), data.qvel.copy()
        a, b = dob.step(k * dt, q, qd), pas.step(k * dt, q, qd)
        worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(np.abs(a), 1.0))))
        data.ctrl[:] = a
        mujoco.mj_step(model, data)
    return pas, worst


def rotation(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def seven_dof(seed=0, gravity=(0.0, 0.0, -9.81)):
    """A 7-DOF arm with tilted frames, offset joint axes and full inertia tensors."""
    rng = np.random.default_rng(seed)
    n = 7
    axes = np.array([[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]], float)
    pos = np.column_stack([rng.uniform(-0.05, 0.05, n), rng.uniform(-0.05, 0.05, n),
                           rng.uniform(0.1, 0.3, n)])  # fmt: skip
    rot = np.array([rotation(rng.normal(size=3), rng.uniform(-0.5, 0.5)) for _ in range(n)])
    inertia = []
    for _ in range(n):
        d = rng.uniform(0.03, 0.05, 3)  # principal moments: any two outweigh the third
        r = rotation(rng.normal(size=3), rng.uniform(0, np.pi))
        inertia.append(r @ np.diag(d) @ r.T)
    return dobkit.robots.SerialChain(
        pos, rot, axes, rng.uniform(0.5, 3.0, n), rng.uniform(-0.05, 0.1, (n, 3)),
        np.array(inertia), joint_pos=rng.uniform(-0.02, 0.02, (n, 3)), gravity=gravity,
    )  # fmt: skip


def run_isolated(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Runs `code` in a child Python, so that a hang or an abort fails a test, not the run."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def two_link():
    """The two-link arm of the robot defect tests."""
    return dobkit.robots.TwoLinkArm(
        m=(1.0, 0.8), l=(0.5, 0.4), lc=(0.25, 0.2), inertia=(0.02, 0.01)
    )


def controllers(traj):
    """One controller of each kind on `traj` (DOB, passivity, computed torque, PD)."""
    R = dobkit.robots
    arm = two_link()
    return [
        R.DobTrackingController(
            mbar=(0.3, 0.1), tau=0.01, zeta=0.9, lam=20.0, trajectory=traj, model=arm, dt=1e-3
        ),
        R.PassivityController(
            Kv=(5.0, 2.0), zeta=0.9, lam=20.0, trajectory=traj, mbar=(0.3, 0.1), dt=1e-3
        ),
        R.ComputedTorqueController(zeta=0.9, lam=20.0, trajectory=traj, model=arm),
        R.PdController(kp=(50.0, 20.0), kd=(5.0, 2.0), trajectory=traj, model=arm),
    ]
