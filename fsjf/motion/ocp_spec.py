"""What an optimal-control plan must do: :class:`OcpTask` and its :class:`OcpWeights`.

Validated at construction, with errors that name the field (:class:`InvalidArgumentError`):
a knot interval <= 0 or longer than the duration, NaN targets, unknown integrators, bounds
<= 0.  Units: SI, angles [rad], inertial frame for ee positions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsjf.errors import InvalidArgumentError
from fsjf.validation import as_finite_array

INTEGRATORS = ("rk4", "euler")
#: Where the two-stage solve's CSQP starts (:func:`fsjf.motion.ocp_two_stage.plan_two_stage`):
#: ``"rest"``, the soft FDDP solve from rest (the default); ``"homotopy"``, that, and where it
#: does not converge on a task with passive targets, the homotopy on those targets
#: (:mod:`fsjf.motion.ocp_homotopy`).
HARD_STARTS = ("rest", "homotopy")


def _rotation(name: str, value: Any) -> np.ndarray:
    """``value`` as a (3, 3) rotation matrix (orthonormal within 1e-6, determinant +1)."""
    r = as_finite_array(name, value, (3, 3)).copy()
    if not (np.allclose(r.T @ r, np.eye(3), atol=1e-6) and np.linalg.det(r) > 0.0):
        raise InvalidArgumentError(name, r.round(6).tolist(), "a rotation matrix (R^T R = E, det R = +1)")
    return r


def _positive(name: str, value: Any, allow_none: bool = True) -> float | None:
    if value is None and allow_none:
        return None
    x = float(as_finite_array(name, value, ()))
    if not x > 0.0:
        raise InvalidArgumentError(name, value, "a finite number > 0")
    return x


@dataclass(frozen=True)
class OcpWeights:
    """Cost weights (running ones per second: the integrators multiply them by dt)."""

    control: float = 1e-2  # |u|^2 [1/(N m)^2 s]
    velocity: float = 1e-2  # |v|^2, every velocity entry
    ee_path: float = 1e2  # |ee - reference|^2 [1/(m^2 s)]
    ee_final: float = 1e6  # |ee(T) - target|^2 [1/m^2]
    ee_orientation_path: float = 1e2  # |log3(R_ref^T R_ee)|^2 [1/(rad^2 s)]
    ee_orientation_final: float = 1e6  # |log3(R_target^T R_ee(T))|^2 [1/rad^2]
    passive_final: float = 1e6  # |theta_P(T) - target|^2 [1/rad^2]
    rest_final: float = 1e5  # |v(T)|^2
    limits: float = 1e4  # joint position / velocity barriers
    base_attitude: float = 1e3  # |log(R_0^T R_0(0))|^2

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            x = float(as_finite_array(f"weights.{name}", getattr(self, name), ()))
            if x < 0.0:
                raise InvalidArgumentError(f"weights.{name}", x, "a weight >= 0")


@dataclass(frozen=True)
class OcpTask:
    """What the plan must do; validated at construction.

    Attributes:
        duration_s: horizon T [s] > 0.
        knots: number K of intervals (knot interval T / K), or give ``knot_interval_s``
            (0 < dt <= T, dividing T within 1e-9).
        integrator: ``"rk4"`` (default) or ``"euler"``.
        ee_target_m: (3,) ee origin at T [m, inertial], or ``None``.
        ee_path: ``t -> (3,)`` ee reference [m, inertial] tracked over the knots, or ``None``.
        ee_target_rotation: (3, 3) ee orientation at T (a rotation matrix, inertial axes),
            or ``None``.
        ee_rotation_path: ``t -> (3, 3)`` ee orientation reference tracked over the knots,
            or ``None``.
        passive_targets_rad: {passive joint number: angle at T [rad]}.
        hold_base_attitude: hold the base attitude at its initial value (running cost).
        rest_at_end: every velocity zero at T.
        weights: :class:`OcpWeights`.
        tau_max_Nm: bound on every active joint's |torque| [N m] (scalar or (a,)), solved
            with BoxFDDP; ``None``: the robot's effort limits, enforced by re-solving with
            BoxFDDP only if the unbounded plan exceeds them.
        position_bound_rad: soft bound on every |joint angle| [rad] (``None``: off).
        velocity_bound_rad_s: soft bound on every |joint rate| [rad/s] (``None``: off).
        use_robot_limits: with a ``position_bound_rad``, also keep each joint inside the
            robot's own position limits [rad], one degree inside each finite limit
            (:func:`fsjf.motion.ocp_costs.barrier_bounds`).
        max_iterations: solver iteration cap.
        max_wall_s: solver wall-time budget [s] (checked every ``fsjf.motion.ocp.ITERATION_CHUNK``
            iterations), ``None`` for none.
        th_stop: Crocoddyl's stopping threshold.
    """

    duration_s: float
    knots: int | None = None
    knot_interval_s: float | None = None
    integrator: str = "rk4"
    ee_target_m: Any = None
    ee_path: Callable[[float], Any] | None = None
    ee_target_rotation: Any = None
    ee_rotation_path: Callable[[float], Any] | None = None
    passive_targets_rad: Mapping[int, float] = field(default_factory=dict)
    hold_base_attitude: bool = False
    rest_at_end: bool = True
    weights: OcpWeights = field(default_factory=OcpWeights)
    tau_max_Nm: Any = None
    position_bound_rad: float | None = math.pi
    velocity_bound_rad_s: float | None = None
    use_robot_limits: bool = False
    max_iterations: int = 200
    max_wall_s: float | None = None
    th_stop: float = 1e-9

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        duration = _positive("duration_s", self.duration_s, allow_none=False)
        set_(self, "duration_s", duration)
        if self.knot_interval_s is not None:
            dt = float(as_finite_array("knot_interval_s", self.knot_interval_s, ()))
            if not 0.0 < dt <= duration:
                raise InvalidArgumentError(
                    "knot_interval_s", dt, f"an interval in (0, {duration:g}] s (the duration)"
                )
            knots = round(duration / dt)
            if abs(knots * dt - duration) > 1e-9 * duration:
                raise InvalidArgumentError(
                    "knot_interval_s", dt, f"an interval that divides the duration {duration:g} s"
                )
            if self.knots is not None and int(self.knots) != knots:
                raise InvalidArgumentError(
                    "knots", self.knots, f"{knots} (= duration / knot_interval_s) or omitted"
                )
        else:
            knots = 100 if self.knots is None else self.knots
        if isinstance(knots, bool) or not isinstance(knots, (int, np.integer)) or knots < 1:
            raise InvalidArgumentError(
                "knots", knots, f"a whole number >= 1 (knot interval in (0, {duration:g}] s)"
            )
        set_(self, "knots", int(knots))
        set_(self, "knot_interval_s", duration / int(knots))
        if self.integrator not in INTEGRATORS:
            raise InvalidArgumentError("integrator", self.integrator, " or ".join(INTEGRATORS))
        if self.ee_target_m is not None:
            set_(self, "ee_target_m", as_finite_array("ee_target_m", self.ee_target_m, (3,)).copy())
        if self.ee_path is not None and not callable(self.ee_path):
            raise InvalidArgumentError("ee_path", self.ee_path, "a callable t -> (3,) ee position [m]")
        if self.ee_target_rotation is not None:
            set_(self, "ee_target_rotation", _rotation("ee_target_rotation", self.ee_target_rotation))
        if self.ee_rotation_path is not None and not callable(self.ee_rotation_path):
            raise InvalidArgumentError(
                "ee_rotation_path", self.ee_rotation_path, "a callable t -> (3, 3) rotation matrix"
            )
        targets = {}
        for joint, angle in dict(self.passive_targets_rad).items():
            targets[int(joint)] = float(as_finite_array(f"passive_targets_rad[{joint}]", angle, ()))
        set_(self, "passive_targets_rad", targets)
        if self.tau_max_Nm is not None:
            bound = as_finite_array("tau_max_Nm", self.tau_max_Nm, None)
            if bound.ndim > 1 or not (bound > 0).all():
                raise InvalidArgumentError(
                    "tau_max_Nm", self.tau_max_Nm, "a torque bound > 0 N m (scalar or one per active joint)"
                )
            set_(self, "tau_max_Nm", bound.copy())
        set_(self, "position_bound_rad", _positive("position_bound_rad", self.position_bound_rad))
        set_(self, "velocity_bound_rad_s", _positive("velocity_bound_rad_s", self.velocity_bound_rad_s))
        if not isinstance(self.use_robot_limits, (bool, np.bool_)):
            raise InvalidArgumentError("use_robot_limits", self.use_robot_limits, "True or False")
        iters = self.max_iterations
        if isinstance(iters, bool) or not isinstance(iters, (int, np.integer)) or iters < 1:
            raise InvalidArgumentError("max_iterations", iters, "a whole number >= 1")
        set_(self, "max_wall_s", _positive("max_wall_s", self.max_wall_s))
        set_(self, "th_stop", _positive("th_stop", self.th_stop, allow_none=False))
        if not isinstance(self.weights, OcpWeights):
            raise InvalidArgumentError("weights", self.weights, "an OcpWeights")
        set_(self, "_ee_refs", self._sample_path())
        set_(self, "_ee_rotation_refs", self._sample_rotations())

    @property
    def times(self) -> np.ndarray:
        """(K + 1,) knot times [s]."""
        return np.linspace(0.0, self.duration_s, self.knots + 1)

    def _sample_path(self) -> np.ndarray | None:
        if self.ee_path is None:
            return None
        refs = []
        for t in self.times[:-1]:
            refs.append(as_finite_array(f"ee_path(t={t:g})", self.ee_path(float(t)), (3,)))
        return np.array(refs)

    def _sample_rotations(self) -> np.ndarray | None:
        if self.ee_rotation_path is None:
            return None
        return np.array(
            [
                _rotation(f"ee_rotation_path(t={t:g})", self.ee_rotation_path(float(t)))
                for t in self.times[:-1]
            ]
        )

    def ee_rotation_references(self) -> np.ndarray | None:
        """(K, 3, 3) the ee orientation reference (rotation matrices, inertial axes) at the
        running knots ``t_k = k dt``, or ``None``."""
        return None if self._ee_rotation_refs is None else self._ee_rotation_refs.copy()

    def ee_references(self) -> np.ndarray | None:
        """(K, 3) the ee reference at the running knots ``t_k = k dt`` [m], or ``None``."""
        return None if self._ee_refs is None else self._ee_refs.copy()


__all__ = ["INTEGRATORS", "OcpTask", "OcpWeights"]
