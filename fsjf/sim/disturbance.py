"""Bounded, band-limited external disturbances: a wrench on the base and torques on the joints.

Each channel is a sum of sinusoids, ``x(t) = sum_k a_k sin(2 pi f_k t + phi_k)``, with
frequencies ``f_k`` uniform in ``[0, cutoff_hz]`` (band-limited by construction), phases
uniform in ``[0, 2 pi)`` and positive amplitudes that sum to the channel's bound, so
``|x(t)| <= bound`` at every t, exactly.  The signal is smooth, so the adaptive integrator
of :func:`fsjf.sim.simulate.simulate_torque` resolves it without special care.

:func:`draw_disturbance` returns a :class:`GeneralizedDisturbance`, a callable
``(t, q, v) -> (nv,)`` generalized force for ``simulate_torque(..., disturbance=...)``:

- base rows: a force ``f`` [N] and a moment ``n`` [N m] about the base origin (C_0 for
  SSRMS), drawn in INERTIAL axes (a thruster misfire or plume fixed in space) and turned
  into Pinocchio's LOCAL base frame, ``tau[:3] = R_0^T f``, ``tau[3:6] = R_0^T n``;
  each inertial component is within its bound;
- joint rows: a torque [N m] on every arm joint in the model, active and passive alike
  (actuator noise, friction, cable drag), each within its bound.

Draws come from a :class:`numpy.random.Generator`, so one seed gives one disturbance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation


def _non_negative(name: str, value, *, positive: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x) or x < 0.0 or (positive and x == 0.0):
        raise InvalidArgumentError(name, value, "a finite number > 0" if positive else "a finite number >= 0")
    return x


@dataclass(frozen=True)
class BandLimitedNoise:
    """``c`` independent channels, each a sum of ``K`` sinusoids (module docstring).

    Attributes:
        amplitudes: (c, K) positive amplitudes, summing per channel to its bound.
        frequencies_hz: (c, K) in ``[0, cutoff]`` [Hz].
        phases_rad: (c, K).
    """

    amplitudes: np.ndarray
    frequencies_hz: np.ndarray
    phases_rad: np.ndarray

    @classmethod
    def draw(
        cls, rng: np.random.Generator, bounds, cutoff_hz: float, components: int = 8
    ) -> BandLimitedNoise:
        """Channels with ``|x_i(t)| <= bounds[i]`` for all t, band-limited to ``cutoff_hz``."""
        bounds = np.atleast_1d(np.asarray(bounds, dtype=float))
        if bounds.ndim != 1 or not np.all(np.isfinite(bounds)) or np.any(bounds < 0):
            raise InvalidArgumentError("bounds", bounds.tolist(), "finite bounds >= 0")
        cutoff = _non_negative("cutoff_hz", cutoff_hz, positive=True)
        if isinstance(components, bool) or not isinstance(components, (int, np.integer)) or components < 1:
            raise InvalidArgumentError("components", components, "an integer >= 1")
        shape = (bounds.size, int(components))
        weights = rng.uniform(0.5, 1.0, shape)
        amplitudes = bounds[:, None] * weights / weights.sum(axis=1, keepdims=True)
        return cls(amplitudes, rng.uniform(0.0, cutoff, shape), rng.uniform(0.0, 2.0 * math.pi, shape))

    @property
    def bounds(self) -> np.ndarray:
        """(c,) the bound of each channel (the sum of its amplitudes)."""
        return self.amplitudes.sum(axis=1)

    def __call__(self, t: float) -> np.ndarray:
        """(c,) the channels at time t [s]."""
        return np.sum(
            self.amplitudes * np.sin(2.0 * math.pi * self.frequencies_hz * t + self.phases_rad), axis=1
        )


@dataclass(frozen=True)
class DisturbanceBounds:
    """Bounds of :func:`draw_disturbance` (per component, see the module docstring).

    Attributes:
        base_force_N: each inertial component of the base force [N], >= 0.
        base_torque_Nm: each inertial component of the moment about the base origin [N m], >= 0.
        joint_torque_Nm: each arm joint's torque [N m], >= 0.
        cutoff_hz: highest frequency [Hz], > 0.
        components: sinusoids per channel, >= 1.
    """

    base_force_N: float = 0.0
    base_torque_Nm: float = 0.0
    joint_torque_Nm: float = 0.0
    cutoff_hz: float = 0.5
    components: int = 8

    def __post_init__(self) -> None:
        _non_negative("base_force_N", self.base_force_N)
        _non_negative("base_torque_Nm", self.base_torque_Nm)
        _non_negative("joint_torque_Nm", self.joint_torque_Nm)
        _non_negative("cutoff_hz", self.cutoff_hz, positive=True)

    @property
    def is_zero(self) -> bool:
        return self.base_force_N == self.base_torque_Nm == self.joint_torque_Nm == 0.0


@dataclass(frozen=True)
class GeneralizedDisturbance:
    """``(t, q, v) -> (nv,)`` generalized force: base wrench (LOCAL frame) and joint torques.

    Attributes:
        base_force, base_torque: 3-channel noises, inertial axes [N], [N m].
        joint_torque: (nv - 6)-channel noise [N m], in v order.
    """

    base_force: BandLimitedNoise
    base_torque: BandLimitedNoise
    joint_torque: BandLimitedNoise

    def wrench_world(self, t: float) -> np.ndarray:
        """(6,) [force (3) N, moment about the base origin (3) N m] in inertial axes."""
        return np.concatenate([self.base_force(t), self.base_torque(t)])

    def __call__(self, t: float, q, v=None) -> np.ndarray:
        rot_t = base_rotation(q).T
        wrench = self.wrench_world(t)
        return np.concatenate([rot_t @ wrench[:3], rot_t @ wrench[3:], self.joint_torque(t)])


def draw_disturbance(
    robot: Robot, bounds: DisturbanceBounds, rng: np.random.Generator
) -> GeneralizedDisturbance:
    """A disturbance on ``robot`` within ``bounds``, drawn from ``rng`` (base force, base
    moment, joint torques, in that order)."""
    if not isinstance(bounds, DisturbanceBounds):
        raise InvalidArgumentError("bounds", type(bounds).__name__, "a DisturbanceBounds")
    if not isinstance(rng, np.random.Generator):
        raise InvalidArgumentError("rng", type(rng).__name__, "a numpy.random.Generator")
    draw = lambda bound, n: BandLimitedNoise.draw(rng, np.full(n, bound), bounds.cutoff_hz, bounds.components)  # noqa: E731
    return GeneralizedDisturbance(
        draw(bounds.base_force_N, 3),
        draw(bounds.base_torque_Nm, 3),
        draw(bounds.joint_torque_Nm, robot.nv - 6),
    )


__all__ = ["BandLimitedNoise", "DisturbanceBounds", "GeneralizedDisturbance", "draw_disturbance"]
