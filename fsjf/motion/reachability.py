"""Can the end-effector reach a point at all?  The system CoM decides.

With no external force the total linear momentum P is constant, so the system centre of
mass moves on a straight line, ``c(t) = c(0) + P t / M`` (inertial frame); from rest it
does not move at all.  The vector ``ee - c`` expressed in base axes depends on the joint
angles only (base translation moves both points alike, base rotation turns the vector),
so its length ``|ee - c|`` is a function of the joint angles alone.  A target ``p`` at
time T is therefore reachable only if ``|p - c(T)|`` lies in the range of ``|ee - c|``
over the joint angles the task leaves free (a necessary condition, whatever the planner).

- :func:`reach_bound`: an upper bound R of ``|ee - c|`` over every configuration (the
  longest chain of link offsets from a body's centroid to the ee); beyond R a target is
  bad input.
- :func:`ee_com_distance_range`: the interval of ``|ee - c|`` with some joints held at
  given angles (e.g. the final passive angles), by seeded multi-start Nelder-Mead over the
  other joints.  An inner estimate of the true range (each end is a local optimum).
- :func:`check_ee_reachability`: both, as a report that says why a target is infeasible.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from fsjf.coupling.terms import momentum_world
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import check_state
from fsjf.validation import as_finite_array


def ee_com_distance(robot: Robot, q) -> float:
    """``|ee - c|`` [m] at configuration ``q`` (nq,): ee origin to the system CoM."""
    model, data = robot.model, robot.data
    com = pin.centerOfMass(model, data, np.asarray(q, float))  # also the joint placements
    pin.updateFramePlacement(model, data, robot.ee_frame_id)
    return float(np.linalg.norm(data.oMf[robot.ee_frame_id].translation - com))


def com_at(robot: Robot, q0, v0, t_s: float) -> np.ndarray:
    """(3,) system CoM [m, inertial] at time ``t_s`` [s] from ``(q0, v0)``: c0 + P t / M."""
    q0, v0 = check_state(robot, q0, v0)
    c0 = pin.centerOfMass(robot.model, robot.data, q0).copy()
    linear = momentum_world(robot, q0, v0)[:3]
    return c0 + linear * float(t_s) / robot.total_mass_kg()


def reach_bound(robot: Robot) -> float:
    """Upper bound R [m] of ``|ee - c|`` over all configurations.

    ``ee - c = sum_i (m_i / M) (ee - c_i)``, and ``|ee - c_i|`` is at most the body's
    centroid offset plus the joint offsets on the tree path from body i to the ee frame.
    """
    model = robot.model
    ee = model.frames[robot.ee_frame_id]
    ee_joint = ee.parentJoint

    def ancestry(j: int) -> list[int]:
        out = []
        while j > 0:
            out.append(j)
            j = model.parents[j]
        return out

    offset = [float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(model.njoints)]
    up_ee = ancestry(ee_joint)
    bound = 0.0
    for j in range(1, model.njoints):
        if model.inertias[j].mass <= 0.0:
            continue
        up_j = ancestry(j)
        common = set(up_j) & set(up_ee)
        lca = max(common, key=lambda k: len(ancestry(k))) if common else 0
        path = [k for k in up_j if k not in common] + [k for k in up_ee if k not in common]
        # from body j's frame to the ee: the offsets of the joints below the lowest common
        # ancestor on the ee side; on the body side, the offsets up to it
        length = sum(offset[k] for k in path if k != lca)
        length += float(np.linalg.norm(model.inertias[j].lever)) + float(
            np.linalg.norm(ee.placement.translation)
        )
        bound = max(bound, length)
    return bound


def ee_com_distance_range(
    robot: Robot, fixed_rad: Mapping[int, float] | None = None, *, starts: int = 8, seed: int = 0
) -> tuple[float, float]:
    """``(min, max)`` [m] of ``|ee - c|`` with the joints of ``fixed_rad`` ({joint number:
    angle [rad]}) held and the others free; seeded multi-start Nelder-Mead (``starts``
    random starts, each end a local optimum: an inner estimate of the range)."""
    fixed = {int(j): float(a) for j, a in (fixed_rad or {}).items()}
    for j, a in fixed.items():
        robot.q_index(j)  # JointNumberError for a joint not in the model
        if not np.isfinite(a):
            raise InvalidArgumentError(f"fixed angle of joint {j}", a, "a finite angle [rad]")
    free = [robot.q_index(j) for j in robot.joint_numbers if j not in fixed]
    q = pin.neutral(robot.model)
    for j, a in fixed.items():
        q[robot.q_index(j)] = a
    if not free:
        d = ee_com_distance(robot, q)
        return d, d
    rng = np.random.default_rng(seed)

    def distance(z):
        qq = q.copy()
        qq[free] = z
        return ee_com_distance(robot, qq)

    lo, hi = np.inf, 0.0
    for _ in range(starts):
        z0 = rng.uniform(-np.pi, np.pi, len(free))
        for sign in (1.0, -1.0):
            res = minimize(
                lambda z, s=sign: s * distance(z),
                z0,
                method="Nelder-Mead",
                options={"maxiter": 2000, "xatol": 1e-6, "fatol": 1e-9},
            )
            if sign > 0:
                lo = min(lo, float(res.fun))
            else:
                hi = max(hi, -float(res.fun))
    return lo, hi


@dataclass(frozen=True)
class ReachabilityReport:
    """Whether an ee target at time T is compatible with the fixed CoM line.

    Attributes:
        target_m: (3,) the ee target [m, inertial].
        com_m: (3,) the system CoM at T [m, inertial].
        distance_m: ``|target - com|`` [m].
        bound_m: :func:`reach_bound` [m].
        range_m: ``(min, max)`` of ``|ee - c|`` with ``fixed_deg`` held, or ``None``.
        fixed_deg: {joint: angle [deg]} held for ``range_m``.
        feasible: ``distance_m`` inside the range (within 1 mm), or below the bound when
            no range was computed.
        reason: a sentence with the numbers.
    """

    target_m: tuple[float, ...]
    com_m: tuple[float, ...]
    distance_m: float
    bound_m: float
    range_m: tuple[float, float] | None
    fixed_deg: dict
    feasible: bool
    reason: str


def check_ee_reachability(
    robot: Robot, q0, v0, duration_s: float, ee_target_m, fixed_rad: Mapping[int, float] | None = None
) -> ReachabilityReport:
    """The necessary condition of the module docstring for ``ee_target_m`` at ``duration_s``."""
    target = as_finite_array("ee_target_m", ee_target_m, (3,))
    com = com_at(robot, q0, v0, duration_s)
    distance = float(np.linalg.norm(target - com))
    bound = reach_bound(robot)
    where = f"the ee target {np.round(target, 3).tolist()} m is {distance:.3f} m from the system CoM at t = {duration_s:g} s, {np.round(com, 3).tolist()} m"
    if distance > bound:
        return ReachabilityReport(
            tuple(target), tuple(com), distance, bound, None, {}, False,
            f"{where}; no configuration puts the ee more than {bound:.3f} m from it ({distance - bound:.3f} m too far)",
        )  # fmt: skip
    fixed = {int(j): float(a) for j, a in (fixed_rad or {}).items()}
    if not fixed:
        return ReachabilityReport(
            tuple(target),
            tuple(com),
            distance,
            bound,
            None,
            {},
            True,
            f"{where}, within the reach bound {bound:.3f} m",
        )
    lo, hi = ee_com_distance_range(robot, fixed)
    fixed_deg = {j: float(np.degrees(a)) for j, a in fixed.items()}
    held = ", ".join(f"joint {j} at {a:.4g} deg" for j, a in fixed_deg.items())
    ok = lo - 1e-3 <= distance <= hi + 1e-3
    reason = f"{where}; with {held}, |ee - CoM| ranges over [{lo:.3f}, {hi:.3f}] m"
    reason += " (reachable)" if ok else ": infeasible for any planner"
    return ReachabilityReport(tuple(target), tuple(com), distance, bound, (lo, hi), fixed_deg, ok, reason)


def require_within_reach(
    robot: Robot, q0, v0, duration_s: float, ee_target_m, name: str = "ee_target_m"
) -> None:
    """Raise :class:`InvalidArgumentError` naming ``name`` when the target is beyond :func:`reach_bound`."""
    report = check_ee_reachability(robot, q0, v0, duration_s, ee_target_m)
    if not report.feasible:
        raise InvalidArgumentError(name, list(report.target_m), f"a point the arm can reach: {report.reason}")


__all__ = [
    "ReachabilityReport",
    "check_ee_reachability",
    "com_at",
    "ee_com_distance",
    "ee_com_distance_range",
    "reach_bound",
    "require_within_reach",
]
