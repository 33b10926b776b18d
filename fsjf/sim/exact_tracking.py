"""The only motion that tracks a task exactly, where the task leaves no redundancy.

With tau_b = 0 and the passive torques zero, the free-floating arm's accelerations obey
``M(q) qddot + c(q, v) = S^T tau_A``.  A task of ``m`` rows prescribes ``m`` accelerations,
``a = A thetaddot_A + b`` (:mod:`fsjf.motion.task_pd`: ``A = M_task M_tauA``, the exact
eq 63 maps).  Where the task has as many rows as there are active joints (``m = a``: the
ee's six rows with one joint of a 7-DOF arm free-swinging) and ``A`` is regular, the
accelerations are fixed by the state: ``thetaddot_A = A^-1 (a_ref - b)``.  From a start on
the reference (the ee there, at rest, like the paper's scenarios), the motion that meets the
reference *exactly* is then the solution of one ordinary differential equation, so it is
unique: there is no other.  :func:`exact_tracking_motion` integrates it on the zero-torque
physics (the task-PD law with the exact maps; on the reference its error terms stay zero,
and the closed form ``e'' + K_D e' + K_P e = 0`` keeps them there) to the end, or until
``A`` becomes nearly singular (``"singular"``, sigma_min below the threshold: the exact
motion needs unbounded torque there, eq 63's dynamic singularity).  On the way it records the
first joint that leaves the joint range, when, and how far it goes: any motion that stays in
the range differs from the exact one there by at least the angle it went past its bound,
while it must still stay within the task's tolerances.

Where ``A`` is singular at *every* configuration (:func:`structural_rank_loss`), the
torques cannot set one combination of the task accelerations at any instant, so exact
tracking is no longer one ODE: that combination must be held on the reference by the state,
which the torques steer only at a higher derivative.  This module does not decide whether
they can (``rules_out_exact_tracking_in_range`` stays false).  Measured on SSRMS with joint
6 or 7 passive: sigma_min of ``A`` is 1e-15 of its largest at the start and at random
configurations, and by a second route (Pinocchio's forward dynamics) one combination of the
ee accelerations is the same for any torques (``tests/sim/test_exact_tracking.py``).  For
joint 7 that combination stays fixed at every order (link 7 keeps its spin, proved in
:mod:`fsjf.motion.passive_spin`); for joint 6 its rate does depend on the torques, so
nothing is proved there.

The results page ``exact-tracking`` (``scripts/results_exact.py``) runs the same motion
with ``--planner task-pd`` past the singular instants, damped; this module stops there, so
that every run (``summary["exact_tracking"]``, :func:`fsjf.scenarios.planners.task_reference.task_bounds`)
and the atlas's reasons can carry it (0.0-4.3 s a failure set on track-ee).

What this proves and what it does not: it is exact for exact tracking.  A tube of
tolerance around the reference admits other motions; the numbers say how far they must be
from the exact one (``angle_past_bound_deg``), not that none exists.

Units: SI, angles [rad] (``*_deg`` fields [deg]); ee errors in the inertial frame.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.task_pd import TaskPD, TaskReference
from fsjf.robot.model import Robot
from fsjf.robot.state import rotation_angle_rad
from fsjf.sim.budget import BUDGET_STATUS
from fsjf.sim.simulate import simulate_torque

#: sigma_min / sigma_max below which ``A`` counts as singular at a configuration.
STRUCTURAL_RELATIVE_SIGMA = 1e-10
#: Configurations sampled (with the start) by :func:`structural_rank_loss`.
STRUCTURAL_SAMPLES = 8
#: How far from the reference [m, rad; m/s, rad/s] the start may be for exact tracking.
START_TOLERANCE = 1e-6
#: sigma_min of ``A`` [units of A: m/rad for linear rows, 1 for angular] where the exact
#: motion stops as singular (the task-PD default threshold).
SINGULAR_SIGMA = 1e-3


@dataclass(frozen=True)
class ExactTracking:
    """What :func:`exact_tracking_motion` found.

    Attributes:
        n_rows, n_active: task rows and active joints; ``redundancy = n_active - n_rows``.
        sigma_start: sigma_min of ``A`` at the start; ``structural``: singular at every
            sampled configuration (:func:`structural_rank_loss`).
        unique: the exact motion is one ODE's solution (no redundancy, ``A`` not singular
            everywhere); it is integrated only from a start on the reference
            (``start_on_reference``: the ee there, within :data:`START_TOLERANCE`, and the
            reference at rest, like the system) where ``A`` is regular.
        stop: why the integration ended early: ``"singular"`` (sigma_min of ``A`` below
            the threshold), ``"budget"`` (wall time, or ``integrate=False``), ``"failed"``
            (the integrator; ``stop_message`` says why), ``None`` (it reached
            ``duration_s``), ``"singular-at-start"``, or ``"not-integrated"`` (not unique, or
            the start off the reference).
        t_stop_s: simulated time where it ended [s]; ``duration_s``: the task's [s].
        joint: the first joint (1-based) to leave the range, or ``None``;
            ``t_leaves_range_s`` when [s]; ``angle_deg`` the farthest it went (at
            ``t_angle_s``) and ``bound_deg`` the bound it passed [deg];
            ``angle_past_bound_deg``: how far past.
        sigma_stop: sigma_min of ``A`` where it ended.
        max_ee_error_m, max_ee_error_deg: the largest ee position / orientation error from
            the reference up to then (inertial frame): how exact the integration was;
            ``None`` without ee rows.
    """

    n_rows: int
    n_active: int
    sigma_start: float
    structural: bool
    unique: bool
    stop: str | None
    t_stop_s: float
    duration_s: float
    start_on_reference: bool = True
    stop_message: str | None = None
    joint: int | None = None
    t_leaves_range_s: float | None = None
    angle_deg: float | None = None
    t_angle_s: float | None = None
    bound_deg: float | None = None
    angle_past_bound_deg: float | None = None
    sigma_stop: float | None = None
    max_ee_error_m: float | None = None
    max_ee_error_deg: float | None = None

    @property
    def redundancy(self) -> int:
        return self.n_active - self.n_rows

    @property
    def rules_out_exact_tracking_in_range(self) -> bool:
        """No motion tracks the reference exactly inside the range: the unique exact motion,
        from a start on the reference, leaves the range or meets a singularity before the
        end.  A task matrix singular everywhere (``structural``) does not rule it out: the
        torques then cannot set one combination of the task accelerations at an instant, but
        they may still steer it through the state (at a higher derivative)."""
        return self.unique and self.start_on_reference and (self.joint is not None or self.stop == "singular")

    @classmethod
    def from_dict(cls, record: dict) -> ExactTracking:
        """The result back from :meth:`as_dict` (a run summary's ``exact_tracking``)."""
        return cls(**{k: record[k] for k in cls.__dataclass_fields__ if k in record})

    def as_dict(self) -> dict:
        return {
            **asdict(self),
            "redundancy": self.redundancy,
            "rules_out_exact_tracking_in_range": self.rules_out_exact_tracking_in_range,
        }

    def in_words(self) -> str:
        """One sentence: what exact tracking does (for a warning or an atlas reason)."""
        rows = f"{self.n_rows} task rows on {self.n_active} active joints"
        if self.structural:
            return (
                f"{rows}: the task matrix is singular at every configuration sampled (sigma_min "
                f"{self.sigma_start:.2g} at the start): the torques cannot set one combination of the task "
                "accelerations at any instant, so exact tracking has no unique motion to integrate; whether "
                "the state can hold that combination on the reference is not decided here"
            )
        if self.redundancy != 0:
            return f"{rows} (redundancy {self.redundancy}): exact tracking is not unique"
        if not self.start_on_reference:
            return f"{rows}: the start is not on the reference (or the reference not at rest there), so no motion from rest tracks it exactly"
        if self.stop == "singular-at-start":
            return f"{rows}: the task matrix is nearly singular at the start (sigma_min {self.sigma_start:.2g}): not integrated"
        parts = [f"{rows} leave no redundancy: the only motion that tracks the reference exactly"]
        if self.joint is not None:
            parts.append(
                f"takes joint {self.joint} past {self.bound_deg:.0f} deg at t = {self.t_leaves_range_s:.3g} s "
                f"and to {self.angle_deg:.1f} deg at t = {self.t_angle_s:.3g} s"
            )
        if self.stop == "singular":
            parts.append(
                f"{'and then ' if self.joint is not None else ''}meets a dynamic singularity at "
                f"t = {self.t_stop_s:.3g} s (sigma_min {self.sigma_stop:.2g}), where it needs unbounded torque"
            )
        elif self.stop in ("budget", "failed"):
            why = "budget" if self.stop == "budget" else self.stop_message
            parts.append(f"(integrated to t = {self.t_stop_s:.3g} s of {self.duration_s:g} s: {why})")
        elif self.joint is None:
            parts.append(f"stays inside the joint range for the whole {self.duration_s:g} s")
        text = " ".join(parts)
        if self.max_ee_error_m is not None:
            text += f" (the ee within {self.max_ee_error_m:.1e} m and {self.max_ee_error_deg:.1e} deg of it until then)"
        if self.joint is not None:
            text += ": a motion inside the range must leave the exact one, within the task's tolerances"
        return text


def _task_matrix(controller: TaskPD, q, v) -> np.ndarray:
    return controller.command(0.0, q, v)["A"]


def _relative_sigma(a_mat: np.ndarray) -> tuple[float, float]:
    s = np.linalg.svd(a_mat, compute_uv=False)
    return float(s[-1]), float(s[-1] / s[0]) if s[0] > 0.0 else 0.0


def _ee_error(robot: Robot, point, q) -> tuple[float, float]:
    """(|p_ee - p_ref| [m], angle of R_ref^T R_ee [rad], 0 without an orientation) at q."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    pose = robot.data.oMf[robot.ee_frame_id]
    error_m = float(np.linalg.norm(pose.translation - point.position))
    if point.rotation is None:
        return error_m, 0.0
    return error_m, rotation_angle_rad(point.rotation, pose.rotation)


def _start_on_reference(robot: Robot, partition: Partition, reference: TaskReference, q0) -> bool:
    """The ee at the reference at t = 0 and the reference at rest there (the system starts at
    rest), within :data:`START_TOLERANCE`; the passive reference likewise."""
    if reference.ee is not None:
        point = reference.ee(0.0)
        rates = [point.velocity] + ([] if point.angular_velocity is None else [point.angular_velocity])
        if (
            max(_ee_error(robot, point, q0)) > START_TOLERANCE
            or max(float(np.abs(r).max()) for r in rates) > START_TOLERANCE
        ):
            return False
    if reference.passive is not None:
        theta, rate, _ = reference.passive(0.0)
        angles = np.array([q0[robot.q_index(j)] for j in partition.passive])
        if np.abs(np.asarray(theta) - angles).max() > START_TOLERANCE or np.abs(rate).max() > START_TOLERANCE:
            return False
    return True


def structural_rank_loss(
    robot: Robot, controller: TaskPD, q0, *, samples: int = STRUCTURAL_SAMPLES, seed: int = 0
) -> bool:
    """Whether ``A`` is singular (sigma_min / sigma_max below
    :data:`STRUCTURAL_RELATIVE_SIGMA`) at ``q0`` and at ``samples`` configurations drawn
    uniformly in [-pi, pi] per joint (seeded, the base as in ``q0``), at rest."""
    v0 = np.zeros(robot.nv)
    if _relative_sigma(_task_matrix(controller, q0, v0))[1] >= STRUCTURAL_RELATIVE_SIGMA:
        return False
    rng = np.random.default_rng(seed)
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    for _ in range(samples):
        q = np.array(q0, float)
        q[cols] = rng.uniform(-math.pi, math.pi, len(cols))
        if _relative_sigma(_task_matrix(controller, q, v0))[1] >= STRUCTURAL_RELATIVE_SIGMA:
            return False
    return True


def exact_tracking_motion(
    robot: Robot,
    partition: Partition,
    rows,
    reference: TaskReference,
    q0,
    duration_s: float,
    *,
    range_rad=(-math.pi, math.pi),
    max_wall_s: float | None = 30.0,
    singular_sigma: float = SINGULAR_SIGMA,
    integrate: bool = True,
) -> ExactTracking:
    """The exact-tracking motion of ``rows`` (:data:`fsjf.motion.task_pd.TASK_BLOCKS`) on
    ``reference`` from ``q0`` (nq,) at rest over ``duration_s`` [s] (module docstring),
    judged against ``range_rad = (lower, upper)`` [rad]: each a number for every joint or an
    (n,) array in ``robot.joint_numbers`` order (a scenario's: :func:`fsjf.scenarios.limit_targets.scenario_limits`).
    ``integrate=False``: the rank and uniqueness checks only (``stop = "budget"`` where it
    would have integrated).

    Raises:
        InvalidArgumentError: a range with lower >= upper on a joint, a duration <= 0.
    """
    n = robot.n_joints
    try:
        lo, hi = (np.broadcast_to(np.asarray(x, float), (n,)).copy() for x in range_rad)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(
            "range_rad", range_rad, f"(lower, upper), each a number or {n} [rad]"
        ) from exc
    if not np.all(lo < hi):
        raise InvalidArgumentError(
            "range_rad", range_rad, "(lower, upper) with lower < upper on every joint [rad]"
        )
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise InvalidArgumentError("duration_s", duration_s, "a duration > 0 [s]")
    controller = TaskPD(robot, partition, rows, reference, damping=0.0, max_damping=0.0)
    q0 = np.asarray(q0, float)
    v0 = np.zeros(robot.nv)
    sigma0, _ = _relative_sigma(_task_matrix(controller, q0, v0))
    n_rows, n_active = controller.n_rows, len(partition.active)
    structural = structural_rank_loss(robot, controller, q0)
    unique = n_rows == n_active and not structural
    base = dict(n_rows=n_rows, n_active=n_active, sigma_start=sigma0, structural=structural, unique=unique)
    on_reference = _start_on_reference(robot, partition, controller.reference, q0)
    early = None
    if not (unique and on_reference):
        early = "not-integrated"
    elif sigma0 < singular_sigma:
        early = "singular-at-start"
    elif not integrate:
        early = "budget"
    if early is not None:
        return ExactTracking(
            **base, stop=early, t_stop_s=0.0, duration_s=float(duration_s), start_on_reference=on_reference
        )
    cols = np.array([robot.q_index(j) for j in robot.joint_numbers])
    has_ee = controller.reference.ee is not None and any(b.startswith("ee_") for b in controller.rows)
    worst = {"m": 0.0, "deg": 0.0}
    found: dict = {}

    def guard(t, q, v):
        angles = q[cols]
        if "first" not in found:
            out = np.flatnonzero((angles < lo) | (angles > hi))
            if out.size:
                found["first"] = (int(out[0]), float(t))
        if "first" in found:  # how far that joint goes past its bound while the motion stays exact
            i = found["first"][0]
            excess = max(lo[i] - angles[i], angles[i] - hi[i])
            if excess > found.get("extreme", (0.0, 0.0, -math.inf))[2]:
                found["extreme"] = (float(angles[i]), float(t), float(excess))
        if has_ee:
            error_m, error_rad = _ee_error(robot, controller.reference.ee(t), q)
            worst["m"], worst["deg"] = max(worst["m"], error_m), max(worst["deg"], math.degrees(error_rad))
        sigma = _relative_sigma(_task_matrix(controller, q, v))[0]
        if sigma < singular_sigma:
            found["sigma"] = sigma
            return "singular"
        return None

    physics = simulate_torque(
        robot, partition, q0, v0, (0.0, float(duration_s)), controller,
        rtol=1e-10, atol=1e-10, max_wall_s=max_wall_s, stop=guard,
    )  # fmt: skip
    t_end = float(physics.t[-1])
    stop = message = None
    if "sigma" in found:
        stop = "singular"
    elif t_end < duration_s * (1.0 - 1e-9):
        stop = "budget" if physics.status == BUDGET_STATUS else "failed"
        message = None if stop == "budget" else str(physics.message)
    extra = {}
    if "first" in found:
        i, t_first = found["first"]
        angle, t_extreme, _ = found["extreme"]
        bound = lo[i] if angle < lo[i] else hi[i]
        extra = dict(
            joint=int(robot.joint_numbers[i]), t_leaves_range_s=t_first, angle_deg=math.degrees(angle),
            t_angle_s=t_extreme, bound_deg=math.degrees(bound), angle_past_bound_deg=math.degrees(abs(angle - bound)),
        )  # fmt: skip
    q_end, v_end = physics.q[-1], physics.v[-1]
    return ExactTracking(
        **base, stop=stop, t_stop_s=t_end, duration_s=float(duration_s), stop_message=message, **extra,
        sigma_stop=found.get("sigma", _relative_sigma(_task_matrix(controller, q_end, v_end))[0]),
        max_ee_error_m=worst["m"] if has_ee else None, max_ee_error_deg=worst["deg"] if has_ee else None,
    )  # fmt: skip


__all__ = [
    "SINGULAR_SIGMA",
    "STRUCTURAL_RELATIVE_SIGMA",
    "ExactTracking",
    "exact_tracking_motion",
    "structural_rank_loss",
]
