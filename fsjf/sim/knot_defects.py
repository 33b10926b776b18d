"""How far an optimal-control plan's knots are from fsjf's physics, one interval at a time.

Crocoddyl integrates each knot interval with one RK4 (or Euler) step.  Where the plan
moves fast for its knot interval (a joint spun like a reaction wheel, measured at 444
deg/s on regulate-fixed-attitude with joint 3 passive at 0.8 s knots), that step is no
longer the zero-torque dynamics, and the plan asks for a motion the arm does not make.

For each interval k, :func:`knot_defects` starts the physics (:func:`fsjf.sim.sampled.
simulate_sampled`: ``pin.aba``, DOP853) at the planned state ``xs[k]``, holds the plan's
feed-forward torque ``us[k]`` over ``[t_k, t_k+1]``, and compares the end with the planned
``xs[k+1]`` in the tangent space (``xs[k+1] (+) d = x_physics``).  The defect of a joint is
``|d|`` on its angle [rad] and its rate [rad/s]; of the base, ``|d|`` on its position [m]
and its attitude [rad] (the base's LOCAL tangent rows).

**The plan's own momentum.**  With no external force the physics conserves the total
momentum, so the system CoM moves on the line ``c0 + P0 t / M`` (from rest it does not
move).  One RK4 step per knot does not conserve it: the base rows of its defects add up
over the knots even where the joints' are small, and the plan then moves its CoM where the
physics cannot follow.  Measured on track-ee-and-regulate with joint 2 passive at 50
knots, a CSQP plan meeting every constraint: joint defects 0.011 deg at most, base defects
0.154 deg per interval, and the plan's CoM 26 cm off its line (linear momentum up to 3.2
kg m/s, from 0); the physics, with the CoM fixed, ended 30 cm off the ee line.  The same
task at 200 knots: 0.2 mm.  So :class:`KnotDefects` also records, at every knot, the plan's
CoM off that line [m] and the change of its momentum (linear [kg m/s], angular about the
inertial origin [kg m^2/s]), and a plan whose CoM leaves the line by more than
:data:`COM_DRIFT_WARN_M` is coarse as well.

A defect is a property of the plan alone: whatever follows the plan (the Riccati feedback
of an OCP run, task-pd tracking it as a reference) has to absorb it at every knot.
Measured (SSRMS, 40 s, the atlas's cells, before the refinement of
:mod:`fsjf.scenarios.planners.ocp_task`): 5e-5 to 0.04 deg where the execution met its
targets; 0.28-23 deg on regulate-fixed-attitude with joints 2, 3 and 4 passive and on
track-ee-and-regulate with joints 2, 5 and 6, whose executions left their plans by more
than 90 deg (on regulate-fixed-attitude joint 7 spun at 444-480 deg/s).  A small defect
did not promise a stable execution: track-ee-and-regulate with joint 3 had 0.026 deg and
its execution still left its unconverged plan.  An interval whose physics run stops early
(a failed integration), or whose planned state or torque is not finite, is listed in
``incomplete`` (the defect of a non-finite interval is not computed, and counts as coarse).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import momentum_world
from fsjf.motion.ocp import OcpPlan
from fsjf.robot.model import Robot
from fsjf.sim.sampled import simulate_sampled

#: A largest joint-angle defect above this [deg] is reported as a warning: more than the
#: finest tolerance the shipped scenarios set on an angle (0.1 deg).
KNOT_DEFECT_WARN_DEG = 0.1
#: A plan whose CoM leaves the line the physics keeps it on by more than this [m] is coarse:
#: the finest tolerance the shipped scenarios set on a length (1 cm).
COM_DRIFT_WARN_M = 0.01
#: How :meth:`KnotDefects.warning` begins.
KNOT_DEFECT_WARNING_START = "the OCP's knots are coarse for its motion"


@dataclass(frozen=True)
class KnotDefects:
    """Per-interval defects of a plan (module docstring).

    Attributes:
        angle_rad: (K, n) |angle defect| [rad] of each chain joint (``joints`` order) per interval.
        rate_rad_s: (K, n) |rate defect| [rad/s], same layout.
        joints: the chain joint numbers of the columns.
        knot_times_s: (K + 1,) the plan's knot times [s].
        incomplete: the intervals whose physics run did not reach the next knot.
        base_position_m: (K,) |base position defect| [m] per interval (base LOCAL rows).
        base_attitude_rad: (K,) |base attitude defect| [rad] per interval.
        com_drift_m: (K + 1,) the plan's CoM off the line ``c0 + P0 t / M`` at each knot [m]
            (NaN at a non-finite knot).
        momentum_change: (K + 1, 2) ``|P_k - P_0|`` [kg m/s] and ``|L_k - L_0|`` [kg m^2/s]
            (about the inertial origin) of the plan at each knot.
    """

    angle_rad: np.ndarray
    rate_rad_s: np.ndarray
    joints: tuple[int, ...]
    knot_times_s: np.ndarray
    incomplete: tuple[int, ...] = ()
    base_position_m: np.ndarray | None = None
    base_attitude_rad: np.ndarray | None = None
    com_drift_m: np.ndarray | None = None
    momentum_change: np.ndarray | None = None

    @property
    def max_angle_deg(self) -> float:
        """The largest joint-angle defect over every interval and joint [deg]."""
        return math.degrees(float(self.angle_rad.max())) if self.angle_rad.size else 0.0

    @property
    def max_com_drift_m(self) -> float:
        """The plan's largest CoM departure from its momentum line [m] (0 when not recorded)."""
        return _largest(self.com_drift_m)  # a non-finite knot has none: the finite knots' largest

    @property
    def coarse(self) -> bool:
        """The plan is coarse for its motion: :attr:`max_angle_deg` above
        :data:`KNOT_DEFECT_WARN_DEG`, its CoM off its line by more than
        :data:`COM_DRIFT_WARN_M`, or an interval :attr:`incomplete`."""
        return (
            self.max_angle_deg > KNOT_DEFECT_WARN_DEG
            or self.max_com_drift_m > COM_DRIFT_WARN_M
            or bool(self.incomplete)
        )

    @property
    def worst(self) -> tuple[int, int]:
        """``(interval k, joint number)`` of :attr:`max_angle_deg`."""
        k, col = np.unravel_index(int(np.argmax(self.angle_rad)), self.angle_rad.shape)
        return int(k), self.joints[int(col)]

    def as_dict(self) -> dict:
        """JSON-ready: the largest angle [deg] and rate [rad/s] defects, where, and :attr:`coarse`."""
        k, joint = self.worst
        return {
            "max_angle_deg": self.max_angle_deg,
            "coarse": self.coarse,
            "max_rate_rad_s": float(self.rate_rad_s.max()) if self.rate_rad_s.size else 0.0,
            "worst_interval": k,
            "worst_interval_s": [float(self.knot_times_s[k]), float(self.knot_times_s[k + 1])],
            "worst_joint": joint,
            "incomplete_intervals": list(self.incomplete),
            "max_base_position_m": _largest(self.base_position_m),
            "max_base_attitude_deg": math.degrees(_largest(self.base_attitude_rad)),
            "max_com_drift_m": self.max_com_drift_m,
            "max_linear_momentum_change": _largest(
                None if self.momentum_change is None else self.momentum_change[:, 0]
            ),
            "max_angular_momentum_change": _largest(
                None if self.momentum_change is None else self.momentum_change[:, 1]
            ),
            "meaning": "|physics - plan| at knot k+1, starting the physics at knot k with us[k] held; "
            "the plan's CoM off the line c0 + P0 t / M the physics keeps it on, and its momentum change",
        }

    def warning(self) -> str | None:
        """A one-line warning when the plan is :attr:`coarse`, else ``None``."""
        if not self.coarse:
            return None
        k, joint = self.worst
        causes = []  # only the criteria that fired
        if self.max_angle_deg > KNOT_DEFECT_WARN_DEG:
            causes.append(
                f"over interval {k} ([{self.knot_times_s[k]:.4g}, {self.knot_times_s[k + 1]:.4g}] s) the physics "
                f"ends {self.max_angle_deg:.3g} deg from the planned angle of joint {joint} (more than "
                f"{KNOT_DEFECT_WARN_DEG:g} deg is coarse)"
            )
        if self.max_com_drift_m > COM_DRIFT_WARN_M:
            causes.append(
                f"the plan moves the system CoM {100.0 * self.max_com_drift_m:.3g} cm off the line the physics "
                f"keeps it on (its momentum is not conserved between its knots; more than "
                f"{100.0 * COM_DRIFT_WARN_M:g} cm is coarse)"
            )
        if self.incomplete:
            causes.append(f"intervals {list(self.incomplete)} could not be run on the physics")
        return (
            f"{KNOT_DEFECT_WARNING_START}: {'; '.join(causes)}; whatever follows the plan must absorb that at "
            "every knot (more knots, or a velocity bound, make the plan closer to the physics)"
        )


