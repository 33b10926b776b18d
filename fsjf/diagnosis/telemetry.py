"""Telemetry: what a fault detector is fed, sampled at a fixed rate with seeded sensor noise.

A :class:`Telemetry` holds the sampled state and the *commanded* torque of a free-floating
arm, in Pinocchio's free-flyer layout (DESIGN.md): ``q = [r_0 (3) inertial [m], quaternion
x y z w (4), joint angles [rad]]``, ``v = [v_0, omega_0 (LOCAL base frame), joint rates]``.
``tau_cmd[j]`` is the command issued at ``t[j]`` and held until ``t[j + 1]`` (sample and
hold); the base rows are zero (nothing is commanded there).

:func:`sample_telemetry` turns a simulated run into telemetry: it picks the run's state at
the sample times ``t0 + j / rate_hz`` and the command held then, and adds Gaussian noise
drawn from ``np.random.default_rng(seed)``:

- joint angles ``q[7:]``: standard deviation ``angle_noise_deg`` [deg];
- joint rates ``v[6:]`` and base angular rates ``v[3:6]`` (a gyro's, base axes):
  ``rate_noise_deg_s`` [deg/s];
- base attitude: ``R_0 -> R_0 exp(delta)``, ``delta`` (3,) in base axes with standard
  deviation ``attitude_noise_deg`` [deg] per axis (the quaternion stays unit).

Base position and linear velocity are left exact (no sensor is modelled for them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.state import check_unit_quaternion
from fsjf.validation import as_finite_array, check_positive


def check_series(
    t: Any, q: Any, v: Any, tau_cmd: Any, *, nq: int | None = None, nv: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validated sampled series ``t (N,), q (N, nq), v (N, nv), tau_cmd (N, nv)``.

    ``t`` [s] strictly increasing, N >= 2; ``q`` with unit base quaternions; free-flyer sizes
    (``nq = nv + 1``); ``nq``/``nv`` when given (a robot's) must match.

    Raises:
        ShapeError, NonFiniteError, InvalidArgumentError: naming the array and what is allowed.
    """
    t = as_finite_array("t", t, (-1,))
    if t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise InvalidArgumentError(
            "t", f"<array of {t.size} times>", "at least 2 strictly increasing times [s]"
        )
    n = t.size
    q = as_finite_array("q", q, (n, -1 if nq is None else nq))
    v = as_finite_array("v", v, (n, -1 if nv is None else nv))
    if q.shape[1] != v.shape[1] + 1 or v.shape[1] < 7:
        raise ShapeError("q", q.shape, f"(N, nv + 1) = ({n}, {v.shape[1] + 1}), a free-flyer configuration")
    tau = as_finite_array("tau_cmd", tau_cmd, (n, v.shape[1]))
    check_unit_quaternion("q", q)
    return t, q, v, tau


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class Telemetry:
    """Sampled telemetry of one run (see the module docstring for layout and frames).

    Attributes:
        t: (N,) sample times [s], strictly increasing.
        q: (N, nq) measured configurations (unit quaternions).
        v: (N, nv) measured velocities (base twist in the LOCAL base frame).
        tau_cmd: (N, nv) commanded generalized forces [N m on joint rows], held from
            ``t[j]`` to ``t[j + 1]``; base rows 0.
        rate_hz: the sample rate [Hz] (``None`` for an irregular record).
        angle_noise_deg: std of the joint-angle noise [deg].
        rate_noise_deg_s: std of the joint- and base-angular-rate noise [deg/s].
        attitude_noise_deg: std of the base attitude error per axis [deg].
        seed: the noise seed (``None``: fresh entropy, not reproducible).

    The arrays are read-only copies; construction validates them (:func:`check_series`).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_cmd: np.ndarray
    rate_hz: float | None = None
    angle_noise_deg: float = 0.0
    rate_noise_deg_s: float = 0.0
    attitude_noise_deg: float = 0.0
    seed: int | None = None

    def __post_init__(self) -> None:
        for name, value in zip(
            ("t", "q", "v", "tau_cmd"), check_series(self.t, self.q, self.v, self.tau_cmd), strict=True
        ):
            object.__setattr__(self, name, _frozen(value))

    @property
    def nv(self) -> int:
        return self.v.shape[1]


def _non_negative(name: str, value: Any) -> float:
    x = float(as_finite_array(name, value, ()))
    if x < 0.0:
        raise InvalidArgumentError(name, value, "a standard deviation >= 0")
    return x


def sample_times(t0: float, t1: float, rate_hz: Any) -> np.ndarray:
    """(M,) times ``t0 + j / rate_hz`` [s] in ``[t0, t1]`` (``rate_hz`` > 0 [Hz])."""
    rate = check_positive("rate_hz", rate_hz, "a finite sample rate > 0 Hz")
    count = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
    return t0 + np.arange(count) / rate


def sample_telemetry(
    t: Any,
    q: Any,
    v: Any,
    tau_cmd: Any,
    *,
    rate_hz: float,
    angle_noise_deg: float = 0.0,
    rate_noise_deg_s: float = 0.0,
    attitude_noise_deg: float = 0.0,
    seed: int | None = None,
    state_at: Any = None,
) -> Telemetry:
    """Telemetry at ``rate_hz`` from a simulated run (arrays of a run, e.g. a ``SimulationResult``).

    Args:
        t: (N,) the run's sample times [s].
        q: (N, nq) and v: (N, nv): the run's states (free-flyer layout, LOCAL base twist).
        tau_cmd: (N, nv) the commanded torque at each run sample [N m] (held between
            samples; for a failed joint, what the controller asked for, not what it got).
        rate_hz: telemetry rate [Hz] > 0; samples at ``t[0] + j / rate_hz`` up to ``t[-1]``.
        angle_noise_deg, rate_noise_deg_s, attitude_noise_deg: noise std (>= 0), see the
            module docstring.
        seed: seed of ``np.random.default_rng`` (same seed, same noise); ``None``: fresh.
        state_at: optional ``state_at(t) -> (q, v)`` (a run's dense output) for sample times
            that are not among ``t``; without it every sample time must be one of ``t``
            (simulate with ``t_eval`` on the telemetry grid).

    The command at a sample time is the one held then: ``tau_cmd`` of the latest run sample
    at or before it.  The observer treats it as held over the telemetry interval, which is
    exact when the controller's knots lie on the telemetry grid.

    Raises:
        InvalidArgumentError: ``rate_hz <= 0``, a negative noise std, a sample time the run
            does not have (and no ``state_at``); ShapeError / NonFiniteError for bad arrays.
    """
    t, q, v, tau = check_series(t, q, v, tau_cmd)
    noise = {
        "angle_noise_deg": _non_negative("angle_noise_deg", angle_noise_deg),
        "rate_noise_deg_s": _non_negative("rate_noise_deg_s", rate_noise_deg_s),
        "attitude_noise_deg": _non_negative("attitude_noise_deg", attitude_noise_deg),
    }
    ts = sample_times(t[0], t[-1], rate_hz)
    tol = 1e-9 * max(1.0, float(np.abs(t).max()))
    held = np.searchsorted(t, ts + tol, side="right") - 1
    nearest = np.minimum(np.searchsorted(t, ts - tol, side="left"), t.size - 1)  # first t >= ts - tol
    exact = np.abs(t[nearest] - ts) <= tol
    qs, vs = q[nearest].copy(), v[nearest].copy()
    if not exact.all():
        if state_at is None:
            missing = float(ts[np.flatnonzero(~exact)[0]])
            raise InvalidArgumentError(
                "rate_hz",
                rate_hz,
                f"a rate whose sample times are among the run's times (t = {missing:.9g} s is not), "
                "or pass state_at(t) -> (q, v)",
            )
        for j in np.flatnonzero(~exact):
            qj, vj = state_at(float(ts[j]))
            qs[j], vs[j] = qj, vj
    n_arm = v.shape[1] - 6
    rng = np.random.default_rng(seed)
    qs[:, 7:] += np.radians(noise["angle_noise_deg"]) * rng.standard_normal((ts.size, n_arm))
    vs[:, 6:] += np.radians(noise["rate_noise_deg_s"]) * rng.standard_normal((ts.size, n_arm))
    vs[:, 3:6] += np.radians(noise["rate_noise_deg_s"]) * rng.standard_normal((ts.size, 3))
    tilt = np.radians(noise["attitude_noise_deg"]) * rng.standard_normal((ts.size, 3))
    if noise["attitude_noise_deg"] > 0.0:
        for j in range(ts.size):
            true = qs[j, 3:7].copy()
            rot = pin.Quaternion(true).toRotationMatrix() @ pin.exp3(tilt[j])
            meas = pin.Quaternion(rot).coeffs()  # x y z w
            qs[j, 3:7] = meas if np.dot(meas, true) >= 0.0 else -meas
    return Telemetry(t=ts, q=qs, v=vs, tau_cmd=tau[held], rate_hz=float(rate_hz), seed=seed, **noise)


__all__ = ["Telemetry", "check_series", "sample_telemetry", "sample_times"]
