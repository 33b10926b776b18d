"""Two routes to every link frame: Pinocchio's model (what fsjf simulates) and yourdfpy's own
forward kinematics of the same URDF, at random joint angles inside each joint's limits."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from fsjf.robot.catalog import resolve_robot
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.robot.urdf_reader import read_urdf


@pytest.mark.parametrize("name", ["ssrms", "ur5", "panda", "kinova"])
def test_pinocchio_and_yourdfpy_agree_on_every_link_frame(name, rng):
    robot = load_robot(name)
    path = resolve_robot(name).urdf
    doc = read_urdf(path)
    fk = yourdfpy.URDF.load(
        str(path), build_scene_graph=True, load_meshes=False, filename_handler=yourdfpy.filename_handler_null
    )
    frames = [(k, f.name) for k, f in enumerate(robot.model.frames) if f.type == pin.FrameType.BODY]
    assert {n for _, n in frames} == {link.name for link in fk.robot.links}
    limits = robot.limits
    lower = np.maximum(limits.lower_rad, -2 * math.pi)
    upper = np.minimum(limits.upper_rad, 2 * math.pi)
    worst = 0.0
    for _ in range(20):
        theta = rng.uniform(lower, upper)
        # base at the identity: Pinocchio's world frame is the URDF's root link frame
        q = make_configuration(robot, theta)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        fk.update_cfg(dict(zip(robot.joint_names, theta.tolist(), strict=True)))
        for fid, link in frames:
            t_y = fk.get_transform(frame_to=link, frame_from=doc.root_link)
            worst = max(worst, float(np.abs(robot.data.oMf[fid].homogeneous - t_y).max()))
    assert worst <= 1e-12, worst


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_limits_equal_pinocchios_reading_of_the_urdf(name):
    """The reader's limits are urdfdom's (Pinocchio's own URDF parser), where urdfdom keeps them."""
    robot = load_robot(name)
    model = pin.buildModelFromUrdf(str(resolve_robot(name).urdf))
    for k, joint in enumerate(robot.limits.joint_names):
        j = model.joints[model.getJointId(joint)]
        assert robot.limits.velocity_rad_s[k] == model.velocityLimit[j.idx_v]
        assert robot.limits.effort_Nm[k] == model.effortLimit[j.idx_v]
        if robot.limits.joint_types[k] == "continuous":
            assert np.isinf(robot.limits.lower_rad[k]) and np.isinf(robot.limits.upper_rad[k])
        else:
            assert robot.limits.lower_rad[k] == model.lowerPositionLimit[j.idx_q]
            assert robot.limits.upper_rad[k] == model.upperPositionLimit[j.idx_q]
