"""The momentum regressor against Pinocchio's centroidal momentum, its batched route against
the per-sample one, parameter vectors and names, and bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from id_samples import WILD, random_states, world_momentum

from fsjf.errors import (
    FsjfError,
    InvalidInertiaError,
    InvalidMassError,
    JointNumberError,
    NonFiniteError,
    ShapeError,
)
from fsjf.identify.regressor import (
    body_columns,
    body_labels,
    body_numbers,
    momentum_regressor,
    parameter_names,
    parameter_units,
    parameter_vector,
    payload_body,
    stacked_regressor,
    with_parameters,
)
from fsjf.robot.model import load_robot
from fsjf.robot.perturbation import perturb_robot


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.mark.parametrize("name", ["ssrms", "ssrms_light", "ur5"])
def test_y_pi_is_pinocchios_momentum_for_random_physical_bodies(name, request, rng):
    # every body drawn far from nominal (physical), random states: Y pi = h (world origin)
    robot = request.getfixturevalue(name)
    for _ in range(3):
        plant = perturb_robot(robot, WILD, rng)
        pi = parameter_vector(plant)
        qs, vs = random_states(plant, 20, rng)
        stacked = stacked_regressor(robot, qs, vs).reshape(20, 6, -1)
        for q, v, y in zip(qs, vs, stacked, strict=True):
            h = world_momentum(plant, q, v)
            scale = np.linalg.norm(h)
            # the regressor is the nominal robot's: it depends on the kinematics only
            assert np.linalg.norm(momentum_regressor(robot, q, v) @ pi - h) <= 1e-12 * scale
            assert np.linalg.norm(y @ pi - h) <= 1e-12 * scale


def test_the_identity_behind_it():
    # body momentum in the body frame: I v = bodyRegressor(0, v) pi (not bodyRegressor(v, 0))
    rng = np.random.default_rng(1)
    for _ in range(10):
        inertia, v = pin.Inertia.Random(), pin.Motion(rng.normal(size=6))
        h = (inertia * v).vector
        assert np.allclose(
            pin.bodyRegressor(pin.Motion.Zero(), v) @ inertia.toDynamicParameters(), h, atol=1e-14
        )


def _odd_model(spherical: bool) -> pin.Model:
    """Free-flyer, prismatic and unaligned joints at random placements (and a spherical one)."""
    model = pin.Model()
    rng = np.random.default_rng(5)
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    joints = [
        pin.JointModelPrismaticUnaligned(*rng.normal(size=3)),
        pin.JointModelRevoluteUnaligned(*rng.normal(size=3)),
        pin.JointModelPY(),
        pin.JointModelRX(),
        pin.JointModelSpherical() if spherical else pin.JointModelRZ(),
    ]
    model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    for k, joint in enumerate(joints):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    model.gravity.setZero()
    return model


@pytest.mark.parametrize("spherical", [False, True], ids=["batched", "per-sample fallback"])
def test_other_joint_types(spherical):
    model = _odd_model(spherical)
    data = model.createData()
    rng = np.random.default_rng(2)
    qs = np.array([pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(8)])
    vs = rng.normal(size=(8, model.nv))
    stacked = stacked_regressor(model, qs, vs).reshape(8, 6, -1)
    pi = parameter_vector(model)
    for q, v, y in zip(qs, vs, stacked, strict=True):
        hg = pin.computeCentroidalMomentum(model, data, q, v)
        h = np.concatenate([hg.linear, hg.angular + np.cross(data.com[0], hg.linear)])
        assert np.linalg.norm(y @ pi - h) <= 1e-12 * np.linalg.norm(h)
        assert np.allclose(y, momentum_regressor(model, q, v), rtol=0.0, atol=1e-13 * np.abs(y).max())


def test_batched_route_equals_pinocchios_on_a_locked_arm(light_locked, rng):
    qs, vs = random_states(light_locked, 30, rng)
    stacked = stacked_regressor(light_locked, qs, vs).reshape(30, 6, -1)
    for q, v, y in zip(qs, vs, stacked, strict=True):
        ref = momentum_regressor(light_locked, q, v)
        assert np.abs(y - ref).max() <= 1e-13 * np.abs(ref).max()


def test_names_units_and_layout(ssrms, light_locked):
    names, units = parameter_names(ssrms), parameter_units(ssrms)
    assert len(names) == len(units) == 80 == parameter_vector(ssrms).size
    assert names[:2] == ("base m", "base m c_x") and names[4] == "base I_xx"
    assert names[10 * 3 + 4] == "link 3 (joint3) I_xx"
    assert units[:5] == ("kg", "kg m", "kg m", "kg m", "kg m^2")
    assert body_numbers(ssrms) == (0, 1, 2, 3, 4, 5, 6, 7) and payload_body(ssrms) == 7
    assert body_columns(ssrms, 7).tolist() == list(range(70, 80))
    pi = parameter_vector(ssrms)
    assert pi[70] == ssrms.model.inertias[8].mass
    # joints 4 and 7 locked: their links are merged into 3 and 6, and numbers skip them
    assert body_numbers(light_locked) == (0, 1, 2, 3, 5, 6)
    assert body_labels(light_locked)[-1] == "link 6 (joint6)" and payload_body(light_locked) == 6


def test_with_parameters_reproduces_and_replaces_the_inertias(ssrms_light, rng):
    same = with_parameters(ssrms_light, parameter_vector(ssrms_light.model))
    assert same.model is not ssrms_light.model
    for b in range(1, ssrms_light.model.njoints):
        assert same.model.inertias[b].isApprox(ssrms_light.model.inertias[b], 1e-12)
    assert same.base_mass_kg == ssrms_light.base_mass_kg
    plant = perturb_robot(ssrms_light, WILD, rng)
    copy = with_parameters(ssrms_light, parameter_vector(plant))
    for b in range(1, plant.model.njoints):
        assert copy.model.inertias[b].isApprox(plant.model.inertias[b], 1e-12)
    assert copy.base_mass_kg == pytest.approx(plant.base_mass_kg, rel=1e-14)
    assert np.allclose(copy.base_inertia_kg_m2, plant.base_inertia_kg_m2, rtol=1e-12)
    assert parameter_vector(ssrms_light)[0] == 100.0  # the nominal robot is untouched


def test_with_parameters_refuses_a_body_that_is_not_physical(ssrms_light):
    pi = parameter_vector(ssrms_light)
    light = pi.copy()
    light[20] = -1.0
    with pytest.raises(InvalidMassError, match=r"link 2 \(joint2\) mass"):
        with_parameters(ssrms_light, light)
    flat = pi.copy()
    flat[24] += 50.0  # I_xx of link 2 far above I_yy + I_zz
    with pytest.raises(InvalidInertiaError, match="triangle"):
        with_parameters(ssrms_light, flat)


def _one_line(err: pytest.ExceptionInfo) -> str:
    text = str(err.value)
    assert "\n" not in text and isinstance(err.value, FsjfError)
    return text


def test_bad_input_is_named(ssrms, rng):
    qs, vs = random_states(ssrms, 3, rng)
    with pytest.raises(ShapeError) as err:
        stacked_regressor(ssrms, qs[:, :-1], vs)
    assert "qs" in _one_line(err) and "(N, 14)" in str(err.value)
    with pytest.raises(ShapeError, match="vs"):
        stacked_regressor(ssrms, qs, vs[:2])
    bad = vs.copy()
    bad[1, 4] = np.nan
    with pytest.raises(NonFiniteError, match="vs"):
        stacked_regressor(ssrms, qs, bad)
    unnormalized = qs.copy()
    unnormalized[2, 3:7] *= 2.0
    with pytest.raises(FsjfError, match=r"qs\[2, 3:7\]"):
        stacked_regressor(ssrms, unnormalized, vs)
    with pytest.raises(ShapeError, match="q"):
        momentum_regressor(ssrms, qs[0, :7], vs[0])
    with pytest.raises(JointNumberError) as err:
        body_columns(ssrms, 9)
    assert "body=9" in _one_line(err) and "[1, 2, 3, 4, 5, 6, 7]" in str(err.value)
    with pytest.raises(FsjfError, match="model"):
        parameter_vector("ssrms")
    with pytest.raises(ShapeError, match="pi"):
        with_parameters(ssrms, np.zeros(79))
