"""MuJoCo adapters: MJCF export of dobkit robots and :func:`from_mujoco` for MJCF arms.

mujoco is imported lazily, by the functions that need it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dobkit import _core
from dobkit._args import real, require
from dobkit._core import SerialChain, TwoLinkArm
from dobkit.exceptions import InvalidValueError
from dobkit.robots import RobotResult

__all__ = ["from_mujoco", "load", "run_controller", "to_mjcf"]

_JOINT = 'type="hinge" damping="0" armature="0" frictionloss="0" limited="false"'


def _f(values: Any) -> str:
    """Floats in shortest round-trip form: MJCF then carries the exact binary values."""
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _chain_mjcf(
    robot: SerialChain, timestep: float, *, name: str = "dobkit_serial_chain", first: int = 0
) -> str:
    """The MJCF of ``robot``: bodies ``link{first}``, ... with joints ``j{first}``, ...."""
    n = robot.n_joints
    pos, rot, axis, jpos = robot.pos, robot.rot, robot.axis, robot.joint_pos
    mass, com, inertia = robot.mass, robot.com, robot.inertia
    body, close = [], []
    for i in range(n):
        ind = "  " * (i + 2)
        r = rot[i]
        full = [inertia[i][0, 0], inertia[i][1, 1], inertia[i][2, 2],
                inertia[i][0, 1], inertia[i][0, 2], inertia[i][1, 2]]  # fmt: skip
        k = i + first
        body.append(
            f'{ind}<body name="link{k}" pos="{_f(pos[i])}" xyaxes="{_f(r[:, 0])} {_f(r[:, 1])}">\n'
            f'{ind}  <joint name="j{k}" {_JOINT} pos="{_f(jpos[i])}" axis="{_f(axis[i])}"/>\n'
            f'{ind}  <inertial pos="{_f(com[i])}" mass="{_f(mass[i])}" fullinertia="{_f(full)}"/>'
        )
        close.append(f"{ind}</body>")
    motors = "\n".join(
        f'    <motor joint="j{i + first}" gear="1" ctrllimited="false"/>' for i in range(n)
    )
    return f"""<mujoco model="{name}">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep!r}" integrator="RK4" gravity="{_f(robot.gravity_vector)}">
    <flag contact="disable"/>
  </option>
  <worldbody>
{chr(10).join(body)}
{chr(10).join(reversed(close))}
  </worldbody>
  <actuator>
{motors}
  </actuator>
