"""Joint-mode events in the zero-torque physics: momentum through every event, the lock
impulse against an independent KKT solve, locked joints against the reduced model, free
events, condition events at their crossing, and the no-event run against simulate_torque."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import LIGHT_BASE

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import momentum_world
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.robot.model import load_robot
from fsjf.sim.budget import BUDGET_STATUS
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeEvent, ModeSchedule
from fsjf.sim.monitors import monitor
from fsjf.sim.results import load_result, save_result
from fsjf.sim.simulate import simulate_torque

T_END = 3.0
TOL = {"rtol": 1e-12, "atol": 1e-12}
#: Torque amplitudes [N m] of joints 2..7 and their angular frequency [rad/s].
AMPLITUDE = {2: 20.0, 3: -30.0, 4: 60.0, 5: -20.0, 6: 10.0, 7: 0.05}
OMEGA = 2.0 * np.pi / T_END


def drive(t, q, v, modes=None):
    """Sinusoidal torques on whichever of joints 2..7 are active now."""
    return {
        k: a * np.sin(OMEGA * t + k) for k, a in AMPLITUDE.items() if modes is None or modes[k] == "active"
    }


@pytest.fixture(scope="module")
def robot(ssrms_light):
    return ssrms_light


@pytest.fixture(scope="module")
def q0(light_q0):
    return light_q0


def mass(robot, q):
    """M (nv, nv) straight from pin.crba (both triangles)."""
    M = pin.crba(robot.model, robot.data, q)
    return np.triu(M) + np.triu(M, 1).T


def momentum_scale(robot, q, v):
    """(linear, angular) sums over the bodies of |their momentum| (world frame, about the
    origin) [kg m/s, kg m^2/s]: what "relative to the momentum scale" divides by."""
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q, v)
    lin = ang = 0.0
    for i in range(1, model.njoints):
        f = data.oMi[i].act(model.inertias[i] * data.v[i])
        lin += np.linalg.norm(f.linear)
        ang += np.linalg.norm(f.angular)
    return lin, ang


@pytest.fixture(scope="module")
def run(robot, q0):
    """Joint 1 free from the start; joint 3 fails free at 1.0 s, joint 4 brakes at 1.5 s,
    joint 6 brakes at 2.2 s (joint 4 still locked), joint 4's brake releases at 2.6 s."""
    events = [
        ModeEvent(3, "free", t_s=1.0),
        ModeEvent(4, "locked", t_s=1.5),
        ModeEvent(6, "locked", t_s=2.2),
        ModeEvent(4, "free", t_s=2.6),
    ]
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, events, t_span=(0.0, T_END))
    res = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive, **TOL)
    assert res.success, res.message
    assert [(e.t_s, e.joint, e.old_mode, e.new_mode) for e in res.events] == [
        (1.0, 3, "active", "free"),
        (1.5, 4, "active", "locked"),
        (2.2, 6, "active", "locked"),
        (2.6, 4, "locked", "free"),
    ]
    return res


def test_momentum_is_continuous_across_every_event(robot, run):
    for e in run.events:
        before, after = momentum_world(robot, e.q, e.v_before), momentum_world(robot, e.q, e.v_after)
        lin, ang = momentum_scale(robot, e.q, e.v_before)
        assert lin > 1.0 and ang > 1.0  # the arm is moving: the scale is not trivial
        assert np.abs(after[:3] - before[:3]).max() <= 1e-9 * lin
        assert np.abs(after[3:] - before[3:]).max() <= 1e-9 * ang
        # ... and about another fixed point
        p = [2.0, -1.0, 0.5]
        assert np.allclose(
            momentum_world(robot, e.q, e.v_after, p),
            momentum_world(robot, e.q, e.v_before, p),
            rtol=0,
            atol=1e-9 * ang,
        )
    # over the whole run (the samples hold the states before and after every event)
    mon = monitor(robot, run)
    lin, ang = momentum_scale(robot, run.q[-1], run.v[-1])
    assert mon["linear_momentum_drift"] <= 1e-9 * lin and mon["angular_momentum_drift"] <= 1e-9 * ang
    assert np.sum(np.diff(run.t) == 0.0) == len(run.events)  # every event sampled twice