def knot_defects(
    robot: Robot, partition: Partition, plan: OcpPlan, *, rtol: float = 1e-10, atol: float = 1e-10
) -> KnotDefects:
    """The :class:`KnotDefects` of ``plan`` (module docstring): K one-interval physics runs
    from the planned states with the planned feed-forward torques held."""
    joints = tuple(robot.joint_numbers)
    cols = np.array([robot.v_index(j) for j in joints])
    nv = robot.nv
    knots = len(plan.us)
    angle, rate = np.zeros((knots, len(joints))), np.zeros((knots, len(joints)))
    base_position, base_attitude = np.zeros(knots), np.zeros(knots)
    com_drift, momentum_change = _momentum_consistency(robot, plan)
    incomplete = []
    for k in range(knots):
        span = plan.t[k : k + 2]
        if not (
            np.isfinite(plan.xs[k]).all()
            and np.isfinite(plan.xs[k + 1]).all()
            and np.isfinite(plan.us[k]).all()
        ):
            incomplete.append(k)  # an unconverged solve's iterate: nothing to run
            continue
        run = simulate_sampled(
            robot, partition, plan.q[k], plan.v[k], span, lambda _i, _q, _v, u=plan.us[k]: u,
            rtol=rtol, atol=atol, t_eval=span,
        )  # fmt: skip
        if run.status != 0:
            incomplete.append(k)
        gap = plan.state.diff(plan.xs[k + 1], np.concatenate([run.q[-1], run.v[-1]]))
        angle[k], rate[k] = np.abs(gap[cols]), np.abs(gap[nv + cols])
        base_position[k], base_attitude[k] = np.linalg.norm(gap[:3]), np.linalg.norm(gap[3:6])
    return KnotDefects(
        angle, rate, joints, np.asarray(plan.t, float).copy(), tuple(incomplete),
        base_position, base_attitude, com_drift, momentum_change,
    )  # fmt: skip