</mujoco>
"""


def to_mjcf(robot: TwoLinkArm | SerialChain, *, timestep: float = 1e-3) -> str:
    """An MJCF model of ``robot`` with the same rigid-body dynamics.

    Explicit inertials, no contacts, damping, armature or friction loss, RK4 integration and
    one motor per joint with gear 1 and no control range, so that MuJoCo's ``qM`` and
    ``qfrc_bias`` are the robot's ``M(q)`` and ``C(q, qd) qd + G(q)`` (eq. 63). A
    :class:`~dobkit.robots.TwoLinkArm` is written as its
    :meth:`~dobkit.robots.TwoLinkArm.to_chain`: it moves in the x-y plane with gravity along
    -y.

    Examples
    --------
    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> xml = mujoco.to_mjcf(arm, timestep=1e-3)
    >>> 'integrator="RK4"' in xml
    True
    """
    timestep = real(timestep, "timestep")
    if timestep <= 0:
        raise InvalidValueError(f"timestep must be > 0 s, got {timestep}")
    require(robot, (TwoLinkArm, SerialChain), "robot")
    if isinstance(robot, TwoLinkArm):
        # the two-joint chain with its dynamics, under the arm's names (link1/j1, link2/j2)
        return _chain_mjcf(robot.to_chain(), timestep, name="dobkit_two_link", first=1)
    return _chain_mjcf(robot, timestep)


def load(robot: TwoLinkArm | SerialChain, **kwargs: Any) -> tuple[Any, Any]:
    """``(model, data)`` of :func:`to_mjcf`'s model (imports mujoco).

    Examples
    --------
    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> model, data = mujoco.load(arm)
    >>> model.nv
    2
    """
    import mujoco

    model = mujoco.MjModel.from_xml_string(to_mjcf(robot, **kwargs))
    return model, mujoco.MjData(model)


def _require_model(model: Any, name: str = "model") -> Any:
    import mujoco

    return require(model, mujoco.MjModel, name)


def from_mujoco(model: Any) -> SerialChain:
    """The :class:`~dobkit.robots.SerialChain` of a MuJoCo model of hinges in one serial chain.

    Reads ``body_pos``/``body_quat`` (link frames), ``jnt_axis``/``jnt_pos`` (joint axes),
    ``body_mass``, ``body_ipos`` and ``body_inertia`` rotated by ``body_iquat`` (inertia
    tensors) and ``opt.gravity`` (zero when the gravity flag is disabled). Bodies without a joint
    are allowed: before the first joint they are welded to the world (their mass does not enter
    the joint dynamics); after it, a massless one folds its frame into the next link's and one
    with mass (a tool, a payload) is merged into the link it is welded to (masses added,
    inertias by the parallel-axis theorem).

    Joint damping, stiffness and friction loss are passive forces, not rigid-body dynamics: they
    are left out with a warning. Armature (rotor inertia) and a nonzero joint reference
    (``ref``) change ``M`` and the meaning of ``q``; they are refused.

    Raises
    ------
    InvalidValueError
        For a joint that is not a hinge (naming it and its type), a body with several joints,
        a tree that branches, armature, a nonzero ``ref``, or a model without hinges.

    Examples
    --------
    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> model, data = mujoco.load(arm)
    >>> chain = mujoco.from_mujoco(model)
    >>> q = np.array([0.3, -0.2])
    >>> bool(np.allclose(chain.mass_matrix(q), arm.mass_matrix(q), rtol=1e-12))
    True
    """
    import warnings

    import mujoco

    _require_model(model)

    def mat(quat: Any) -> np.ndarray:
        out = np.zeros(9)
        mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
        return out.reshape(3, 3)

    def name_of(kind: Any, i: int, default: str) -> str:
        return mujoco.mj_id2name(model, kind, i) or default

    names = {int(v): k for k, v in vars(mujoco.mjtJoint).items() if k.startswith("mjJNT_")}
    rows: dict[str, list[Any]] = {k: [] for k in ("pos", "rot", "axis", "joint_pos", "mass",
                                                   "com", "inertia")}  # fmt: skip
    off_r, off_p = np.eye(3), np.zeros(3)
    last, jointed = 0, False
    for b in range(1, model.nbody):
        name = name_of(mujoco.mjtObj.mjOBJ_BODY, b, f"body {b}")
        if int(model.body_parentid[b]) != last:
            raise InvalidValueError(
                f"from_mujoco: body {name!r} does not continue the chain (its parent is body "
                f"{int(model.body_parentid[b])}, the chain ends at body {last}); trees are not "
                "serial chains"
            )
        r_b, p_b = mat(model.body_quat[b]), np.asarray(model.body_pos[b], dtype=float)
        r, p = off_r @ r_b, off_p + off_r @ p_b
        nj = int(model.body_jntnum[b])
        mass_b = float(model.body_mass[b])
        if nj == 0:
            if jointed and mass_b > 0:
                # welded to the last link: merge it there (frames in that link's coordinates)
                ri = r @ mat(model.body_iquat[b])
                c_b = p + r @ np.asarray(model.body_ipos[b], dtype=float)
                i_b = ri @ np.diag(model.body_inertia[b]) @ ri.T
                link = (rows["mass"][-1], rows["com"][-1], rows["inertia"][-1])
                m, c, rows["inertia"][-1] = _core._merge_bodies(link, (mass_b, c_b, i_b))
                rows["mass"][-1], rows["com"][-1] = m, c
            off_r, off_p = r, p
            last = b
            continue
        if nj > 1:
            raise InvalidValueError(f"from_mujoco: body {name!r} has {nj} joints; one hinge each")
        j = int(model.body_jntadr[b])
        jname = name_of(mujoco.mjtObj.mjOBJ_JOINT, j, f"joint {j}")
        jtype = int(model.jnt_type[j])
        if jtype != int(mujoco.mjtJoint.mjJNT_HINGE):
            raise InvalidValueError(
                f"from_mujoco: joint {jname!r} is a {names.get(jtype, jtype)}; only hinge "
                "joints make a SerialChain"
            )
        dof = int(model.jnt_dofadr[j])
        if model.dof_armature[dof] != 0:
            raise InvalidValueError(
                f"from_mujoco: joint {jname!r} has armature {model.dof_armature[dof]}, which a "
                "SerialChain does not model (it adds to M); set it to 0 or put the rotor "
                "inertia into the link"
            )
        if model.qpos0[int(model.jnt_qposadr[j])] != 0:
            raise InvalidValueError(
                f"from_mujoco: joint {jname!r} has ref = {model.qpos0[int(model.jnt_qposadr[j])]}"
                "; MuJoCo then measures q from it, a SerialChain from the MJCF pose: use ref=0"
            )
        passive = {"damping": model.dof_damping[dof], "stiffness": model.jnt_stiffness[j],
                   "frictionloss": model.dof_frictionloss[dof]}  # fmt: skip
        if any(v != 0 for v in passive.values()):
            warnings.warn(
                f"from_mujoco: joint {jname!r} has "
                + ", ".join(f"{k} {v}" for k, v in passive.items() if v != 0)
                + "; passive forces are not part of the rigid-body dynamics and are left out",
                stacklevel=2,
            )
        ri = mat(model.body_iquat[b])
        rows["pos"].append(p)
        rows["rot"].append(r)
        rows["axis"].append(np.asarray(model.jnt_axis[j], dtype=float))
        rows["joint_pos"].append(np.asarray(model.jnt_pos[j], dtype=float))
        rows["mass"].append(mass_b)
        rows["com"].append(np.asarray(model.body_ipos[b], dtype=float))
        rows["inertia"].append(ri @ np.diag(model.body_inertia[b]) @ ri.T)
        off_r, off_p = np.eye(3), np.zeros(3)
        last, jointed = b, True
    if not rows["mass"]:
        raise InvalidValueError("from_mujoco: the model has no hinge joints")
    if model.nv != len(rows["mass"]):
        raise InvalidValueError(
            f"from_mujoco: the model has {model.nv} degrees of freedom, "
            f"the chain {len(rows['mass'])}"
        )
    gravity_off = model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    gravity = (0.0, 0.0, 0.0) if gravity_off else tuple(model.opt.gravity)
    return SerialChain(
        np.array(rows["pos"]), np.array(rows["rot"]), np.array(rows["axis"]),
        np.array(rows["mass"]), np.array(rows["com"]), np.array(rows["inertia"]),
        joint_pos=np.array(rows["joint_pos"]), gravity=gravity,
    )  # fmt: skip


def _torque_channel(model: Any) -> str:
    """Where the torque goes: ``"ctrl"`` or ``"qfrc"``.

    ``"ctrl"`` when every joint has one gear-1 motor (in joint order), ``"qfrc"`` without
    actuators; anything else is refused (a servo would add its own forces).
    """
    import mujoco

    if model.nu == 0:
        return "qfrc"
    ok = model.nu == model.nv and all(
        int(model.actuator_trntype[i]) == int(mujoco.mjtTrn.mjTRN_JOINT)
        and int(model.jnt_dofadr[int(model.actuator_trnid[i, 0])]) == i
        and model.actuator_gear[i, 0] == 1.0
        and model.actuator_gainprm[i, 0] == 1.0
        and not np.any(model.actuator_biasprm[i])
        and not model.actuator_ctrllimited[i]
        and int(model.actuator_dyntype[i]) == int(mujoco.mjtDyn.mjDYN_NONE)
        for i in range(model.nu)
    )
    if not ok:
        raise InvalidValueError(
            "run_controller: the model's actuators are not one unlimited gear-1 motor per joint "
            "in joint order (position servos, gears or control ranges would change the torque); "
            "remove them, and the torque goes to qfrc_applied"
        )
    return "ctrl"


def run_controller(
    model: Any,
    data: Any,
    controller: Any,
    *,
    t_final: float,
    dt: float | None = None,
    disturbance: Any = None,
) -> RobotResult:
    """Run a dobkit controller on a MuJoCo model.

    Per step ``mj_forward``, the torque from ``controller.step(k dt, qpos, qvel)``, then
    ``mj_step``.

    The torque goes to ``ctrl`` when the model has one unlimited gear-1 motor per joint (as
    :func:`to_mjcf` writes), to ``qfrc_applied`` when it has no actuators; other actuators are
    refused. Time is ``k dt`` (MuJoCo's ``data.time`` accumulates rounding); ``dt`` defaults to
    the model's timestep and must equal it and the controller's sampling time.
    ``disturbance(t, q, qd)``, if given, returns joint torques subtracted from the robot's
    (``qfrc_applied -= d``), evaluated once per step at its start and held: unlike
    :func:`dobkit.robots.simulate`, which evaluates friction at every RK4 stage. The controller
    is reset at the current state first.

    Returns
    -------
    dobkit.robots.RobotResult
        ``t`` (N,), ``q``, ``qd``, ``tau`` as ``(n_joints, N)``.

    Examples
    --------
    The DOB controller of section 4 on the arm in MuJoCo, against dobkit's own run from the same
    state:

    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    >>> dob = robots.DobTrackingController(
    ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    ... )
    >>> model, data = mujoco.load(arm)
    >>> data.qvel[:] = traj(0.0)[1]  # start on the trajectory, as robots.simulate does
    >>> run = mujoco.run_controller(model, data, dob, t_final=0.5)
    >>> ours = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
    >>> bool(np.abs(run["q"] - ours["q"]).max() < 1e-12)
    True
    """
    import mujoco

    _require_model(model)
    require(data, mujoco.MjData, "data")
    if not (
        callable(getattr(controller, "step", None)) and callable(getattr(controller, "reset", None))
    ):
        raise TypeError(
            f"controller: expected a dobkit tracking controller (with step and reset), got "
            f"{type(controller).__name__}"
        )
    t_final = real(t_final, "t_final")
    if t_final <= 0:
        raise InvalidValueError(f"t_final must be > 0 s, got {t_final}")
    dt = float(model.opt.timestep) if dt is None else real(dt, "dt")
    if dt <= 0:
        raise InvalidValueError(f"dt must be > 0 s, got {dt}")
    if abs(dt - model.opt.timestep) > 1e-12 * dt:
        raise InvalidValueError(f"dt = {dt} differs from the model's timestep {model.opt.timestep}")
    cdt = getattr(controller, "dt", None)
    if cdt is not None and abs(cdt - dt) > 1e-12 * dt:
        raise InvalidValueError(f"the controller samples at dt = {cdt}, the model steps {dt}")
    channel = _torque_channel(model)
    steps = round(t_final / dt)
    n = model.nv
    q, qd, tau = (np.zeros((n, steps)) for _ in range(3))
    controller.reset(data.qpos.copy(), data.qvel.copy())
    for k in range(steps):
        mujoco.mj_forward(model, data)
        q[:, k], qd[:, k] = data.qpos, data.qvel
        tau[:, k] = controller.step(k * dt, q[:, k], qd[:, k])
        applied = np.zeros(n) if channel == "ctrl" else tau[:, k].copy()
        if channel == "ctrl":
            data.ctrl[:] = tau[:, k]
        if disturbance is not None:
            applied -= np.asarray(disturbance(k * dt, q[:, k], qd[:, k]))
        data.qfrc_applied[:] = applied
        mujoco.mj_step(model, data)
    t = np.asarray(dt * np.arange(steps), dtype=np.float64)
    return RobotResult(t, {"q": q, "qd": qd, "tau": tau})
