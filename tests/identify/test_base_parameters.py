"""Identifiability of stacked momentum regressors: rank, base parameters, named null space."""

from __future__ import annotations

import numpy as np
import pytest
from id_samples import plant_with_payload, random_states, zero_momentum_samples

from fsjf.errors import FsjfError, InvalidArgumentError, JointNumberError, NonFiniteError, ShapeError
from fsjf.identify.base_parameters import (
    RANK_RTOL,
    body_identifiability,
    identifiable_parameters,
    typical_scale,
)
from fsjf.identify.regressor import body_columns, parameter_vector, payload_body, stacked_regressor


@pytest.fixture(scope="module")
def samples(ssrms_light):
    """300 zero-momentum samples of the light-base SSRMS with a 20 kg payload, and their Y."""
    rng = np.random.default_rng(11)
    plant = plant_with_payload(ssrms_light, rng)
    qs, vs = zero_momentum_samples(plant, 300, rng)
    return plant, stacked_regressor(ssrms_light, qs, vs)


def test_every_body_at_once_is_rank_deficient_and_the_null_space_is_exact(ssrms_light, samples):
    plant, y = samples
    ident = identifiable_parameters(ssrms_light, y)
    assert ident.rank == 58 < 80 and not ident.full_rank
    assert len(ident.dependent) == len(ident.null_directions) == ident.null_space.shape[1] == 22
    # the named null directions are annihilated, to rounding
    assert np.abs(y @ ident.null_space).max() <= 1e-12 * np.abs(y).max() * np.abs(ident.null_space).max()
    # Y pi = Y_ind (pi_ind + beta pi_dep) for ANY pi: the base parameters carry all Y sees
    pi = np.random.default_rng(3).normal(size=80)
    assert np.allclose(y[:, ident.independent_columns] @ ident.base_parameters(pi), y @ pi, atol=1e-9)
    # zero momentum is homogeneous: the true parameters are in the null space (scale unknown)
    truth = parameter_vector(plant)
    coefs = np.linalg.lstsq(ident.null_space, truth, rcond=None)[0]
    assert np.linalg.norm(ident.null_space @ coefs - truth) <= 1e-9 * np.linalg.norm(truth)
    # there is a gap at the rank: rounding below, real excitation above
    assert ident.r_ratios[ident.rank] < 1e-13 < 1e-6 < ident.r_ratios[ident.rank - 1]
    assert np.isfinite(ident.condition) and ident.condition >= 1.0
    for name, direction in zip(ident.dependent, ident.null_directions, strict=True):
        assert direction.startswith(name + " ")  # "dep - b_1 ind_1 + ...", one per dependent column


def test_the_structural_rank_does_not_depend_on_sample_count_row_units_or_base(ssrms, ssrms_light, samples):
    _, y = samples  # 300 samples
    rng = np.random.default_rng(4)
    few = stacked_regressor(ssrms_light, *zero_momentum_samples(ssrms_light, 15, rng))
    heavy = stacked_regressor(ssrms, *zero_momentum_samples(ssrms, 40, rng))
    ranks = [
        identifiable_parameters(ssrms_light, 1e4 * y).rank,
        identifiable_parameters(ssrms_light, few).rank,
    ]
    assert ranks + [identifiable_parameters(ssrms, heavy).rank] == [58, 58, 58]
    # states that do not conserve momentum identify more (the scale direction is gone)
    y = stacked_regressor(ssrms_light, *random_states(ssrms_light, 40, rng))
    assert identifiable_parameters(ssrms_light, y).rank == 59


def test_the_payload_body_alone_is_identifiable(ssrms_light, samples):
    _, y = samples
    ident = body_identifiability(ssrms_light, y, payload_body(ssrms_light))
    assert ident.full_rank and ident.rank == 10 and ident.dependent == ()
    assert ident.columns.tolist() == body_columns(ssrms_light, 7).tolist()
    assert set(ident.independent) == set(ident.names) and ident.names[0] == "link 7 (joint7) m"
    assert ident.base_parameter_names == ident.independent  # no combinations when full rank
    assert ident.condition < 1e3


def test_one_sample_names_what_it_cannot_identify(ssrms_light, samples):
    _, y = samples
    ident = body_identifiability(ssrms_light, y[:6], 7)
    assert ident.rank == 6 and len(ident.dependent) == 4
    assert all(name.startswith("link 7 (joint7) ") for name in ident.dependent)
    assert np.abs(y[:6, ident.columns] @ ident.null_space).max() <= 1e-12 * np.abs(y[:6]).max()
    for name, direction in zip(ident.dependent, ident.null_directions, strict=True):
        assert direction.startswith(name + " ")


def test_typical_scale(ssrms_light):
    scale = typical_scale(ssrms_light)
    m, length2 = 42.5, (0.8854 + 0.0531 + 0.8854 + 2 * 42.5 * 0.25**2) / (2 * 42.5)
    assert scale[10] == pytest.approx(m)
    assert scale[11] == pytest.approx(m * np.sqrt(length2))
    assert scale[14] == pytest.approx(m * length2)


def test_bad_input_is_named(ssrms_light, samples):
    _, y = samples
    with pytest.raises(ShapeError, match=r"Y=.*\(N, 80\)"):
        identifiable_parameters(ssrms_light, y[:, :79])
    bad = y.copy()
    bad[3, 2] = np.inf
    with pytest.raises(NonFiniteError, match="Y"):
        identifiable_parameters(ssrms_light, bad)
    with pytest.raises(InvalidArgumentError, match=r"columns=\[80\]"):
        identifiable_parameters(ssrms_light, y, columns=[1, 80])
    with pytest.raises(InvalidArgumentError, match="distinct"):
        identifiable_parameters(ssrms_light, y, columns=[1, 1])
    with pytest.raises(InvalidArgumentError, match="rtol"):
        identifiable_parameters(ssrms_light, y, rtol=0.0)
    with pytest.raises(InvalidArgumentError, match="scale"):
        identifiable_parameters(ssrms_light, y, scale=-typical_scale(ssrms_light))
    with pytest.raises(JointNumberError) as err:
        body_identifiability(ssrms_light, y, 8)
    assert "body=8" in str(err.value) and "\n" not in str(err.value)
    assert isinstance(err.value, FsjfError) and RANK_RTOL == 1e-10
