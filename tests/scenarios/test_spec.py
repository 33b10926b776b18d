"""Scenario files: every shipped one loads; bad ones are refused by name and key."""

from __future__ import annotations

import math

import pytest

from fsjf.errors import ScenarioError, UnknownScenarioError
from fsjf.scenarios import known_scenarios, load_scenario, scenario_from_dict
from fsjf.scenarios.spec import scenario_dir

PAPER_SCENARIOS = {
    "track-ee",
    "regulate-passive",
    "track-ee-and-regulate",
    "regulate-fixed-attitude",
    "pd-regulate",
}


#: The scenarios of issue 15 (joint-mode events during the task; tests/scenarios/events/test_event_task.py).
EVENT_SCENARIOS = {"fail-during-track", "release-regulate-lock"}


def test_shipped_scenarios():
    assert set(known_scenarios()) == PAPER_SCENARIOS | EVENT_SCENARIOS
    for name in PAPER_SCENARIOS:
        assert load_scenario(name).events == () and load_scenario(name).locked == ()
    for name in PAPER_SCENARIOS:
        s = load_scenario(name)
        assert s.name == name and s.duration_s == 40.0
        assert s.q0 == (-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0) and s.q0_units == ("deg",) * 7
    assert load_scenario("regulate-passive").passive == (1, 4)
    assert load_scenario("regulate-passive").base_mass_kg == 100.0
    pd = load_scenario("pd-regulate")
    assert pd.pd["kp"] == 0.1 and pd.pd["kd"] == 0.5 and pd.pd["passive_target"] == (-30.0,)
    assert pd.pd["passive_target_units"] == ("deg",)
    assert pd.base_mass_kg is None  # the Table 2 base of the URDF


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(UnknownScenarioError) as info:
        load_scenario("track-eee")
    for name in PAPER_SCENARIOS:
        assert name in str(info.value)


def _base():
    return {
        "name": "x",
        "kind": "pd",
        "duration_s": 10.0,
        "passive": [1],
        "q0_deg": [0.0] * 7,
        "pd": {"passive_target_deg": [1.0], "kp": 1.0, "kd": 1.0},
    }


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda d: d.pop("duration_s"), "'duration_s': missing"),
        (lambda d: d.update(duration_s=-1.0), "'duration_s': expected a number > 0"),
        (lambda d: d.update(duration_s=0.0), "'duration_s'"),
        (lambda d: d.update(kind="lqr"), "'kind'"),
        (lambda d: d["pd"].update(kp="fast"), "'pd.kp'"),
        (
            lambda d: d["pd"].update(passive_target_deg=[1.0, 2.0]),
            "'pd.passive_target_deg': expected 1 numbers",
        ),
        (lambda d: d.update(passive=[]), "'passive'"),
        (lambda d: d.pop("pd"), "'pd': missing"),
        (lambda d: d["pd"].update(kpp=1.0), "'pd.kpp': unknown"),
        (lambda d: d.update(durations=1.0), "'durations': unknown"),
        (
            lambda d: d["pd"].update(passive_target_deg=[float("nan")]),
            "'pd.passive_target_deg': expected finite",
        ),
        (lambda d: d.update(duration_s=float("inf")), "'duration_s': expected a finite number"),
        (lambda d: d.update(max_wall_s=0.0), "'max_wall_s': expected a number > 0"),
    ],
)
def test_malformed_scenarios_name_the_key(edit, key):
    data = _base()
    edit(data)
    with pytest.raises(ScenarioError, match=key.replace("(", r"\(")):
        scenario_from_dict(data, "bad.toml")


def test_malformed_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\nkind = ")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)
    plan = tmp_path / "plan.toml"
    plan.write_text(
        'name = "p"\nkind = "plan"\nduration_s = 5.0\npassive = [1]\nq0_deg = [0,0,0,0,0,0,0]\n'
        '[plan]\ntask = "regulate-passive"\nrows = ["passive"]\n'
    )
    with pytest.raises(ScenarioError, match="'plan.passive_target_deg': missing"):
        load_scenario(plan)


