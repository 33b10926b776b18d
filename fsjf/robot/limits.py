"""Joint limits of the arm chain: position [rad], velocity [rad/s], effort [N m].

One :class:`JointLimits` per :class:`~fsjf.robot.model.Robot`, for the joints still in its
model (locked joints are rigid, so they have no limits here), in ``v`` order.  Unbounded is
``inf``: continuous joints' positions, and velocity or effort limits that the description
does not give.

URDF cannot say "unbounded" for a velocity or effort limit: urdfdom (hence Pinocchio)
requires both on every revolute ``<limit>`` and refuses ``inf``.  fsjf writes
:data:`UNBOUNDED_SENTINEL` there, and reads any value >= it back as ``inf``.

A prismatic joint on the chain has its limits in m, m/s and N in the same arrays;
:attr:`JointLimits.joint_types` says which joints are prismatic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsjf.errors import InvalidArgumentError, JointNumberError

#: Velocity/effort limit written into a URDF for "unbounded"; values >= it read as inf.
UNBOUNDED_SENTINEL = 1e30


def unbounded_if_sentinel(value: float) -> float:
    """``inf`` for a velocity/effort value >= :data:`UNBOUNDED_SENTINEL`, else the value."""
    return math.inf if value >= UNBOUNDED_SENTINEL else float(value)


def sentinel_if_unbounded(value: float) -> float:
    """The value to write into a URDF: :data:`UNBOUNDED_SENTINEL` for ``inf``."""
    return UNBOUNDED_SENTINEL if math.isinf(value) else float(value)


def check_joint_limit(where: str, lower: float, upper: float, velocity: float, effort: float) -> None:
    """Refuse limits that make no sense, naming ``where`` (e.g. ``"joint 'j1'"``).

    ``lower <= upper`` (each finite or the matching infinity), ``velocity >= 0`` and
    ``effort >= 0`` (finite or ``+inf``); NaN nowhere.

    Raises:
        InvalidArgumentError: naming the joint, the value and what is allowed.
    """
    for name, value in (("lower", lower), ("upper", upper), ("velocity", velocity), ("effort", effort)):
        if math.isnan(value):
            raise InvalidArgumentError(f"{where} {name} limit", value, "a number, not NaN")
    if lower == math.inf or upper == -math.inf:
        raise InvalidArgumentError(
            f"{where} position limits", (lower, upper), "lower < +inf and upper > -inf"
        )
    if lower > upper:
        raise InvalidArgumentError(f"{where} position limits", (lower, upper), "lower <= upper")
    for name, value in (("velocity", velocity), ("effort", effort)):
        if value < 0.0:
            raise InvalidArgumentError(f"{where} {name} limit", value, "a limit >= 0")


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Limits of the model's chain joints, in ``v`` order (``joint_numbers``).

    Attributes:
        joint_numbers: (n_model,) joint numbers (1-based), as :attr:`Robot.joint_numbers`.
        joint_names: (n_model,) their URDF names.
        joint_types: (n_model,) ``revolute``, ``continuous`` or ``prismatic``.
        lower_rad, upper_rad: (n_model,) position range [rad] (``-inf``/``inf``: unbounded).
        velocity_rad_s: (n_model,) largest |qdot| [rad/s] (``inf``: unbounded).
        effort_Nm: (n_model,) largest |tau| [N m] (``inf``: unbounded).
    """

    joint_numbers: tuple[int, ...]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    velocity_rad_s: np.ndarray
    effort_Nm: np.ndarray

    @classmethod
    def create(cls, joint_numbers, joint_names, joint_types, lower, upper, velocity, effort) -> JointLimits:
        """Checked limits (:func:`check_joint_limit` per joint); the arrays are read-only copies."""
        arrays = [np.array(x, dtype=float).reshape(-1) for x in (lower, upper, velocity, effort)]
        n = len(joint_numbers)
        if any(a.shape != (n,) for a in arrays) or len(joint_names) != n or len(joint_types) != n:
            raise InvalidArgumentError("joint limits", [a.shape for a in arrays], f"{n} values each")
        for k in range(n):
            check_joint_limit(f"joint {joint_numbers[k]} ({joint_names[k]!r})", *(a[k] for a in arrays))
        for a in arrays:
            a.flags.writeable = False
        return cls(tuple(int(j) for j in joint_numbers), tuple(joint_names), tuple(joint_types), *arrays)

    def index(self, joint_number: int) -> int:
        """Position of ``joint_number`` in the arrays."""
        if joint_number not in self.joint_numbers:
            raise JointNumberError("joint with limits", joint_number, max(self.joint_numbers, default=0))
        return self.joint_numbers.index(joint_number)

    def position_range_rad(self, joint_number: int) -> tuple[float, float]:
        """(lower, upper) [rad] of ``joint_number`` (infinite when unbounded)."""
        k = self.index(joint_number)
        return float(self.lower_rad[k]), float(self.upper_rad[k])

    def tightened(self, *, effort_Nm=None, velocity_rad_s=None) -> JointLimits:
        """These limits with velocity/effort limits lowered to ``min(own, given)`` (a scalar
        for every joint or one value per joint); never loosened."""
        velocity = (
            self.velocity_rad_s if velocity_rad_s is None else np.minimum(self.velocity_rad_s, velocity_rad_s)
        )
        effort = self.effort_Nm if effort_Nm is None else np.minimum(self.effort_Nm, effort_Nm)
        return JointLimits.create(
            self.joint_numbers,
            self.joint_names,
            self.joint_types,
            self.lower_rad,
            self.upper_rad,
            velocity,
            effort,
        )

    def to_dict(self) -> list[dict]:
        """JSON-ready, one entry per joint: angles [deg] (m for prismatic), rates [deg/s]
        and [rad/s] (m/s), effort [N m] (N); ``None`` where unbounded."""
        out = []
        for k, number in enumerate(self.joint_numbers):
            entry: dict = {"number": number, "name": self.joint_names[k], "type": self.joint_types[k]}
            lower, upper, velocity = self.lower_rad[k], self.upper_rad[k], self.velocity_rad_s[k]
            if self.joint_types[k] == "prismatic":
                entry.update(lower_m=lower, upper_m=upper, velocity_m_s=velocity, effort_N=self.effort_Nm[k])
            else:
                entry.update(
                    lower_deg=math.degrees(lower),
                    upper_deg=math.degrees(upper),
                    velocity_deg_s=math.degrees(velocity),
                    velocity_rad_s=velocity,
                    effort_Nm=self.effort_Nm[k],
                )
            out.append(
                {key: _finite(v) if key not in ("number", "name", "type") else v for key, v in entry.items()}
            )
        return out


def _finite(x: float) -> float | None:
    return None if math.isinf(x) else float(x)


__all__ = [
    "JointLimits",
    "UNBOUNDED_SENTINEL",
    "check_joint_limit",
    "sentinel_if_unbounded",
    "unbounded_if_sentinel",
]