def test_lock_impulse_matches_the_kkt_solve(robot, run):
    lock = run.events[1]  # joint 4, nothing else locked
    j = robot.v_index(4)
    M = mass(robot, lock.q)
    nv = robot.nv
    e = np.zeros(nv)
    e[j] = 1.0
    kkt = np.block([[M, -e[:, None]], [e[None, :], np.zeros((1, 1))]])
    sol = np.linalg.solve(kkt, np.concatenate([M @ lock.v_before, [0.0]]))
    v_plus, impulse = sol[:nv], sol[nv]
    assert abs(lock.v_before[j]) > 1e-3  # the joint was moving
    assert lock.v_after[j] == 0.0
    assert np.abs(lock.v_after - v_plus).max() <= 1e-12 * np.abs(lock.v_before).max()
    assert lock.impulse_Nms[4] == pytest.approx(impulse, rel=1e-10)
    # the other generalized momenta are unchanged; the impulse is on row j only
    dp = M @ lock.v_after - M @ lock.v_before
    others = np.delete(np.arange(nv), j)
    assert np.abs(dp[others]).max() <= 1e-12 * np.abs(M @ lock.v_before).max()
    # kinetic energy drops by (e_j^T v-)^2 / (2 e_j^T M^-1 e_j)
    loss = lock.v_before[j] ** 2 / (2.0 * np.linalg.solve(M, e)[j])
    assert lock.kinetic_energy_before_J - lock.kinetic_energy_after_J == pytest.approx(loss, rel=1e-9)
    assert 0.5 * v_plus @ M @ v_plus == pytest.approx(lock.kinetic_energy_after_J, rel=1e-10)
    assert loss > 1e-3 * lock.kinetic_energy_before_J


def test_second_lock_keeps_the_first_brake_holding(robot, run):
    """Joint 6 locks while joint 4 is locked: both brakes react (KKT with both rows)."""
    lock = run.events[2]
    rows = [robot.v_index(4), robot.v_index(6)]
    M = mass(robot, lock.q)
    nv = robot.nv
    E = np.eye(nv)[:, rows]
    kkt = np.block([[M, -E], [E.T, np.zeros((2, 2))]])
    v_plus = np.linalg.solve(kkt, np.concatenate([M @ lock.v_before, [0.0, 0.0]]))[:nv]
    assert lock.v_before[rows[0]] == 0.0 and abs(lock.v_before[rows[1]]) > 1e-4
    assert lock.v_after[rows[0]] == 0.0 and lock.v_after[rows[1]] == 0.0
    assert np.abs(lock.v_after - v_plus).max() <= 1e-12 * np.abs(lock.v_before).max()
    dp = M @ (lock.v_after - lock.v_before)
    assert np.abs(np.delete(dp, rows)).max() <= 1e-12 * np.abs(M @ lock.v_before).max()
    assert lock.kinetic_energy_after_J < lock.kinetic_energy_before_J
    # the one-row formula alone would have set joint 4 moving again
    u = np.linalg.solve(M, np.eye(nv)[:, rows[1]])
    naive = lock.v_before - u * lock.v_before[rows[1]] / u[rows[1]]
    assert abs(naive[rows[0]]) > 1e-6


def test_locked_joints_hold_their_angle(robot, run):
    for joint, (t_a, t_b) in ((4, (1.5, 2.6)), (6, (2.2, T_END))):
        held = run.mode_of(joint) == "locked"
        assert np.all(run.t[held] >= t_a) and np.all(run.t[held] <= t_b) and held.sum() > 3
        angle = run.q[held, robot.q_index(joint)]
        assert np.ptp(angle) <= 1e-10
        assert np.all(run.v[held, robot.v_index(joint)] == 0.0)
        assert np.all(run.tau[held, robot.v_index(joint)] != 0.0)  # the brake holds it
    # released at 2.6 s without a jump, joint 4 swings again
    release = run.events[3]
    assert np.array_equal(release.v_after, release.v_before)
    assert abs(run.v[-1, robot.v_index(4)]) > 1e-4


