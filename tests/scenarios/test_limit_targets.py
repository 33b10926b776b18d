"""Joint limits as task targets: excursions and effort use recomputed from the physics record."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fsjf.coupling.partition import Partition
from fsjf.errors import ScenarioError
from fsjf.robot.state import make_configuration
from fsjf.scenarios import load_scenario, run_scenario
from fsjf.scenarios.limit_targets import LIMIT_ENTRIES, judge_limits
from fsjf.scenarios.spec import scenario_dir
from fsjf.scenarios.targets import apply_verdict
from fsjf.sim.results import SimulationResult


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


def _record(robot, angles_deg: dict, rates: dict, torques: dict, n: int = 5):
    """A synthetic physics record of ``n`` samples 1 s apart on ``robot``: per joint number,
    the angles [deg], rates [rad/s] and torques [N m] at each sample (0 where not given).
    The first and the last sample differ, and the extremes are negative as well as positive."""
    t = np.arange(float(n))
    q = np.tile(make_configuration(robot, np.zeros(robot.n_joints)), (n, 1))
    v, tau = np.zeros((n, robot.nv)), np.zeros((n, robot.nv))
    for joint, values in angles_deg.items():
        q[:, robot.q_index(joint)] = np.radians(values)
    for joint, values in rates.items():
        v[:, robot.v_index(joint)] = values
    for joint, values in torques.items():
        tau[:, robot.v_index(joint)] = values
    return SimulationResult(t=t, q=q, v=v, tau=tau, status=0, message="synthetic", metadata={})


def test_every_limit_is_judged_by_its_worst_joint_with_negative_values(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    physics = _record(
        ssrms_light,
        angles_deg={2: [10.0, 50.0, -200.0, 30.0, 12.0], 6: [0.0, 179.0, 0.0, 0.0, 5.0]},
        rates={
            3: [0.0, -0.005, -0.03, 0.02, 0.001],
            5: [0.0, 0.015, 0.0, 0.0, 0.0],
            1: [0.0, 0.0, 0.0, -0.012, 0.0],
        },
        torques={
            4: [0.0, -50.0, 20.0, 0.0, 5.0],
            7: [0.0, 0.0, 0.0, 30.0, 0.0],
            1: [0.0, 1e3, 0.0, 0.0, 0.0],
        },
    )
    scenario = dataclasses.replace(
        load_scenario("pd-regulate"), limits={"velocity_rad_s": 0.01, "effort_Nm": 40.0}
    )
    _, entries = judge_limits(ssrms_light, part, physics, scenario)
    by_name = {e["name"]: e for e in entries}
    assert list(by_name) == list(LIMIT_ENTRIES)
    position = by_name["joint_position_limits"]  # joint 2 at -200 deg on [-180, 180]: use 200/180
    assert (position["at_joint"], position["time_s"], position["kind"]) == (2, 2.0, "position_lower")
    assert position["error"] == pytest.approx(200.0 / 180.0, rel=1e-12) and not position["met"]
    assert position["reached"] == pytest.approx(-200.0) and position["wanted"] == pytest.approx(-180.0)
    assert position["ratio"] == position["error"] and position["value_unit"] == "deg"
    velocity = by_name["joint_velocity_limits"]  # joint 3's -0.03 rad/s beats joint 1's and 5's
    assert (velocity["at_joint"], velocity["time_s"], velocity["met"]) == (3, 2.0, False)
    assert velocity["error"] == pytest.approx(3.0, rel=1e-12)
    assert velocity["reached"] == pytest.approx(math.degrees(0.03)) and velocity["value_unit"] == "deg/s"
    effort = by_name["joint_effort_limits"]  # active joint 4's -50 N m; passive joint 1's 1e3 is not judged
    assert (effort["at_joint"], effort["time_s"], effort["met"]) == (4, 1.0, False)
    assert effort["error"] == pytest.approx(1.25, rel=1e-12) and effort["value_unit"] == "N m"
    summary = apply_verdict({"completed": True}, entries, completed=True)
    assert summary["task_met"] is False and len(summary["warnings"]) == 3  # every miss warns
    assert "joint 3 reached 1.719 deg/s" in summary["warnings"][1]


def test_a_passive_joints_velocity_limit_is_judged_and_limits_inside_are_met(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    physics = _record(ssrms_light, {2: [0.0, 90.0, -90.0, 0.0, 1.0]}, {1: [0.0, 0.0, -0.02, 0.0, 0.0]}, {})
    scenario = dataclasses.replace(load_scenario("pd-regulate"), limits={"velocity_rad_s": 0.01})
    by_name = {e["name"]: e for e in judge_limits(ssrms_light, part, physics, scenario)[1]}
    assert by_name["joint_velocity_limits"]["at_joint"] == 1 and not by_name["joint_velocity_limits"]["met"]
    position = by_name["joint_position_limits"]
    assert position["met"] and position["error"] == pytest.approx(0.5) and position["at_joint"] == 2
    assert "joint_effort_limits" not in by_name  # SSRMS: no effort limit


def test_position_use_is_the_distance_from_mid_range_over_the_half_range(ssrms_light):
    from fsjf.scenarios.limit_targets import position_use
    from fsjf.sim.limit_monitor import monitor_limits

    robot = dataclasses.replace(
        ssrms_light,
        limits=ssrms_light.limits.__class__.create(
            ssrms_light.limits.joint_numbers, ssrms_light.limits.joint_names, ssrms_light.limits.joint_types,
            [-1.0, -1.0, 0.0, -math.inf, -1.0, -math.inf, -2.0], [3.0, 1.0, 2.0, math.inf, math.inf, 1.0, -2.0],
            [math.inf] * 7, [math.inf] * 7,
        ),
    )  # fmt: skip
    physics = _record(robot, {1: [0.0, 0.0, 172.0, 0.0, 0.0], 3: [0.0, 0.0, 0.0, 0.0, 57.2958], 5: [0, -80.0, 0, 0, 0],
                              6: [0, 0, 0, 0, 70.0], 7: [0, 0, 0, 0, -114.59]}, {}, {})  # fmt: skip
    use, side = position_use(monitor_limits(robot, physics, Partition.for_robot(robot, [4])))
    mid, half = 1.0, 2.0  # joint 1 on [-1, 3] rad reaches 3.002 rad
    assert use[0] == pytest.approx((math.radians(172.0) - mid) / half) and side[0] == "position_upper"
    assert use[1] == pytest.approx(0.0)  # joint 2 stays at the middle of [-1, 1]
    assert (
        use[2] == pytest.approx(1.0, abs=1e-6) and side[2] == "position_lower"
    )  # 0 and 1 rad on [0, 2]: both ends
    assert use[3] == 0.0  # unbounded
    assert use[4] == pytest.approx(1.0 + (math.radians(80.0) - 1.0)) and side[4] == "position_lower"
    assert use[5] == pytest.approx(1.0 + (math.radians(70.0) - 1.0)) and side[5] == "position_upper"
    assert use[6] == pytest.approx(math.inf) or use[6] > 1e6  # a zero-width range left
