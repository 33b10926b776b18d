"""The Crocoddyl shooting problem of an :class:`~fsjf.motion.ocp.OcpTask`: knots, costs, bounds.

Each of the K intervals is a ``DifferentialActionModelFreeFwdDynamics`` (``pin.aba`` with
the selection actuation of :mod:`fsjf.motion.ocp_actuation`, so ``tau_b = tau_P = 0``)
integrated over ``dt = T / K`` by RK4 (``IntegratedActionModelRK``, default) or Euler
(``IntegratedActionModelEuler``: its knots do not conserve momentum, and the optimizer
exploits that); the terminal model has ``dt = 0``.  Running costs are multiplied by ``dt``
inside the integrators, so running weights are per second.

Costs (weights in :class:`~fsjf.motion.ocp.OcpWeights`):

- running: control regularization ``|u|^2``; velocity regularization ``|v|^2``; the ee
  origin on its reference at ``t_k = k dt`` (``ResidualModelFrameTranslation``, inertial)
  and, where given, the ee orientation on its reference (``ResidualModelFrameRotation``:
  ``log3(R_ref^T R_ee)``);
  the base attitude held at its initial value (``ResidualModelFrameRotation`` on the base
  frame); joint position / velocity barriers (``ActivationModelQuadraticBarrier`` on the
  tangent residual ``x (-) 0``);
- terminal: the ee at its target (and its orientation, where given); passive angles at their targets and, with ``rest_at_end``,
  every velocity (base twist too) at zero, as one weighted state residual.

Tangent-space residuals (``2 nv`` entries ``[dq (nv), dv (nv)]``): joint k's angle is
entry ``robot.v_index(k)`` (= 5 + k with every joint in the model), its rate entry
``nv + robot.v_index(k)``.

Torque bounds ``u_lb``/``u_ub`` are written on EVERY running model: Crocoddyl's default is
``effortLimit.tail(nu)``, the wrong rows when a passive joint sits mid-chain.
"""

from __future__ import annotations

import crocoddyl
import numpy as np
import pinocchio as pin

from fsjf.motion.ocp_actuation import SelectionActuation
from fsjf.robot.model import Robot

#: Finite stand-in for "no bound" in barrier bounds (ActivationBounds does arithmetic on them).
NO_BOUND = 1e9
#: How far inside each finite joint limit the soft barrier starts [rad] (1 deg).
LIMIT_MARGIN_RAD = float(np.radians(1.0))


def base_frame_id(robot: Robot) -> int:
    """Id of the body frame attached to the free-flyer joint (the base)."""
    for fid, frame in enumerate(robot.model.frames):
        if frame.parentJoint == 1 and frame.type == pin.FrameType.BODY:
            return fid
    return robot.model.getFrameId(robot.model.names[1])


def _residual_cost(state, residual, weights=None):
    if weights is None:
        return crocoddyl.CostModelResidual(state, residual)
    return crocoddyl.CostModelResidual(state, crocoddyl.ActivationModelWeightedQuad(weights), residual)


