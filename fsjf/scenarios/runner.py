"""One runner for every scenario: plan or control, physics, summary, files.

- ``kind = "plan"``: a first-order plan (:mod:`fsjf.motion.first_order_planner`) in the chosen form, then
  its physics replay (:mod:`fsjf.sim.replay`).  With ``planner="exact"`` and a passive joint
  that does not conserve its generalized momentum, no exact first-order relation exists:
  the runner switches to second-order control (eq 82 along the same reference, closed
  loop on the zero-torque physics) and says so in ``summary["method"]`` and ``notes``.
- ``kind = "plan"`` with ``planner="ocp"``: an optimal-control plan over the exact
  zero-torque dynamics (Crocoddyl), executed with the solver's sampled feedback in fsjf's
  simulator (:mod:`fsjf.scenarios.ocp_task`); ``summary["ocp"]`` holds the solver's
  statistics.  ``planner="auto"`` (:func:`choose_planner`) picks ``exact`` where every
  passive joint conserves its momentum and no torque bound is asked for, else ``ocp``.
- ``kind = "pd"``: the PD law of eq 82 (``planner`` picks eq 56 or eq 49 for M_PA, C_PA)
  run closed loop in the torque-driven simulator; compared with the closed-form
  solution of ``e'' + K_D e' + K_P e = 0``.

Outputs (each written atomically) in the output directory: ``result.npz`` (the physics
run), ``summary.json``, and PNG figures in the style of the paper's figures.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.coupling.first_order import NoExactFirstOrderRelation, first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.first_order_planner import Plan, plan_first_order
from fsjf.motion.passive_pd import PassivePD, pd_error_closed_form, settling_time
from fsjf.motion.reachability import require_within_reach
from fsjf.motion.trajectories import QuarticSpeedProfile, QuinticProfile
from fsjf.robot.model import Robot, load_robot
from fsjf.robot.state import base_rotation, make_configuration
from fsjf.scenarios.ocp_task import ee_trajectory, run_ocp
from fsjf.scenarios.spec import Scenario
from fsjf.sim.replay import ReplayReport, attitude_change_deg, ee_positions, replay_plan
from fsjf.sim.simulate import SimulationResult, monitor, simulate_torque

PLANNERS = ("auto", "ocp", "exact", "paper")


def choose_planner(
    robot: Robot, partition: Partition, scenario: Scenario, q0, tau_max=None
) -> tuple[str, str]:
    """``(planner, why)`` for ``planner = "auto"``: ``exact`` where every passive joint conserves
    its generalized momentum and the task is first-order (a ``plan`` task without a torque
    bound), else ``ocp``; PD scenarios keep their PD law (``exact``, eq 56)."""
    if scenario.kind == "pd":
        return "exact", "a PD scenario: its task is the PD law of eq 82 (eq 56, exact)"
    if tau_max is not None or "tau_max_Nm" in scenario.ocp:
        return "ocp", "a torque bound is asked for, which a first-order plan cannot honour"
    check = first_order_coupling(robot, partition, q0, "exact")
    if check.exists:
        return (
            "exact",
            "every passive joint conserves its generalized momentum: the exact first-order relation holds",
        )
    return "ocp", f"no exact first-order plan ({check.reason})"


@dataclass
class ScenarioRun:
    """Everything a scenario run produced (in memory), for figures and reports.

    Attributes:
        scenario, planner, robot, partition: what was run.
        physics: the zero-torque simulation (replay of the plan, or the closed loop).
        plan: the first-order plan (``None`` for second-order runs).
        replay: the replay report (``None`` for second-order runs).
        reference: ``t -> (theta_d (p,), ...)`` passive reference [rad] (or ``None``).
        ee_desired_m: (N, 3) desired ee path at the physics sample times, or ``None``.
        summary: the ``summary.json`` content.
    """

    scenario: Scenario
    planner: str
    robot: Robot
    partition: Partition
    physics: SimulationResult
    plan: Plan | None = None
    replay: ReplayReport | None = None
    reference: object = None
    ee_desired_m: np.ndarray | None = None
    summary: dict = field(default_factory=dict)


def scenario_robot(
    scenario: Scenario, robot_path: str | None = None, ee_frame: str | None = None, base: dict | None = None
) -> Robot:
    """The robot of ``scenario`` with its base override (``base``, the ``load_robot``
    base keywords, replaces the scenario's when given)."""
    kwargs = {}
    if scenario.base_mass_kg is not None:
        kwargs["base_mass_kg"] = scenario.base_mass_kg
    if scenario.base_inertia_diag_kg_m2 is not None:
        kwargs["base_inertia_kg_m2"] = scenario.base_inertia_diag_kg_m2
    if base:
        kwargs = dict(base)
    return load_robot(robot_path, ee_frame=ee_frame, **kwargs)


def initial_configuration(robot: Robot, scenario: Scenario) -> np.ndarray:
    """q0 (nq,) from the scenario's joint angles [deg] and base pose [m, deg]."""
    if len(scenario.q0_deg) != robot.n_joints:
        raise InvalidArgumentError(
            f"scenario {scenario.source}: q0_deg",
            list(scenario.q0_deg),
            f"{robot.n_joints} joint angles for this robot",
        )
    pose = np.asarray(scenario.base_pose)
    return make_configuration(robot, np.radians(scenario.q0_deg), pose[:3], np.radians(pose[3:]))


def _profile(kind: str, duration_s: float, length: float):
    return (QuarticSpeedProfile if kind == "quartic" else QuinticProfile)(duration_s, length)


def passive_reference(robot: Robot, partition: Partition, q0, targets_deg, duration_s, profile: str):
    """``t -> (theta_d, thetadot_d, thetaddot_d)`` (p,) from q0's passive angles to the targets."""
    start = q0[[robot.q_index(j) for j in partition.passive]]
    delta = np.radians(targets_deg) - start
    timing = _profile(profile, duration_s, 1.0)

    def reference(t: float):
        s, sdot, sddot = timing(t)
        return start + delta * s, delta * sdot, delta * sddot

    return reference


def _ee_pose(robot: Robot, q) -> pin.SE3:
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id]


