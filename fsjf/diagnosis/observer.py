"""The generalized-momentum residual (De Luca & Mattone 2003, 2005): a torque-loss observer.

With ``p = M(q) v`` the generalized momentum and Pinocchio's Coriolis matrix ``C(q, v)``
(``pin.computeCoriolisMatrix``), ``dM/dt = C + C^T`` along any motion, so the equations of
motion ``M a + C v = tau`` give ``dp/dt = tau + C^T v``: no acceleration and no inverse of
M are needed.  The residual

    r(t) = K_O [p(t) - p(0) - int_0^t (tau_cmd + C(q, v)^T v + r) ds]

obeys ``dr/dt = K_O (tau_applied - tau_cmd - r)``: each row is a first-order filter, time
constant ``1 / K_O``, of the generalized force its coordinate did not get (``tau_applied -
tau_cmd``).  A joint that stops delivering its command (free-swinging) drives ``r_k`` to
``-tau_cmd_k``; a healthy joint keeps ``r_k`` at the model and integration error.  The six
base rows have nothing commanded or applied: their residual is the model error (or an
external wrench).  Frames: Pinocchio's coordinates; the base rows are the LOCAL base frame
(``v[:6] = [v_0, omega_0]`` in base axes, rows 0-2 forces [N], rows 3-5 torques [N m]).

Discretization (exact for held torques).  Over ``[t_{i-1}, t_i]`` (``dt = t_i - t_{i-1}``):

- the command integral is ``tau_cmd[i-1] dt`` exactly (sample and hold);
- ``int C^T v`` is the trapezoid ``(b_{i-1} + b_i) dt / 2`` with ``b = C(q, v)^T v``: its
  error is ``O(dt^3)`` per step, the only approximation;
- the unknown force is taken constant over the step, ``d_i = (p_i - p_{i-1} - tau_cmd[i-1]
  dt - (b_{i-1} + b_i) dt / 2) / dt``, and the filter advanced exactly:
  ``r_i = e^{-K dt} r_{i-1} + (1 - e^{-K dt}) d_i``, ``r_0 = 0``.

So a step of missing force ``d`` at a sample time ``t_f`` gives ``r = d (1 - e^{-K (t - t_f)})``
at the samples, to the trapezoid's error.

The smoothed residual (:func:`smoothed`).  Measurement noise on the rates enters ``p = M v``
directly, so it reaches ``r`` unfiltered, times K: the residual's noise is white at the
telemetry rate, and lowering K slows the signal as much as the noise.  A second pole, ``ds/dt
= K_S (r - s)``, discretized ``s_i = e^{-K_S dt} s_{i-1} + (1 - e^{-K_S dt}) r_i``, divides that
noise by about ``sqrt(2 / (K_S dt))`` (6.3 at K_S = 5 /s and 100 Hz) for a lag of about
``1 / K_S`` on the signal.  Its row of a loss is still that joint's (the filter is the same on
every row), so isolation is unchanged.  Noise-free, the raw residual is the faster of the two;
with noise, the smoothed one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.diagnosis.telemetry import check_series
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array


@dataclass(frozen=True, eq=False)
class MomentumResidual:
    """The momentum residual of one record.

    Attributes:
        t: (N,) sample times [s].
        r: (N, nv) residual, Pinocchio's v order: rows 0-2 base force [N] and 3-5 base
            torque [N m] in the LOCAL base frame, rows 6.. joint torques [N m] (joint
            ``joint_numbers[i]`` is row ``6 + i``).  ``r[0] = 0``.
        gain: (nv,) observer gain K_O per row [1/s] (time constant ``1 / gain``).
        joint_numbers: the arm joints (1-based) of rows 6.., in v order.
        smoothing: (nv,) the second pole K_S per row [1/s] of a smoothed residual
            (:func:`smoothed`), ``None`` for the observer's own.
    """

    t: np.ndarray
    r: np.ndarray
    gain: np.ndarray
    joint_numbers: tuple[int, ...]
    smoothing: np.ndarray | None = None

    def row(self, joint_number: int) -> int:
        """The row (index into v) of arm joint ``joint_number`` (1-based)."""
        if joint_number not in self.joint_numbers:
            raise InvalidArgumentError(
                "joint_number", joint_number, f"one of the joints {list(self.joint_numbers)}"
            )
        return 6 + self.joint_numbers.index(joint_number)

    def joint(self, joint_number: int) -> np.ndarray:
        """(N,) residual of arm joint ``joint_number`` [N m]."""
        return self.r[:, self.row(joint_number)]

    def response(self, row: int, loss: np.ndarray) -> np.ndarray:
        """(N,) what this residual's row ``row`` shows of a held ``loss`` (N,) [N m]
        (``tau_applied - tau_cmd`` on that row, held from each sample): the observer's filter,
        then the smoothing pole where this residual has one."""
        y = filtered(self.t, loss, self.gain[row])
        return y if self.smoothing is None else smooth_samples(self.t, y, self.smoothing[row])


def observer_gain(gain: Any, nv: int) -> np.ndarray:
    """(nv,) gain K_O [1/s] from a scalar or a per-row (nv,) array; every entry finite > 0."""
    k = as_finite_array("gain", gain)
    if k.ndim == 0:
        k = np.full(nv, float(k))
    if k.shape != (nv,):
        raise ShapeError("gain", k.shape, f"a scalar or ({nv},), one gain per row of v [1/s]")
    if np.any(k <= 0.0):
        raise InvalidArgumentError("gain", k, "gains > 0 [1/s]")
    return k


def momentum_and_drift(robot: Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``p = M(q) v`` (N, nv) and ``b = C(q, v)^T v`` (N, nv) along validated samples."""
    model, data = robot.model, robot.data
    if np.any(model.gravity.linear != 0.0):
        raise InvalidArgumentError("robot", robot, "a model without gravity (fsjf's models: space)")
    p, b = np.empty_like(v), np.empty_like(v)
    zero = np.zeros(model.nv)
    for i in range(v.shape[0]):
        p[i] = pin.rnea(model, data, q[i], zero, v[i])  # M(q) v: no gravity in fsjf's models
        b[i] = pin.computeCoriolisMatrix(model, data, q[i], v[i]).T @ v[i]
    return p, b


