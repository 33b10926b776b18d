"""Hard constraints of an optimal-control plan (Crocoddyl constraint models, solved by CSQP).

:class:`HardConstraints` says what must hold; :func:`constraint_builder` turns it into one
``crocoddyl.ConstraintModelManager`` per knot of the problem of
:func:`fsjf.motion.ocp_costs.build_problem`; :func:`plan_violations` checks a plan against
it by a second route (Pinocchio forward kinematics on the plan's states, not the solver's
residuals).

At every knot ``k = 1..K`` (on ``x_k``; the running knots ``0..K-1`` also bound the torques
``u_k``; knot 0's state is the given start, so a constraint on it alone would decide
nothing; mim-solvers' own examples leave it out too):

- **joint range**: every joint angle inside ``[lower + margin, upper - margin]``: the
  range (default the paper's [-180, 180] deg, intersected with the robot's own limits)
  moved ``position_margin_rad`` (default 0.1 deg) inside.  The margin is there because an
  active joint that a constraint holds lands *exactly* on its bound, and the knots are
  exact only to the integrator's accuracy: without it, joint 6 reached 180.0001 deg
  under the physics (issue 23);
- **joint rates**: every joint rate within ``+-velocity_bound_rad_s``;
- **torques** (running knots): the active torques within the task's bounds
  ``[tau_lb, tau_ub]`` where they are finite (effort limits or ``tau_max_Nm``);
- **ee path tube** (with ``ee_path_tolerance_m`` and a task ``ee_path``): the ee origin
  inside the axis-aligned box of half-width :data:`EE_BOX_FRACTION` x tolerance around the
  reference point of that knot's time (inertial frame).  A box of +-tol per axis admits
  ``sqrt(3) tol`` in Euclidean norm at its corners (and the physics did reach 1.73 cm for a
  1 cm tube); the box inscribed in the ball of radius tol has half-width ``tol / sqrt(3) =
  0.577 tol``; 0.55 leaves about 5 % of the tolerance for the drift of the executed ee
  between the knots (measured: 0.954 cm for a 1 cm tube);
- **base attitude band** (with ``base_attitude_tolerance_rad`` and a task that holds the
  base attitude): ``log3(R_0(0)^T R_0)`` within +-:data:`EE_BOX_FRACTION` x tolerance per
  axis (the same inscribed-box argument).

At the terminal knot only:

- **passive targets**: each passive angle within +-:data:`TERMINAL_FRACTION` x
  ``passive_tolerance_rad`` of its target (half the tolerance, so that the execution's drift
  from the plan has the other half: 0.05 deg for a 0.1 deg target);
- **ee target** (with ``ee_final_tolerance_m``): the ee inside the inscribed box
  (:data:`EE_BOX_FRACTION`) of that tolerance around ``task.ee_target_m``;
- **rest** (with ``rest``): every joint rate within +-``rest_tolerance_rad_s`` (default
  1e-3 rad/s, 0.057 deg/s).  Not an equality (``0 <= qdot <= 0``; mim-solvers takes
  equalities only as equal bounds, and refuses Crocoddyl's equality API), because rest rows
  are (nearly) linearly dependent on the dynamics: momentum conservation ties the base twist
  to the joint rates, and a momentum-conserving passive joint's rate (joint 1) is fixed by
  the others' at zero momentum.  Measured on track-ee-and-regulate (50 knots): with every
  velocity as an equality the multipliers grew to 3e4 and CSQP's KKT residual stalled at
  6e-2 (on the base rows); with the joint rates as equalities, at 1.5e-2 (on joint 1's
  row); with a 1e-4 rad/s box, 1.5e-3 after 40 iterations; with 1e-3 rad/s it converges
  (17 iterations, KKT 6.4e-4).  The task's soft rest cost does the rest of the work.  The
  base twist is never constrained.

Terminal targets as soft costs are not enough: at 1e4 joint 1 ended at -0.60 deg (issue 23).

Residual rows: the joint range, rates and rest are one ``ConstraintModelResidual`` on
``ResidualModelState(x (-) 0)`` (2 nv rows ``[dq, dv]``; unbounded rows are +-inf, which
CSQP treats as inactive).  Units: SI, angles [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import crocoddyl
import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp_costs import base_frame_id
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

#: Half-width of the ee (and base attitude) box as a fraction of the tolerance (module docstring).
EE_BOX_FRACTION = 0.55
#: Terminal passive bound as a fraction of the passive tolerance (module docstring).
TERMINAL_FRACTION = 0.5
#: Default margin inside the joint range [rad] (0.1 deg).
DEFAULT_POSITION_MARGIN_RAD = math.radians(0.1)
#: Default bound on every joint rate at the end [rad/s] (module docstring: rest).
DEFAULT_REST_TOLERANCE_RAD_S = 1e-3
#: Torque bounds at or above this [N m] are "none" (fsjf.motion.ocp caps infinite effort at 1e12).
NO_TORQUE_BOUND_NM = 1e11


def _optional_positive(name: str, value) -> float | None:
    if value is None:
        return None
    x = float(as_finite_array(name, value, ()))
    if not x > 0.0:
        raise InvalidArgumentError(name, value, "a finite number > 0, or None for no constraint")
    return x


@dataclass(frozen=True)
class HardConstraints:
    """What CSQP must meet (module docstring); validated at construction.

    Attributes:
        position_lower_rad, position_upper_rad: the joint range [rad], the same for every
            joint (default the paper's [-pi, pi]); lower < upper.
        use_robot_limits: also keep each joint inside the robot's own position limits.
        position_margin_rad: how far inside the range the constraint sits [rad] (>= 0,
            default 0.1 deg; less than half the range).
        velocity_bound_rad_s: bound on every |joint rate| [rad/s], or ``None``.
        ee_path_tolerance_m: the ee path tolerance [m] (the tube: a box about the reference
            point, axes of the inertial frame), or ``None``.
        ee_final_tolerance_m: the terminal ee tolerance [m], or ``None``.
        passive_tolerance_rad: the terminal passive tolerance [rad], or ``None``.
        base_attitude_tolerance_rad: the base attitude band [rad], or ``None``.
        rest: every joint rate within +-``rest_tolerance_rad_s`` [rad/s] (> 0) at the end.
        ee_box_fraction: box half-width / tolerance (default :data:`EE_BOX_FRACTION`), in (0, 1].
        terminal_fraction: terminal passive bound / tolerance (default
            :data:`TERMINAL_FRACTION`), in (0, 1].
    """

    position_lower_rad: float = -math.pi
    position_upper_rad: float = math.pi
    use_robot_limits: bool = True
    position_margin_rad: float = DEFAULT_POSITION_MARGIN_RAD
    velocity_bound_rad_s: float | None = None
    ee_path_tolerance_m: float | None = None
    ee_final_tolerance_m: float | None = None
    passive_tolerance_rad: float | None = None
    base_attitude_tolerance_rad: float | None = None
    rest: bool = True
    rest_tolerance_rad_s: float = DEFAULT_REST_TOLERANCE_RAD_S
    ee_box_fraction: float = EE_BOX_FRACTION
    terminal_fraction: float = TERMINAL_FRACTION

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        lower = float(as_finite_array("position_lower_rad", self.position_lower_rad, ()))
        upper = float(as_finite_array("position_upper_rad", self.position_upper_rad, ()))
        if not lower < upper:
            raise InvalidArgumentError(
                "position_lower_rad", lower, f"a lower bound below position_upper_rad={upper!r}"
            )
        margin = float(as_finite_array("position_margin_rad", self.position_margin_rad, ()))
        if not 0.0 <= margin < (upper - lower) / 2.0:
            raise InvalidArgumentError(
                "position_margin_rad",
                margin,
                f"a margin in [0, {(upper - lower) / 2.0:g}) rad (half the range)",
            )
        set_(self, "position_lower_rad", lower)
        set_(self, "position_upper_rad", upper)
        set_(self, "position_margin_rad", margin)
        for name in (
            "velocity_bound_rad_s",
            "ee_path_tolerance_m",
            "ee_final_tolerance_m",
            "passive_tolerance_rad",
            "base_attitude_tolerance_rad",
        ):
            set_(self, name, _optional_positive(name, getattr(self, name)))
        rest_tol = float(as_finite_array("rest_tolerance_rad_s", self.rest_tolerance_rad_s, ()))
        if not rest_tol > 0.0:
            raise InvalidArgumentError("rest_tolerance_rad_s", rest_tol, "a rate > 0 rad/s")
        set_(self, "rest_tolerance_rad_s", rest_tol)
        for name in ("ee_box_fraction", "terminal_fraction"):
            x = float(as_finite_array(name, getattr(self, name), ()))
            if not 0.0 < x <= 1.0:
                raise InvalidArgumentError(name, x, "a fraction of the tolerance in (0, 1]")
            set_(self, name, x)
        for name in ("use_robot_limits", "rest"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise InvalidArgumentError(name, getattr(self, name), "True or False")

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def joint_box(robot: Robot, hard: HardConstraints) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` (n,) [rad]: each joint's constrained range, the margin already inside.

    Raises:
        InvalidArgumentError: a joint whose range (with the robot's limits) is narrower
            than twice the margin.
    """
    n = robot.n_joints
    lo = np.full(n, hard.position_lower_rad)
    hi = np.full(n, hard.position_upper_rad)
    if hard.use_robot_limits:
        lo = np.maximum(lo, np.asarray(robot.limits.lower_rad, float))
        hi = np.minimum(hi, np.asarray(robot.limits.upper_rad, float))
    lo, hi = lo + hard.position_margin_rad, hi - hard.position_margin_rad
    bad = np.flatnonzero(~(lo < hi))
    if bad.size:
        joint = robot.joint_numbers[bad[0]]
        raise InvalidArgumentError(
            "position_margin_rad",
            hard.position_margin_rad,
            f"a margin below half of joint {joint}'s range with the robot's limits",
        )
    return lo, hi


def _state_bounds(robot: Robot, hard: HardConstraints, task, terminal: bool):
    """(2 nv,) bounds of ``x (-) 0`` at a running or the terminal knot."""
    nv = robot.nv
    lb, ub = np.full(2 * nv, -np.inf), np.full(2 * nv, np.inf)
    lo, hi = joint_box(robot, hard)
    rows = np.array([robot.v_index(j) for j in robot.joint_numbers])
    lb[rows], ub[rows] = lo, hi
    if hard.velocity_bound_rad_s is not None:
        lb[nv + rows], ub[nv + rows] = -hard.velocity_bound_rad_s, hard.velocity_bound_rad_s
    if terminal:
        if hard.passive_tolerance_rad is not None:
            half = hard.terminal_fraction * hard.passive_tolerance_rad
            for joint, angle in task.passive_targets_rad.items():
                i = robot.v_index(joint)
                lb[i], ub[i] = max(lb[i], angle - half), min(ub[i], angle + half)
        if hard.rest:  # the joint rates only: the base twist follows (module docstring)
            lb[nv + rows], ub[nv + rows] = -hard.rest_tolerance_rad_s, hard.rest_tolerance_rad_s
    return lb, ub


def _box(state, nu, residual, half: float) -> crocoddyl.ConstraintModelResidual:
    return crocoddyl.ConstraintModelResidual(state, residual, np.full(3, -half), np.full(3, half))


def constraint_builder(robot: Robot, task, hard: HardConstraints, x0: np.ndarray, tau_lb, tau_ub):
    """``(state, nu, k) -> crocoddyl.ConstraintModelManager``: the constraints of knot ``k``
    (``k = task.knots``: terminal), for :func:`fsjf.motion.ocp_costs.build_problem`.

    ``task``: the :class:`~fsjf.motion.ocp_spec.OcpTask` (its ee references at the knot
    times, passive targets, ee target); ``x0`` (nx,): the start (the base attitude band's
    reference); ``tau_lb``/``tau_ub`` (a,) [N m]: torque bounds (rows at or beyond
    :data:`NO_TORQUE_BOUND_NM` are left free).

    Raises:
        InvalidArgumentError: a tolerance the task has nothing to apply to (an ee tolerance
            without an ee path or target, a passive tolerance without passive targets, a
            base attitude band on a task that does not hold the base attitude).
    """
    refs = task.ee_references()
    if hard.ee_path_tolerance_m is not None and refs is None:
        raise InvalidArgumentError(
            "ee_path_tolerance_m", hard.ee_path_tolerance_m, "None (the task has no ee path)"
        )
    if hard.ee_final_tolerance_m is not None and task.ee_target_m is None:
        raise InvalidArgumentError(
            "ee_final_tolerance_m", hard.ee_final_tolerance_m, "None (the task has no ee target)"
        )
    if hard.passive_tolerance_rad is not None and not task.passive_targets_rad:
        raise InvalidArgumentError(
            "passive_tolerance_rad", hard.passive_tolerance_rad, "None (the task has no passive targets)"
        )
    if hard.base_attitude_tolerance_rad is not None and not task.hold_base_attitude:
        raise InvalidArgumentError(
            "base_attitude_tolerance_rad",
            hard.base_attitude_tolerance_rad,
            "None (the task does not hold the base)",
        )
    tau_lb, tau_ub = np.asarray(tau_lb, float), np.asarray(tau_ub, float)
    torque_rows = (np.abs(tau_lb) < NO_TORQUE_BOUND_NM) | (np.abs(tau_ub) < NO_TORQUE_BOUND_NM)
    knots = task.knots
    rot0 = pin.Quaternion(np.asarray(x0[3:7], float)).normalized().toRotationMatrix()
    running_bounds = _state_bounds(robot, hard, task, terminal=False)
    terminal_bounds = _state_bounds(robot, hard, task, terminal=True)

    def build(state, nu, k):
        terminal = k == knots
        manager = crocoddyl.ConstraintModelManager(state, nu)
        if not terminal and torque_rows.any():
            lo = np.where(torque_rows, tau_lb, -np.inf)
            hi = np.where(torque_rows, tau_ub, np.inf)
            res = crocoddyl.ResidualModelControl(state, nu)
            # T_act False: no control at the terminal knot
            manager.addConstraint("torque", crocoddyl.ConstraintModelResidual(state, res, lo, hi, False))
        if k == 0:
            # x0 is given, not decided: a constraint on it alone can only be met or not
            return manager
        lb, ub = terminal_bounds if terminal else running_bounds
        state_res = crocoddyl.ResidualModelState(state, state.zero(), nu)
        manager.addConstraint("state", crocoddyl.ConstraintModelResidual(state, state_res, lb, ub))
        ee_tol = hard.ee_final_tolerance_m if terminal else hard.ee_path_tolerance_m
        if terminal and ee_tol is None and hard.ee_path_tolerance_m is not None:
            ee_tol = hard.ee_path_tolerance_m  # the path ends at the target
        if ee_tol is not None:
            point = np.asarray(task.ee_target_m if terminal else refs[k], float)
            if terminal and task.ee_target_m is None:
                point = np.asarray(task.ee_path(task.duration_s), float)
            res = crocoddyl.ResidualModelFrameTranslation(state, robot.ee_frame_id, point, nu)
            manager.addConstraint("ee", _box(state, nu, res, hard.ee_box_fraction * ee_tol))
        if hard.base_attitude_tolerance_rad is not None:
            res = crocoddyl.ResidualModelFrameRotation(state, base_frame_id(robot), rot0, nu)
            manager.addConstraint(
                "base_attitude", _box(state, nu, res, hard.ee_box_fraction * hard.base_attitude_tolerance_rad)
            )
        return manager

    return build


def plan_violations(robot: Robot, xs, us, task, hard: HardConstraints, tau_lb=None, tau_ub=None) -> dict:
    """Largest violation of each constraint family on a plan, by forward kinematics.

    ``xs`` (K + 1, nx), ``us`` (K, a).  Returns ``{family: largest excess beyond its bound}``
    (0.0 where met; units of the family: rad, rad/s, m, N m), with families ``joint_range``,
    ``joint_rate``, ``ee_box``, ``passive_final``, ``rest``, ``torque`` and ``base_attitude``
    (the ones that apply), and ``ee_path_norm_m``: the largest Euclidean distance from the
    reference at the knots (inertial frame; not a violation: for comparison with the
    tolerance).
    """
    model, data = robot.model, robot.data
    xs = np.asarray(xs, float)
    nq = model.nq
    qcols = np.array([robot.q_index(j) for j in robot.joint_numbers])
    vcols = nq + np.array([robot.v_index(j) for j in robot.joint_numbers])
    lo, hi = joint_box(robot, hard)
    q = xs[:, qcols]
    out = {"joint_range": float(max(0.0, (lo - q).max(), (q - hi).max()))}
    if hard.velocity_bound_rad_s is not None:
        out["joint_rate"] = float(max(0.0, np.abs(xs[:, vcols]).max() - hard.velocity_bound_rad_s))
    refs = task.ee_references()
    if refs is not None or task.ee_target_m is not None:
        points = []
        for x in xs:
            pin.framesForwardKinematics(model, data, x[:nq])
            points.append(data.oMf[robot.ee_frame_id].translation.copy())
        points = np.array(points)
        end = task.ee_target_m if task.ee_target_m is not None else task.ee_path(task.duration_s)
        wanted = np.vstack([refs, end]) if refs is not None else np.asarray(end, float)[None]
        got = points if refs is not None else points[-1:]
        out["ee_path_norm_m"] = float(np.linalg.norm(got - wanted, axis=1).max())
        if hard.ee_path_tolerance_m is not None:
            half = hard.ee_box_fraction * hard.ee_path_tolerance_m
            out["ee_box"] = float(max(0.0, np.abs(got - wanted).max() - half))
    if hard.passive_tolerance_rad is not None:
        half = hard.terminal_fraction * hard.passive_tolerance_rad
        errs = [abs(xs[-1, robot.q_index(j)] - a) for j, a in task.passive_targets_rad.items()]
        out["passive_final"] = float(max(0.0, max(errs) - half))
    if hard.rest:
        out["rest"] = float(max(0.0, np.abs(xs[-1, vcols]).max() - hard.rest_tolerance_rad_s))
    if tau_lb is not None and us is not None and len(us):
        us = np.asarray(us, float)
        rows = np.abs(np.asarray(tau_ub)) < NO_TORQUE_BOUND_NM
        if rows.any():
            out["torque"] = float(
                max(
                    0.0,
                    (us[:, rows] - np.asarray(tau_ub)[rows]).max(),
                    (np.asarray(tau_lb)[rows] - us[:, rows]).max(),
                )
            )
    if hard.base_attitude_tolerance_rad is not None:
        r0 = pin.Quaternion(xs[0, 3:7]).normalized().toRotationMatrix()
        worst = max(
            np.abs(pin.log3(r0.T @ pin.Quaternion(x[3:7]).normalized().toRotationMatrix())).max() for x in xs
        )
        out["base_attitude"] = float(
            max(0.0, worst - hard.ee_box_fraction * hard.base_attitude_tolerance_rad)
        )
    return out


__all__ = [
    "DEFAULT_POSITION_MARGIN_RAD",
    "EE_BOX_FRACTION",
    "TERMINAL_FRACTION",
    "HardConstraints",
    "constraint_builder",
    "joint_box",
    "plan_violations",
]