def _build_task(robot: Robot, partition: Partition, scenario: Scenario, q0):
    """(rows, task_velocity(t, q), passive reference or None, ee trajectory or None)."""
    plan = scenario.plan
    task, gain, duration = plan["task"], plan["feedback_gain"], scenario.duration_s
    passive_q = [robot.q_index(j) for j in partition.passive]
    reference = None
    if "passive_target_deg" in plan:
        reference = passive_reference(
            robot, partition, q0, plan["passive_target_deg"], duration, plan["profile"]
        )
    trajectory = None
    if task in ("track-ee", "track-ee-and-regulate"):
        trajectory = ee_trajectory(robot, plan, q0, duration)

    def passive_rate(t, q):
        theta, rate, _ = reference(t)
        return rate + gain * (theta - q[passive_q])

    def ee_linear_rate(t, q):
        point = trajectory(t)
        return point.velocity + gain * (point.position - _ee_pose(robot, q).translation)

    def task_velocity(t, q):
        if task == "track-ee":
            point = trajectory(t)
            pose = _ee_pose(robot, q)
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


#: Integration tolerances of every scenario simulation.  Momentum drift scales as about
#: 1e4 x the tolerance for this arm (momentum scale ~1e4 SI), so 1e-12 keeps it ~1e-8.
SIM_TOL = 1e-12
#: Output sampling of scenario simulations [samples per second] (the replay's 30 fps).
SAMPLES_PER_S = 30