def momentum_residual(robot: Robot, t: Any, q: Any, v: Any, tau_cmd: Any, gain: Any) -> MomentumResidual:
    """The momentum residual of a record (module docstring: definition and discretization).

    Args:
        robot: the observer's model (it may differ from the plant: the difference shows in
            the residual).
        t: (N,) sample times [s], strictly increasing.
        q: (N, nq) configurations (free-flyer layout, unit quaternions).
        v: (N, nv) velocities (base twist in the LOCAL base frame).
        tau_cmd: (N, nv) commanded generalized forces [N m], held from ``t[i]`` to
            ``t[i + 1]``; base rows 0.
        gain: K_O [1/s] > 0, a scalar or (nv,) per row.

    Returns:
        A :class:`MomentumResidual`.

    Raises:
        ShapeError, NonFiniteError, InvalidArgumentError: bad arrays or gain.
    """
    t, q, v, tau = check_series(t, q, v, tau_cmd, nq=robot.nq, nv=robot.nv)
    k = observer_gain(gain, robot.nv)
    p, b = momentum_and_drift(robot, q, v)
    r = np.zeros_like(v)
    for i in range(1, t.size):
        dt = t[i] - t[i - 1]
        d = (p[i] - p[i - 1] - tau[i - 1] * dt - 0.5 * (b[i - 1] + b[i]) * dt) / dt
        decay = np.exp(-k * dt)
        r[i] = decay * r[i - 1] + (1.0 - decay) * d
    return MomentumResidual(t=t, r=r, gain=k, joint_numbers=tuple(robot.joint_numbers))


def filtered(t: np.ndarray, u: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """(N, ...) the observer's filter applied to a held input ``u`` (N, ...), from 0 at ``t[0]``.

    ``y_i = e^{-K dt} y_{i-1} + (1 - e^{-K dt}) u_{i-1}``: the exact response of
    ``dy/dt = K (u - y)`` to ``u`` held over each interval; the residual of a loss
    ``tau_applied - tau_cmd = u`` (held) is ``filtered(t, u, gain)``.
    """
    y = np.zeros_like(u, dtype=float)
    for i in range(1, t.size):
        decay = np.exp(-gain * (t[i] - t[i - 1]))
        y[i] = decay * y[i - 1] + (1.0 - decay) * u[i - 1]
    return y


def smooth_samples(t: np.ndarray, x: np.ndarray, gain) -> np.ndarray:
    """``s_i = e^{-K dt} s_{i-1} + (1 - e^{-K dt}) x_i`` from ``s_0 = 0``, of the samples ``x``
    (N, ...) at ``t`` (N,) [s] (module docstring: the smoothed residual; ``r_0 = 0``): the
    recursion of :func:`filtered`, fed each interval's closing sample instead of its opening one."""
    x = np.asarray(x, dtype=float)
    return filtered(t, np.concatenate([x[1:], x[-1:]]), gain)  # the last entry is never read


def smoothed(residual: MomentumResidual, gain: Any) -> MomentumResidual:
    """The residual through a second pole ``K_S`` = ``gain`` [1/s] (scalar or (nv,), > 0):
    the same rows and samples, ``smoothing`` set (module docstring: the smoothed residual)."""
    if residual.smoothing is not None:
        raise InvalidArgumentError("residual", "<a smoothed residual>", "the observer's own residual")
    k = observer_gain(gain, residual.r.shape[1])
    return dataclasses.replace(residual, r=smooth_samples(residual.t, residual.r, k), smoothing=k)


__all__ = [
    "MomentumResidual",
    "filtered",
    "momentum_and_drift",
    "momentum_residual",
    "observer_gain",
    "smooth_samples",
    "smoothed",
]
