"""Simulated runs for the fault-detection tests: SSRMS on the paper's light base (100 kg,
diag(100) kg m^2), every joint active, under a sample-and-hold controller at 100 Hz.

The controller (:func:`command`) holds, over knot interval k, ``tau = BIAS + AMPLITUDE
cos(2 pi t_k / PERIOD) - DAMPING qdot_k`` [N m].  Joint 3 gets a constant 40 N m (no
damping, no sine), so a loss of it is a torque step of known size; joint 7's command is
0.001 N m, too small to see its loss.  A failure at ``t_f`` (a knot) scales what the plant
gets on one joint by ``1 - fraction`` from then on (``fraction = 1``: free-swinging), or
locks the joint (:func:`locked_run`, through ``simulate_with_events``).  The commanded
torque is recorded separately, at the knots, as the controller computed it.

Runs are cached (one simulation per set of arguments per test session).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeEvent, ModeSchedule
from fsjf.sim.sampled import simulate_sampled

RATE_HZ = 100.0
HORIZON_S = 3.0
T_FAIL_S = 1.0
PERIOD_S = 4.0
#: Joints 1..7 [N m]: bias, cosine amplitude, and damping [N m s/rad].
BIAS = np.array([10.0, -20.0, 40.0, 15.0, -10.0, 5.0, 0.001])
AMPLITUDE = np.array([20.0, 30.0, 0.0, 20.0, 10.0, 5.0, 0.0])
DAMPING = np.array([50.0, 50.0, 0.0, 50.0, 20.0, 5.0, 0.0])
Q_DEG = np.array([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])


@cache
def robot(base_mass_kg: float = 100.0):
    return load_robot(base_mass_kg=base_mass_kg, base_inertia_kg_m2=[base_mass_kg] * 3)


def q0(rob) -> np.ndarray:
    return make_configuration(rob, np.radians(Q_DEG))


def knots(horizon_s: float = HORIZON_S) -> np.ndarray:
    return np.arange(int(round(horizon_s * RATE_HZ)) + 1) / RATE_HZ


def command(t: float, qdot: np.ndarray | None) -> np.ndarray:
    """(7,) the controller's torque [N m] at knot time ``t`` with joint rates ``qdot``."""
    tau = BIAS + AMPLITUDE * np.cos(2.0 * np.pi * t / PERIOD_S)
    return tau if qdot is None else tau - DAMPING * qdot


@dataclass(frozen=True)
class Run:
    """A simulated run sampled at the knots: t (N,), q (N, nq), v (N, nv), tau_cmd and
    tau_applied (N, nv) [N m] (base rows 0)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_cmd: np.ndarray
    tau_applied: np.ndarray


@cache
def sampled_run(
    joint: int | None = None, fraction: float = 1.0, horizon_s: float = HORIZON_S, per_knot: int = 1
) -> Run:
    """A run under :func:`command`; with ``joint``, that joint gets ``(1 - fraction)`` of its
    command from ``T_FAIL_S`` on.  Sampled ``per_knot`` times per knot interval (the command
    recorded at each sample is the one held then)."""
    rob = robot()
    ts = knots(horizon_s)
    t_eval = np.arange((ts.size - 1) * per_knot + 1) / (RATE_HZ * per_knot)
    cmd = np.zeros((ts.size, rob.nv))

    def control(k, q, v):
        tau = command(ts[k], v[6:])
        cmd[k, 6:] = tau
        got = tau.copy()
        if joint is not None and ts[k] >= T_FAIL_S - 1e-12:
            got[joint - 1] *= 1.0 - fraction
        return got

    part = Partition.for_robot(rob, [])
    res = simulate_sampled(rob, part, q0(rob), np.zeros(rob.nv), ts, control, t_eval=t_eval)
    assert res.success, res.message
    held = np.minimum(np.arange(t_eval.size) // per_knot, ts.size - 2)
    return Run(res.t, res.q, res.v, cmd[held], res.tau)


@cache
def locked_run(joint: int, horizon_s: float = HORIZON_S) -> Run:
    """A run under the constant command ``command(0, None)`` (no feedback), with ``joint`` locked by its brake at ``T_FAIL_S`` (an impulse on its row, then a rigid joint)."""
    rob = robot()
    ts = knots(horizon_s)
    schedule = ModeSchedule.for_robot(
        rob, events=[ModeEvent(joint=joint, becomes="locked", t_s=T_FAIL_S)], t_span=(0.0, horizon_s)
    )

    tau = command(0.0, None)  # constant, so that held and continuous torques agree

    def tau_active(t, q, v, modes):
        return {k: tau[k - 1] for k, mode in modes.items() if mode == "active"}

    res = simulate_with_events(
        rob, q0(rob), np.zeros(rob.nv), (0.0, horizon_s), schedule, tau_active, t_eval=ts
    )
    assert res.success, res.message
    cmd = np.zeros((ts.size, rob.nv))
    cmd[:, 6:] = tau
    return Run(res.t, res.q, res.v, cmd, res.tau)