def test_free_event_has_no_jump_and_zero_torque_from_then_on(robot, run):
    fail = run.events[0]
    assert np.array_equal(fail.v_after, fail.v_before)
    assert fail.kinetic_energy_after_J == fail.kinetic_energy_before_J
    j = robot.v_index(3)
    free = run.mode_of(3) == "free"
    assert np.all(run.t[free] >= 1.0) and free[-1]
    assert np.all(run.tau[run.t > 1.0, j] == 0.0) and np.all(run.tau[free, j] == 0.0)
    assert np.abs(run.tau[run.t < 1.0, j]).max() > 1.0  # it was driven before


@pytest.fixture(scope="module")
def lock_run(robot, q0):
    """Joint 1 free; joint 4 brakes at 1.0 s; samples every 0.05 s."""
    schedule = ModeSchedule.for_robot(
        robot, {1: "free"}, [ModeEvent(4, "locked", t_s=1.0)], t_span=(0.0, T_END)
    )
    t_eval = np.linspace(0.0, T_END, 61)
    res = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive, t_eval=t_eval, **TOL
    )
    assert res.success and np.array_equal(res.t, t_eval)
    return res


def test_locked_run_matches_the_reduced_model(robot, lock_run):
    """An independent route: pin.buildReducedModel at the lock angle, a free run from the
    state after the lock gives the same motion of every other coordinate."""
    lock = lock_run.events[0]
    qi, vi = robot.q_index(4), robot.v_index(4)
    reduced = load_robot(**LIGHT_BASE, locked={4: float(lock.q[qi])})
    q_r, v_r = np.delete(lock.q, qi), np.delete(lock.v_after, vi)
    after = lock_run.t >= 1.0
    ref = simulate_torque(
        reduced, Partition.for_robot(reduced, [1]), q_r, v_r, (1.0, T_END),
        lambda t, q, v: drive(t, q, v, {k: "locked" if k == 4 else "active" for k in range(1, 8)}),
        t_eval=lock_run.t[after], **TOL,
    )  # fmt: skip
    assert ref.success
    assert np.abs(np.delete(lock_run.q[after], qi, axis=1) - ref.q).max() <= 1e-7
    assert np.abs(np.delete(lock_run.v[after], vi, axis=1) - ref.v).max() <= 1e-7
    assert np.abs(lock_run.q[after, qi] - lock.q[qi]).max() <= 1e-10
    assert np.ptp(ref.q[:, 7:], axis=0).max() > 0.01  # the others move meanwhile
    # the brake torque: the full model's rnea of the reduced model's acceleration
    k = np.flatnonzero(after)[10]
    q, v = lock_run.q[k], lock_run.v[k]
    a_r = pin.aba(
        reduced.model, reduced.data, np.delete(q, qi), np.delete(v, vi), np.delete(lock_run.tau[k], vi)
    )
    tau = pin.rnea(robot.model, robot.data, q, v, np.insert(a_r, vi, 0.0))
    assert np.abs(tau - lock_run.tau[k]).max() <= 1e-8 * np.abs(tau).max()


