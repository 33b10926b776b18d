"""Forward dynamics of the free-floating arm with zero base wrench and zero passive torques.

State and frames (DESIGN.md): Pinocchio's free-flyer layout, ``q = [r_0 (3) inertial
frame [m], quaternion x y z w (4), joint angles [rad]]`` and ``v = [v_0, omega_0 (LOCAL
base frame) [m/s, rad/s], joint rates [rad/s]]``.  Gravity is zero in every model.

Two modes:

- **torque-driven** (:func:`simulate_torque`): the active joints get ``tau_A(t, q, v)``;
  the base and the passive joints get zero; ``a = pin.aba(q, v, tau)``.
- **motion-driven** (:func:`simulate_motion`): the active joints follow a prescribed
  ``theta_A(t)``; base and passive accelerations come from eq 56 (exact form,
  :class:`fsjf.dynamics.MotionDrivenAcceleration`), and the torques that motion needs
  come from ``pin.rnea`` (eq 57).  The active entries of the state are integrated too
  (their rates are the prescribed rates), but every right-hand side evaluation, every
  output sample and :meth:`SimulationResult.state_at` use the *prescribed* values;
  the largest difference between integrated and prescribed values is recorded in
  ``metadata["active_consistency"]`` as a check of the integration.

Integration: :func:`scipy.integrate.solve_ivp` (DOP853 by default) on
``y = [q (nq), v (nv)]`` with the exact kinematic relation ``qdot``
(:func:`configuration_rate`): ``rdot_0 = R_0 v_0``, ``quatdot = 1/2 quat (x) [omega_0, 0]``,
joint angle rates = joint rates.  The quaternion is integrated in R^4 and normalized
wherever it is used: on entry to every right-hand side evaluation and in every output
sample (so ``result.q[:, 3:7]`` has unit norm).  The flow of ``quatdot`` preserves the
norm, so the renormalization only removes the integrator's error.  The dense output is
kept: :meth:`SimulationResult.state_at` gives normalized ``(q, v)`` at any time in the span.

Monitors (:func:`monitor`): total momentum about an inertial point (inertial frame),
kinetic energy, the passive joints' torque and the active power.

Files (:func:`save_result`, :func:`load_result`): ``.npz`` with the keys ``t, q, v,
tau, status, message`` (Pinocchio's layout) and ``metadata`` (a JSON string).

Not thread-safe: the right-hand side uses ``robot.data`` as workspace.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from fsjf.dynamics import MotionDrivenAcceleration, mass_matrix
from fsjf.errors import (
    FsjfError,
    InvalidArgumentError,
    NonFiniteError,
    ResultFileError,
    ShapeError,
    TimeSpanError,
)
from fsjf.fileio import atomic_write_bytes
from fsjf.kinematics import momentum_world
from fsjf.model import Robot
from fsjf.partition import Partition
from fsjf.validation import as_finite_array

METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
MODES = ("torque", "motion")
RESULT_KEYS = ("t", "q", "v", "tau", "status", "message", "metadata")

#: ``tau_active(t, q, v) -> (a,)`` active joint torques [N m].
TorqueFunction = Callable[[float, np.ndarray, np.ndarray], Any]
#: ``theta_A(t) -> (position (a,) [rad], velocity (a,) [rad/s], acceleration (a,) [rad/s^2])``.
MotionFunction = Callable[[float], tuple[Any, Any, Any]]


class NoDenseOutputError(FsjfError):
    """A result without dense output (e.g. loaded from a file) was asked for a state between samples."""


# -- kinematics of the state --------------------------------------------------------------
def normalize_configuration(q: np.ndarray) -> np.ndarray:
    """Copy of ``q`` (nq,) with its base quaternion ``q[3:7]`` scaled to unit norm."""
    out = np.array(q, dtype=float)
    norm = np.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2 + out[6] ** 2)
    if not norm > 1e-12:
        raise InvalidArgumentError("q[3:7]", out[3:7].tolist(), "a nonzero base quaternion (x y z w)")
    out[3:7] /= norm
    return out


def configuration_rate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(nq,) ``dq/dt`` for the free-flyer layout; ``q`` (nq,) with a unit quaternion, ``v`` (nv,).

    ``rdot_0 = R_0 v[0:3]`` (inertial frame [m/s]); ``quatdot = 1/2 quat (x) [omega, 0]``
    with ``omega = v[3:6]`` in the local base frame (Hamilton product, x y z w order);
    ``d q_k / dt = v_k`` for the 1-DOF arm joints.
    """
    x, y, z, w = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    vx, vy, vz = v[0], v[1], v[2]
    # R_0 v_lin, with R_0 from the unit quaternion
    rdot = (
        (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - z * w) * vy + 2 * (x * z + y * w) * vz,
        2 * (x * y + z * w) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - x * w) * vz,
        2 * (x * z - y * w) * vx + 2 * (y * z + x * w) * vy + (1 - 2 * (x * x + y * y)) * vz,
    )
    quatdot = (
        0.5 * (w * wx + y * wz - z * wy),
        0.5 * (w * wy + z * wx - x * wz),
        0.5 * (w * wz + x * wy - y * wx),
        -0.5 * (x * wx + y * wy + z * wz),
    )
    out = np.empty(len(q))
    out[0:3] = rdot
    out[3:7] = quatdot
    out[7:] = v[6:]
    return out


