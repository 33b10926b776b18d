"""The typed TOML reader: a wrong type is said in words ("a number", "a whole number",
"true or false", "a string", "a list of numbers", "a table"), never as Python classes."""

from __future__ import annotations

import pytest

from fsjf.errors import ScenarioError
from fsjf.scenarios.spec import load_scenario, scenario_dir
from fsjf.scenarios.spec_tables import say_type


def _edited(tmp_path, name: str, old: str, new: str):
    text = scenario_dir().joinpath(f"{name}.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_types_in_words():
    assert say_type((int, float)) == "a number"
    assert (say_type(int), say_type(bool), say_type(str), say_type(dict)) == (
        "a whole number",
        "true or false",
        "a string",
        "a table",
    )
    assert say_type((str, list)) == "a string or a list"
    assert say_type(tuple) == "a tuple"  # a kind without words: its name, not "<class ...>"


@pytest.mark.parametrize(
    ("name", "old", "new", "needle"),
    [
        (
            "pd-regulate",
            "duration_s = 40.0",
            'duration_s = "40"',
            "key 'duration_s': expected a number, got '40'",
        ),
        ("pd-regulate", "kp = 0.1", "kp = true", "key 'pd.kp': expected a number, got True"),
        ("pd-regulate", 'section = "5.2.2"', "section = 5.2", "key 'section': expected a string, got 5.2"),
        (
            "pd-regulate",
            "q0_deg = [-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]",
            "q0_deg = 5",
            "key 'q0_deg': expected a list of numbers, got 5",
        ),
        (
            "pd-regulate",
            "q0_deg = [-50.0,",
            'q0_deg = ["-50",',
            "key 'q0_deg': expected a list of numbers, got ['-50',",
        ),
        (
            "track-ee-and-regulate",
            "velocity_bound_rad_s = 0.5",
            "velocity_bound_rad_s = 0.5\nknots = 2.5",
            "key 'ocp.knots': expected a whole number >= 1, got 2.5",
        ),
        (
            "track-ee-and-regulate",
            "velocity_bound_rad_s = 0.5",
            'velocity_bound_rad_s = 0.5\nrefine = "yes"',
            "key 'ocp.refine': expected true or false, got 'yes'",
        ),
        (
            "track-ee-and-regulate",
            "steps = 400",
            "steps = 400\nlimit_weighting = 1",
            "key 'plan.limit_weighting': expected true or false, got 1",
        ),
        (
            "track-ee-and-regulate",
            "[base]\nmass_kg = 100.0\ninertia_diag_kg_m2 = [100.0, 100.0, 100.0]\n",
            "",
            None,
        ),
    ],
)
def test_a_wrong_type_is_said_in_words(tmp_path, name, old, new, needle):
    path = _edited(tmp_path, name, old, new)
    if needle is None:  # the control: the edit alone is a valid scenario
        load_scenario(path)
        return
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert needle in message and "<class" not in message and "\n" not in message, message


def test_a_table_that_is_not_a_table(tmp_path):
    path = tmp_path / "bad.toml"
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    path.write_text(text.replace('kind = "pd"', 'kind = "pd"\nbase = 3'))
    with pytest.raises(ScenarioError, match=r"key 'base': expected a table \[base\], got 3"):
        load_scenario(path)


def test_ocp_hard_start_is_read_and_a_bad_one_names_the_choices(tmp_path):
    good = _edited(
        tmp_path,
        "track-ee-and-regulate",
        "velocity_bound_rad_s = 0.5",
        'velocity_bound_rad_s = 0.5\nhard_start = "homotopy"',
    )
    assert load_scenario(good).ocp["hard_start"] == "homotopy"
    bad = _edited(
        tmp_path,
        "track-ee-and-regulate",
        "velocity_bound_rad_s = 0.5",
        'velocity_bound_rad_s = 0.5\nhard_start = "clipped"',
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(bad)
    message = str(info.value)
    assert "'clipped' is not one of rest, homotopy" in message and "\n" not in message, message


def test_ocp_fine_knots_is_read_and_a_bad_one_is_refused(tmp_path):
    good = _edited(
        tmp_path,
        "track-ee-and-regulate",
        "velocity_bound_rad_s = 0.5",
        "velocity_bound_rad_s = 0.5\nfine_knots = 200",
    )
    assert load_scenario(good).ocp["fine_knots"] == 200
    for value in ("0", "2.5", '"many"'):
        bad = _edited(
            tmp_path,
            "track-ee-and-regulate",
            "velocity_bound_rad_s = 0.5",
            f"velocity_bound_rad_s = 0.5\nfine_knots = {value}",
        )
        with pytest.raises(ScenarioError, match="fine_knots"):
            load_scenario(bad)
