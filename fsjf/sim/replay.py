"""Physics replay of a first-order plan: the zero-torque dynamics judge every plan.

The planned active motion theta_A(t) drives the motion-driven simulator
(:func:`fsjf.sim.simulate.simulate_motion`), in which the base and the passive joints move as
tau_b = 0 and tau_P = 0 make them (eq 56).  The report says how far the passive joints,
the end-effector and the base end up from the plan, and which passive torque the plan
would have needed (inverse dynamics of the planned motion, ``pin.rnea``).

The active motion is rebuilt from the plan's samples: a quintic spline through the planned
active rates (C4), its antiderivative for the angles (anchored at the plan's initial
angles) and its derivative for the accelerations.  The same spline differentiates the
plan's v to get the planned accelerations for the inverse dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline, PPoly, make_interp_spline

from fsjf.coupling.partition import Partition
from fsjf.motion.first_order_planner import Plan
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, rotation_angle_rad
from fsjf.sim.simulate import SimulationResult, simulate_motion


@dataclass(frozen=True)
class ReplayReport:
    """How a plan fares under the true zero-torque physics.

    Attributes:
        result: the motion-driven simulation, sampled at the plan's times.
        passive_final: (p,) passive joint values at the end of the replay [rad | m].
        passive_error: (p,) max over time of |replay - plan| per passive joint [rad | m]
            (a prismatic joint's in m).
        ee_error_m: max over time of the ``ee`` position distance replay - plan [m].
        base_attitude_change_deg: rotation angle of the base from start to end of the
            replay [deg].
        plan_base_attitude_change_deg: the same for the plan [deg].
        passive_torque_required_max_Nm: max |tau_P| the planned motion needs (rnea) [N m]
            (zero for a plan the free-swinging joints can follow).
        passive_torque_required_Nm: (N, p) that torque along the plan [N m].
    """

    result: SimulationResult
    passive_final: np.ndarray
    passive_error: np.ndarray
    ee_error_m: float
    base_attitude_change_deg: float
    plan_base_attitude_change_deg: float
    passive_torque_required_max_Nm: float
    passive_torque_required_Nm: np.ndarray


def attitude_change_deg(q_start, q_end) -> float:
    """Rotation angle [deg] between the base attitudes of two configurations."""
    return math.degrees(rotation_angle_rad(base_rotation(q_start), base_rotation(q_end)))


def ee_positions(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """(N, 3) ``ee`` origin positions [m], inertial frame, for configurations (N, nq)."""
    out = np.empty((len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out[k] = robot.data.oMf[robot.ee_frame_id].translation
    return out


def planned_torques(robot: Robot, plan: Plan) -> np.ndarray:
    """(N, nv) generalized forces the planned motion needs (``pin.rnea``), Pinocchio layout."""
    accel = CubicSpline(plan.t, plan.v, axis=0).derivative()(plan.t)
    return np.array(
        [pin.rnea(robot.model, robot.data, q, v, a) for q, v, a in zip(plan.q, plan.v, accel, strict=True)]
    )


def _active_motion_spline(t: np.ndarray, rates: np.ndarray) -> PPoly:
    """One piecewise polynomial giving [angle - angle(t0), rate, acceleration] (3a,) at t.

    A quintic interpolating spline through the rates (C4: the integrator meets no
    discontinuity below the 5th derivative of the rates at the knots, which keeps the
    replay's momentum drift small), its antiderivative and its derivative, stacked
    (lower-degree coefficients padded with zeros) so that one evaluation gives all three.
    """
    columns = [PPoly.from_spline(make_interp_spline(t, rates[:, k], k=5)) for k in range(rates.shape[1])]
    rate = PPoly(np.stack([c.c for c in columns], axis=-1), columns[0].x)
    parts = [rate.antiderivative(), rate, rate.derivative()]
    order = max(p.c.shape[0] for p in parts)
    coeffs = [np.concatenate([np.zeros((order - p.c.shape[0], *p.c.shape[1:])), p.c]) for p in parts]
    return PPoly(np.concatenate(coeffs, axis=-1), rate.x)


def replay_plan(
    robot: Robot,
    partition: Partition,
    plan: Plan,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    scenario: str | None = None,
    max_wall_s: float | None = None,
    progress=None,
) -> ReplayReport:
    """Replay ``plan``'s active motion through the zero-torque dynamics (see the module docstring).

    ``max_wall_s`` [s] and ``progress(t)`` are :func:`fsjf.sim.simulate.simulate_motion`'s.
    """
    partition.check_robot(robot)
    active_q = [robot.q_index(j) for j in partition.active]
    passive_q = [robot.q_index(j) for j in partition.passive]
    motion = _active_motion_spline(plan.t, plan.active_rates)
    theta0 = plan.q[0, active_q]
    n_act = len(active_q)

    def theta_active(t: float):
        out = motion(t)
        return theta0 + out[:n_act], out[n_act : 2 * n_act], out[2 * n_act :]

    result = simulate_motion(
        robot,
        partition,
        plan.q[0],
        plan.v[0],
        (float(plan.t[0]), float(plan.t[-1])),
        theta_active,
        rtol=rtol,
        atol=atol,
        t_eval=plan.t,
        scenario=scenario,
        max_wall_s=max_wall_s,
        progress=progress,
    )
    planned_q = plan.q[: len(result.t)]  # the samples the replay reached (all, unless stopped early)
    passive_error = np.abs(result.q[:, passive_q] - planned_q[:, passive_q]).max(axis=0)
    ee_error = float(
        np.linalg.norm(ee_positions(robot, result.q) - ee_positions(robot, planned_q), axis=1).max()
    )
    tau_needed = planned_torques(robot, plan)[:, partition.passive_indices]
    return ReplayReport(
        result=result,
        passive_final=result.q[-1, passive_q].copy(),
        passive_error=passive_error,
        ee_error_m=ee_error,
        base_attitude_change_deg=attitude_change_deg(result.q[0], result.q[-1]),
        plan_base_attitude_change_deg=attitude_change_deg(plan.q[0], plan.q[-1]),
        passive_torque_required_max_Nm=float(np.abs(tau_needed).max()),
        passive_torque_required_Nm=tau_needed,
    )
