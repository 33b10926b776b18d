"""Estimates from zero-momentum samples: the payload exactly from noise-free data, the
constrained fit when least squares leaves the physical set, covariance, and bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from id_samples import noisy, plant_with_payload, zero_momentum_samples

from fsjf.errors import FsjfError, InvalidArgumentError, JointNumberError, NonFiniteError, ShapeError
from fsjf.identify.base_parameters import typical_scale
from fsjf.identify.estimate import estimate_parameters, payload_from_estimate
from fsjf.identify.physical import is_consistent, projected
from fsjf.identify.regressor import body_columns, parameter_vector, payload_body, stacked_regressor


@pytest.fixture(scope="module")
def payload_case(ssrms_light):
    """(plant with a 20 kg payload, its true payload in the ee frame, qs, vs) on 200 samples."""
    rng = np.random.default_rng(7)
    plant = plant_with_payload(ssrms_light, rng)
    cols = body_columns(ssrms_light, 7)
    added = parameter_vector(plant)[cols] - parameter_vector(ssrms_light)[cols]
    frame = ssrms_light.model.frames[ssrms_light.ee_frame_id]
    truth = frame.placement.actInv(pin.Inertia.FromDynamicParameters(added))  # Pinocchio's route
    qs, vs = zero_momentum_samples(plant, 200, rng)
    return plant, truth, qs, vs


def test_noise_free_samples_give_the_payload_exactly(ssrms_light, payload_case):
    plant, truth, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs, vs)
    est = estimate_parameters(ssrms_light, y, parameter_vector(ssrms_light), bodies=payload_body(ssrms_light))
    assert est.method == "least-squares" and est.consistent and est.rank == 10
    assert est.residual_norm <= 1e-10 * np.linalg.norm(y @ parameter_vector(ssrms_light))
    assert est.bodies == (7,) and est.body_labels == ("link 7 (joint7)",)
    err = est.error_against(plant)
    assert err.bodies[0].mass_rel_pct < 1e-8 and err.bodies[0].inertia_rel_pct < 1e-8
    assert np.all(err.absolute[:70] == 0.0)  # known entries are the nominal ones, as given
    payload = payload_from_estimate(ssrms_light, est)
    assert payload.mass_kg == pytest.approx(20.0, rel=1e-8)
    assert np.allclose(payload.centroid_ee_m, truth.lever, rtol=0, atol=1e-9)
    assert np.allclose(payload.inertia_kg_m2, truth.inertia, rtol=0, atol=1e-8 * np.abs(truth.inertia).max())
    assert payload.consistent and payload.inertia.isApprox(truth, 1e-8)
    assert payload.mass_std_kg < 1e-8


def test_noisy_samples_give_the_payload_within_its_spread(ssrms_light, payload_case):
    plant, truth, qs, vs = payload_case
    qn, vn = noisy(qs, vs, 1e-4, np.random.default_rng(8))
    est = estimate_parameters(
        ssrms_light, stacked_regressor(ssrms_light, qn, vn), parameter_vector(ssrms_light), bodies=[7]
    )
    payload = payload_from_estimate(ssrms_light, est)
    assert abs(payload.mass_kg - 20.0) < 0.01 * 20.0
    assert abs(payload.mass_kg - 20.0) < 6.0 * payload.mass_std_kg
    assert np.linalg.norm(payload.centroid_ee_m - truth.lever) < 0.01
    assert est.std[70] > 0.0 and np.all(est.std[:70] == 0.0)
    assert est.covariance.shape == (10, 10) and np.allclose(est.covariance, est.covariance.T)


def test_base_and_payload_together(ssrms_light, payload_case):
    # 20 unknowns; the known links fix the scale
    plant, _, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs, vs)
    est = estimate_parameters(ssrms_light, y, parameter_vector(ssrms_light), bodies=[0, 7])
    assert est.rank == 20 and est.unknown.tolist() == [*range(10), *range(70, 80)]
    assert [b.mass_rel_pct < 1e-8 for b in est.error_against(plant).bodies] == [True, True]


def test_least_squares_outside_the_physical_set_is_pulled_back(ssrms_light):
    # a 1 kg, 5 cm payload under heavy rate noise: least squares gives a non-physical body
    rng = np.random.default_rng(0)
    plant = plant_with_payload(ssrms_light, rng, payload_kg=1.0, size_m=0.05)
    qs, vs = zero_momentum_samples(plant, 100, rng)
    y = stacked_regressor(ssrms_light, qs, vs + 0.05 * rng.normal(size=vs.shape))
    nominal = parameter_vector(ssrms_light)
    est = estimate_parameters(ssrms_light, y, nominal, bodies=7)
    cols = body_columns(ssrms_light, 7)
    assert not is_consistent(est.least_squares)
    assert est.method == "constrained" and est.consistent and is_consistent(est.estimate[cols])
    # between the unconstrained optimum and the projected start it was warm-started from
    start, ls = nominal.copy(), nominal.copy()
    length = np.sqrt(typical_scale(ssrms_light)[74] / typical_scale(ssrms_light)[70])
    start[cols], ls[cols] = projected(est.least_squares, length), est.least_squares
    assert np.linalg.norm(y @ ls) <= est.residual_norm <= np.linalg.norm(y @ start)
    assert est.residual_norm == pytest.approx(np.linalg.norm(y @ est.estimate), rel=1e-12)
    assert "not physically consistent" in est.message


def test_columns_of_part_of_a_body(ssrms_light, payload_case):
    plant, _, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs, vs)
    known = parameter_vector(plant)
    unknown = known.copy()
    unknown[[70, 79]] = np.nan  # NaN is fine where the parameter is unknown
    est = estimate_parameters(ssrms_light, y, unknown, columns=[70, 79])
    assert np.allclose(est.estimate[[70, 79]], known[[70, 79]], rtol=1e-9)
    assert est.bodies == (7,) and est.method == "least-squares"


def test_one_sample_names_the_unidentifiable_parameters(ssrms_light, payload_case):
    _, _, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs[:1], vs[:1])
    with pytest.raises(InvalidArgumentError) as err:
        estimate_parameters(ssrms_light, y, parameter_vector(ssrms_light), bodies=7)
    text = str(err.value)
    assert "\n" not in text and "rank 6 of 10" in text
    assert len(err.value.value) == 4 and all(name.startswith("link 7 (joint7) ") for name in err.value.value)
    assert all(name in text for name in err.value.value)


def test_every_parameter_unknown_is_refused(ssrms_light, payload_case):
    _, _, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs[:20], vs[:20])
    with pytest.raises(InvalidArgumentError) as err:
        estimate_parameters(ssrms_light, y, np.full(80, np.nan), bodies=range(8))
    assert "all 80 parameters" in str(err.value) and "homogeneous" in str(err.value)
    assert "\n" not in str(err.value)


def test_bad_input_is_named(ssrms_light, payload_case):
    _, _, qs, vs = payload_case
    y = stacked_regressor(ssrms_light, qs[:20], vs[:20])
    nominal = parameter_vector(ssrms_light)
    with pytest.raises(JointNumberError) as err:
        estimate_parameters(ssrms_light, y, nominal, bodies=8)
    assert "body=8" in str(err.value)
    with pytest.raises(InvalidArgumentError, match="exactly one of"):
        estimate_parameters(ssrms_light, y, nominal)
    with pytest.raises(InvalidArgumentError, match="exactly one of"):
        estimate_parameters(ssrms_light, y, nominal, bodies=7, columns=[70])
    with pytest.raises(ShapeError, match="known"):
        estimate_parameters(ssrms_light, y, nominal[:79], bodies=7)
    bad = nominal.copy()
    bad[3] = np.nan
    with pytest.raises(NonFiniteError, match=r"known holds NaN or inf at index \[3\]"):
        estimate_parameters(ssrms_light, y, bad, bodies=7)
    with pytest.raises(ShapeError, match="Y"):
        estimate_parameters(ssrms_light, y[:, :70], nominal, bodies=7)
    with pytest.raises(FsjfError, match="distinct"):
        estimate_parameters(ssrms_light, y, nominal, bodies=[7, 7])
    est = estimate_parameters(ssrms_light, y, nominal, bodies=0)
    with pytest.raises(InvalidArgumentError, match="body 7 whole"):
        payload_from_estimate(ssrms_light, est)