def _largest(values) -> float:
    return (
        0.0 if values is None or not np.size(values) or np.isnan(values).all() else float(np.nanmax(values))
    )


def _momentum_consistency(robot: Robot, plan: OcpPlan) -> tuple[np.ndarray, np.ndarray]:
    """``(com_drift_m (K + 1,), momentum_change (K + 1, 2))`` of the plan's knots (the
    :class:`KnotDefects` attributes), NaN at a non-finite knot."""
    model, data = robot.model, robot.data
    mass = robot.total_mass_kg()
    drift = np.full(len(plan.t), np.nan)
    change = np.full((len(plan.t), 2), np.nan)
    if not np.isfinite(plan.xs[0]).all():
        return drift, change
    start = momentum_world(robot, plan.q[0], plan.v[0])
    com0 = pin.centerOfMass(model, data, plan.q[0]).copy()
    for k, t in enumerate(plan.t):
        if not np.isfinite(plan.xs[k]).all():
            continue
        h = momentum_world(robot, plan.q[k], plan.v[k])
        line = com0 + start[:3] * (float(t) - float(plan.t[0])) / mass
        drift[k] = np.linalg.norm(pin.centerOfMass(model, data, plan.q[k]) - line)
        change[k] = np.linalg.norm(h[:3] - start[:3]), np.linalg.norm(h[3:] - start[3:])
    return drift, change


__all__ = [
    "COM_DRIFT_WARN_M",
    "KNOT_DEFECT_WARNING_START",
    "KNOT_DEFECT_WARN_DEG",
    "KnotDefects",
    "knot_defects",
]