def test_condition_event_fires_at_the_crossing(robot, q0):
    """Joint 1 (free) swings down from -50 deg; it locks where it enters 0.01 deg of -50.05 deg."""
    event = ModeEvent.when_angle_reaches(1, -50.05, 0.01)
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [event], t_span=(0.0, T_END))
    res = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive, **TOL)
    assert len(res.events) == 1
    hit = res.events[0]
    assert hit.cause == "condition" and 0.0 < hit.t_s < T_END and hit.new_mode == "locked"
    angle = hit.q[robot.q_index(1)]
    assert abs(angle - np.radians(-50.05 + 0.01)) <= 1e-9  # entered from above, at the band's edge
    assert np.ptp(res.q[res.t >= hit.t_s, robot.q_index(1)]) <= 1e-10
    # a band far narrower than a step is still caught (the angle crosses it in one step)
    narrow = ModeSchedule.for_robot(
        robot, {1: "free"}, [ModeEvent.when_angle_reaches(1, -50.05, 1e-7)], t_span=(0, T_END)
    )
    res2 = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, T_END), narrow, drive, **TOL)
    assert len(res2.events) == 1
    assert abs(res2.events[0].q[robot.q_index(1)] - np.radians(-50.05 + 1e-7)) <= 1e-9
    # inside the band at the start: fires at once
    at_start = ModeSchedule.for_robot(
        robot, {1: "free"}, [ModeEvent.when_angle_reaches(1, -50.0, 0.01)], t_span=(0, 1)
    )
    res3 = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, 1.0), at_start, drive, **TOL)
    assert res3.events[0].t_s == 0.0 and np.all(res3.v[:, robot.v_index(1)] == 0.0)


def test_user_condition_with_direction(robot, q0):
    cond = ModeEvent(3, "free", condition=lambda t, q, v: t - 1.234, direction=1, label="t > 1.234 s")
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [cond], t_span=(0.0, 2.0))
    res = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, 2.0), schedule, drive, **TOL)
    assert res.events[0].t_s == pytest.approx(1.234, abs=1e-12) and res.events[0].label == "t > 1.234 s"
    assert np.all(res.tau[res.t > 1.234, robot.v_index(3)] == 0.0)


@pytest.mark.parametrize("t_eval", [None, np.linspace(0.0, 2.0, 41)])
def test_no_events_equals_simulate_torque(robot, q0, t_eval):
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [], t_span=(0.0, 2.0))
    res = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, 2.0), schedule, drive, t_eval=t_eval, **TOL
    )
    ref = simulate_torque(robot, [1], q0, np.zeros(robot.nv), (0.0, 2.0), drive, t_eval=t_eval, **TOL)
    assert np.array_equal(res.t, ref.t)
    assert np.abs(res.q - ref.q).max() <= 1e-12 and np.abs(res.v - ref.v).max() <= 1e-12
    assert np.abs(res.tau - ref.tau).max() <= 1e-12
    assert np.abs(res.v[-1, 6:]).max() > 1e-3  # the arm moved


def test_array_torques_follow_the_active_joints(robot, q0):
    """An array callback gives the torques of the joints active now, in joint order."""
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [ModeEvent(3, "free", t_s=0.5)], t_span=(0.0, 1.0))

    def array_drive(t, q, v, modes):
        return np.array([a * np.sin(OMEGA * t + k) for k, a in AMPLITUDE.items() if modes[k] == "active"])

    res = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, 1.0), schedule, array_drive, **TOL)
    ref = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, 1.0), schedule, drive, **TOL)
    assert np.array_equal(res.v, ref.v) and np.array_equal(res.tau, ref.tau)


def test_bad_run_inputs(robot, q0):
    span = (0.0, 1.0)
    locked4 = ModeSchedule.for_robot(robot, {4: "locked"}, [], t_span=span)
    v0 = np.zeros(robot.nv)
    v0[robot.v_index(4)] = 0.1
    with pytest.raises(InvalidArgumentError, match="joint 4, locked"):
        simulate_with_events(robot, q0, v0, span, locked4, drive)
    with pytest.raises(JointNumberError, match="active joint"):
        simulate_with_events(robot, q0, np.zeros(robot.nv), span, locked4, lambda t, q, v, m: {4: 1.0})
    other = ModeSchedule({1: "free"}, [], n_joints=6, t_span=span)
    with pytest.raises(InvalidArgumentError, match="schedule"):
        simulate_with_events(robot, q0, np.zeros(robot.nv), span, other, drive)
    late = ModeSchedule.for_robot(robot, {}, [ModeEvent(2, "free", t_s=0.9)], t_span=span)
    with pytest.raises(InvalidArgumentError, match="events\\[0\\].t_s"):
        simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, 0.5), late, drive)
    with pytest.raises(InvalidArgumentError, match="max_wall_s"):
        simulate_with_events(robot, q0, np.zeros(robot.nv), span, locked4, drive, max_wall_s=0.0)


