"""The numbers of a scenario run that its figures draw, in the figures' units, computed once.

A :class:`RunData` wraps a :class:`~fsjf.scenarios.runner.ScenarioRun`: the PHYSICS track
(the zero-torque simulation) and, for first-order runs, the PLAN track, each with ``t``
(N,) [s], ``q`` (N, nq) and ``v`` (N, nv) in Pinocchio's free-flyer layout, plus the
passive reference, targets and monitors.  Joint quantities come out in each joint's display
unit (:mod:`fsjf.robot.joint_units`): deg, deg/s and deg/s^2 for a revolute joint, m, m/s
and m/s^2 for a prismatic one, for the paper's 1-based joint numbers; :meth:`RunData.axis_label`
names an axis's unit; positions in m (inertial frame);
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

from fsjf.robot.joint_units import joint_units
from fsjf.robot.state import base_rotation, rotation_angle_rad
from fsjf.scenarios.figures.style import PHYSICS, PLAN
from fsjf.scenarios.spec import passive_target_of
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
    return np.degrees([rotation_angle_rad(r0, base_rotation(q)) for q in qs])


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

    # joint quantities in each joint's unit [deg, deg/s, deg/s^2 | m, m/s, m/s^2]
    def to_display(self, values: np.ndarray, joints) -> np.ndarray:
        """(N, len(joints)) SI joint values [rad... | m...] in each joint's display unit."""
        scale = np.array([1.0 if joint_units(self.robot, j).prismatic else np.degrees(1.0) for j in joints])
        return np.asarray(values, dtype=float) * scale

    def positions(self, track: Track, joints) -> np.ndarray:
        """(N, len(joints)) joint positions [deg | m]."""
        return self.to_display(track.q[:, [self.robot.q_index(j) for j in joints]], joints)

    def rates(self, track: Track, joints) -> np.ndarray:
        """(N, len(joints)) joint rates [deg/s | m/s]."""
        return self.to_display(track.v[:, [self.robot.v_index(j) for j in joints]], joints)

    def accels(self, track: Track, joints) -> np.ndarray:
        """(N, len(joints)) joint accelerations [deg/s^2 | m/s^2]."""
        return self.to_display(track.a[:, [self.robot.v_index(j) for j in joints]], joints)

    def axis_label(self, joints, quantity: str) -> str:
        """The y label of an axis plotting ``joints``' ``quantity``: ``"position"``,
        ``"velocity"``, ``"acceleration"``, ``"deviation"`` or ``"effort"``, with the unit of the
        joints (``"angle [deg]"``, ``"displacement [m]"``; mixed: ``"... [deg; m: joint 3]"``)."""
        kinds = {
            "position": ("angle", "displacement", "deg", "m"),
            "deviation": ("deviation", "deviation", "deg", "m"),
            "velocity": ("velocity", "velocity", "deg/s", "m/s"),
            "acceleration": ("acceleration", "acceleration", "deg/s$^2$", "m/s$^2$"),
            "effort": ("torque", "force", "N m", "N"),
        }
        angular, linear, angular_unit, linear_unit = kinds[quantity]
        prismatic = [j for j in joints if joint_units(self.robot, j).prismatic]
        if not prismatic:
            return f"{angular} [{angular_unit}]"
        if len(prismatic) == len(joints):
            return f"{linear} [{linear_unit}]"
        listed = ", ".join(map(str, prismatic))
        return f"{angular} [{angular_unit}; {linear_unit}: joint {listed}]"

    def ee_m(self, track: Track) -> np.ndarray:
        return ee_positions(self.robot, track.q)

    @cached_property
    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(theta_d (N, p) [deg | m], thetadot_d (N, p) [deg/s | m/s]) of the passive joints at
        the physics times, or None."""
        if self.run.reference is None:
            return None
        values = [self.run.reference(float(t)) for t in self.physics.t]
        theta = np.array([np.atleast_1d(v[0]) for v in values], dtype=float)
        rate = np.array([np.atleast_1d(v[1]) for v in values], dtype=float)
        return self.to_display(theta, self.passive), self.to_display(rate, self.passive)

    @cached_property
    def passive_targets(self) -> list[tuple[float, str]] | None:
        """``[(target, unit), ...]`` of the passive joints in display units, or None."""
        given = passive_target_of(self.run.scenario)
        return None if given is None else list(zip(*given, strict=True))

    @cached_property
    def monitor(self) -> dict:
        return monitor(self.robot, self.run.physics)


__all__ = ["RunData", "Track", "base_rpy_deg", "deflection_deg", "ee_rpy_deg"]
