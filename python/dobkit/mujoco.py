"""MuJoCo adapters (mujoco is imported lazily): MJCF export of dobkit robots."""

from __future__ import annotations

from typing import Any

from dobkit._core import TwoLinkArm

__all__ = ["to_mjcf", "load"]


def to_mjcf(robot: TwoLinkArm, *, timestep: float = 1e-3) -> str:
    """An MJCF model of ``robot`` with the same rigid-body dynamics.

    Explicit inertials, no contacts, damping, armature or friction loss, RK4 integration and
    one motor per joint with gear 1 and no control range, so that MuJoCo's ``qM`` and
    ``qfrc_bias`` are the robot's ``M(q)`` and ``C(q, qd) qd + G(q)`` (eq. 63). Planar arms move
    in the x-y plane with gravity along -y.
    """
    if not isinstance(robot, TwoLinkArm):
        raise TypeError(f"to_mjcf: expected a dobkit robot, got {type(robot).__name__}")
    (m1, m2), (l1, _l2), (c1, c2), (i1, i2) = robot.m, robot.l, robot.lc, robot.inertia

    def inertial(mass: float, com: float, izz: float) -> str:
        # Only rotation about z matters in the plane; the other axes satisfy MuJoCo's
        # triangle inequality.
        return (
            f'<inertial pos="{com!r} 0 0" mass="{mass!r}" diaginertia="{izz!r} {izz!r} {izz!r}"/>'
        )

    joint = 'type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" limited="false"'
    return f"""<mujoco model="dobkit_two_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep!r}" integrator="RK4" gravity="0 {-robot.g!r} 0">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="j1" {joint}/>
      {inertial(m1, c1, i1)}
      <body name="link2" pos="{l1!r} 0 0">
        <joint name="j2" {joint}/>
        {inertial(m2, c2, i2)}
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" gear="1" ctrllimited="false"/>
    <motor joint="j2" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
"""


def load(robot: TwoLinkArm, **kwargs: Any) -> tuple[Any, Any]:
    """``(model, data)`` of :func:`to_mjcf`'s model (imports mujoco)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(to_mjcf(robot, **kwargs))
    return model, mujoco.MjData(model)