def test_a_base_mass_without_its_inertia_is_refused(tmp_path):
    from fsjf.scenarios.spec import load_scenario as load

    text = (scenario_dir().joinpath("regulate-passive.toml")).read_text()
    half = text.replace("inertia_diag_kg_m2 = [100.0, 100.0, 100.0]\n", "")
    assert half != text
    path = tmp_path / "half.toml"
    path.write_text(half)
    with pytest.raises(ScenarioError, match="'base.mass_kg': given without base.inertia_diag_kg_m2"):
        load(path)


def test_as_scenario_takes_a_scenario_a_name_or_a_path(tmp_path):
    from fsjf.errors import InvalidArgumentError
    from fsjf.scenarios.spec import as_scenario

    by_name = as_scenario("pd-regulate")
    assert as_scenario(by_name) is by_name
    path = tmp_path / "pd.toml"
    path.write_bytes(scenario_dir().joinpath("pd-regulate.toml").read_bytes())
    assert as_scenario(path).q0 == by_name.q0
    with pytest.raises(InvalidArgumentError, match="scenario=3"):
        as_scenario(3)


def test_plan_limit_weighting_is_a_boolean_defaulting_to_false():
    plan = {**_base(), "kind": "plan"}
    del plan["pd"]
    plan["plan"] = {"task": "regulate-passive", "rows": ["passive"], "passive_target_deg": [1.0]}
    assert scenario_from_dict(plan).plan["limit_weighting"] is False
    plan["plan"]["limit_weighting"] = True
    assert scenario_from_dict(plan).plan["limit_weighting"] is True
    plan["plan"]["limit_weighting"] = "yes"
    with pytest.raises(ScenarioError, match="'plan.limit_weighting': expected true or false, got 'yes'"):
        scenario_from_dict(plan, "bad.toml")


def test_joint_values_carry_their_units():
    data = _base()
    del data["q0_deg"], data["pd"]["passive_target_deg"]
    data["q0"] = ["0 deg", "0.5rad", "0.2 m", "200 mm", "-10deg", "0 deg", "1e1 deg"]
    data["pd"]["passive_target"] = ["-30 deg"]
    s = scenario_from_dict(data)
    assert s.q0 == pytest.approx((0.0, math.degrees(0.5), 0.2, 0.2, -10.0, 0.0, 10.0), rel=1e-15)
    assert s.q0_units == ("deg", "deg", "m", "m", "deg", "deg", "deg")
    assert s.pd["passive_target"] == (-30.0,) and s.pd["passive_target_units"] == ("deg",)


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda d: d.update(q0=["0 deg"] * 7), "'q0': given together with q0_deg"),
        (lambda d: d["pd"].update(passive_target=["3 furlongs"]), "'pd.passive_target': given together"),
        (
            lambda d: (d["pd"].pop("passive_target_deg"), d["pd"].update(passive_target=["3 furlongs"])),
            "furlongs",
        ),
        (
            lambda d: (d["pd"].pop("passive_target_deg"), d["pd"].update(passive_target=["10"])),
            "with its unit",
        ),
        (
            lambda d: (d["pd"].pop("passive_target_deg"), d["pd"].update(passive_target=["1 m", "2 m"])),
            "expected 1 values",
        ),
        (lambda d: (d.pop("q0_deg"), d.update(q0=["nan deg"] * 7)), "a finite number"),
    ],
)
def test_malformed_joint_values_name_the_key(edit, key):
    data = _base()
    edit(data)
    with pytest.raises(ScenarioError, match=key):
        scenario_from_dict(data, "bad.toml")


def test_what_a_user_reads_speaks_of_the_scenario_not_of_our_issue_tracker():
    """Titles and the text of every shipped scenario file, and every CLI help text."""
    import re

    from fsjf.cli.main import get_argument_parser

    tracker = re.compile(r"\bissue\s*#?\d+", re.IGNORECASE)
    for name in known_scenarios():
        assert not tracker.search(load_scenario(name).title), name
        assert not tracker.search(scenario_dir().joinpath(f"{name}.toml").read_text()), name
    parser = get_argument_parser()
    texts = [parser.format_help()]
    for action in parser._subparsers._group_actions:  # each subcommand's own --help
        texts += [sub.format_help() for sub in action.choices.values()]
    assert len(texts) > 5 and not [t for t in texts if tracker.search(t)]
