"""Scenario runs with joint-mode events (issue 15): the physics across every event, recomputed.

- momentum is continuous across every event, to 1e-9 of the momentum scale;
- at a lock: the locked rate is zero right after (1e-12), the jump is the closed form
  computed here (impulse on that joint's row only: the other coordinates' generalized
  momenta unchanged), kinetic energy does not rise, and the joint stays put afterwards;
- at a free event: no jump, and tau = 0 on that joint in the record from the event on;
- the verdicts: the ee targets recomputed from the final configuration.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from fsjf.coupling.terms import momentum_world
from fsjf.scenarios import load_scenario
from fsjf.scenarios.runner import run_scenario
from fsjf.sim.joint_modes import ModeEvent
from fsjf.sim.monitors import relative_momentum_drift


@pytest.fixture(scope="module")
def lock_run():
    return run_scenario("release-regulate-lock")


@pytest.fixture(scope="module")
def fail_run():
    # no wall-time budget: on a busy machine the default 120 s cut this run short before its
    # event (t_end 4 s of 40, no event, zero momentum), which is the machine, not the physics
    return run_scenario("fail-during-track", max_wall_s=math.inf)


def _mass(robot, q):
    m = pin.crba(robot.model, robot.data, q).copy()
    return np.triu(m) + np.triu(m, 1).T


def _ee(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].translation.copy()


def _check_momentum_across_events(run):
    robot, physics = run.robot, run.physics
    _, scale = relative_momentum_drift(robot, physics.q, physics.v)
    assert scale > 0.0 and len(physics.events) >= 1
    for e in physics.events:
        h0, h1 = momentum_world(robot, e.q, e.v_before), momentum_world(robot, e.q, e.v_after)
        assert np.abs(h1 - h0).max() <= 1e-9 * scale
        before, after = np.flatnonzero(physics.t < e.t_s), np.flatnonzero(physics.t >= e.t_s)
        if len(before) and len(after):  # the samples either side: integration included
            i, j = before[-1], after[0]
            ha = momentum_world(robot, physics.q[i], physics.v[i])
            hb = momentum_world(robot, physics.q[j], physics.v[j])
            assert np.abs(hb - ha).max() <= 1e-9 * scale
    # over the whole run (the stitched recovery included)
    h = np.array([momentum_world(robot, q, v) for q, v in zip(physics.q, physics.v, strict=True)])
    assert np.abs(h - h[0]).max() <= 1e-8 * scale


@pytest.mark.slow  # the whole release-regulate-lock run: ~7 s; make test-slow (and .ci/run) runs it
def test_release_lock_physics(lock_run):
    run = lock_run
    robot, physics, s = run.robot, run.physics, run.summary
    _check_momentum_across_events(run)
    release, lock = physics.events
    k = robot.v_index(4)
    # release at t = 0: locked -> free, no jump
    assert (release.t_s, release.old_mode, release.new_mode) == (0.0, "locked", "free")
    assert np.array_equal(release.v_after, release.v_before)
    # the lock: a condition event inside the band, with the closed-form jump
    assert (lock.old_mode, lock.new_mode, lock.cause) == ("free", "locked", "condition")
    angle_deg = np.degrees(lock.q[robot.q_index(4)])
    assert abs(angle_deg - (-30.0)) <= 0.05 + 1e-9
    assert abs(lock.v_before[k]) > 1e-4  # it locks while moving: a real impulse
    assert abs(lock.v_after[k]) <= 1e-12
    m = _mass(robot, lock.q)
    e = np.zeros(robot.nv)
    e[k] = 1.0
    minv_e = np.linalg.solve(m, e)
    closed = lock.v_before - minv_e * lock.v_before[k] / minv_e[k]
    assert np.allclose(lock.v_after, closed, rtol=0, atol=1e-12 * max(1.0, np.abs(lock.v_before).max()))
    p0, p1 = m @ lock.v_before, m @ lock.v_after
    others = [i for i in range(robot.nv) if i != k]
    assert np.allclose(p1[others], p0[others], rtol=0, atol=1e-9 * np.abs(p0).max())
    ke0, ke1 = 0.5 * lock.v_before @ m @ lock.v_before, 0.5 * lock.v_after @ m @ lock.v_after
    assert ke1 <= ke0 and ke1 == pytest.approx(lock.kinetic_energy_after_J, rel=1e-9)
    # held afterwards: constant angle and zero rate in the full-model record
    later = physics.t >= lock.t_s
    assert np.all(physics.q[later, robot.q_index(4)] == lock.q[robot.q_index(4)])
    assert np.all(physics.v[later, k] == 0.0)
    assert set(physics.mode_of(4)[later]) == {"locked"}
    # base and joint 4 unactuated while free: zero torque in the record
    free = (physics.t < lock.t_s) & (physics.t > 0.0)
    assert np.all(physics.tau[:, :6] == 0.0) and np.all(physics.tau[free, k] == 0.0)
    # the verdict: joint 4 and the ee after the lock, recomputed from the final state
    target = np.array(run.scenario.recovery["ee_target_m"])
    assert np.linalg.norm(_ee(robot, physics.q[-1]) - target) <= 0.01
    assert abs(np.degrees(physics.q[-1, robot.q_index(4)]) + 30.0) <= 0.05 + 1e-9
    assert s["task_met"] is True and s["completed"] is True
    assert s["recovery"]["locked_joints"] == [4] and s["recovery"]["ocp"]["converged"]
    # open loop (the PD law running on with joint 4 braked) misses the ee target
    assert s["without_recovery"]["task_met"] is False
    assert s["without_recovery"]["ee_final_error_m"] > 0.01


@pytest.mark.slow  # the whole 40 s scenario with its OCP re-plan: minutes; make test-slow runs it
def test_fail_during_track_physics(fail_run):
    run = fail_run
    robot, physics, s = run.robot, run.physics, run.summary
    _check_momentum_across_events(run)
    (event,) = physics.events
    assert (event.t_s, event.joint, event.old_mode, event.new_mode) == (12.0, 3, "active", "free")
    assert np.array_equal(event.v_after, event.v_before)  # no jump to free
    assert event.kinetic_energy_after_J == event.kinetic_energy_before_J
    k3, k1 = robot.v_index(3), robot.v_index(1)
    after = physics.t >= 12.0
    assert after.any() and np.all(physics.tau[after, k3] == 0.0)
    assert np.abs(physics.tau[~after, k3]).max() > 0.0  # it was driven before
    assert np.all(physics.tau[:, k1] == 0.0) and np.all(physics.tau[:, :6] == 0.0)
    assert set(physics.mode_of(3)[after]) == {"free"} and set(physics.mode_of(3)[~after]) == {"active"}
    # recovery meets the ee target within 1 cm (recomputed); open loop does not
    target = np.array(run.scenario.plan["ee_target_m"])
    error = np.linalg.norm(_ee(robot, physics.q[-1]) - target)
    assert error <= 0.01 and error == pytest.approx(s["ee_final_error_m"], abs=1e-12)
    assert s["without_recovery"]["ee_final_error_m"] > 0.01
    task = {e["name"]: e for e in s["task"]}
    assert task["ee_final_position"]["met"]
    # why no exact first-order re-plan: joint 1 (momentum-conserving) still has p_1 = 0 from
    # rest, but joint 3 carries generalized momentum at the event
    p = _mass(robot, event.q) @ event.v_after
    scale = np.abs(p).max()
    reported = s["recovery"]["free_joint_generalized_momentum_Nms"]
    assert reported["1"] == pytest.approx(p[k1], abs=1e-9 * scale) and abs(p[k1]) <= 1e-9 * scale
    assert reported["3"] == pytest.approx(p[k3], rel=1e-9) and abs(p[k3]) > 1e-3 * scale
    # 5 active joints after the event cannot hold 6 rows: the summary says so
    assert s["recovery"]["active_joints"] == [2, 4, 5, 6, 7]
    assert any("only 5 joints are active for the task's 6 rows" in w for w in s["warnings"])
    assert not task["ee_final_orientation"]["met"] and s["task_met"] is False


def test_api_events_go_through_the_event_run():
    """events= (ModeEvent objects) on a short pd-regulate without re-planning: joint 2 freed at 2 s."""
    scenario = dataclasses.replace(load_scenario("pd-regulate"), duration_s=4.0, recovery={"replan": False})
    run = run_scenario(scenario, events=[ModeEvent(2, "free", t_s=2.0)])
    physics, s = run.physics, run.summary
    assert [(e["t_s"], e["joint"], e["new_mode"]) for e in s["events"]] == [(2.0, 2, "free")]
    assert np.all(physics.tau[physics.t >= 2.0, run.robot.v_index(2)] == 0.0)
    assert np.abs(physics.tau[physics.t < 2.0, run.robot.v_index(2)]).max() > 0.0
    same = run_scenario(scenario, events=[{"t_s": 2.0, "joint": 2, "becomes": "free"}]).physics
    assert np.array_equal(same.q, physics.q)


@pytest.mark.parametrize("planner", ["ocp", "task-pd", "ocp+task-pd"])
@pytest.mark.parametrize("name", ["fail-during-track", "release-regulate-lock"])
def test_event_runs_refuse_planners_they_cannot_run_before_the_event(name, planner):
    """The nominal run of an event scenario is a first-order plan or the PD law: any other
    planner is refused by name (never silently replaced by another)."""
    from fsjf.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match="auto, exact or paper"):
        run_scenario(name, planner)
