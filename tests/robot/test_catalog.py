"""example-robot-data arms load by name, on a free flyer, with their chains numbered 1..n."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import mass_matrix, random_state

from fsjf.robot.catalog import EXAMPLE_ROBOTS, example_robot_data_dir, known_robots, resolve_robot
from fsjf.robot.model import load_robot


def test_example_robot_data_is_installed():
    assert example_robot_data_dir() is not None  # the tests install the `robots` extra
    assert set(known_robots()) >= {"ssrms", "ur5", "panda", "kinova", "z1"}


@pytest.mark.parametrize("name", sorted(EXAMPLE_ROBOTS))
def test_arms_load(name, rng):
    robot = load_robot(name, base_mass_kg=50.0, base_inertia_kg_m2=[5.0, 5.0, 5.0])
    source = resolve_robot(name)
    assert robot.ee_frame == source.ee_frame and robot.nq == robot.nv + 1
    assert robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    np.testing.assert_array_equal(robot.model.gravity.linear, 0.0)
    assert robot.n_joints == robot.nv - 6 >= 6
    # joint k is the k-th joint along the chain: each one's parent is the previous one
    ids = [robot.model.getJointId(n) for n in robot.joint_names]
    assert all(robot.model.parents[b] == a for a, b in zip(ids, ids[1:], strict=False))
    q, _ = random_state(robot, rng)
    m = mass_matrix(robot, q)
    assert np.linalg.eigvalsh(m).min() > 0
    assert all(str(source.package_dirs[0]) in d for d in robot.package_dirs)
    pin.framesForwardKinematics(robot.model, robot.data, q)


def test_off_chain_joints_are_locked_and_reported():
    panda = load_robot("panda")
    assert panda.n_joints == 7 and any("panda_finger_joint1" in n for n in panda.notes)
    z1 = load_robot("z1")
    assert z1.n_joints == 6 and any("jointGripper" in n for n in z1.notes)
    kinova = load_robot("kinova")
    assert any("continuous" in n for n in kinova.notes)
