"""The numbers of a scenario run that its figures draw, in the figures' units, computed once.

A :class:`RunData` wraps a :class:`~fsjf.scenarios.runner.ScenarioRun`: the PHYSICS track
(the zero-torque simulation) and, for first-order runs, the PLAN track, each with ``t``
(N,) [s], ``q`` (N, nq) and ``v`` (N, nv) in Pinocchio's free-flyer layout, plus the
passive reference, targets and monitors.  Joint quantities come out in deg, deg/s and
deg/s^2 for the paper's 1-based joint numbers; positions in m (inertial frame);
attitudes as roll-pitch-yaw [deg] in the ``pin.rpy`` convention, unwrapped over time.

Accelerations of the physics are exact, not finite differences: ``pin.aba(q, v, tau)``
with the stored generalized forces (in torque mode the applied ones; in motion mode
``tau = rnea(q, v, a)``, whose forward dynamics returns ``a``).  The plan's come from a
cubic spline of its velocities.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from fsjf.robot.state import base_rotation
from fsjf.scenarios.figures.style import PHYSICS, PLAN
from fsjf.sim.monitors import monitor
from fsjf.sim.replay import ee_positions


def ee_rpy_deg(robot, qs: np.ndarray) -> np.ndarray:
    """(N, 3) ``ee`` roll, pitch, yaw [deg] (pin.rpy), unwrapped over time."""
    out = np.empty((len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out[k] = pin.rpy.matrixToRpy(robot.data.oMf[robot.ee_frame_id].rotation)
    return np.degrees(np.unwrap(out, axis=0))


def base_rpy_deg(qs: np.ndarray) -> np.ndarray:
    """(N, 3) base roll, pitch, yaw [deg] (pin.rpy), unwrapped over time."""
    rpy = np.array([pin.rpy.matrixToRpy(base_rotation(q)) for q in qs]).reshape(-1, 3)
    return np.degrees(np.unwrap(rpy, axis=0))


def deflection_deg(qs: np.ndarray) -> np.ndarray:
    """(N,) rotation angle [deg] of the base from its attitude at the first sample."""
    r0 = base_rotation(qs[0])
    return np.degrees([np.linalg.norm(pin.log3(r0.T @ base_rotation(q))) for q in qs])


@dataclass
class Track:
    """One time history (physics or plan) in the units of the figures."""

    label: str
    style: dict
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    accel: Callable[[], np.ndarray]  # (N, nv), computed on demand

    @cached_property
    def a(self) -> np.ndarray:
        return self.accel()


class RunData:
    """The numbers of a run the figures need, computed once (lazily)."""

    def __init__(self, run):
        self.run = run
        self.robot = run.robot
        self.partition = run.partition
        self.passive = tuple(run.partition.passive)
        self.active = tuple(run.partition.active)
        physics = run.physics
        label = (
            "physics (closed loop, zero-torque passive)"
            if run.plan is None
            else "physics (zero-torque replay)"
        )
        self.physics = Track(label, PHYSICS, physics.t, physics.q, physics.v, self._physics_accel)
        self.plan = None
        if run.plan is not None:
            plan = run.plan
            label = getattr(plan, "label", f"plan ({plan.form} first-order relation)")
            self.plan = Track(label, PLAN, plan.t, plan.q, plan.v, self._plan_accel)

    @property
    def tracks(self) -> list[Track]:
        """The plan (if any) then the physics: the physics is drawn on top."""
        return [track for track in (self.plan, self.physics) if track is not None]

    def _physics_accel(self) -> np.ndarray:
        model, data, phys = self.robot.model, self.robot.data, self.run.physics
        return np.array(
            [pin.aba(model, data, q, v, tau) for q, v, tau in zip(phys.q, phys.v, phys.tau, strict=True)]
        ).reshape(len(phys.t), self.robot.nv)

    def _plan_accel(self) -> np.ndarray:
        plan = self.run.plan
        return CubicSpline(plan.t, plan.v, axis=0).derivative()(plan.t)

    # joint quantities [deg, deg/s, deg/s^2]
    def angles_deg(self, track: Track, joints) -> np.ndarray:
        return np.degrees(track.q[:, [self.robot.q_index(j) for j in joints]])

    def rates_deg(self, track: Track, joints) -> np.ndarray:
        return np.degrees(track.v[:, [self.robot.v_index(j) for j in joints]])

    def accels_deg(self, track: Track, joints) -> np.ndarray:
        return np.degrees(track.a[:, [self.robot.v_index(j) for j in joints]])

    def ee_m(self, track: Track) -> np.ndarray:
        return ee_positions(self.robot, track.q)

    @cached_property
    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(theta_d [deg] (N, p), thetadot_d [deg/s] (N, p)) at the physics times, or None."""
        if self.run.reference is None:
            return None
        values = [self.run.reference(float(t)) for t in self.physics.t]
        theta = np.array([np.atleast_1d(v[0]) for v in values], dtype=float)
        rate = np.array([np.atleast_1d(v[1]) for v in values], dtype=float)
        return np.degrees(theta), np.degrees(rate)

    @cached_property
    def passive_targets_deg(self) -> list[float] | None:
        scenario = self.run.scenario
        table = scenario.pd if scenario.kind == "pd" else scenario.plan
        targets = table.get("passive_target_deg")
        return None if targets is None else list(targets)

    @cached_property
    def monitor(self) -> dict:
        return monitor(self.robot, self.run.physics)


__all__ = ["RunData", "Track", "base_rpy_deg", "deflection_deg", "ee_rpy_deg"]
