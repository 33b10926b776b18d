"""The task judge on synthetic physics: closed-form errors, met and missed, nothing dropped."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.robot.state import make_configuration
from fsjf.scenarios import known_scenarios, load_scenario, scenario_from_dict
from fsjf.scenarios.targets import (
    DEFAULT_TOLERANCES,
    Target,
    apply_verdict,
    entry_ratio,
    failure_set_text,
    judge_task,
    missed_message,
    rotation_angle_deg,
    scenario_targets,
    target_entry,
    worst_entry,
)
from fsjf.sim.replay import ee_positions
from fsjf.sim.results import SimulationResult

Q0_DEG = np.array([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])


def _result(robot, qs) -> SimulationResult:
    qs = np.asarray(qs, float)
    n = len(qs)
    return SimulationResult(
        t=np.linspace(0.0, 1.0, n),
        q=qs,
        v=np.zeros((n, robot.nv)),
        tau=np.zeros((n, robot.nv)),
        status=0,
        message="synthetic",
    )


def _rotation(axis, angle_rad) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return pin.exp3(axis * angle_rad)


def _one(entries, name) -> dict:
    (entry,) = [e for e in entries if e["name"] == name]
    return entry


@pytest.fixture(scope="module")
def part(ssrms_light):
    return Partition.for_robot(ssrms_light, [4])


def test_passive_final_angle_met_missed_and_wrapped(ssrms_light, part):
    robot = ssrms_light
    final = Q0_DEG.copy()
    final[3] = 29.95
    qs = [make_configuration(robot, np.radians(Q0_DEG)), make_configuration(robot, np.radians(final))]
    physics = _result(robot, qs)
    met = judge_task(physics, robot, part, (Target("p4", "passive_final_deg", 30.0, 0.1, "deg", 4),))
    assert met[0]["met"] and met[0]["error"] == pytest.approx(0.05, abs=1e-10)
    assert met[0]["reached"] == pytest.approx(29.95, abs=1e-10) and met[0]["joint"] == 4
    missed = judge_task(physics, robot, part, (Target("p4", "passive_final_deg", 30.0, 0.01, "deg", 4),))
    assert not missed[0]["met"]
    # -179 deg reached for a +179 deg target is 2 deg away, not 358
    final[3] = -179.0
    physics = _result(robot, [qs[0], make_configuration(robot, np.radians(final))])
    wrapped = judge_task(physics, robot, part, (Target("p4", "passive_final_deg", 179.0, 0.1, "deg", 4),))
    assert wrapped[0]["error"] == pytest.approx(2.0, abs=1e-9)


def test_ee_final_position_is_the_distance_to_the_target(ssrms_light, part):
    robot = ssrms_light
    physics = _result(robot, [make_configuration(robot, np.radians(Q0_DEG))] * 3)
    p_end = ee_positions(robot, physics.q[-1:])[0]
    wanted = tuple(p_end + [0.003, 0.004, 0.0])  # a 3-4-5 triangle: 5 mm away
    for tol, met in ((0.01, True), (0.004, False)):
        (entry,) = judge_task(physics, robot, part, (Target("ee", "ee_final_position_m", wanted, tol, "m"),))
        assert entry["error"] == pytest.approx(0.005, abs=1e-12) and entry["met"] is met
        assert entry["wanted"] == pytest.approx(list(wanted)) and entry["unit"] == "m"


def test_path_deviation_of_a_straight_line_offset_by_a_known_amount(ssrms_light, part):
    """The base translates along x with the arm rigid, so the ee moves on a straight line
    p0 + s e_x; a desired line offset along z by 0.02 sin(pi k / (N-1)) deviates by 0.02 m at most."""
    robot = ssrms_light
    s = np.linspace(0.0, 1.5, 31)
    qs = [make_configuration(robot, np.radians(Q0_DEG), [x, 0.0, 0.0]) for x in s]
    physics = _result(robot, qs)
    p0 = ee_positions(robot, physics.q[:1])[0]
    line = p0 + np.outer(s, [1.0, 0.0, 0.0])  # the closed form of the motion
    offset = 0.02 * np.sin(np.pi * np.arange(len(s)) / (len(s) - 1))
    desired = line + np.outer(offset, [0.0, 0.0, 1.0])
    target = (Target("path", "ee_path_deviation_m", 0.0, 0.01, "m"),)
    (entry,) = judge_task(physics, robot, part, target, ee_desired_m=desired)
    assert entry["error"] == pytest.approx(0.02, abs=1e-12) and not entry["met"]
    (on_line,) = judge_task(physics, robot, part, target, ee_desired_m=line)
    assert on_line["error"] < 1e-12 and on_line["met"]


def test_a_path_target_without_its_reference_is_missed_not_dropped(ssrms_light, part):
    robot = ssrms_light
    physics = _result(robot, [make_configuration(robot, np.radians(Q0_DEG))] * 2)
    targets = (
        Target("path", "ee_path_deviation_m", 0.0, 0.01, "m"),
        Target("orient", "ee_orientation_path_deviation_deg", 0.0, 0.1, "deg"),
    )
    entries = judge_task(physics, robot, part, targets)
    assert [e["name"] for e in entries] == ["path", "orient"]
    assert all(not e["met"] and e["error"] is None for e in entries)
    assert "not judged" in missed_message(entries[0])


def test_base_attitude_change_is_the_largest_rotation_from_the_start(ssrms_light, part):
    """The base turns about a fixed axis to 30 deg and back to 10 deg: the held attitude is 30 deg off at worst."""
    robot = ssrms_light
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    angles = np.radians(np.concatenate([np.linspace(0.0, 30.0, 16), np.linspace(30.0, 10.0, 11)[1:]]))
    qs = []
    for a in angles:
        q = make_configuration(robot, np.radians(Q0_DEG))
        q[3:7] = pin.Quaternion(_rotation(axis, a)).coeffs()
        qs.append(q)
    physics = _result(robot, qs)
    (entry,) = judge_task(physics, robot, part, (Target("att", "base_attitude_change_deg", 0.0, 0.1, "deg"),))
    assert entry["error"] == pytest.approx(30.0, abs=1e-9) and not entry["met"]


def test_ee_orientation_final_and_along_the_path(ssrms_light, part):
    robot = ssrms_light
    physics = _result(robot, [make_configuration(robot, np.radians(Q0_DEG))] * 4)
    pin.framesForwardKinematics(robot.model, robot.data, physics.q[-1])
    r_ee = robot.data.oMf[robot.ee_frame_id].rotation.copy()
    wanted = r_ee @ _rotation([0.0, 1.0, 1.0], math.radians(0.05))
    targets = (
        Target("final", "ee_final_orientation_deg", wanted, 0.1, "deg"),
        Target("path", "ee_orientation_path_deviation_deg", 0.0, 0.1, "deg"),
    )
    desired = np.array([r_ee @ _rotation([1.0, 0.0, 0.0], math.radians(a)) for a in (0.0, 0.2, 0.05, 0.0)])
    final, path = judge_task(physics, robot, part, targets, ee_desired_rotation=desired)
    assert final["error"] == pytest.approx(0.05, abs=1e-9) and final["met"]
    assert np.allclose(pin.rpy.rpyToMatrix(np.radians(final["wanted"])), wanted, atol=1e-12)
    assert path["error"] == pytest.approx(0.2, abs=1e-9) and not path["met"]
    assert rotation_angle_deg(r_ee, r_ee) == pytest.approx(0.0, abs=1e-12)


def test_entries_and_the_verdict():
    nan = target_entry("x", 0.0, math.nan, math.nan, 1.0, "m")
    assert not nan["met"] and nan["error"] is None  # a NaN never meets a tolerance
    ok = target_entry("y", 1.0, 1.0, 0.0, 0.1, "deg")
    assert ok["met"] and set(ok) == {
        "name",
        "wanted",
        "reached",
        "error",
        "tolerance",
        "ratio",
        "met",
        "unit",
    }
    assert ok["ratio"] == 0.0 and nan["ratio"] is None
    extra = target_entry("joint 2 position limit", [-1.0, 1.0], 1.2, 0.2, 0.05, "rad")
    assert extra["ratio"] == pytest.approx(4.0) and entry_ratio(extra) == pytest.approx(4.0)
    assert entry_ratio(nan) == math.inf and worst_entry([ok, extra, nan]) is nan
    assert worst_entry([ok, extra]) is extra and worst_entry([]) is None
    with pytest.raises(InvalidArgumentError, match="a tolerance > 0"):
        target_entry("z", 0.0, 0.0, 0.0, 0.0, "m")  # a ratio needs a tolerance
    summary = {"warnings": ["earlier"]}
    apply_verdict(summary, [ok, extra], completed=True)
    assert summary["task_met"] is False and summary["task"] == [ok, extra]
    assert summary["warnings"] == ["earlier", missed_message(extra)]
    assert "joint 2 position limit" in summary["warnings"][1] and "0.2 rad" in summary["warnings"][1]
    truncated = apply_verdict({}, [ok], completed=False)
    assert truncated["task_met"] is False and truncated["warnings"] == []
    assert apply_verdict({}, [ok], completed=True)["task_met"] is True


def test_every_shipped_task_implies_its_targets():
    names = {n: [t.name for t in scenario_targets(load_scenario(n))] for n in known_scenarios()}
    assert names == {
        "pd-regulate": ["passive_final_joint_1"],
        "regulate-fixed-attitude": ["passive_final_joint_1", "base_attitude_change"],
        "regulate-passive": ["passive_final_joint_1", "passive_final_joint_4"],
        "track-ee": [
            "ee_final_position",
            "ee_path_deviation",
            "ee_final_orientation",
            "ee_orientation_path_deviation",
        ],
        "track-ee-and-regulate": ["ee_final_position", "ee_path_deviation", "passive_final_joint_1"],
        # issue 15: the original track-ee targets; the ee target of [recovery] after the lock
        "fail-during-track": [
            "ee_final_position",
            "ee_path_deviation",
            "ee_final_orientation",
            "ee_orientation_path_deviation",
        ],
        "release-regulate-lock": ["ee_final_position", "passive_final_joint_4"],
    }


def _pd_data(targets: dict, passive=(1,)) -> dict:
    return {
        "name": "x",
        "kind": "pd",
        "duration_s": 1.0,
        "passive": list(passive),
        "q0_deg": [0.0] * 7,
        "pd": {"passive_target_deg": [1.0] * len(passive), "kp": 1.0, "kd": 1.0},
        "targets": targets,
    }


def test_targets_follow_the_failure_set_and_the_file():
    scenario = load_scenario("track-ee-and-regulate")
    moved = dataclasses.replace(scenario, passive=(4,))
    assert [t.joint for t in scenario_targets(moved) if t.joint] == [4]
    # a key left out gets the default; a key the task does not imply adds a target
    data = _pd_data({"base_attitude_change_deg": 2.0}, passive=[2])
    data["pd"]["passive_target_deg"] = [5.0]
    targets = scenario_targets(scenario_from_dict(data))
    assert [(t.name, t.wanted, t.tolerance) for t in targets] == [
        ("passive_final_joint_2", 5.0, DEFAULT_TOLERANCES["passive_final_deg"]),
        ("base_attitude_change", 0.0, 2.0),
    ]


@pytest.mark.parametrize(
    ("targets", "needle"),
    [
        ({"ee_final_position_m": 0.01}, "'targets.ee_final_position_m': this task has no ee_target_m"),
        ({"passive_final_deg": 0.0}, "'targets.passive_final_deg': expected a number > 0"),
        ({"passive_final_deg": math.nan}, "'targets.passive_final_deg': expected a finite number"),
        ({"ee_final": 0.01}, "'targets.ee_final': unknown"),
    ],
)
def test_bad_targets_are_refused_by_key(targets, needle):
    with pytest.raises(ScenarioError, match=needle.replace("(", r"\(")):
        scenario_from_dict(_pd_data(targets))


def test_failure_set_text(ssrms_light, light_locked):
    assert failure_set_text(Partition.for_robot(ssrms_light, [4])) == "joint 4 passive"
    assert failure_set_text(Partition.for_robot(ssrms_light, [1, 4, 6])) == "joints 1, 4 and 6 passive"
    assert (
        failure_set_text(Partition.for_robot(light_locked, [1])) == "joint 1 passive, joints 4 and 7 locked"
    )


def _moving_record(robot, n: int = 7):
    """Physics whose every sample differs: the base translates along x while joints 6 and 7
    turn, so the ee moves and turns (the first sample is not the last)."""
    qs = []
    for k in range(n):
        angles = Q0_DEG.copy()
        angles[5] += 4.0 * k
        angles[6] += 7.0 * k
        qs.append(make_configuration(robot, np.radians(angles), [0.1 * k, 0.0, 0.0]))
    physics = _result(robot, qs)
    return physics, ee_positions(robot, physics.q), np.array([_ee_rotation(robot, q) for q in physics.q])


def _ee_rotation(robot, q) -> np.ndarray:
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].rotation.copy()


def test_path_deviation_is_the_euclidean_distance_not_the_largest_component(ssrms_light, part):
    """A desired path 6 mm off the ee on each axis at one sample is sqrt(3) * 6 mm = 10.4 mm
    away: a 1 cm path tolerance is missed, though no single component exceeds 6 mm."""
    robot = ssrms_light
    physics, positions, _ = _moving_record(robot)
    assert np.linalg.norm(positions[-1] - positions[0]) > 0.1  # the ee really moved
    desired = positions.copy()
    desired[3] += [0.006, -0.006, 0.006]  # a diagonal offset, at a middle sample
    target = (Target("path", "ee_path_deviation_m", 0.0, 0.01, "m"),)
    (entry,) = judge_task(physics, robot, part, target, ee_desired_m=desired)
    assert entry["error"] == pytest.approx(0.006 * math.sqrt(3.0), rel=1e-9)
    assert not entry["met"]


def test_the_first_sample_of_a_path_is_judged(ssrms_light, part):
    """The physics leaves the desired path only at t_0 (by 0.3 deg and 2 cm): both path
    targets are missed; with that sample on the path too, both are met."""
    robot = ssrms_light
    physics, positions, rotations = _moving_record(robot)
    assert rotation_angle_deg(rotations[0], rotations[-1]) > 10.0  # the ee really turned
    desired_p, desired_r = positions.copy(), rotations.copy()
    desired_p[0] += [0.0, 0.02, 0.0]
    desired_r[0] = rotations[0] @ _rotation([1.0, -1.0, 2.0], math.radians(0.3))
    targets = (
        Target("path", "ee_path_deviation_m", 0.0, 0.01, "m"),
        Target("orient", "ee_orientation_path_deviation_deg", 0.0, 0.1, "deg"),
    )
    path, orient = judge_task(
        physics, robot, part, targets, ee_desired_m=desired_p, ee_desired_rotation=desired_r
    )
    assert path["error"] == pytest.approx(0.02, rel=1e-9) and not path["met"]
    assert orient["error"] == pytest.approx(0.3, rel=1e-9) and not orient["met"]
    on_path = judge_task(physics, robot, part, targets, ee_desired_m=positions, ee_desired_rotation=rotations)
    assert all(e["met"] and e["error"] < 1e-9 for e in on_path)


def test_each_path_target_is_judged_with_its_own_tolerance(ssrms_light, part):
    """The file's final and path tolerances differ: a 1 deg (and 3 cm) deviation along the
    path meets the 2 deg (5 cm) path tolerance, though it is above the final 0.5 deg (2 cm)."""
    robot = ssrms_light
    scenario = dataclasses.replace(
        load_scenario("track-ee"),
        targets={
            "ee_final_position_m": 0.02,
            "ee_path_deviation_m": 0.05,
            "ee_final_orientation_deg": 0.5,
            "ee_orientation_path_deviation_deg": 2.0,
        },
    )
    targets = {t.name: t for t in scenario_targets(scenario)}
    paths = (targets["ee_path_deviation"], targets["ee_orientation_path_deviation"])
    physics, positions, rotations = _moving_record(robot)
    desired_p, desired_r = positions.copy(), rotations.copy()
    desired_p[2] += [0.0, 0.0, 0.03]
    desired_r[4] = rotations[4] @ _rotation([0.0, 1.0, 0.0], math.radians(1.0))
    path, orient = judge_task(
        physics, robot, part, paths, ee_desired_m=desired_p, ee_desired_rotation=desired_r
    )
    assert path["error"] == pytest.approx(0.03, rel=1e-9) and path["tolerance"] == 0.05 and path["met"]
    assert orient["error"] == pytest.approx(1.0, rel=1e-9) and orient["tolerance"] == 2.0 and orient["met"]
    # the final targets keep theirs: the same errors at the end miss them
    final_p = Target("fp", "ee_final_position_m", tuple(positions[-1] + [0.0, 0.0, 0.03]), 1.0, "m")
    final_r = Target(
        "fr", "ee_final_orientation_deg", desired_r[4] @ rotations[4].T @ rotations[-1], 1.0, "deg"
    )
    for name, final in (("ee_final_position", final_p), ("ee_final_orientation", final_r)):
        own = dataclasses.replace(final, tolerance=targets[name].tolerance)
        (entry,) = judge_task(physics, robot, part, (own,))
        assert entry["error"] > entry["tolerance"] and not entry["met"]


def test_every_missed_target_warns_once():
    """Two missed targets and one met: two warnings, one naming each missed target."""
    entries = [
        target_entry("first", 0.0, 0.5, 0.5, 0.1, "deg"),
        target_entry("met", 0.0, 0.05, 0.05, 0.1, "deg"),
        target_entry("second", 0.0, 0.03, 0.03, 0.01, "m"),
    ]
    summary = apply_verdict({}, entries, completed=True)
    assert summary["task_met"] is False
    assert summary["warnings"] == [missed_message(entries[0]), missed_message(entries[2])]
    assert (
        "target first missed" in summary["warnings"][0] and "target second missed" in summary["warnings"][1]
    )