def barrier_bounds(robot: Robot, task) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lb, ub)`` (2 nv,) of the joint barrier in the state residual's tangent space, or ``None``.

    Angles [rad]: every joint within ``+-task.position_bound_rad``; with
    ``task.use_robot_limits``, also within the robot's own position limits, each finite
    limit moved :data:`LIMIT_MARGIN_RAD` inside (the barrier is a soft cost).  Rates
    [rad/s]: within ``+-task.velocity_bound_rad_s``.  Base rows are unbounded.
    """
    if task.position_bound_rad is None and task.velocity_bound_rad_s is None:
        return None
    nv = robot.nv
    lb, ub = np.full(2 * nv, -NO_BOUND), np.full(2 * nv, NO_BOUND)
    for k, joint in enumerate(robot.joint_numbers):
        i = robot.v_index(joint)
        if task.position_bound_rad is not None:
            lo, hi = -task.position_bound_rad, task.position_bound_rad
            if task.use_robot_limits:
                lower, upper = float(robot.limits.lower_rad[k]), float(robot.limits.upper_rad[k])
                margin = min(LIMIT_MARGIN_RAD, (upper - lower) / 4.0)
                lo, hi = max(lo, lower + margin), min(hi, upper - margin)
            lb[i], ub[i] = lo, hi
        if task.velocity_bound_rad_s is not None:
            lb[nv + i], ub[nv + i] = -task.velocity_bound_rad_s, task.velocity_bound_rad_s
    return lb, ub


def _barrier_cost(state, nu, task, robot: Robot):
    """Quadratic barrier on the joint angles and rates (``None`` without bounds)."""
    bounds = barrier_bounds(robot, task)
    if bounds is None:
        return None
    activation = crocoddyl.ActivationModelQuadraticBarrier(crocoddyl.ActivationBounds(*bounds))
    return crocoddyl.CostModelResidual(
        state, activation, crocoddyl.ResidualModelState(state, state.zero(), nu)
    )


def build_problem(
    robot: Robot, partition, x0: np.ndarray, task, tau_lb: np.ndarray, tau_ub: np.ndarray, constraints=None
):
    """``(problem, state)``: a ``crocoddyl.ShootingProblem`` from ``x0`` (nx,) for ``task``.

    ``tau_lb``/``tau_ub`` (a,) [N m] are set on every running model.  ``task`` is a
    validated :class:`~fsjf.motion.ocp.OcpTask`; its passive targets must be passive joints
    of ``partition`` (checked by the caller).

    ``constraints``: ``None`` (FDDP / BoxFDDP problems), or ``(state, nu, k) ->
    crocoddyl.ConstraintModelManager | None`` called for every knot ``k = 0..K`` (``K``: the
    terminal knot), whose manager is handed to that knot's differential model (hard
    constraints for mim-solvers' CSQP, :mod:`fsjf.motion.ocp_constraints`).
    """
    model = robot.model
    state = crocoddyl.StateMultibody(model)
    actuation = SelectionActuation(state, partition.active_indices)
    nu, nv, nq = actuation.nu, state.nv, model.nq
    w, dt, knots = task.weights, task.knot_interval_s, task.knots

    def integrated(diff, step):
        if task.integrator == "rk4":
            return crocoddyl.IntegratedActionModelRK(diff, crocoddyl.RKType.four, step)
        return crocoddyl.IntegratedActionModelEuler(diff, step)

    u_cost = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, nu))
    v_weights = np.concatenate([np.zeros(nv), np.ones(nv)])
    v_cost = _residual_cost(state, crocoddyl.ResidualModelState(state, state.zero(), nu), v_weights)
    barrier = _barrier_cost(state, nu, task, robot)
    base_cost = None
    if task.hold_base_attitude:
        rot0 = pin.Quaternion(x0[3:7]).normalized().toRotationMatrix()
        base_cost = _residual_cost(
            state, crocoddyl.ResidualModelFrameRotation(state, base_frame_id(robot), rot0, nu)
        )
    ee_refs = task.ee_references()  # (K, 3) at t_k, or None
    ee_rotations = task.ee_rotation_references()  # (K, 3, 3) at t_k, or None

    def dynamics(k, costs):
        manager = None if constraints is None else constraints(state, nu, k)
        if manager is None:
            return crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs)
        return crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs, manager)

    running = []
    for k in range(knots):
        costs = crocoddyl.CostModelSum(state, nu)
        costs.addCost("control", u_cost, w.control)
        if w.velocity > 0.0:
            costs.addCost("velocity", v_cost, w.velocity)
        if barrier is not None:
            costs.addCost("limits", barrier, w.limits)
        if base_cost is not None:
            costs.addCost("base_attitude", base_cost, w.base_attitude)
        if ee_refs is not None and w.ee_path > 0.0:
            res = crocoddyl.ResidualModelFrameTranslation(state, robot.ee_frame_id, ee_refs[k], nu)
            costs.addCost("ee_path", _residual_cost(state, res), w.ee_path)
        if ee_rotations is not None and w.ee_orientation_path > 0.0:
            res = crocoddyl.ResidualModelFrameRotation(state, robot.ee_frame_id, ee_rotations[k], nu)
            costs.addCost("ee_orientation_path", _residual_cost(state, res), w.ee_orientation_path)
        iam = integrated(dynamics(k, costs), dt)
        iam.u_lb = np.array(tau_lb, float)
        iam.u_ub = np.array(tau_ub, float)
        running.append(iam)

    terminal = crocoddyl.CostModelSum(state, nu)
    goal = x0.copy()
    goal[nq:] = 0.0
    goal_w = np.zeros(2 * nv)
    for joint, angle in task.passive_targets_rad.items():
        goal[robot.q_index(joint)] = angle
        goal_w[robot.v_index(joint)] = w.passive_final
    if task.rest_at_end:
        goal_w[nv:] = w.rest_final
    if goal_w.any():
        terminal.addCost(
            "goal", _residual_cost(state, crocoddyl.ResidualModelState(state, goal, nu), goal_w), 1.0
        )
    if task.ee_target_m is not None:
        res = crocoddyl.ResidualModelFrameTranslation(
            state, robot.ee_frame_id, np.asarray(task.ee_target_m), nu
        )
        terminal.addCost("ee_final", _residual_cost(state, res), w.ee_final)
    if task.ee_target_rotation is not None:
        res = crocoddyl.ResidualModelFrameRotation(
            state, robot.ee_frame_id, np.asarray(task.ee_target_rotation), nu
        )
        terminal.addCost("ee_orientation_final", _residual_cost(state, res), w.ee_orientation_final)
    end = integrated(dynamics(knots, terminal), 0.0)
    return crocoddyl.ShootingProblem(x0, running, end), state


__all__ = ["NO_BOUND", "base_frame_id", "build_problem"]