def test_wall_budget_stops_the_run(robot, q0):
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [ModeEvent(3, "free", t_s=0.2)], t_span=(0.0, 5.0))
    seen = []
    res = simulate_with_events(
        robot,
        q0,
        np.zeros(robot.nv),
        (0.0, 5.0),
        schedule,
        drive,
        max_wall_s=1e-9,
        progress=seen.append,
        **TOL,
    )
    assert res.status == BUDGET_STATUS and not res.success and "budget" in res.message
    assert res.t[-1] < 5.0 and seen and max(seen) < 5.0
    assert res.metadata["max_wall_s"] == 1e-9


def test_event_result_file_round_trip(robot, lock_run, tmp_path):
    path = save_result(tmp_path / "result.npz", lock_run)
    back = load_result(path, robot)
    assert np.array_equal(back.q, lock_run.q) and np.array_equal(back.tau, lock_run.tau)
    (event,) = back.metadata["mode_events"]
    assert event["joint"] == 4 and event["new_mode"] == "locked" and event["t_s"] == 1.0
    assert np.allclose(event["velocity_jump"], lock_run.events[0].velocity_jump, rtol=0, atol=0)
    assert back.metadata["initial_modes"]["1"] == "free"
    assert list(back.passive_indices) == [robot.v_index(1)]


def test_stop_after_event_ends_at_the_first_event_after_the_start(robot, q0, run):
    """stop_after_event: the run of the module fixture, cut at its first event (joint 3 at
    1.0 s), the same samples up to there; a condition event stops it the same way."""
    events = [ModeEvent(3, "free", t_s=1.0), ModeEvent(4, "locked", t_s=1.5)]
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, events, t_span=(0.0, T_END))
    cut = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive, stop_after_event=True, **TOL
    )
    assert cut.status == 0 and "stopped after the events at t = 1" in cut.message
    assert [(e.t_s, e.joint) for e in cut.events] == [(1.0, 3)] and cut.t[-1] == 1.0
    n = len(cut.t)
    assert np.allclose(cut.q, run.q[:n], rtol=0, atol=1e-12) and np.array_equal(cut.t, run.t[:n])
    assert np.array_equal(cut.events[0].v_after, run.events[0].v_after)
    band = ModeEvent.when_angle_reaches(2, float(np.degrees(q0[robot.q_index(2)])) + 1.0, 0.01)
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [band], t_span=(0.0, T_END))
    hit = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive, stop_after_event=True, **TOL
    )
    (event,) = hit.events
    assert event.cause == "condition" and hit.t[-1] == event.t_s < T_END
    assert abs(np.degrees(event.q[robot.q_index(2)] - q0[robot.q_index(2)]) - 1.0) <= 0.01 + 1e-9


def drive_believing(t, q, v, modes=None):
    """The sinusoids on joints 2..7 whatever the modes: a controller that never noticed."""
    return drive(t, q, v)


