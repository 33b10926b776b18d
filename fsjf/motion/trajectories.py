"""Time profiles and paths for end-effector tasks (Section 5 of the paper).

Three pieces, combined by :class:`Trajectory`:

- a *time profile* maps time t in [0, T] [s] to a path parameter s in [0, L] with
  s(0) = 0, s(T) = L and zero rate at both ends; calling it returns ``(s, sdot, sddot)``.
  Outside [0, T] it holds still (s = 0 before, s = L after, zero rates);
- a *path* maps s in [0, L] to a position (3,) [m] in the inertial frame and returns
  ``(p, dp/ds, d2p/ds2)``; :class:`LinePath` and :class:`ArcPath` are parametrized by
  arc length, so ``|dp/ds| = 1`` and s is in metres;
- an *orientation* maps s in [0, L] to a rotation R (3, 3) (body axes -> inertial axes)
  and the angular velocity per unit s, inertial axes; :class:`GeodesicOrientation`
  follows the shortest rotation on SO(3).

The paper's eq 80 speed ``v(t) = k t^2 (T - t)^2`` (:class:`QuarticSpeedProfile`) is the
derivative of the minimum-jerk quintic ``s = L (10 tau^3 - 15 tau^4 + 6 tau^5)``
(:class:`QuinticProfile`): with ``k = 30 L / T^5`` both give the same s(t).  The printed
coefficients of eq 80 imply a path length of :func:`paper_eq80_length` (3.6639 for
T = 40 s).  That number is not the length of the Section 5.1.1 arc (about 5.98 m from the
initial end-effector position through x_e_mid to x_e_des) but, to 3e-5, the angle that
arc sweeps (3.6640 rad): eq 80 seems to time the arc's angle [rad/s], not its length.
With :class:`Trajectory` either reading gives the same motion, because the path is
driven by the profile's progress s / L.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError
from fsjf.validation import as_finite_array

#: Eq 80 as printed: v(t) = c4 t^4 + c3 t^3 + c2 t^2 [m/s], t in seconds.
PAPER_EQ80_COEFFICIENTS = (1.0734e-6, -8.5874e-5, 1.7175e-3)
#: Task execution time of Section 5.1.1 [s].
PAPER_EQ80_DURATION_S = 40.0


# -- checks -------------------------------------------------------------------------------
def _positive(name: str, value: Any) -> float:
    x = float(as_finite_array(name, value, ()))
    if x <= 0.0:
        raise InvalidArgumentError(name, value, "a finite number > 0")
    return x


def _non_negative(name: str, value: Any) -> float:
    x = float(as_finite_array(name, value, ()))
    if x < 0.0:
        raise InvalidArgumentError(name, value, "a finite number >= 0")
    return x


def _point(name: str, value: Any) -> np.ndarray:
    return as_finite_array(name, value, (3,)).copy()


def check_rotation(name: str, value: Any, tol: float = 1e-9) -> np.ndarray:
    """``value`` as a (3, 3) rotation matrix (orthonormal within ``tol``, det +1)."""
    rot = as_finite_array(name, value, (3, 3))
    if not np.allclose(rot.T @ rot, np.eye(3), rtol=0.0, atol=tol) or np.linalg.det(rot) <= 0.0:
        raise InvalidArgumentError(name, rot.tolist(), "a rotation matrix (R^T R = I, det R = +1)")
    return rot.copy()


def _path_parameter(s: Any, length: float) -> float:
    """``s`` as a float in [0, length]; values outside by a rounding error are clamped."""
    x = float(as_finite_array("s", s, ()))
    slack = 1e-9 * max(length, 1.0)
    if x < -slack or x > length + slack:
        raise InvalidArgumentError("s", x, f"a path parameter in [0, {length}]")
    return min(max(x, 0.0), length)


# -- time profiles ------------------------------------------------------------------------
def quartic_speed_coefficients(length: float, duration_s: float) -> tuple[float, float, float]:
    """(c4, c3, c2) of eq 80, ``v(t) = c4 t^4 + c3 t^3 + c2 t^2``, for a path of ``length``.

    ``v = k t^2 (T - t)^2`` with ``k = 30 L / T^5`` so that the integral over [0, T] is L:
    ``c4 = k``, ``c3 = -2 k T``, ``c2 = k T^2``.
    """
    length = _non_negative("length", length)
    t_end = _positive("duration_s", duration_s)
    k = 30.0 * length / t_end**5
    return k, -2.0 * k * t_end, k * t_end**2


def paper_eq80_length(
    coefficients: tuple[float, float, float] = PAPER_EQ80_COEFFICIENTS,
    duration_s: float = PAPER_EQ80_DURATION_S,
) -> float:
    """Path length [m] implied by eq 80's printed coefficients: ``int_0^T v(t) dt``.

    ``c4 T^5 / 5 + c3 T^4 / 4 + c2 T^3 / 3``; about 3.66 m for the paper's T = 40 s.
    """
    c4, c3, c2 = (float(c) for c in as_finite_array("coefficients", coefficients, (3,)))
    t_end = _positive("duration_s", duration_s)
    return c4 * t_end**5 / 5.0 + c3 * t_end**4 / 4.0 + c2 * t_end**3 / 3.0


@dataclass(frozen=True)
class _Profile:
    duration_s: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration_s", _positive("duration_s", self.duration_s))
        object.__setattr__(self, "length", _non_negative("length", self.length))

    def _normalized(self, t: Any) -> tuple[np.ndarray, np.ndarray]:
        """(tau clipped to [0, 1], mask of t inside [0, T])."""
        t = as_finite_array("t", t)
        tau = t / self.duration_s
        return np.clip(tau, 0.0, 1.0), (tau > 0.0) & (tau < 1.0)

    @staticmethod
    def _out(values: tuple[np.ndarray, ...], scalar: bool):
        return tuple(float(x) for x in values) if scalar else values


@dataclass(frozen=True)
class QuarticSpeedProfile(_Profile):
    """Eq 80: speed ``sdot(t) = k t^2 (T - t)^2`` with ``k = 30 L / T^5``.

    ``s(t) = k (T^2 t^3 / 3 - T t^4 / 2 + t^5 / 5)``, ``sddot = 2 k t (T - t)(T - 2 t)``.
    Units: t [s]; s in the path's unit (m for arc-length paths).

    Attributes:
        duration_s: T > 0 [s].
        length: L >= 0, the path length.
    """

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(c4, c3, c2) of ``sdot = c4 t^4 + c3 t^3 + c2 t^2`` (see :func:`quartic_speed_coefficients`)."""
        return quartic_speed_coefficients(self.length, self.duration_s)

    def __call__(self, t: Any):
        """``(s, sdot, sddot)`` at ``t`` [s] (scalar -> floats, array -> arrays of t's shape)."""
        scalar = np.ndim(t) == 0
        tau, inside = self._normalized(t)
        big_t = self.duration_s
        tt = tau * big_t
        k = 30.0 * self.length / big_t**5
        s = k * (big_t**2 * tt**3 / 3.0 - big_t * tt**4 / 2.0 + tt**5 / 5.0)
        sdot = np.where(inside, k * tt**2 * (big_t - tt) ** 2, 0.0)
        sddot = np.where(inside, 2.0 * k * tt * (big_t - tt) * (big_t - 2.0 * tt), 0.0)
        return self._out((s, sdot, sddot), scalar)


