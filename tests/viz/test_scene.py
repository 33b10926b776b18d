"""fsjf.viz.scene: geometry placements against Pinocchio, colours, the triad and CoM nodes,
and the camera."""

from __future__ import annotations

import meshcat
import numpy as np
import pinocchio as pin
import pytest

from fsjf.robot.model import load_robot
from fsjf.viz.page import _Recorder
from fsjf.viz.scene import (
    CAMERA_FOV_DEG,
    LOCKED_JOINT_RGBA,
    PASSIVE_JOINT_RGBA,
    PASSIVE_LINK_RGBA,
    ArmScene,
    _meshcat_geometry,
    camera_position,
)


def test_geometry_matches_pinocchio_placements(ssrms_light, rng):
    """Each meshcat object's world placement (joint node x child offset) puts its axis (y
    for meshcat cylinders) on the URDF geometry's z axis, per pin.updateGeometryPlacements."""
    scene = ArmScene(ssrms_light, passive=(4,))
    q = pin.randomConfiguration(ssrms_light.model, -np.ones(ssrms_light.nq), np.ones(ssrms_light.nq))
    q[3:7] /= np.linalg.norm(q[3:7])
    nodes = scene.transforms(q)
    gdata = scene.geom_model.createData()
    pin.updateGeometryPlacements(scene.model, scene.data, scene.geom_model, gdata, q)
    assert scene.geom_model.ngeoms == 18
    for k, obj in enumerate(scene.geom_model.geometryObjects):
        geometry, offset = _meshcat_geometry(obj)
        world = nodes[scene._joint_path(obj.parentJoint)] @ obj.placement.homogeneous @ offset
        expected = gdata.oMg[k].homogeneous
        np.testing.assert_allclose(world[:3, 3], expected[:3, 3], atol=1e-12)
        if isinstance(geometry, meshcat.geometry.Cylinder):
            np.testing.assert_allclose(world[:3, 1], expected[:3, 2], atol=1e-12)
            assert geometry.height == pytest.approx(2 * obj.geometry.halfLength)
        else:
            np.testing.assert_allclose(world[:3, :3], expected[:3, :3], atol=1e-12)
            assert geometry.lengths == pytest.approx([1.2, 1.2, 1.2])


def test_passive_joint_is_highlighted_and_locked_housing_grey():
    robot = load_robot(locked={6: 0.1})
    scene = ArmScene(robot, passive=(4,), locked=(6,))
    colours = dict(zip((o.name for o in scene.geom_model.geometryObjects), scene._colours(), strict=True))
    assert colours["link4_0"] == PASSIVE_JOINT_RGBA  # housing of joint 4
    assert colours["link4_1"] == colours["link4_2"] == PASSIVE_LINK_RGBA
    assert colours["link6_0"] == LOCKED_JOINT_RGBA
    assert colours["link3_0"] == pytest.approx((0.2, 0.35, 0.75, 1.0))  # URDF fsjf_joint
    assert colours["link3_1"] == pytest.approx((0.55, 0.60, 0.70, 1.0))  # URDF fsjf_link
    assert colours["base_0"] == pytest.approx((0.85, 0.65, 0.13, 1.0))  # URDF fsjf_base


def test_triad_and_com_nodes_follow_pinocchio(ssrms_light, rng):
    scene = ArmScene(ssrms_light)
    q = pin.neutral(ssrms_light.model)
    q[7:] = rng.uniform(-np.pi, np.pi, ssrms_light.nq - 7)
    nodes = scene.transforms(q)
    ee = scene.model.frames[ssrms_light.ee_frame_id]
    triad = nodes[scene._joint_path(ee.parentJoint)] @ ee.placement.homogeneous
    data = ssrms_light.model.createData()
    pin.framesForwardKinematics(ssrms_light.model, data, q)
    np.testing.assert_allclose(triad, data.oMf[ssrms_light.ee_frame_id].homogeneous, atol=1e-12)
    np.testing.assert_allclose(scene.ee_positions(q[None])[0], triad[:3, 3], atol=1e-12)
    np.testing.assert_allclose(
        nodes["fsjf/com"][:3, 3], pin.centerOfMass(ssrms_light.model, data, q), atol=1e-12
    )


def test_camera_sees_every_point(rng):
    points = rng.uniform(-1, 1, (200, 3)) * [6.0, 3.0, 2.0] + [1.0, 0.0, 0.5]
    eye = camera_position(points)
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - eye
    depth = rel @ forward
    half = np.tan(np.radians(CAMERA_FOV_DEG) / 2)
    assert (depth > 0).all()
    assert (np.abs(rel @ right) / depth <= half).all() and (np.abs(rel @ up) / depth <= half).all()


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_example_robot_meshes_are_drawn_and_the_page_renders(name):
    import meshcat.geometry as mg

    from fsjf.viz import replay_html

    robot = load_robot(name)
    assert robot.package_dirs
    scene = ArmScene(robot, passive=(2,))
    assert scene.geom_model.ngeoms > 0
    converted = [_meshcat_geometry(obj) for obj in scene.geom_model.geometryObjects]
    assert all(c is not None and isinstance(c[0], mg.MeshGeometry) for c in converted)
    scene.draw(meshcat.Visualizer(window=_Recorder()))
    assert scene.skipped == []
    t = np.linspace(0.0, 0.5, 6)
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    metadata = {
        "robot": robot.source,
        "robot_name": robot.name,
        "ee_frame": robot.ee_frame,
        "passive": [2],
        "active": [k for k in range(1, robot.n_joints + 1) if k != 2],
        "locked": [],
    }
    page = replay_html(robot, {"t": t, "q": q, "metadata": metadata}, fps=10)
    assert page.startswith("<!DOCTYPE html>") and len(page) > 1e5


def test_unsupported_mesh_is_skipped_not_fatal():
    scene = ArmScene(load_robot("panda"))
    obj = scene.geom_model.geometryObjects[0]
    obj.meshPath = "/nowhere/link0.ply"  # an unsupported format, and missing
    scene.geom_model.geometryObjects[0] = obj
    assert _meshcat_geometry(scene.geom_model.geometryObjects[0]) is None
    scene.draw(meshcat.Visualizer(window=_Recorder()))
    assert scene.skipped == [obj.name]