def _run_pd(robot, partition, q0, duration, reference, kp, kd, form, name, null_damping=0.0):
    active = partition.active_indices
    null_space = None if null_damping == 0.0 else (lambda t, q, v: -null_damping * v[active])
    controller = PassivePD(robot, partition, reference, kp=kp, kd=kd, form=form, null_space=null_space)
    t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
    return simulate_torque(
        robot,
        partition,
        q0,
        np.zeros(robot.nv),
        (0.0, duration),
        controller,
        t_eval=t_eval,
        scenario=name,
        rtol=SIM_TOL,
        atol=SIM_TOL,
    )


def run_scenario(
    scenario: Scenario,
    planner: str = "auto",
    robot_path: str | None = None,
    ee_frame: str | None = None,
    base: dict | None = None,
    ocp_overrides: dict | None = None,
) -> ScenarioRun:
    """Run ``scenario`` with ``planner`` (see :data:`PLANNERS`); no files written.

    ``auto`` resolves by :func:`choose_planner`; ``ocp`` plans with Crocoddyl and executes with
    feedback (:mod:`fsjf.scenarios.ocp_task`); ``exact``/``paper`` are the first-order forms.
    ``robot_path``/``ee_frame``/``base`` choose another arm and base (see :func:`scenario_robot`);
    ``ocp_overrides``: ``knots``, ``integrator``, ``tau_max_Nm`` beating the scenario's ``[ocp]``.
    """
    if planner not in PLANNERS:
        raise InvalidArgumentError("--planner", planner, " or ".join(PLANNERS))
    start_wall = time.perf_counter()
    robot = scenario_robot(scenario, robot_path, ee_frame, base)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    ocp_overrides = dict(ocp_overrides or {})
    if scenario.kind == "plan" and "ee_target_m" in scenario.plan:  # bad input for every planner
        require_within_reach(robot, q0, np.zeros(robot.nv), scenario.duration_s, scenario.plan["ee_target_m"])
    requested, planner_reason = planner, None
    if planner == "auto":
        planner, planner_reason = choose_planner(
            robot, partition, scenario, q0, ocp_overrides.get("tau_max_Nm")
        )
    elif planner == "ocp" and scenario.kind == "pd":
        raise InvalidArgumentError("--planner", planner, "auto, exact or paper for a PD scenario (kind = pd)")
    duration = scenario.duration_s
    passive_q = [robot.q_index(j) for j in partition.passive]
    notes: list[str] = []
    warnings: list[str] = []
    plan = replay = trajectory = None
    summary: dict = {}

    if scenario.kind == "pd":
        targets = np.radians(scenario.pd["passive_target_deg"])
        reference = _constant(targets)
        kp, kd = scenario.pd["kp"], scenario.pd["kd"]
        null_damping = scenario.pd.get("null_space_damping", 0.0)
        physics = _run_pd(
            robot, partition, q0, duration, reference, kp, kd, planner, scenario.name, null_damping
        )
        method = f"second-order PD (eq 82) with {'eq 56 (exact)' if planner == 'exact' else 'eq 49 (paper)'}"
        if null_damping:
            method += f" and eq 78's null-space term zeta = -{null_damping} thetadot_A"
        error = targets - physics.q[:, passive_q]
        closed = np.column_stack(
            [pd_error_closed_form(physics.t, e0, 0.0, kp, kd) for e0 in targets - q0[passive_q]]
        )
        band = math.radians(scenario.pd["settle_band_deg"])
        summary["pd"] = {
            "kp": kp,
            "kd": kd,
            "closed_form_max_deviation_deg": float(np.degrees(np.abs(error - closed).max())),
            "settle_band_deg": scenario.pd["settle_band_deg"],
            "settling_time_s": [settling_time(physics.t, error[:, k], band) for k in range(len(targets))],
            "closed_form_settling_time_s": [
                settling_time(physics.t, closed[:, k], band) for k in range(len(targets))
            ],
        }
        replay_summary = {
            "passive_final_deg": np.degrees(physics.q[-1, passive_q]).tolist(),
            "passive_error_deg": np.degrees(np.abs(error[-1])).tolist(),
            "passive_error_meaning": "|target - physics| at the end",
            "ee_error_m": None,
            "base_attitude_change_deg": attitude_change_deg(physics.q[0], physics.q[-1]),
            "passive_torque_required_max_Nm": float(np.abs(physics.tau[:, partition.passive_indices]).max()),
        }
        passive_target = scenario.pd["passive_target_deg"]
        passive_final = replay_summary["passive_final_deg"]
    elif planner == "ocp":
        rows, task_velocity, reference, trajectory = _build_task(robot, partition, scenario, q0)
        passive_target = scenario.plan.get("passive_target_deg")
        first_order = None
        wants_warm = scenario.ocp.get("warm_start") == "first-order"
        if wants_warm and first_order_coupling(robot, partition, q0, "exact").exists:
            first_order = plan_first_order(
                robot, partition, q0, rows, task_velocity, duration, form="exact",
                steps=scenario.plan["steps"], damping=scenario.plan["damping"],
            )  # fmt: skip
        t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
        ocp_run = run_ocp(
            robot, partition, scenario, q0, overrides=ocp_overrides, first_order=first_order,
            t_eval=t_eval, rtol=SIM_TOL, atol=SIM_TOL,
        )  # fmt: skip
        physics, plan = ocp_run.physics, ocp_run.plan
        notes.extend(ocp_run.notes)
        warnings.extend(ocp_run.warnings)
        status = plan.status
        method = (
            f"optimal control (Crocoddyl {status.solver}, {plan.task.knots} {plan.task.integrator.upper()} knots, "
            f"{'converged' if status.converged else 'NOT converged'} in {status.iterations} iterations, "
            f"{status.wall_s:.2f} s) executed with sampled Riccati feedback on the zero-torque physics"
        )
        summary["ocp"] = ocp_run.summary
        replay_summary = _physics_summary(
            robot, partition, physics, passive_target, scenario.plan.get("ee_target_m")
        )
        summary["ocp"]["passive_final_error_deg"] = replay_summary["passive_error_deg"]
        summary["ocp"]["ee_final_error_m"] = replay_summary["ee_error_m"]
        passive_final = np.degrees(plan.q[-1, passive_q]).tolist()
    else:
        rows, task_velocity, reference, trajectory = _build_task(robot, partition, scenario, q0)
        passive_target = scenario.plan.get("passive_target_deg")
        fallback = None
        if planner == "exact":
            check = first_order_coupling(robot, partition, q0, "exact")
            if not check.exists:
                fallback = check.reason
        if fallback is None:
            try:
                plan = plan_first_order(
                    robot,
                    partition,
                    q0,
                    rows,
                    task_velocity,
                    duration,
                    form=planner,
                    steps=scenario.plan["steps"],
                    damping=scenario.plan["damping"],
                )
            except NoExactFirstOrderRelation as exc:  # lost conservation along the way
                fallback = str(exc)
        if fallback is not None:
            if reference is None:
                raise InvalidArgumentError(
                    f"scenario {scenario.name}",
                    planner,
                    "a task with a passive reference for the second-order fallback",
                )
            kp = scenario.fallback.get("kp", 1.0)
            kd = scenario.fallback.get("kd", 2.0)
            null_damping = scenario.fallback.get("null_space_damping", 0.0)
            notes.append(f"no exact first-order plan: {fallback}")
            notes.append(
                f"switched to second-order control: PD (eq 82, exact) along the same reference, "
                f"K_P = {kp}, K_D = {kd}, eq 78 null-space term zeta = -{null_damping} thetadot_A"
            )
            method = "second-order PD fallback (eq 82, exact)"
            physics = _run_pd(
                robot, partition, q0, duration, reference, kp, kd, "exact", scenario.name, null_damping
            )
            ref = np.array([reference(t)[0] for t in physics.t])
            replay_summary = {
                "passive_final_deg": np.degrees(physics.q[-1, passive_q]).tolist(),
                "passive_error_deg": np.degrees(np.abs(physics.q[:, passive_q] - ref).max(axis=0)).tolist(),
                "passive_error_meaning": "max over time of |physics - reference|",
                "ee_error_m": None,
                "base_attitude_change_deg": attitude_change_deg(physics.q[0], physics.q[-1]),
                "passive_torque_required_max_Nm": float(
                    np.abs(physics.tau[:, partition.passive_indices]).max()
                ),
            }
            passive_final = replay_summary["passive_final_deg"]
        else:
            method = f"first-order plan ({'exact relation' if planner == 'exact' else 'eq 14-16, paper'}) + physics replay"
            warnings.extend(plan.warnings)
            replay = replay_plan(robot, partition, plan, scenario=scenario.name, rtol=SIM_TOL, atol=SIM_TOL)
            physics = replay.result
            replay_summary = replay.summary()
            replay_summary["passive_error_meaning"] = "max over time of |physics - plan|"
            if "ee_linear" not in rows:
                replay_summary["ee_error_m"] = None
            passive_final = np.degrees(plan.q[-1, passive_q]).tolist()

    completed = physics.success and abs(float(physics.t[-1]) - duration) <= 1e-9 * max(1.0, duration)
    if not completed:
        warnings.append(
            f"the simulation stopped at t = {float(physics.t[-1]):.4g} s of {duration:g} s "
            f"({physics.message}): every number in this summary describes the truncated run"
        )
    mon = monitor(robot, physics)
    ee_desired = None
    if trajectory is not None:
        ee_desired = np.array([trajectory(t).position for t in physics.t])
        physics.metadata["ee_desired_path_m"] = ee_desired.tolist()
    summary = {
        "scenario": scenario.name,
        "title": scenario.title,
        "planner": planner,
        "planner_requested": requested,
        "planner_reason": planner_reason,
        "method": method,
        "passive_joints": list(partition.passive),
        "active_joints": list(partition.active),
        "base_mass_kg": robot.base_mass_kg,
        "passive_target_deg": None if passive_target is None else list(passive_target),
        "passive_final_deg": passive_final,
        "replay": replay_summary,
        "momentum_drift": mon["momentum_drift"],
        "peak_active_torque_Nm": float(np.abs(physics.tau[:, partition.active_indices]).max()),
        "wall_s": float(physics.wall_s),
        "total_wall_s": time.perf_counter() - start_wall,
        "completed": bool(completed),
        "t_end_s": float(physics.t[-1]),
        "status": int(physics.status),
        "message": physics.message,
        "notes": notes,
        "warnings": warnings,
        **summary,
    }
    if trajectory is not None:
        summary["ee_final_m"] = ee_positions(robot, physics.q[-1:])[0].tolist()
        summary["ee_target_m"] = list(scenario.plan["ee_target_m"])
    return ScenarioRun(
        scenario, planner, robot, partition, physics, plan, replay, reference, ee_desired, summary
    )


def _physics_summary(robot: Robot, partition: Partition, physics, passive_target_deg, ee_target_m) -> dict:
    """Final passive angles and errors [deg], ee error [m], base rotation [deg] of a physics run."""
    passive_q = [robot.q_index(j) for j in partition.passive]
    final_deg = np.degrees(physics.q[-1, passive_q])
    error = (
        None if passive_target_deg is None else np.abs(final_deg - np.asarray(passive_target_deg)).tolist()
    )
    ee_error = None
    if ee_target_m is not None:
        ee_error = float(np.linalg.norm(ee_positions(robot, physics.q[-1:])[0] - np.asarray(ee_target_m)))
    return {
        "passive_final_deg": final_deg.tolist(),
        "passive_error_deg": error,
        "passive_error_meaning": "|target - physics| at the end",
        "ee_error_m": ee_error,
        "base_attitude_change_deg": attitude_change_deg(physics.q[0], physics.q[-1]),
        "passive_torque_required_max_Nm": float(np.abs(physics.tau[:, partition.passive_indices]).max()),
    }


def _constant(targets):
    zero = np.zeros_like(targets)
    return lambda t: (targets, zero, zero)
