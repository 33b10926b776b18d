"""What a ``kind = "plan"`` scenario asks for, as functions of time: the passive reference,
the ee trajectory and the task velocity of eq 42's rows (used by every planner).

Frames: ee positions and velocities in the inertial frame [m, m/s]; orientations as
rotation matrices in inertial axes; passive angles [rad].
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.motion.first_order_planner import Plan, plan_first_order
from fsjf.motion.passive_spin import TurnBound, body_spin, conserved_spin_axis, orientation_tube_turn_bound
from fsjf.motion.task_pd import TaskReference, task_blocks
from fsjf.motion.trajectories import (
    ArcPath,
    GeodesicOrientation,
    LinePath,
    QuarticSpeedProfile,
    QuinticProfile,
    Trajectory,
)
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, rotation_angle_rad
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.limit_targets import scenario_limits
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.targets import target_tolerance
from fsjf.sim.exact_tracking import ExactTracking, exact_tracking_motion

#: Reference samples per second for :func:`spin_turn_bound` (exact for a geodesic at any count).
SPIN_BOUND_SAMPLES_PER_S = 10
#: Wall-time cap [s] of :func:`exact_tracking_bound`'s integration (measured on track-ee:
#: 0.0-4.3 s a failure set).
EXACT_TRACKING_MAX_WALL_S = 20.0


def speed_profile(kind: str, duration_s: float, length: float):
    """The ``quartic`` or ``quintic`` timing of a path of ``length`` over ``duration_s`` [s]."""
    return (QuarticSpeedProfile if kind == "quartic" else QuinticProfile)(duration_s, length)


def passive_reference(robot: Robot, partition: Partition, q0, targets_si, duration_s, profile: str):
    """``t -> (theta_d, thetadot_d, thetaddot_d)`` (p,) [rad, rad/s, rad/s^2 | m, m/s, m/s^2]
    from q0's passive joint values to the targets ``targets_si`` (p,) [rad | m] over
    ``duration_s`` [s]."""
    start = q0[[robot.q_index(j) for j in partition.passive]]
    delta = np.asarray(targets_si, dtype=float) - start
    timing = speed_profile(profile, duration_s, 1.0)

    def reference(t: float):
        s, sdot, sddot = timing(t)
        return start + delta * s, delta * sdot, delta * sddot

    return reference


def constant_reference(targets_rad):
    """``t -> (targets, 0, 0)``: a passive reference that holds ``targets_rad`` (p,) [rad]."""
    zero = np.zeros_like(targets_rad)
    return lambda t: (targets_rad, zero, zero)


def ee_pose(robot: Robot, q) -> pin.SE3:
    """Pose of the ``ee`` frame in the inertial frame at configuration ``q`` (nq,)."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id]


def ee_trajectory(robot: Robot, plan: dict, q0: np.ndarray, duration_s: float) -> Trajectory | None:
    """The scenario's ee trajectory from the ee pose at ``q0`` (inertial frame), or ``None``.

    Path ``line`` or ``arc`` (through ``ee_mid_m``) to ``ee_target_m`` with the ``profile``
    timing; with ``ee_target_rpy_deg`` (task ``track-ee``) a geodesic orientation too.
    """
    if "ee_target_m" not in plan:
        return None
    start = ee_pose(robot, q0)
    p0 = start.translation.copy()
    target = np.asarray(plan["ee_target_m"], float)
    path = (
        ArcPath(p0, np.asarray(plan["ee_mid_m"]), target) if plan["path"] == "arc" else LinePath(p0, target)
    )
    orientation = None
    if "ee_target_rpy_deg" in plan:
        r1 = pin.rpy.rpyToMatrix(np.radians(plan["ee_target_rpy_deg"]))
        orientation = GeodesicOrientation(start.rotation.copy(), r1, path.length)
    return Trajectory(path, speed_profile(plan["profile"], duration_s, path.length), orientation)


