"""The numbers of a run with joint-mode events for ``summary.json``: each event's record,
momentum continuity across the events, peak torques.

Momentum: the total momentum h (6,) = [P (kg m/s); L about the inertial origin (kg m^2/s)]
in the inertial frame (:func:`fsjf.coupling.terms.momentum_world`), compared with the
momentum scale of :func:`fsjf.sim.monitors.relative_momentum_drift` (the largest momentum
the joint motion alone carries over the run, which the base must cancel).
"""

from __future__ import annotations

import numpy as np

from fsjf.coupling.terms import momentum_world
from fsjf.robot.model import Robot
from fsjf.sim.event_result import EventResult


def event_records(robot: Robot, physics: EventResult, scale: float) -> list[dict]:
    """One JSON-ready dict per event: time [s], joint, old and new mode, cause, |dv| (the
    norm of the velocity jump, Pinocchio's v), kinetic energy before and after [J], momentum
    h before and after (6,) and |h_after - h_before| / ``scale``, the brake impulse [N m s]."""
    out = []
    for e in physics.events:
        h0, h1 = momentum_world(robot, e.q, e.v_before), momentum_world(robot, e.q, e.v_after)
        out.append(
            {
                "t_s": float(e.t_s),
                "joint": int(e.joint),
                "old_mode": e.old_mode,
                "new_mode": e.new_mode,
                "cause": e.cause,
                "label": e.label,
                "velocity_jump_norm": float(np.linalg.norm(e.velocity_jump)),
                "joint_rate_before_rad_s": float(e.v_before[robot.v_index(e.joint)]),
                "joint_rate_after_rad_s": float(e.v_after[robot.v_index(e.joint)]),
                "joint_angle_deg": float(np.degrees(e.q[robot.q_index(e.joint)])),
                "kinetic_energy_before_J": float(e.kinetic_energy_before_J),
                "kinetic_energy_after_J": float(e.kinetic_energy_after_J),
                "momentum_before": h0.tolist(),
                "momentum_after": h1.tolist(),
                "momentum_jump_relative": float(np.abs(h1 - h0).max() / scale) if scale > 0 else 0.0,
                "impulse_Nms": {str(k): float(x) for k, x in e.impulse_Nms.items()},
            }
        )
    return out


def momentum_continuity(robot: Robot, physics: EventResult, scale: float) -> dict:
    """Momentum across the events: the largest jump at an event and the largest change
    between the samples on either side of each event, both relative to ``scale``."""
    jumps, across = [], []
    for e in physics.events:
        h0, h1 = momentum_world(robot, e.q, e.v_before), momentum_world(robot, e.q, e.v_after)
        jumps.append(float(np.abs(h1 - h0).max()))
        before = np.flatnonzero(physics.t < e.t_s)
        after = np.flatnonzero(physics.t >= e.t_s)
        if len(before) and len(after):
            i, j = before[-1], after[0]
            ha = momentum_world(robot, physics.q[i], physics.v[i])
            hb = momentum_world(robot, physics.q[j], physics.v[j])
            across.append(float(np.abs(hb - ha).max()))

    def rel(xs):
        return max(xs) / scale if xs and scale > 0 else 0.0

    return {
        "scale": scale,
        "max_jump_at_event_relative": rel(jumps),
        "max_change_across_event_samples_relative": rel(across),
        "meaning": "max |h_after - h_before| / scale at the events (the impulse), and between "
        "the samples either side of each event (integration included)",
    }


def peak_torques(robot: Robot, physics) -> dict[str, float]:
    """``{joint: max |tau| [N m]}`` over the run, per joint (brake torques included on locked rows)."""
    tau = np.asarray(physics.tau)
    return {
        str(k): float(np.abs(tau[:, robot.v_index(k)]).max()) if len(tau) else 0.0
        for k in robot.joint_numbers
    }


__all__ = ["event_records", "momentum_continuity", "peak_torques"]
