"""Conservation and torque monitors over the samples of a :class:`~fsjf.sim.results.SimulationResult`.

Total momentum about a fixed inertial point (inertial frame), kinetic energy, the passive
joints' torque, the base wrench and the active power, sample by sample.  With zero base
wrench and zero passive torques (the free-floating arm with free-swinging joints) the
momentum is conserved and the kinetic energy changes by the active work only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fsjf.coupling.terms import mass_matrix, momentum_world
from fsjf.errors import ShapeError
from fsjf.robot.model import Robot
from fsjf.sim.results import SimulationResult
from fsjf.validation import as_finite_array


def monitor(robot: Robot, result: SimulationResult, point: Any = (0.0, 0.0, 0.0)) -> dict[str, Any]:
    """Conservation and torque monitors over the samples of ``result``.

    Args:
        robot: the robot the result belongs to (q (N, nq), v (N, nv) must fit it).
        result: a :class:`~fsjf.sim.results.SimulationResult` (fresh or loaded).
        point: (3,) a fixed point of the inertial frame [m], for the angular momentum.

    Raises:
        ShapeError: the result does not fit ``robot``.

    Returns:
        A dict:
        ``momentum`` (N, 6): [P (kg m/s); L about ``point`` (kg m^2/s)], inertial frame;
        ``momentum_drift``: max |momentum - momentum[0]| over samples and components;
        ``linear_momentum_drift``, ``angular_momentum_drift``: the same per half;
        ``kinetic_energy_J`` (N,): 0.5 v^T M(q) v;
        ``passive_torque_Nm`` (N, p): tau on the passive rows (zero when free-swinging);
        ``base_wrench`` (N, 6): tau on the base rows (local frame [N, N m]);
        ``active_power_W`` (N,): tau_A . thetadot_A.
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


def relative_momentum_drift(robot: Robot, q, v) -> tuple[float, float]:
    """``(drift / scale, scale)`` over samples ``q`` (N, nq), ``v`` (N, nv).

    ``drift`` is max |h - h[0]| of the inertial momentum (6,) about the origin; ``scale`` is
    max_t |h(q, [0, thetadot])|, the momentum the joint motion alone carries (what the base
    must cancel), so the ratio says how much of it is lost (0 when nothing moves).
    """
    q, v = np.asarray(q, float), np.asarray(v, float)
    h = np.array([momentum_world(robot, qi, vi) for qi, vi in zip(q, v, strict=True)]).reshape(-1, 6)
    scale = 0.0
    for qi, vi in zip(q, v, strict=True):
        joints_only = vi.copy()
        joints_only[:6] = 0.0
        scale = max(scale, float(np.linalg.norm(momentum_world(robot, qi, joints_only))))
    drift = float(np.abs(h - h[:1]).max()) if len(h) else 0.0
    return (drift / scale if scale > 0.0 else 0.0), scale


__all__ = ["monitor", "relative_momentum_drift"]