# -- result -------------------------------------------------------------------------------
@dataclass(eq=False)
class SimulationResult:
    """Samples of a simulation, with solve_ivp's status.

    Attributes:
        t: (N,) sample times [s].
        q: (N, nq) configurations, Pinocchio layout, unit quaternions.
        v: (N, nv) velocities, Pinocchio layout (base twist in the LOCAL base frame).
        tau: (N, nv) generalized forces acting: torque mode, ``tau_A`` on the active rows
            and exactly zero elsewhere; motion mode, ``pin.rnea(q, v, a)``, whose base
            (local spatial wrench [N, N m]) and passive rows are the residual that should
            be ~0.  Joint rows [N m].
        status: solve_ivp's status (0: reached the end, -1: integration failed).
        message: solve_ivp's message.
        metadata: JSON-ready dict: robot, base mass, partition (1-based joint numbers),
            scenario, mode, solver settings, ``nfev``; motion mode adds
            ``active_consistency``.
        wall_s: wall-clock time of the simulation [s].
        dense: ``t -> (q, v)`` normalized dense output, or ``None`` (loaded results).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    status: int
    message: str
    metadata: dict = field(default_factory=dict)
    wall_s: float = 0.0
    dense: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """True when the integration reached the end of the span (``status >= 0``)."""
        return self.status >= 0

    @property
    def passive_indices(self) -> np.ndarray:
        """(p,) indices into v of the passive joints (from ``metadata``)."""
        return self._indices("passive")

    @property
    def active_indices(self) -> np.ndarray:
        """(a,) indices into v of the active joints (from ``metadata``)."""
        return self._indices("active")

    def _indices(self, key: str) -> np.ndarray:
        try:
            order = sorted(self.metadata["passive"] + self.metadata["active"])
            return np.array([6 + order.index(k) for k in self.metadata[key]], dtype=int)
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidArgumentError(
                "result.metadata", self.metadata, "passive/active joint lists"
            ) from exc

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q (nq,), v (nv,))`` at scalar time ``t`` [s] in the span, from the dense output.

        Unit quaternion; in motion mode the active entries are the prescribed ones.
        Raises :class:`NoDenseOutputError` when there is no dense output and
        :class:`InvalidArgumentError` when ``t`` is outside the simulated span.
        """
        t = float(as_finite_array("t", t, ()))
        if self.dense is None:
            raise NoDenseOutputError(
                "this result has no dense output (loaded from a file?): use the samples t, q, v"
            )
        lo, hi = float(self.t[0]), float(self.t[-1])
        slack = 1e-12 * max(1.0, abs(lo), abs(hi))
        if not lo - slack <= t <= hi + slack:
            raise InvalidArgumentError("t", t, f"a time in the simulated span [{lo}, {hi}] s")
        return self.dense(min(max(t, lo), hi))