def test_commands_to_joints_that_failed_are_recorded_not_applied(robot, q0, run):
    """believed_active: the controller keeps commanding joints 3, 4 and 6 after they fail; the
    physics is the run that commands only the active joints (the module fixture), bit for bit
    in the applied torques, and ``tau_cmd`` holds the commands: equal to ``tau`` on the active
    rows, the sinusoid on the failed rows, where ``tau`` is 0 (free) or the brake's torque."""
    schedule = ModeSchedule.for_robot(
        robot,
        {1: "free"},
        [
            ModeEvent(3, "free", t_s=1.0),
            ModeEvent(4, "locked", t_s=1.5),
            ModeEvent(6, "locked", t_s=2.2),
            ModeEvent(4, "free", t_s=2.6),
        ],
        t_span=(0.0, T_END),
    )
    believed = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, drive_believing,
        believed_active=range(2, 8), **TOL,
    )  # fmt: skip
    assert np.array_equal(believed.t, run.t)
    assert np.abs(believed.q - run.q).max() <= 1e-12 and np.abs(believed.tau - run.tau).max() <= 1e-9
    commanded = np.array([[drive(t, None, None)[k] for k in range(2, 8)] for t in believed.t])
    rows = [robot.v_index(k) for k in range(2, 8)]
    np.testing.assert_allclose(believed.tau_cmd[:, rows], commanded, rtol=0, atol=1e-12)
    assert not believed.tau_cmd[:, :6].any() and not believed.tau_cmd[:, robot.v_index(1)].any()
    for k in range(2, 8):
        active = believed.mode_of(k) == "active"
        row = robot.v_index(k)
        assert np.array_equal(believed.tau_cmd[active, row], believed.tau[active, row])
    free3 = believed.mode_of(3) == "free"
    assert not believed.tau[free3, robot.v_index(3)].any()
    assert np.abs(believed.tau_cmd[free3, robot.v_index(3)]).max() > 10.0  # 30 N m sinusoid
    # the default records the commands of the active joints only: tau_cmd == tau off the brakes
    braked = np.zeros_like(run.tau, dtype=bool)
    for k in range(2, 8):
        braked[:, robot.v_index(k)] = run.mode_of(k) == "locked"
    assert np.array_equal(run.tau_cmd[~braked], run.tau[~braked]) and not run.tau_cmd[braked].any()


def test_believed_active_must_name_joints_of_the_robot(robot, q0):
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [], t_span=(0.0, 0.5))
    for bad in ([9], "2,3", [True], 3):
        with pytest.raises(InvalidArgumentError, match="believed_active"):
            simulate_with_events(
                robot, q0, np.zeros(robot.nv), (0.0, 0.5), schedule, drive, believed_active=bad
            )
    with pytest.raises(JointNumberError, match="believes active"):  # joint 1 is not believed active
        simulate_with_events(
            robot, q0, np.zeros(robot.nv), (0.0, 0.5), schedule, lambda t, q, v, m: {1: 1.0},
            believed_active=[2, 3],
        )  # fmt: skip


def test_a_digital_controller_is_the_sampled_simulation(robot, q0):
    """control_period_s: asked at the knots only and held; with no event the run is
    :func:`fsjf.sim.sampled.simulate_sampled`'s on the same knots (two routes, one physics)."""
    from fsjf.sim.sampled import simulate_sampled

    period, t_end = 0.1, 1.0
    knots = np.linspace(0.0, t_end, 11)
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, [], t_span=(0.0, t_end))
    asked = []

    def law(t, q, v, modes):
        asked.append(t)
        return drive(t, q, v, modes)

    held = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, t_end), schedule, law, control_period_s=period,
        t_eval=knots, **TOL,
    )  # fmt: skip
    np.testing.assert_allclose(asked, knots[:-1], rtol=0, atol=1e-12)  # once per knot, at the knot
    part = Partition.for_robot(robot, [1])
    ref = simulate_sampled(
        robot, part, q0, np.zeros(robot.nv), knots,
        lambda k, q, v: [drive(knots[k], q, v)[j] for j in range(2, 8)], t_eval=knots, **TOL,
    )  # fmt: skip
    assert np.abs(held.q - ref.q).max() <= 1e-10 and np.abs(held.v - ref.v).max() <= 1e-10
    np.testing.assert_allclose(held.tau_cmd, ref.tau, rtol=0, atol=1e-12)
    assert len(held.mode_segments) == 1  # the knots split the integration, not the modes
    with pytest.raises(InvalidArgumentError, match="control_period_s"):
        simulate_with_events(
            robot, q0, np.zeros(robot.nv), (0.0, t_end), schedule, drive, control_period_s=0.0
        )
