"""Real arms shipped by a package (example-robot-data's URDFs) loaded by MuJoCo, and MuJoCo's
dynamics terms at a state: the independent truth of the robot tests.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

ROBOTS = importlib.metadata.distribution("example-robot-data")
ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ()),
    "panda": ("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
}


def urdf_model(arm: str) -> mujoco.MjModel:
    rel, weld = ARMS[arm]
    path = ROBOTS.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{rel}")
    root = ET.parse(str(path)).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    for joint in root.iter("joint"):
        if joint.get("name") in weld:
            joint.set("type", "fixed")
    extra = ET.SubElement(root, "mujoco")
    ET.SubElement(extra, "compiler", discardvisual="true", fusestatic="false")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def mujoco_terms(model, q, qd, qdd=None):
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q, qd
    mujoco.mj_forward(model, data)
    m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, m)
    out = {"M": m, "bias": data.qfrc_bias.copy(), "passive": data.qfrc_passive.copy()}
    if qdd is not None:
        data.qacc[:] = qdd
        mujoco.mj_inverse(model, data)
        out["inverse"] = data.qfrc_inverse.copy()
    return out
