"""The ``[detect]`` table: defaults, and every bad value named with what is allowed."""

from __future__ import annotations

import pytest
from conftest import raw_scenario

from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.scenarios import run_scenario
from fsjf.scenarios.events.detect_spec import DETECT_KEYS, DetectSettings, parse_detect
from fsjf.scenarios.spec import scenario_from_dict


def test_defaults_and_a_table():
    assert parse_detect(None, "s") is None
    assert parse_detect(True, "s") == DetectSettings().as_dict() == parse_detect({}, "s")
    table = parse_detect({"rate_hz": 200, "noise_deg_s": 5.7e-4, "seed": 3}, "s")
    assert table["rate_hz"] == 200.0 and table["seed"] == 3 and table["gain_per_s"] == 5.0
    assert set(table) == set(DETECT_KEYS)


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [
        ("rate_hz", 0, "> 0 Hz"),
        ("gain_per_s", -1.0, "> 0 1/s"),
        ("smoothing_per_s", -1.0, ">= 0 1/s"),
        ("noise_deg", -0.1, ">= 0 deg"),
        ("noise_deg_s", float("nan"), ">= 0 deg/s"),
        ("mass_uncertainty", 1.0, "[0, 1)"),
        ("factor", 0.5, ">= 1"),
        ("persistence_s", 0.0, "> 0 s"),
        ("seed", -1, ">= 0"),
        ("calibration_runs", 0, ">= 1"),
        ("calibration_runs", True, ">= 1"),
        ("threshold", 1.0, "unknown"),
    ],
)
def test_a_bad_value_names_its_key(key, value, allowed):
    with pytest.raises(ScenarioError, match=f"detect.{key}") as info:
        parse_detect({key: value}, "s.toml")
    assert allowed in str(info.value)


def test_a_scenario_table_and_run_scenario_without_events():
    data = raw_scenario("fail-during-track")
    data["detect"] = {"noise_deg_s": 1e-3}
    scenario = scenario_from_dict(data)
    assert scenario.recovery["detect"]["noise_deg_s"] == 1e-3
    with pytest.raises(ScenarioError, match="detect"):
        scenario_from_dict({**data, "detect": [1]})
    with pytest.raises(InvalidArgumentError, match="a run with events"):
        run_scenario("pd-regulate", detect=True)