@dataclass(frozen=True)
class QuinticProfile(_Profile):
    """Minimum-jerk quintic ``s = L (10 tau^3 - 15 tau^4 + 6 tau^5)``, ``tau = t / T``.

    Zero rate and zero acceleration at both ends.  Same s(t) as
    :class:`QuarticSpeedProfile` (see the module docstring).
    """

    def __call__(self, t: Any):
        """``(s, sdot, sddot)`` at ``t`` [s] (scalar -> floats, array -> arrays of t's shape)."""
        scalar = np.ndim(t) == 0
        tau, inside = self._normalized(t)
        big_t, length = self.duration_s, self.length
        s = length * tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        sdot = np.where(inside, length / big_t * 30.0 * tau**2 * (1.0 - tau) ** 2, 0.0)
        sddot = np.where(inside, length / big_t**2 * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau), 0.0)
        return self._out((s, sdot, sddot), scalar)


# -- paths --------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinePath:
    """Straight segment from ``p0`` to ``p1`` (3,) [m], inertial frame, arc-length parametrized.

    ``p(s) = p0 + s u`` with ``u = (p1 - p0) / L``, s in [0, L], ``L = |p1 - p0|``.  A
    zero-length segment has a zero tangent.
    """

    p0: np.ndarray
    p1: np.ndarray
    length: float = field(init=False)
    _tangent: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p0, p1 = _point("p0", self.p0), _point("p1", self.p1)
        length = float(np.linalg.norm(p1 - p0))
        object.__setattr__(self, "p0", p0)
        object.__setattr__(self, "p1", p1)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "_tangent", (p1 - p0) / length if length > 0.0 else np.zeros(3))

    def __call__(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p (3,), dp/ds (3,), d2p/ds2 (3,))`` at scalar ``s`` in [0, L] [m]."""
        s = _path_parameter(s, self.length)
        return self.p0 + s * self._tangent, self._tangent.copy(), np.zeros(3)


@dataclass(frozen=True)
class ArcPath:
    """Circular arc from ``p0`` through ``pm`` to ``p1`` (each (3,) [m], inertial frame).

    The circle is the one through the three points; s is arc length from ``p0``:
    ``p(s) = c + r (cos(s/r) e1 + sin(s/r) e2)`` with ``e1 = (p0 - c) / r`` and ``e2 =
    n x e1``, n the unit normal of the plane oriented so that the arc meets ``pm``
    before ``p1``.

    Attributes (derived): center (3,) [m], radius [m], normal (3,), angle (swept, rad,
    in (0, 2 pi)), length = radius * angle [m].

    Raises:
        InvalidArgumentError: the three points are (nearly) collinear or coincide.
    """

    p0: np.ndarray
    pm: np.ndarray
    p1: np.ndarray
    center: np.ndarray = field(init=False)
    radius: float = field(init=False)
    normal: np.ndarray = field(init=False)
    angle: float = field(init=False)
    length: float = field(init=False)
    _e1: np.ndarray = field(init=False, repr=False)
    _e2: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        p0, pm, p1 = _point("p0", self.p0), _point("pm", self.pm), _point("p1", self.p1)
        u, w = pm - p0, p1 - p0
        cross = np.cross(u, w)
        scale = np.linalg.norm(u) * np.linalg.norm(w)
        if not scale > 0.0 or np.linalg.norm(cross) <= 1e-9 * scale:
            raise InvalidArgumentError(
                "arc points",
                [p0.tolist(), pm.tolist(), p1.tolist()],
                "three distinct points that are not collinear",
            )
        cross2 = float(cross @ cross)
        # circumcenter: p0 + (|u|^2 (w x n) + |w|^2 (n x u)) / (2 |n|^2), n = u x w
        center = p0 + (float(u @ u) * np.cross(w, cross) + float(w @ w) * np.cross(cross, u)) / (2.0 * cross2)
        radius = float(np.linalg.norm(p0 - center))
        normal = cross / np.sqrt(cross2)
        e1 = (p0 - center) / radius
        e2 = np.cross(normal, e1)
        d1 = p1 - center
        angle = float(np.arctan2(d1 @ e2, d1 @ e1)) % (2.0 * np.pi)
        for name, value in (("p0", p0), ("pm", pm), ("p1", p1), ("center", center)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "angle", angle)
        object.__setattr__(self, "length", radius * angle)
        object.__setattr__(self, "_e1", e1)
        object.__setattr__(self, "_e2", e2)

    def __call__(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p (3,), dp/ds (3,) unit tangent, d2p/ds2 (3,) = -(p - c)/r^2)`` at scalar s [m]."""
        s = _path_parameter(s, self.length)
        phi = s / self.radius
        radial = np.cos(phi) * self._e1 + np.sin(phi) * self._e2
        tangent = -np.sin(phi) * self._e1 + np.cos(phi) * self._e2
        return self.center + self.radius * radial, tangent, -radial / self.radius


