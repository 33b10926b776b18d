"""Perturbed plants: physical bodies, bounds kept, payload exact, seeded, nominal untouched."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.robot.perturbation import (
    PlantUncertainty,
    payload_inertia,
    perturb_robot,
    second_moments,
)
from fsjf.robot.state import make_configuration
from fsjf.validation import check_inertia, check_mass


def _bodies(robot):
    return [robot.model.inertias[j] for j in range(1, robot.model.njoints)]


def test_every_perturbed_body_is_physical(ssrms_light):
    """Large bounds (90 %): mass > 0, SPD, triangle inequality, 6x6 spatial inertia SPD."""
    u = PlantUncertainty(mass=0.9, inertia=0.9, centroid=2.0, rotation_rad=1.0, payload_kg=50.0)
    for seed in range(20):
        plant = perturb_robot(ssrms_light, u, np.random.default_rng(seed))
        for k, body in enumerate(_bodies(plant)):
            check_mass(f"body {k}", body.mass)
            moments = np.linalg.eigvalsh(check_inertia(f"body {k}", body.inertia))
            assert moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9)
            assert np.linalg.eigvalsh(body.matrix())[0] > 0


def test_bounds_are_kept(ssrms_light):
    """Masses within +-20 %, second moments within +-20 % (no rotation), centroid shift
    within 20 % of the radius of gyration."""
    u = PlantUncertainty(mass=0.2, inertia=0.2, centroid=0.2, rotation_rad=0.0)
    for seed in range(10):
        plant = perturb_robot(ssrms_light, u, np.random.default_rng(seed))
        for nominal, drawn in zip(_bodies(ssrms_light), _bodies(plant), strict=True):
            assert 0.8 <= drawn.mass / nominal.mass <= 1.2
            sigma0 = np.sort(second_moments(nominal.inertia)[0])
            sigma1 = np.sort(second_moments(drawn.inertia)[0])
            keep = sigma0 > 1e-9 * sigma0.max()
            ratio = sigma1[keep] / sigma0[keep]
            assert np.all((ratio >= 0.8 - 1e-9) & (ratio <= 1.2 + 1e-9))
            gyration = math.sqrt(np.trace(nominal.inertia) / (2 * nominal.mass))
            assert np.linalg.norm(drawn.lever - nominal.lever) <= 0.2 * gyration * (1 + 1e-12)


def test_second_moments_rebuild_the_inertia():
    rot = pin.exp3(np.array([0.3, -0.2, 0.5]))
    inertia = rot @ np.diag([1.0, 2.0, 2.5]) @ rot.T
    sigma, axes = second_moments(inertia)
    assert np.all(sigma >= 0)  # triangle inequality <=> second moments >= 0
    np.testing.assert_allclose(axes @ np.diag(sigma.sum() - sigma) @ axes.T, inertia, atol=1e-14)


def test_zero_uncertainty_is_the_nominal_model_bit_for_bit(ssrms_light):
    plant = perturb_robot(ssrms_light, PlantUncertainty(), np.random.default_rng(0))
    assert plant.model is not ssrms_light.model and plant.data is not ssrms_light.data
    for a, b in zip(_bodies(ssrms_light), _bodies(plant), strict=True):
        assert np.array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    assert plant.base_mass_kg == ssrms_light.base_mass_kg


def test_payload_adds_its_mass_and_moves_the_centre_of_mass_exactly(ssrms_light, rng):
    m_p = 20.0
    u = PlantUncertainty(payload_kg=m_p, payload_offset_m=0.8)
    plant = perturb_robot(ssrms_light, u, np.random.default_rng(7))
    payload = payload_inertia(u, np.random.default_rng(7))  # the same draw: nothing else is drawn
    assert plant.total_mass_kg() == pytest.approx(ssrms_light.total_mass_kg() + m_p, rel=1e-14)
    q = make_configuration(
        ssrms_light, rng.uniform(-np.pi, np.pi, 7), rng.uniform(-1, 1, 3), [0.2, -0.4, 1.0]
    )
    com_nominal = pin.centerOfMass(ssrms_light.model, ssrms_light.data, q).copy()
    com_plant = pin.centerOfMass(plant.model, plant.data, q).copy()
    pin.framesForwardKinematics(ssrms_light.model, ssrms_light.data, q)
    payload_world = ssrms_light.data.oMf[ssrms_light.ee_frame_id].act(payload.lever)
    mass = ssrms_light.total_mass_kg()
    np.testing.assert_allclose(
        com_plant, (mass * com_nominal + m_p * payload_world) / (mass + m_p), atol=1e-12
    )
    # the payload's rotational inertia about its centroid is that of a box within the size bound
    moments = np.linalg.eigvalsh(payload.inertia)
    assert moments.max() <= m_p * 2 * u.payload_size_m**2 / 3 * (1 + 1e-12)


def test_seeded_and_nominal_untouched(ssrms_light):
    before = [b.toDynamicParameters().copy() for b in _bodies(ssrms_light)]
    u = PlantUncertainty.relative(0.2, payload_kg=10.0)
    a = perturb_robot(ssrms_light, u, np.random.default_rng(3))
    b = perturb_robot(ssrms_light, u, np.random.default_rng(3))
    c = perturb_robot(ssrms_light, u, np.random.default_rng(4))
    pa, pb, pc = (np.concatenate([x.toDynamicParameters() for x in _bodies(r)]) for r in (a, b, c))
    assert np.array_equal(pa, pb) and not np.array_equal(pa, pc)
    for old, body in zip(before, _bodies(ssrms_light), strict=True):
        assert np.array_equal(old, body.toDynamicParameters())
    assert a.base_mass_kg == a.model.inertias[1].mass != ssrms_light.base_mass_kg


@pytest.mark.parametrize(
    "kwargs",
    [{"mass": -0.1}, {"mass": 1.0}, {"inertia": float("nan")}, {"payload_kg": -1.0}, {"payload_size_m": 0.0}],
)
def test_bad_bounds_are_refused(kwargs):
    with pytest.raises(InvalidArgumentError):
        PlantUncertainty(**kwargs)


def test_bad_arguments_are_refused(ssrms_light):
    with pytest.raises(InvalidArgumentError, match="rng"):
        perturb_robot(ssrms_light, PlantUncertainty(), 3)
    with pytest.raises(InvalidArgumentError, match="uncertainty"):
        perturb_robot(ssrms_light, 0.2, np.random.default_rng(0))