# -- validation helpers -------------------------------------------------------------------
def _check_vector(name: str, value: Any, size: int) -> np.ndarray:
    """Fast check of a callback's output: a finite (size,) float array."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, value, f"an array of {size} real numbers") from exc
    if arr.shape != (size,):
        if arr.size == size and arr.ndim <= 1:
            arr = arr.reshape(size)
        else:
            raise ShapeError(name, arr.shape, f"({size},)")
    if not np.isfinite(arr).all():
        raise NonFiniteError(name, np.flatnonzero(~np.isfinite(arr)).tolist())
    return arr


def _check_span(t_span: Any) -> tuple[float, float]:
    span = as_finite_array("t_span", t_span, (2,))
    t0, t1 = float(span[0]), float(span[1])
    if not t1 > t0:
        raise TimeSpanError("t_span", t0, t1)
    return t0, t1


def _check_options(rtol: Any, atol: Any, method: str, max_step: Any) -> dict:
    if method not in METHODS:
        raise InvalidArgumentError("method", method, " or ".join(repr(m) for m in METHODS))
    out = {}
    for name, value in (("rtol", rtol), ("atol", atol)):
        x = float(as_finite_array(name, value, ()))
        if not x > 0.0:
            raise InvalidArgumentError(name, value, "a finite tolerance > 0")
        out[name] = x
    step = float(np.asarray(max_step, dtype=float))
    if np.isnan(step) or not step > 0.0:
        raise InvalidArgumentError("max_step", max_step, "a step > 0 [s] (inf for no limit)")
    out["max_step"] = step
    return out


def _check_t_eval(t_eval: Any, t0: float, t1: float) -> np.ndarray | None:
    if t_eval is None:
        return None
    te = as_finite_array("t_eval", t_eval, (-1,))
    if te.size == 0 or te[0] < t0 or te[-1] > t1 or np.any(np.diff(te) <= 0.0):
        raise InvalidArgumentError(
            "t_eval", f"<array of {te.size} times>", f"increasing times inside t_span [{t0}, {t1}] s"
        )
    return te


def _check_initial(robot: Robot, partition: Partition, q0: Any, v0: Any) -> tuple[np.ndarray, np.ndarray]:
    partition.check_robot(robot)
    if partition.nv != robot.nv:
        raise ShapeError("partition", (partition.nv,), f"nv = {robot.nv} of the robot model")
    q0 = normalize_configuration(as_finite_array("q0", q0, (robot.nq,)))
    v0 = as_finite_array("v0", v0, (robot.nv,)).copy()
    return q0, v0


def _metadata(robot: Robot, partition: Partition, mode: str, scenario: str | None, options: dict) -> dict:
    return {
        "robot": robot.source,
        "base_mass_kg": float(robot.base_mass_kg),
        "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2, float).tolist(),
        "passive": list(partition.passive),
        "active": list(partition.active),
        "locked": list(partition.locked),
        "locked_angles_rad": {str(k): float(a) for k, a in robot.locked.items()},
        "robot_name": robot.name,
        "ee_frame": robot.ee_frame,
        "scenario": scenario,
        "mode": mode,
        **options,
        "max_step": None if np.isinf(options["max_step"]) else options["max_step"],  # strict JSON
    }


# -- simulation ---------------------------------------------------------------------------
def _integrate(rhs, y0, t0, t1, t_eval, options, method):
    return solve_ivp(
        rhs,
        (t0, t1),
        y0,
        method=method,
        t_eval=t_eval,
        dense_output=True,
        rtol=options["rtol"],
        atol=options["atol"],
        max_step=options["max_step"],
    )


def simulate_torque(
    robot: Robot,
    partition: Partition,
    q0: Any,
    v0: Any,
    t_span: Any,
    tau_active: TorqueFunction,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    t_eval: Any = None,
    max_step: float = np.inf,
    scenario: str | None = None,
) -> SimulationResult:
    """Torque-driven forward dynamics: tau_A on the active joints, zero elsewhere.

    Args:
        robot: the free-floating arm (gravity zero).
        partition: passive / active / locked joints; must fit ``robot``.
        q0: (nq,) initial configuration (the quaternion is normalized).
        v0: (nv,) initial velocity, base twist in the LOCAL base frame.
        t_span: (t0, t1) [s], t1 > t0.
        tau_active: ``tau_active(t, q, v) -> (a,)`` active torques [N m], in the
            partition's active order; ``q`` has a unit quaternion.
        rtol, atol: solve_ivp tolerances (atol applies to every state component, SI).
            The momentum drift scales with them: for SSRMS with a 100 kg base and tens
            of N m for 40 s it is about 1e4 x tol (8e-7 at 1e-10, 8e-10 at 1e-13), so a
            1e-8 conservation budget needs about 1e-13.
        method: a solve_ivp method (default DOP853).
        t_eval: (N,) output times within t_span, or ``None`` for the solver's steps.
        max_step: largest step [s].
        scenario: a name stored in the metadata.

    Returns:
        A :class:`SimulationResult`; ``tau`` is zero on the base and passive rows.

    Raises:
        TimeSpanError, NonFiniteError, ShapeError, InvalidArgumentError, PartitionError on
        bad inputs; ShapeError / NonFiniteError naming ``tau_active`` when the callback
        returns a bad value.
    """
    start = time.perf_counter()
    t0, t1 = _check_span(t_span)
    options = _check_options(rtol, atol, method, max_step)
    t_eval = _check_t_eval(t_eval, t0, t1)
    q0, v0 = _check_initial(robot, partition, q0, v0)
    if not callable(tau_active):
        raise InvalidArgumentError("tau_active", tau_active, "a callable tau_active(t, q, v) -> (a,)")
    model, data = robot.model, robot.data
    nq, nv = robot.nq, robot.nv
    act = partition.active_indices
    n_act = len(act)

    def torques(t, q, v):
        tau_a = _check_vector(f"tau_active(t={t:.6g})", tau_active(t, q.copy(), v.copy()), n_act)
        tau = np.zeros(nv)
        tau[act] = tau_a
        return tau

    def rhs(t, y):
        q = normalize_configuration(y[:nq])
        v = y[nq:]
        out = np.empty(nq + nv)
        out[:nq] = configuration_rate(q, v)
        out[nq:] = pin.aba(model, data, q, v, torques(t, q, v))
        return out

    sol = _integrate(rhs, np.concatenate([q0, v0]), t0, t1, t_eval, options, method)
    qs = np.array([normalize_configuration(y) for y in sol.y[:nq].T]).reshape(-1, nq)
    vs = sol.y[nq:].T.copy()
    taus = np.array([torques(t, q, v) for t, q, v in zip(sol.t, qs, vs, strict=True)]).reshape(-1, nv)

    def dense(t):
        y = sol.sol(t)
        return normalize_configuration(y[:nq]), y[nq:].copy()

    meta = _metadata(robot, partition, "torque", scenario, {**options, "method": method})
    meta["nfev"] = int(sol.nfev)
    return SimulationResult(
        t=np.asarray(sol.t, float).copy(),
        q=qs,
        v=vs,
        tau=taus,
        status=int(sol.status),
        message=str(sol.message),
        metadata=meta,
        wall_s=time.perf_counter() - start,
        dense=dense if sol.sol is not None else None,
    )


def simulate_motion(
    robot: Robot,
    partition: Partition,
    q0: Any,
    v0: Any,
    t_span: Any,
    theta_active: MotionFunction,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    t_eval: Any = None,
    max_step: float = np.inf,
    scenario: str | None = None,
    consistency_tol: float = 1e-9,
) -> SimulationResult:
    """Motion-driven forward dynamics: active joints follow ``theta_active``, eq 56 for the rest.

    Args:
        robot, partition, t_span, rtol, atol, method, t_eval, max_step, scenario: as in
            :func:`simulate_torque`.
        q0: (nq,) initial configuration; its active entries must equal the prescribed
            positions at t0 (within ``consistency_tol``).
        v0: (nv,) initial velocity (LOCAL base twist); its active entries must equal the
            prescribed rates at t0.
        theta_active: ``theta_active(t) -> (pos (a,) [rad], vel (a,) [rad/s], acc (a,)
            [rad/s^2])`` for the active joints, in the partition's active order.
        consistency_tol: allowed mismatch of q0/v0 with the prescribed motion at t0.

    Returns:
        A :class:`SimulationResult`; ``tau`` is ``pin.rnea(q, v, a)``: its active rows
        are the torques tau_A the motion needs (eq 57), its base and passive rows the
        residual (~0).  ``metadata["active_consistency"]`` holds the largest difference
        between the integrated and the prescribed active positions [rad] and rates [rad/s].

    Raises:
        As :func:`simulate_torque`, plus InvalidArgumentError when q0/v0 disagree with
        the prescribed motion at t0.
    """
    start = time.perf_counter()
    t0, t1 = _check_span(t_span)
    options = _check_options(rtol, atol, method, max_step)
    t_eval = _check_t_eval(t_eval, t0, t1)
    q0, v0 = _check_initial(robot, partition, q0, v0)
    if not callable(theta_active):
        raise InvalidArgumentError(
            "theta_active", theta_active, "a callable theta_active(t) -> (pos, vel, acc)"
        )
    model, data = robot.model, robot.data
    nq, nv = robot.nq, robot.nv
    act = partition.active_indices
    base_passive_acceleration = MotionDrivenAcceleration(robot, partition)  # eq 56
    act_q = act + 1  # 1-DOF joints: q index = v index + 1 (the quaternion has 4 coordinates)
    n_act = len(act)

    def prescribed(t):
        out = theta_active(t)
        try:
            pos, vel, acc = out
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(
                f"theta_active(t={t:.6g})", type(out).__name__, "a (pos, vel, acc) tuple"
            ) from exc
        name = f"theta_active(t={t:.6g})"
        return (
            _check_vector(f"{name} position", pos, n_act),
            _check_vector(f"{name} velocity", vel, n_act),
            _check_vector(f"{name} acceleration", acc, n_act),
        )

    def state(t, y):
        pos, vel, acc = prescribed(t)
        q = normalize_configuration(y[:nq])
        v = np.array(y[nq:], dtype=float)
        q[act_q] = pos
        v[act] = vel
        return q, v, acc

    pos0, vel0, _ = prescribed(t0)
    tol = float(as_finite_array("consistency_tol", consistency_tol, ()))
    mismatch = max(np.max(np.abs(q0[act_q] - pos0)), np.max(np.abs(v0[act] - vel0)))
    if mismatch > tol:
        raise InvalidArgumentError(
            "q0/v0",
            f"<active entries off by {mismatch:.3g}>",
            f"active positions and rates equal to theta_active(t0) within {tol:g}",
        )

    def rhs(t, y):
        q, v, acc = state(t, y)
        out = np.empty(nq + nv)
        out[:nq] = configuration_rate(q, v)
        out[nq:] = base_passive_acceleration(q, v, acc)
        return out

    sol = _integrate(rhs, np.concatenate([q0, v0]), t0, t1, t_eval, options, method)
    n = len(sol.t)
    qs, vs, taus = np.empty((n, nq)), np.empty((n, nv)), np.empty((n, nv))
    for i, (t, y) in enumerate(zip(sol.t, sol.y.T, strict=True)):
        q, v, acc = state(t, y)
        a = base_passive_acceleration(q, v, acc)
        qs[i], vs[i] = q, v
        taus[i] = pin.rnea(model, data, q, v, a)
    raw_q, raw_v = sol.y[:nq].T, sol.y[nq:].T

    def dense(t):
        q, v, _ = state(t, sol.sol(t))
        return q, v

    meta = _metadata(robot, partition, "motion", scenario, {**options, "method": method})
    meta["nfev"] = int(sol.nfev)
    meta["active_consistency"] = {
        "position_rad": float(np.max(np.abs(raw_q[:, act_q] - qs[:, act_q]))) if n else 0.0,
        "velocity_rad_s": float(np.max(np.abs(raw_v[:, act] - vs[:, act]))) if n else 0.0,
    }
    return SimulationResult(
        t=np.asarray(sol.t, float).copy(),
        q=qs,
        v=vs,
        tau=taus,
        status=int(sol.status),
        message=str(sol.message),
        metadata=meta,
        wall_s=time.perf_counter() - start,
        dense=dense if sol.sol is not None else None,
    )


# -- monitors -----------------------------------------------------------------------------
def monitor(robot: Robot, result: SimulationResult, point: Any = (0.0, 0.0, 0.0)) -> dict[str, Any]:
    """Conservation and torque monitors over the samples of ``result``.

    Returns a dict:
        ``momentum`` (N, 6): [P (kg m/s); L about ``point`` (kg m^2/s)], inertial frame;
        ``momentum_drift``: max |momentum - momentum[0]| over samples and components;
        ``linear_momentum_drift``, ``angular_momentum_drift``: the same per half;
        ``kinetic_energy_J`` (N,): 0.5 v^T M(q) v;
        ``passive_torque_Nm`` (N, p): tau on the passive rows (zero when free-swinging);
        ``base_wrench`` (N, 6): tau on the base rows (local frame [N, N m]);
        ``active_power_W`` (N,): tau_A . thetadot_A.

    ``point`` (3,) is a fixed point of the inertial frame [m].
    """
    q = np.asarray(result.q, float)
    v = np.asarray(result.v, float)
    if q.ndim != 2 or q.shape[1] != robot.nq or v.shape != (q.shape[0], robot.nv):
        raise ShapeError("result.q/result.v", q.shape, f"(N, {robot.nq}) and (N, {robot.nv}) for this robot")
    point = as_finite_array("point", point, (3,))
    momentum = np.array([momentum_world(robot, qi, vi, point) for qi, vi in zip(q, v, strict=True)])
    momentum = momentum.reshape(-1, 6)
    energy = np.array([0.5 * vi @ mass_matrix(robot, qi) @ vi for qi, vi in zip(q, v, strict=True)])
    drift = np.abs(momentum - momentum[:1]) if len(momentum) else np.zeros((0, 6))
    pas, act = result.passive_indices, result.active_indices
    return {
        "momentum": momentum,
        "momentum_drift": float(drift.max()) if drift.size else 0.0,
        "linear_momentum_drift": float(drift[:, :3].max()) if drift.size else 0.0,
        "angular_momentum_drift": float(drift[:, 3:].max()) if drift.size else 0.0,
        "kinetic_energy_J": energy,
        "passive_torque_Nm": result.tau[:, pas],
        "base_wrench": result.tau[:, :6],
        "active_power_W": np.sum(result.tau[:, act] * v[:, act], axis=1),
    }


# -- files --------------------------------------------------------------------------------
def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def save_result(path: str | Path, result: SimulationResult) -> Path:
    """Write ``result`` to ``path`` (``.npz``) atomically.

    Keys: ``t (N,)``, ``q (N, nq)``, ``v (N, nv)``, ``tau (N, nv)``, ``status`` (int),
    ``message`` (str) and ``metadata`` (JSON string of ``result.metadata`` plus
    ``wall_s``).  The dense output is not saved.
    """
    meta = dict(result.metadata)
    meta["wall_s"] = float(result.wall_s)
    buffer = io.BytesIO()
    np.savez(
        buffer,
        t=np.asarray(result.t, float),
        q=np.asarray(result.q, float),
        v=np.asarray(result.v, float),
        tau=np.asarray(result.tau, float),
        status=np.array(int(result.status)),
        message=np.array(str(result.message)),
        metadata=np.array(json.dumps(meta, default=_json_default, sort_keys=True, allow_nan=False)),
    )
    return atomic_write_bytes(path, buffer.getvalue())


def load_result(path: str | Path, robot: Robot | None = None) -> SimulationResult:
    """Read a result written by :func:`save_result` (never unpickles).

    With ``robot``, the arrays must fit it (q (N, nq), v and tau (N, nv)).

    Raises:
        ResultFileError: missing or corrupt file, missing keys, bad shapes, bad metadata,
            or arrays that do not fit ``robot``.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(path, "no such file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            if not hasattr(npz, "files"):
                raise ResultFileError(path, "not an .npz archive (a single array?)")
            missing = [k for k in RESULT_KEYS if k not in npz.files]
            if missing:
                raise ResultFileError(path, f"missing keys {missing} (has {sorted(npz.files)})")
            arrays = {k: npz[k] for k in RESULT_KEYS}
    except ResultFileError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ResultFileError(path, f"corrupt or not an .npz file ({type(exc).__name__}: {exc})") from exc
    except Exception as exc:  # zlib.error and friends from a damaged archive
        raise ResultFileError(path, f"corrupt .npz file ({type(exc).__name__}: {exc})") from exc

    try:
        t = np.asarray(arrays["t"], dtype=float)
        q = np.asarray(arrays["q"], dtype=float)
        v = np.asarray(arrays["v"], dtype=float)
        tau = np.asarray(arrays["tau"], dtype=float)
        status = int(arrays["status"])
        message = str(arrays["message"][()])
        meta = json.loads(str(arrays["metadata"][()]))
    except (TypeError, ValueError) as exc:
        raise ResultFileError(path, f"bad value ({exc})") from exc
    if not isinstance(meta, dict):
        raise ResultFileError(path, "metadata is not a JSON object")
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 0 or q.ndim != 2 or v.ndim != 2 or q.shape[0] != n or v.shape[0] != n or tau.shape != v.shape:
        raise ResultFileError(
            path,
            f"inconsistent shapes t {t.shape}, q {q.shape}, v {v.shape}, tau {tau.shape}: "
            "expected (N,), (N, nq), (N, nv), (N, nv)",
        )
    if robot is not None and (q.shape[1] != robot.nq or v.shape[1] != robot.nv):
        raise ResultFileError(
            path,
            f"q has {q.shape[1]} and v {v.shape[1]} columns but the robot has nq = {robot.nq}, "
            f"nv = {robot.nv} (another robot or locked joints?)",
        )
    wall_s = float(meta.pop("wall_s", 0.0))
    return SimulationResult(
        t=t, q=q, v=v, tau=tau, status=status, message=message, metadata=meta, wall_s=wall_s
    )


__all__ = [
    "METHODS",
    "MODES",
    "RESULT_KEYS",
    "NoDenseOutputError",
    "SimulationResult",
    "configuration_rate",
    "load_result",
    "monitor",
    "normalize_configuration",
    "save_result",
    "simulate_motion",
    "simulate_torque",
]