# -- orientation --------------------------------------------------------------------------
@dataclass(frozen=True)
class GeodesicOrientation:
    """Shortest rotation from ``R0`` to ``R1`` over s in [0, length].

    ``R(s) = R0 exp((s / L) log(R0^T R1))``.  Rotations map body axes to inertial axes.
    The angular velocity per unit s is constant, ``omega_s = R0 log(R0^T R1) / L``
    (inertial axes, rad per unit of s), and its s-derivative is zero.

    Attributes:
        R0, R1: (3, 3) rotation matrices.
        length: L > 0, the parameter range (use the position path's length to share s).
        axis_angle: (3,) ``log(R0^T R1)`` in R0's axes [rad] (derived).
    """

    R0: np.ndarray
    R1: np.ndarray
    length: float = 1.0
    axis_angle: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        r0, r1 = check_rotation("R0", self.R0), check_rotation("R1", self.R1)
        object.__setattr__(self, "R0", r0)
        object.__setattr__(self, "R1", r1)
        object.__setattr__(self, "length", _positive("length", self.length))
        object.__setattr__(self, "axis_angle", np.asarray(pin.log3(r0.T @ r1), float).copy())

    @property
    def angular_velocity_per_s(self) -> np.ndarray:
        """(3,) omega_s, inertial axes [rad per unit s]."""
        return self.R0 @ self.axis_angle / self.length

    def __call__(self, s: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(R (3, 3), omega_s (3,))`` at scalar ``s`` in [0, L]; omega_s in inertial axes."""
        s = _path_parameter(s, self.length)
        rot = self.R0 @ pin.exp3(self.axis_angle * (s / self.length))
        return np.asarray(rot), self.angular_velocity_per_s


# -- combined -----------------------------------------------------------------------------
@dataclass(frozen=True)
class TrajectoryPoint:
    """Desired end-effector motion at one time, inertial frame.

    Attributes:
        t: time [s].
        progress: sigma = s / L_profile in [0, 1].
        position, velocity, acceleration: (3,) [m, m/s, m/s^2] (classical acceleration).
        rotation: (3, 3) body -> inertial, or ``None`` without an orientation.
        angular_velocity, angular_acceleration: (3,) [rad/s, rad/s^2], inertial axes, or ``None``.
    """

    t: float
    progress: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None
    angular_acceleration: np.ndarray | None = None


@dataclass(frozen=True)
class Trajectory:
    """A path (and optionally an orientation) timed by a profile.

    Both are driven by the profile's progress ``sigma(t) = s(t) / L_profile`` in [0, 1]:
    the path is evaluated at ``sigma L_path`` and the orientation at ``sigma L_orient``, so
    each keeps its own parameter range (a pure rotation can use a zero-length path).
    For eq 80, build the profile with the path's length: then s is the arc length and
    sdot the speed [m/s].

    ``velocity = p' L_path sigmadot``, ``acceleration = p'' (L_path sigmadot)^2 + p'
    L_path sigmaddot``, ``angular_velocity = omega_s L_orient sigmadot`` and
    ``angular_acceleration = omega_s L_orient sigmaddot`` (omega_s is constant on a geodesic).
    """

    path: LinePath | ArcPath
    profile: QuarticSpeedProfile | QuinticProfile
    orientation: GeodesicOrientation | None = None

    def __post_init__(self) -> None:
        if not self.profile.length > 0.0:
            raise InvalidArgumentError("profile.length", self.profile.length, "a profile of length > 0")

    @property
    def duration_s(self) -> float:
        return self.profile.duration_s

    def __call__(self, t: Any) -> TrajectoryPoint:
        """The desired motion at scalar time ``t`` [s]."""
        t = float(as_finite_array("t", t, ()))
        s, sdot, sddot = self.profile(t)
        sigma, sigmadot, sigmaddot = (x / self.profile.length for x in (s, sdot, sddot))
        lp = self.path.length
        p, dp, ddp = self.path(min(sigma * lp, lp))
        point = {
            "t": t,
            "progress": sigma,
            "position": p,
            "velocity": dp * (lp * sigmadot),
            "acceleration": ddp * (lp * sigmadot) ** 2 + dp * (lp * sigmaddot),
        }
        if self.orientation is not None:
            lo = self.orientation.length
            rot, omega_s = self.orientation(min(sigma * lo, lo))
            point.update(
                rotation=rot,
                angular_velocity=omega_s * (lo * sigmadot),
                angular_acceleration=omega_s * (lo * sigmaddot),
            )
        return TrajectoryPoint(**point)


__all__ = [
    "PAPER_EQ80_COEFFICIENTS",
    "PAPER_EQ80_DURATION_S",
    "ArcPath",
    "GeodesicOrientation",
    "LinePath",
    "QuarticSpeedProfile",
    "QuinticProfile",
    "Trajectory",
    "TrajectoryPoint",
    "check_rotation",
    "paper_eq80_length",
    "quartic_speed_coefficients",
]
