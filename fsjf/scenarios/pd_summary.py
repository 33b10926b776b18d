"""``summary["pd"]`` of a PD run (eq 82): the gains, the physics against the closed form of
``e'' + K_D e' + K_P e = 0`` per passive joint in its own unit (deg | m), and the settling
times of both into the band."""

from __future__ import annotations

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.passive_pd import pd_error_closed_form, settling_time
from fsjf.robot.joint_units import joint_units
from fsjf.robot.model import Robot


def pd_summary(robot: Robot, partition: Partition, physics, q0, targets_si, table: dict) -> dict:
    """``summary["pd"]``: the gains, how far the physics is from the closed-form solution of
    ``e'' + K_D e' + K_P e = 0`` (per passive joint in its unit, deg or m), and the settling
    times [s] of the physics and of the closed form into the band (``settle_band_deg`` for a
    revolute joint, ``settle_band_m`` for a prismatic one)."""
    kp, kd = table["kp"], table["kd"]
    passive_q = [robot.q_index(j) for j in partition.passive]
    error = targets_si - physics.q[:, passive_q]
    closed = np.column_stack(
        [pd_error_closed_form(physics.t, e0, 0.0, kp, kd) for e0 in targets_si - q0[passive_q]]
    )
    units = [joint_units(robot, j) for j in partition.passive]
    bands = [u.from_display(table["settle_band_m" if u.prismatic else "settle_band_deg"]) for u in units]
    deviation = np.abs(error - closed).max(axis=0)
    return {
        "kp": kp,
        "kd": kd,
        "closed_form_max_deviation": [
            {"joint": u.joint, "unit": u.position, "max": u.to_display(d)}
            for u, d in zip(units, deviation, strict=True)
        ],
        "settle_band": [
            {"joint": u.joint, "unit": u.position, "band": u.to_display(b)}
            for u, b in zip(units, bands, strict=True)
        ],
        "settle_band_deg": table["settle_band_deg"],
        "settling_time_s": [settling_time(physics.t, error[:, k], b) for k, b in enumerate(bands)],
        "closed_form_settling_time_s": [
            settling_time(physics.t, closed[:, k], b) for k, b in enumerate(bands)
        ],
    }


__all__ = ["pd_summary"]