def sample_trajectory(trajectory: Trajectory | None, times) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(positions (N, 3) [m], rotations (N, 3, 3) or None)`` of an ee trajectory at ``times``
    (N,) [s] (inertial frame); ``(None, None)`` without a trajectory."""
    if trajectory is None:
        return None, None
    points = [trajectory(t) for t in times]
    positions = np.array([p.position for p in points]).reshape(-1, 3)
    if trajectory.orientation is None:
        return positions, None
    return positions, np.array([p.rotation for p in points]).reshape(-1, 3, 3)


def build_task(robot: Robot, partition: Partition, scenario: Scenario, q0):
    """(rows, task_velocity(t, q), passive reference or None, ee trajectory or None).

    ``task_velocity`` is eq 42's desired task rate with a proportional correction of gain
    ``feedback_gain`` [1/s] toward the reference.
    """
    plan = scenario.plan
    task, gain, duration = plan["task"], plan["feedback_gain"], scenario.duration_s
    passive_q = [robot.q_index(j) for j in partition.passive]
    reference = None
    targets = passive_targets_si(robot, scenario)
    if targets is not None:
        reference = passive_reference(robot, partition, q0, targets, duration, plan["profile"])
    trajectory = None
    if task in ("track-ee", "track-ee-and-regulate"):
        trajectory = ee_trajectory(robot, plan, q0, duration)

    def passive_rate(t, q):
        theta, rate, _ = reference(t)
        return rate + gain * (theta - q[passive_q])

    def ee_linear_rate(t, q):
        point = trajectory(t)
        return point.velocity + gain * (point.position - ee_pose(robot, q).translation)

    def task_velocity(t, q):
        if task == "track-ee":
            point = trajectory(t)
            pose = ee_pose(robot, q)
            rot_error = pin.log3(point.rotation @ pose.rotation.T)  # inertial axes
            return np.concatenate(
                [
                    point.velocity + gain * (point.position - pose.translation),
                    point.angular_velocity + gain * rot_error,
                ]
            )
        if task == "regulate-passive":
            return passive_rate(t, q)
        if task == "track-ee-and-regulate":
            return np.concatenate([ee_linear_rate(t, q), passive_rate(t, q)])
        # regulate-fixed-attitude: passive rates and omega_0 = -gain * attitude error (inertial)
        attitude_error = pin.log3(base_rotation(q0) @ base_rotation(q).T)
        return np.concatenate([passive_rate(t, q), gain * attitude_error])

    return tuple(plan["rows"]), task_velocity, reference, trajectory


def scenario_first_order_plan(
    robot: Robot,
    partition: Partition,
    scenario: Scenario,
    q0,
    rows,
    task_velocity,
    form: str,
    limit_weighting: bool | None = None,
) -> Plan:
    """The first-order plan of a ``kind = "plan"`` scenario in ``form`` (``exact``/``paper``):
    :func:`~fsjf.motion.first_order_planner.plan_first_order` over its duration [s] with its
    ``[plan] steps``, ``damping`` and ``limit_weighting`` (``limit_weighting`` given here
    beats the scenario's), for the ``rows`` and ``task_velocity`` of :func:`build_task`.
    Raises ``NoExactFirstOrderRelation`` where the exact relation is lost."""
    if limit_weighting is None:
        limit_weighting = scenario.plan.get("limit_weighting", False)
    return plan_first_order(
        robot, partition, q0, rows, task_velocity, scenario.duration_s, form=form,
        steps=scenario.plan["steps"], damping=scenario.plan["damping"], limit_weighting=limit_weighting,
    )  # fmt: skip


def spin_turn_bound(
    robot: Robot, partition: Partition, scenario: Scenario, q0, trajectory: Trajectory | None
) -> TurnBound | None:
    """What the ee's orientation tube (``ee_orientation_path_deviation_deg``) needs where a
    passive joint keeps the ee's spin (:mod:`fsjf.motion.passive_spin`), from rest at ``q0``
    over the scenario's duration; ``None`` without an orientation reference, without such a
    joint, or where the tube absorbs the reference's turning about the axis."""
    if trajectory is None or trajectory.orientation is None:
        return None
    axis = conserved_spin_axis(robot, partition)
    if axis is None:
        return None
    delta = math.radians(target_tolerance(scenario, "ee_orientation_path_deviation_deg"))
    if delta > math.pi / 2:  # |D| <= V <= pi for a geodesic: such a tube absorbs any turn about the axis
        return None
    times = np.linspace(
        0.0, scenario.duration_s, int(round(scenario.duration_s * SPIN_BOUND_SAMPLES_PER_S)) + 1
    )
    _, rotations = sample_trajectory(trajectory, times)
    start = ee_pose(robot, q0).rotation
    bound = orientation_tube_turn_bound(
        axis, rotations, times, delta,
        spin_rad_s=body_spin(robot, axis, q0, np.zeros(robot.nv)),
        start_error_rad=rotation_angle_rad(rotations[0], start),
    )  # fmt: skip
    return bound if bound.least_turn_rad > 0.0 else None


def exact_tracking_bound(
    robot: Robot,
    partition: Partition,
    scenario: Scenario,
    q0,
    trajectory: Trajectory | None,
    passive_reference,
    max_wall_s: float | None = EXACT_TRACKING_MAX_WALL_S,
) -> ExactTracking | None:
    """Where the scenario's rows leave no redundancy (as many rows as active joints), the
    only motion that tracks them exactly (:mod:`fsjf.sim.exact_tracking`), from rest at
    ``q0``, judged against the scenario's joint limits (:func:`fsjf.scenarios.limit_targets.scenario_limits`,
    as the run's verdict is); ``None`` for a task with redundancy or without the references
    its rows need.  With less than 1 s of ``max_wall_s`` left, only its rank checks."""
    if scenario.kind != "plan":
        return None
    rows = task_blocks(scenario.plan["rows"])
    n_rows = sum(len(partition.passive) if b == "passive" else 3 for b in rows)
    if n_rows != len(partition.active):
        return None
    if ("passive" in rows and passive_reference is None) or (
        any(b.startswith("ee_") for b in rows) and trajectory is None
    ):
        return None
    reference = TaskReference(ee=trajectory, passive=passive_reference, base_rotation=base_rotation(q0))
    cap = EXACT_TRACKING_MAX_WALL_S if max_wall_s is None else min(max_wall_s, EXACT_TRACKING_MAX_WALL_S)
    limits = scenario_limits(robot, scenario)
    return exact_tracking_motion(
        robot, partition, rows, reference, q0, scenario.duration_s, max_wall_s=cap,
        range_rad=(limits.lower_rad, limits.upper_rad), integrate=cap >= 1.0,
    )  # fmt: skip


def task_bounds(
    robot: Robot,
    partition: Partition,
    scenario: Scenario,
    q0,
    trajectory,
    passive_reference,
    sim_options: dict,
) -> tuple[dict, list[str]]:
    """``({summary key: record}, warnings)`` of what bounds the task for any planner:
    ``spin_bound`` (:func:`spin_turn_bound`) and ``exact_tracking``
    (:func:`exact_tracking_bound`, within ``sim_options["max_wall_s"]``, the run's budget
    left), each where it applies; a warning for the spin bound and where exact tracking
    inside the joint range is ruled out.  ``passive_reference``: the scenario's (a
    task-pd :class:`~fsjf.motion.task_pd.TaskReference` gives its own; one that follows an
    OCP plan, ``ocp+task-pd``, is the plan's, so it is not used)."""
    records, warnings = {}, []
    spin = spin_turn_bound(robot, partition, scenario, q0, trajectory)
    if spin is not None:
        records["spin_bound"] = spin.as_dict()
        warnings.append(spin.in_words())
    if isinstance(passive_reference, TaskReference):  # task-pd's whole reference
        passive_reference = None if passive_reference.active is not None else passive_reference.passive
    exact = exact_tracking_bound(
        robot, partition, scenario, q0, trajectory, passive_reference, sim_options.get("max_wall_s")
    )
    if exact is not None:
        records["exact_tracking"] = exact.as_dict()
        if exact.rules_out_exact_tracking_in_range:
            warnings.append(exact.in_words())
    return records, warnings
