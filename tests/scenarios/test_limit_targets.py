"""Joint limits as task targets: excursions and effort use recomputed from the physics record."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fsjf.errors import ScenarioError
from fsjf.scenarios import load_scenario, run_scenario
from fsjf.scenarios.limit_targets import judge_limits
from fsjf.scenarios.spec import scenario_dir


@pytest.fixture(scope="module")
def short_pd():
    return run_scenario(dataclasses.replace(load_scenario("pd-regulate"), duration_s=3.0), "exact")


def test_a_tightened_effort_limit_is_a_missed_target(short_pd):
    run = short_pd
    peak = np.abs(run.physics.tau[:, run.partition.active_indices]).max(axis=0)
    limit = 0.5 * float(peak.max())  # half the largest active torque of the record
    scenario = dataclasses.replace(run.scenario, limits={"effort_Nm": limit})
    report, entries = judge_limits(run.robot, run.partition, run.physics, scenario)
    effort = {e["name"]: e for e in entries}["joint_effort_limits"]
    assert not effort["met"] and effort["error"] == pytest.approx(peak.max() / limit, rel=1e-12)
    assert effort["at_joint"] == run.partition.active[int(np.argmax(peak))]
    assert report["limits_used"][0]["effort_Nm"] == pytest.approx(limit)
    # and a limit above the peak is met
    loose = dataclasses.replace(run.scenario, limits={"effort_Nm": 2.0 * float(peak.max())})
    entry = {e["name"]: e for e in judge_limits(run.robot, run.partition, run.physics, loose)[1]}
    assert entry["joint_effort_limits"]["met"] and entry["joint_effort_limits"]["error"] == pytest.approx(0.5)


def test_unbounded_effort_is_not_judged_and_positions_are(short_pd):
    run = short_pd
    _, entries = judge_limits(run.robot, run.partition, run.physics, run.scenario)
    assert [e["name"] for e in entries] == ["joint_position_limits"]  # SSRMS: effort unbounded
    q = run.physics.q[:, 7:]
    inside = np.all((q >= run.robot.limits.lower_rad) & (q <= run.robot.limits.upper_rad))
    assert entries[0]["met"] == bool(inside)


@pytest.mark.parametrize("bad", ["effort_Nm = -1.0", "effort_Nm = 0.0", "torque = 3.0"])
def test_bad_limits_tables_are_refused(bad, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(scenario_dir().joinpath("pd-regulate.toml").read_text() + f"\n[limits]\n{bad}\n")
    with pytest.raises(ScenarioError, match="limits"):
        load_scenario(path)
