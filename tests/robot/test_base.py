"""The base override: both halves or a preset, never one half alone (API and CLI names)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import LIGHT_BASE, PAPER_Q_DEG

from fsjf.coupling.indices import local_indices
from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix
from fsjf.errors import IncompleteBaseError, InvalidArgumentError, InvalidMassError
from fsjf.robot.base import BASE_PRESETS, resolve_base
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration


def test_mass_alone_is_refused_with_what_to_pass():
    with pytest.raises(IncompleteBaseError) as info:
        load_robot(base_mass_kg=100)
    message = str(info.value)
    assert "base_mass_kg=100" in message and "base_inertia_kg_m2" in message and "paper-light" in message
    assert "--" not in message  # Python callers see Python names
    with pytest.raises(IncompleteBaseError, match="base_mass_kg"):
        load_robot(base_inertia_kg_m2=[100.0] * 3)


def test_cli_names_when_asked():
    with pytest.raises(IncompleteBaseError) as info:
        resolve_base(None, 100.0, None, names=("--base", "--base-mass", "--base-inertia"))
    assert "--base-inertia 100,100,100" in str(info.value) and "--base paper-light" in str(info.value)


def test_bad_values_are_reported_before_the_missing_half():
    with pytest.raises(InvalidMassError, match="base_mass_kg"):
        load_robot(base_mass_kg=-1.0)


def test_preset_is_the_explicit_override(ssrms_light):
    light = load_robot(base="paper-light")
    q = make_configuration(light, np.radians(PAPER_Q_DEG))
    assert np.array_equal(mass_matrix(light, q), mass_matrix(ssrms_light, q))
    assert light.base_mass_kg == 100.0 and np.array_equal(light.base_inertia_kg_m2, 100.0 * np.eye(3))
    heavy = load_robot(base="paper-heavy")
    assert np.allclose(mass_matrix(heavy, q), mass_matrix(load_robot(), q), rtol=1e-12, atol=1e-6)


def test_the_half_override_changes_the_physics():
    """Why the rule exists: the URDF's 1e6 kg m^2 next to 100 kg is another body."""
    light = load_robot(**LIGHT_BASE)
    half = load_robot(base={"base_mass_kg": 100.0, "base_inertia_kg_m2": [1e6] * 3})
    part = Partition.for_robot(light, [1])
    q = make_configuration(light, np.radians(PAPER_Q_DEG))
    a = local_indices(light, part, q, "paper")["w_pA"]
    b = local_indices(half, part, q, "paper")["w_pA"]
    assert abs(a - b) > 0.1 * abs(a)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"base": "paper-lite"}, "'paper-light'"),
        ({"base": 100}, "a preset name"),
        ({"base": {"base_mas_kg": 100}}, "base key 'base_mas_kg'"),
        ({"base": "paper-light", "base_mass_kg": 5.0}, "not both"),
    ],
)
def test_bad_base_arguments(kwargs, needle):
    with pytest.raises(InvalidArgumentError, match=needle):
        load_robot(**kwargs)


def test_presets_are_physical():
    for mass, diagonal in BASE_PRESETS.values():
        resolved = resolve_base({"base_mass_kg": mass, "base_inertia_kg_m2": diagonal})
        assert resolved[0] == mass and np.array_equal(resolved[1], np.diag(diagonal))


def test_repr_is_a_short_summary(ssrms_light):
    text = repr(ssrms_light)
    assert text == (
        "Robot('ssrms', nq=14, nv=13, base_mass_kg=100, base_inertia_kg_m2=diag(100, 100, 100), ee_frame='ee')"
    )
    assert "dh" not in text.lower()
