"""The unique exact-tracking motion of a task without redundancy (fsjf.sim.exact_tracking)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.task_pd import TaskPD
from fsjf.scenarios.joint_inputs import initial_configuration, with_overrides
from fsjf.scenarios.planners.task_pd_task import scenario_task_reference
from fsjf.scenarios.planners.task_reference import build_task, exact_tracking_bound
from fsjf.scenarios.runner import scenario_robot
from fsjf.scenarios.spec import as_scenario
from fsjf.sim.exact_tracking import ExactTracking, exact_tracking_motion, structural_rank_loss
from fsjf.sim.simulate import monitor, simulate_torque


def _cell(name: str, joint: int):
    scenario = as_scenario(name)
    robot = scenario_robot(scenario)
    scenario = with_overrides(scenario, robot, passive=[joint])
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    rows, reference, _ = scenario_task_reference(robot, partition, scenario, q0)
    return robot, partition, scenario, q0, rows, reference


def _track(robot, partition, rows, reference, q0, t_end, kp, kd):
    controller = TaskPD(robot, partition, rows, reference, kp=kp, kd=kd, damping=0.0, max_damping=0.0)
    return simulate_torque(
        robot, partition, q0, np.zeros(robot.nv), (0.0, t_end), controller,
        rtol=1e-11, atol=1e-11, t_eval=np.linspace(0.0, t_end, 11),
    )  # fmt: skip


def _ee_errors(robot, reference, physics):
    out = []
    for t, q in zip(physics.t, physics.q, strict=True):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out.append(np.linalg.norm(robot.data.oMf[robot.ee_frame_id].translation - reference.ee(t).position))
    return np.array(out)


def test_the_exact_motion_is_unique_whatever_the_gains():
    """Six rows on six active joints: two task-PD laws with different gains, both started on
    the reference, follow one and the same motion (the ODE of the module docstring), with the
    ee on the reference and the momentum conserved."""
    robot, partition, _, q0, rows, reference = _cell("track-ee", 2)
    soft = _track(robot, partition, rows, reference, q0, 5.0, kp=1.0, kd=2.0)
    stiff = _track(robot, partition, rows, reference, q0, 5.0, kp=25.0, kd=10.0)
    assert soft.success and stiff.success
    joints = [robot.q_index(j) for j in robot.joint_numbers]
    moved = np.abs(soft.q[-1, joints] - q0[joints]).max()
    assert moved > 0.1  # the arm moves [rad]: the agreement below is not trivial
    assert np.abs(soft.q[:, joints] - stiff.q[:, joints]).max() < 1e-6
    assert _ee_errors(robot, reference, soft).max() < 1e-8
    assert monitor(robot, soft)["momentum_drift"] < 1e-6


def test_the_exact_motion_of_track_ee_takes_the_passive_joint_out_of_range():
    """Joint 2 passive (from -170 deg): the exact motion takes it past -180 deg; a second
    route (task-PD with other gains) puts the crossing at the same time."""
    robot, partition, scenario, q0, rows, reference = _cell("track-ee", 2)
    result = exact_tracking_motion(robot, partition, rows, reference, q0, scenario.duration_s, max_wall_s=60)
    assert result.unique and not result.structural and result.redundancy == 0
    assert result.joint == 2 and result.bound_deg == pytest.approx(-180.0)
    assert result.angle_deg < -180.0 and result.angle_past_bound_deg == pytest.approx(
        -180.0 - result.angle_deg
    )
    assert result.max_ee_error_m < 1e-8 and result.max_ee_error_deg < 1e-6
    assert result.rules_out_exact_tracking_in_range
    t_cross = result.t_leaves_range_s
    other = _track(robot, partition, rows, reference, q0, t_cross + 0.05, kp=9.0, kd=6.0)
    i = robot.q_index(2)
    before = other.q[np.searchsorted(other.t, t_cross - 0.05) - 1, i]
    assert math.degrees(before) > -180.0 > math.degrees(other.q[-1, i])
    words = result.in_words()
    assert "the only motion that tracks the reference exactly takes joint 2 past -180 deg" in words


@pytest.mark.parametrize("joint", [6, 7])
def test_joint_6_or_7_passive_leaves_one_ee_acceleration_to_the_state(joint):
    """SSRMS with joint 6 or 7 free: the task matrix is singular everywhere, and by a second
    route (Pinocchio's forward dynamics) its left null combination of the ee accelerations
    is the same for any active torques."""
    robot, partition, scenario, q0, rows, reference = _cell("track-ee", joint)
    controller = TaskPD(robot, partition, rows, reference)
    assert structural_rank_loss(robot, controller, q0)
    rng = np.random.default_rng(3)
    q = q0.copy()
    q[[robot.q_index(j) for j in robot.joint_numbers]] = rng.uniform(-3.0, 3.0, robot.n_joints)
    u = np.linalg.svd(controller.command(0.0, q, np.zeros(robot.nv))["A"])[0][:, -1]
    model, data = robot.model, robot.data
    combos, spread = [], []
    for _ in range(3):
        tau = np.zeros(robot.nv)
        tau[partition.active_indices] = rng.normal(scale=50.0, size=len(partition.active))
        qdd = pin.aba(model, data, q, np.zeros(robot.nv), tau)  # at rest: the ee's acceleration is J qdd
        jac = pin.computeFrameJacobian(model, data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
        acc = jac @ qdd
        combos.append(float(u @ acc))
        spread.append(acc)
    assert np.ptp(combos) < 1e-9 * np.abs(np.array(spread)).max()
    assert np.ptp(np.array(spread), axis=0).max() > 1e-3  # the torques do move the ee
    result = exact_tracking_motion(robot, partition, rows, reference, q0, scenario.duration_s)
    assert result.structural and not result.unique and result.stop == "not-integrated"
    # an instantaneous rank loss: the torques may still steer that combination through the state
    assert not result.rules_out_exact_tracking_in_range
    assert "singular at every configuration sampled" in result.in_words()
    assert "not decided here" in result.in_words()


def test_a_full_rank_failure_is_not_structural():
    robot, partition, _, q0, rows, reference = _cell("track-ee", 2)
    assert not structural_rank_loss(robot, TaskPD(robot, partition, rows, reference), q0)


def test_a_task_with_redundancy_is_not_integrated():
    """track-ee-and-regulate has 4 rows on 6 active joints: exact tracking is not unique."""
    scenario = as_scenario("track-ee-and-regulate")
    robot = scenario_robot(scenario)
    scenario = with_overrides(scenario, robot, passive=[2])
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    _, _, passive_ref, trajectory = build_task(robot, partition, scenario, q0)
    assert exact_tracking_bound(robot, partition, scenario, q0, trajectory, passive_ref) is None
    robot, partition, _, q0, _, reference = _cell("track-ee", 2)
    result = exact_tracking_motion(robot, partition, ("ee_linear",), reference, q0, 40.0)
    assert result.redundancy == 3 and not result.unique and result.stop == "not-integrated"
    assert not result.rules_out_exact_tracking_in_range
    assert "not unique" in result.in_words()


def test_the_record_round_trips_and_bad_input_is_refused():
    record = ExactTracking(
        n_rows=6, n_active=6, sigma_start=0.4, structural=False, unique=True, stop="singular",
        t_stop_s=8.66, duration_s=40.0, joint=2, t_leaves_range_s=4.79, angle_deg=-222.1, t_angle_s=8.66,
        bound_deg=-180.0, angle_past_bound_deg=42.1, sigma_stop=9.5e-4,
    )  # fmt: skip
    assert ExactTracking.from_dict(record.as_dict()) == record
    assert "meets a dynamic singularity at t = 8.66 s" in record.in_words()
    robot, partition, _, q0, rows, reference = _cell("track-ee", 2)
    with pytest.raises(InvalidArgumentError, match="range_rad"):
        exact_tracking_motion(robot, partition, rows, reference, q0, 40.0, range_rad=(1.0, -1.0))
    with pytest.raises(InvalidArgumentError, match="range_rad"):
        exact_tracking_motion(robot, partition, rows, reference, q0, 40.0, range_rad=([0.0] * 3, 1.0))
    with pytest.raises(InvalidArgumentError, match="duration_s"):
        exact_tracking_motion(robot, partition, rows, reference, q0, 0.0)


def test_a_start_off_the_reference_is_not_integrated():
    """From rest 0.01 rad off the start, no motion tracks the reference exactly from t = 0: the
    result says so and rules nothing out."""
    robot, partition, scenario, q0, rows, reference = _cell("track-ee", 2)
    moved = q0.copy()
    moved[robot.q_index(4)] += 0.01
    result = exact_tracking_motion(robot, partition, rows, reference, moved, scenario.duration_s)
    assert result.unique and not result.start_on_reference and result.stop == "not-integrated"
    assert not result.rules_out_exact_tracking_in_range
    assert "the start is not on the reference" in result.in_words()


def test_each_joint_is_judged_against_its_own_bounds():
    """A range wider on joint 2 only (to -4 rad): the exact motion's first joint out is then
    another one, or none, and never joint 2 at -180 deg; integrate=False only checks ranks."""
    robot, partition, scenario, q0, rows, reference = _cell("track-ee", 2)
    lower = np.full(robot.n_joints, -math.pi)
    lower[robot.joint_numbers.index(2)] = -4.0
    wide = exact_tracking_motion(
        robot, partition, rows, reference, q0, 10.0, range_rad=(lower, math.pi), max_wall_s=60
    )
    assert wide.joint != 2
    checked = exact_tracking_motion(robot, partition, rows, reference, q0, 40.0, integrate=False)
    assert checked.unique and checked.stop == "budget" and checked.t_stop_s == 0.0
    assert not checked.rules_out_exact_tracking_in_range


@pytest.mark.parametrize(
    ("stop", "message", "said"),
    [
        ("budget", None, "of 40 s: budget)"),
        ("failed", "step size too small", "of 40 s: step size too small)"),
    ],
)
def test_an_early_stop_says_how_far_it_got_and_why(stop, message, said):
    record = ExactTracking(
        n_rows=6, n_active=6, sigma_start=0.2, structural=False, unique=True, stop=stop, t_stop_s=12.5,
        duration_s=40.0, stop_message=message, max_ee_error_m=1e-11, max_ee_error_deg=1e-10,
    )  # fmt: skip
    words = record.in_words()
    assert f"(integrated to t = 12.5 s {said}" in words
    assert not record.rules_out_exact_tracking_in_range  # stopped early, inside the range: nothing ruled out
