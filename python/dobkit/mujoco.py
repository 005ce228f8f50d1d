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

__all__ = ["from_mujoco", "load", "run_controller", "to_mjcf", "to_spec"]

_JOINT = 'type="hinge" frictionloss="0" limited="false"'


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
    arm, damp, stiff, ref = robot.armature, robot.damping, robot.stiffness, robot.spring_ref
    body, close = [], []
    for i in range(n):
        ind = "  " * (i + 2)
        r = rot[i]
        full = [inertia[i][0, 0], inertia[i][1, 1], inertia[i][2, 2],
                inertia[i][0, 1], inertia[i][0, 2], inertia[i][1, 2]]  # fmt: skip
        k = i + first
        body.append(
            f'{ind}<body name="link{k}" pos="{_f(pos[i])}" xyaxes="{_f(r[:, 0])} {_f(r[:, 1])}">\n'
            f'{ind}  <joint name="j{k}" {_JOINT} pos="{_f(jpos[i])}" axis="{_f(axis[i])}" '
            f'armature="{_f(arm[i])}" damping="{_f(damp[i])}" stiffness="{_f(stiff[i])}" '
            f'springref="{_f(ref[i])}"/>\n'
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
    """An MJCF model of ``robot`` with the same dynamics.

    Explicit inertials, the chain's armature, damping and springs, no contacts, joint limits
    or friction loss, RK4 integration and one motor per joint with gear 1 and no control
    range, so that MuJoCo's ``qM``, ``qfrc_bias`` and ``qfrc_passive`` are the robot's
    ``M(q)``, ``C(q, qd) qd + G(q)`` (eq. 63) and passive torques. Every number is written
    in its shortest round-trip form, so the model holds the exact values: MuJoCo's own
    writer (``MjSpec.to_xml``) keeps 6 significant digits, which is why this one writes the
    text, and :func:`to_spec` builds the same model as an ``MjSpec``. A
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


def to_spec(robot: TwoLinkArm | SerialChain, *, timestep: float = 1e-3) -> Any:
    """:func:`to_mjcf`'s model as a ``mujoco.MjSpec``, built element by element (imports mujoco).

    The spec holds the exact values (its compiled model equals the MJCF's bit for bit), and
    can be edited before ``spec.compile()``: a payload body, sensors, other actuators.

    Examples
    --------
    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> spec = mujoco.to_spec(arm)
    >>> model = spec.compile()
    >>> model.nv, model.opt.timestep
    (2, 0.001)
    """
    import mujoco

    timestep = real(timestep, "timestep")
    if timestep <= 0:
        raise InvalidValueError(f"timestep must be > 0 s, got {timestep}")
    require(robot, (TwoLinkArm, SerialChain), "robot")
    first = 1 if isinstance(robot, TwoLinkArm) else 0
    chain = robot.to_chain() if isinstance(robot, TwoLinkArm) else robot
    spec = mujoco.MjSpec()
    spec.modelname = "dobkit_two_link" if first else "dobkit_serial_chain"
    spec.compiler.degree = False
    spec.compiler.autolimits = False
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = list(chain.gravity_vector)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    parent = spec.worldbody
    for i in range(chain.n_joints):
        k = i + first
        r = chain.rot[i]
        body = parent.add_body(name=f"link{k}", pos=chain.pos[i])
        # the frame as MJCF's xyaxes, which MuJoCo's compiler turns into the same quaternion
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
        body.alt.xyaxes = np.concatenate([r[:, 0], r[:, 1]])
        body.explicitinertial = True
        body.mass = float(chain.mass[i])
        body.ipos = chain.com[i]
        I = chain.inertia[i]  # noqa: E741 - the inertia tensor
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        body.add_joint(
            name=f"j{k}", type=mujoco.mjtJoint.mjJNT_HINGE, pos=chain.joint_pos[i],
            axis=chain.axis[i], armature=float(chain.armature[i]),
            damping=float(chain.damping[i]), stiffness=float(chain.stiffness[i]),
            springref=float(chain.spring_ref[i]), frictionloss=0.0,
            limited=int(mujoco.mjtLimited.mjLIMITED_FALSE),
        )  # fmt: skip
        parent = body
    for i in range(chain.n_joints):
        spec.add_actuator(
            target=f"j{i + first}", trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0, 0, 0, 0, 0], ctrllimited=int(mujoco.mjtLimited.mjLIMITED_FALSE),
        )  # fmt: skip
    return spec


def load(robot: TwoLinkArm | SerialChain, **kwargs: Any) -> tuple[Any, Any]:
    """``(model, data)`` of :func:`to_mjcf`'s model, compiled from :func:`to_spec`.

    Examples
    --------
    >>> from dobkit import mujoco, robots
    >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    >>> model, data = mujoco.load(arm)
    >>> model.nv
    2
    """
    import mujoco

    model = to_spec(robot, **kwargs).compile()
    return model, mujoco.MjData(model)


def _require_model(model: Any, name: str = "model") -> Any:
    import mujoco

    return require(model, mujoco.MjModel, name)


def from_mujoco(model: Any, *, limits: str = "refuse", frictionloss: str = "refuse") -> SerialChain:
    """The :class:`~dobkit.robots.SerialChain` of a MuJoCo model of hinges in one serial chain.

    Reads ``body_pos``/``body_quat`` (link frames), ``jnt_axis``/``jnt_pos`` (joint axes),
    ``body_mass``, ``body_ipos`` and ``body_inertia`` rotated by ``body_iquat`` (inertia
    tensors) and ``opt.gravity`` (zero when the gravity flag is disabled). Bodies without a joint
    are allowed: before the first joint they are welded to the world (their mass does not enter
    the joint dynamics); after it, a massless one folds its frame into the next link's and one
    with mass (a tool, a payload) is merged into the link it is welded to (masses added,
    inertias by the parallel-axis theorem). Branches without mass or joints (a URDF's tool and
    sensor frames) are left out.

    The joints' ``armature`` (added to ``M``'s diagonal), ``damping``, ``stiffness`` and
    ``springref`` (the passive torques) are read into the chain. A nonzero joint reference
    (``ref``) changes the meaning of ``q`` and is refused.

    Parameters
    ----------
    model : mujoco.MjModel
    limits : {"refuse", "ignore"}
        MuJoCo enforces the ``range`` of a limited joint with a constraint force, which a
        SerialChain does not model: runs that reach a limit differ. ``"refuse"`` names the
        limited joints and their ranges; ``"ignore"`` reads the chain anyway (with a warning),
        e.g. for a trajectory that stays inside the ranges.
    frictionloss : {"refuse", "ignore"}
        MuJoCo's friction loss is a dry-friction constraint, not part of the chain's
        dynamics; ``"ignore"`` leaves it out (with a warning): pass it to
        :func:`dobkit.robots.simulate` as ``coulomb=`` to model it as Coulomb friction.

    MuJoCo forces without a term in the chain are refused: gravity compensation, tendons,
    equality constraints and fluid forces. What the model's flags disable (``limit``,
    ``frictionloss``, ``spring``, ``damper``, ``constraint``) does not act and is not read.
    Contacts are not modelled: a model with geoms and contacts enabled is read with a
    warning.

    Raises
    ------
    InvalidValueError
        For a joint that is not a hinge (naming it and its type), a body with several joints,
        a tree that branches, a nonzero ``ref``, limited joints or friction loss (unless
        ignored), forces the chain does not model, or a model without hinges.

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
    for name, value in (("limits", limits), ("frictionloss", frictionloss)):
        if value not in ("refuse", "ignore"):
            raise InvalidValueError(
                f"from_mujoco: {name} must be 'refuse' or 'ignore', got {value!r}"
            )

    def mat(quat: Any) -> np.ndarray:
        out = np.zeros(9)
        mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=float))
        return out.reshape(3, 3)

    def name_of(kind: Any, i: int, default: str) -> str:
        return mujoco.mj_id2name(model, kind, i) or default

    names = {int(v): k for k, v in vars(mujoco.mjtJoint).items() if k.startswith("mjJNT_")}
    rows: dict[str, list[Any]] = {k: [] for k in ("pos", "rot", "axis", "joint_pos", "mass",
                                                   "com", "inertia", "armature", "damping",
                                                   "stiffness", "spring_ref")}  # fmt: skip
    limited: list[str] = []
    friction: list[str] = []
    # forces of MuJoCo's that a chain has no term for: refused by name
    opt = model.opt
    disabled = int(opt.disableflags)

    def off(flag: str) -> bool:
        return bool(disabled & int(getattr(mujoco.mjtDisableBit, flag)))

    foreign = []
    if np.any(model.body_gravcomp != 0):
        foreign.append("gravity compensation (body gravcomp)")
    if model.ntendon > 0:
        foreign.append(f"{model.ntendon} tendon(s)")
    if model.neq > 0 and not off("mjDSBL_EQUALITY") and not off("mjDSBL_CONSTRAINT"):
        foreign.append(f"{model.neq} equality constraint(s)")
    if opt.density != 0 or opt.viscosity != 0 or np.any(opt.wind != 0):
        foreign.append("fluid forces (option density, viscosity or wind)")
    if foreign:
        raise InvalidValueError(
            "from_mujoco: the model has " + ", ".join(foreign) + ", which a SerialChain "
            "does not model"
        )
    # what MuJoCo's flags switch off does not act, and is neither read nor refused
    no_limits = off("mjDSBL_LIMIT") or off("mjDSBL_CONSTRAINT")
    no_friction = off("mjDSBL_FRICTIONLOSS") or off("mjDSBL_CONSTRAINT")
    no_spring, no_damper = off("mjDSBL_SPRING"), off("mjDSBL_DAMPER")
    if model.ngeom > 0 and not off("mjDSBL_CONTACT"):
        warnings.warn(
            f"from_mujoco: the model has {model.ngeom} geom(s) and contacts enabled; "
            "a SerialChain has no contact forces (runs that touch anything differ)",
            stacklevel=2,
        )
    # bodies whose subtree has neither mass nor a joint (a URDF's tool and sensor frames)
    # shape nothing: they may branch off the chain (MuJoCo numbers children after parents)
    relevant = [
        bool(model.body_mass[b] > 0 or model.body_jntnum[b] > 0) for b in range(model.nbody)
    ]
    for b in range(model.nbody - 1, 0, -1):
        if relevant[b]:
            relevant[int(model.body_parentid[b])] = True
    # each placed body: its link (-1 before the first joint) and its frame in that link's
    frame: dict[int, tuple[int, np.ndarray, np.ndarray]] = {0: (-1, np.eye(3), np.zeros(3))}
    for b in range(1, model.nbody):
        if not relevant[b]:
            continue
        name = name_of(mujoco.mjtObj.mjOBJ_BODY, b, f"body {b}")
        link_of, off_r, off_p = frame[int(model.body_parentid[b])]
        r_b, p_b = mat(model.body_quat[b]), np.asarray(model.body_pos[b], dtype=float)
        r, p = off_r @ r_b, off_p + off_r @ p_b
        nj = int(model.body_jntnum[b])
        mass_b = float(model.body_mass[b])
        if nj == 0:
            if link_of >= 0 and mass_b > 0:
                # welded to a link (a tool, a payload, welded fingers): merged into it
                ri = r @ mat(model.body_iquat[b])
                c_b = p + r @ np.asarray(model.body_ipos[b], dtype=float)
                i_b = ri @ np.diag(model.body_inertia[b]) @ ri.T
                link = (rows["mass"][link_of], rows["com"][link_of], rows["inertia"][link_of])
                m, c, i = _core._merge_bodies(link, (mass_b, c_b, i_b))
                rows["mass"][link_of], rows["com"][link_of], rows["inertia"][link_of] = m, c, i
            frame[b] = (link_of, r, p)
            continue
        if link_of != len(rows["mass"]) - 1:
            raise InvalidValueError(
                f"from_mujoco: body {name!r} does not continue the chain (its joint hangs off "
                f"link {link_of}, the chain ends at link {len(rows['mass']) - 1}); trees are "
                "not serial chains"
            )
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
        dof, qadr = int(model.jnt_dofadr[j]), int(model.jnt_qposadr[j])
        if model.jnt_limited[j] and not no_limits:
            lo, hi = model.jnt_range[j]
            limited.append(f"{jname!r} in [{lo:.4g}, {hi:.4g}] rad")
        if model.dof_frictionloss[dof] != 0 and not no_friction:
            friction.append(f"{jname!r} {model.dof_frictionloss[dof]:.4g} N m")
        if model.qpos0[qadr] != 0:
            raise InvalidValueError(
                f"from_mujoco: joint {jname!r} has ref = {model.qpos0[int(model.jnt_qposadr[j])]}"
                "; MuJoCo then measures q from it, a SerialChain from the MJCF pose: use ref=0"
            )
        rows["armature"].append(float(model.dof_armature[dof]))
        rows["damping"].append(0.0 if no_damper else float(model.dof_damping[dof]))
        rows["stiffness"].append(0.0 if no_spring else float(model.jnt_stiffness[j]))
        rows["spring_ref"].append(float(model.qpos_spring[qadr]))
        ri = mat(model.body_iquat[b])
        rows["pos"].append(p)
        rows["rot"].append(r)
        rows["axis"].append(np.asarray(model.jnt_axis[j], dtype=float))
        rows["joint_pos"].append(np.asarray(model.jnt_pos[j], dtype=float))
        rows["mass"].append(mass_b)
        rows["com"].append(np.asarray(model.body_ipos[b], dtype=float))
        rows["inertia"].append(ri @ np.diag(model.body_inertia[b]) @ ri.T)
        frame[b] = (len(rows["mass"]) - 1, np.eye(3), np.zeros(3))
    if not rows["mass"]:
        raise InvalidValueError("from_mujoco: the model has no hinge joints")
    for what, found, policy, why in (
        ("limited joints", limited, limits, "MuJoCo enforces their range, a SerialChain does "
         "not: runs that reach a limit differ"),
        ("friction loss", friction, frictionloss, "a dry-friction constraint, not part of "
         "the chain (model it as simulate(..., coulomb=))"),
    ):  # fmt: skip
        if not found:
            continue
        message = f"from_mujoco: {what} {', '.join(found)}: {why}"
        if policy == "refuse":
            opt = "limits" if what == "limited joints" else "frictionloss"
            raise InvalidValueError(f"{message}; pass {opt}='ignore' to read the chain anyway")
        warnings.warn(message, stacklevel=2)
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
        armature=np.array(rows["armature"]), damping=np.array(rows["damping"]),
        stiffness=np.array(rows["stiffness"]), spring_ref=np.array(rows["spring_ref"]),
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
    integrator = mujoco.mjtIntegrator(int(model.opt.integrator)).name
    if integrator != "mjINT_RK4":
        import warnings

        # dobkit's runs use RK4 (or its own semi-implicit Euler, without MuJoCo's implicit
        # damping): the same controller on the same robot then differs at O(dt)
        warnings.warn(
            f"run_controller: MuJoCo integrates this model with {integrator}; "
            "dobkit.robots.simulate integrates with RK4 by default (integrator='rk4'), or "
            "with semi-implicit Euler (integrator='semi_implicit_euler', damping explicit): "
            "expect O(dt) differences, or set the model's integrator to RK4",
            stacklevel=2,
        )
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
    return RobotResult(t, {"q": q, "qd": qd, "tau": tau}, controller)
