"""A free-swinging last joint keeps its body's spin, and what that costs an orientation task.

**The conserved spin.**  Let passive revolute joint j carry the last body of the chain (no
joint below it; the ee rides on it), with its centroid on the joint axis n and n a
principal axis of its inertia about the centroid, the two other principal moments equal
(an axisymmetric body: SSRMS's link 7, ``diag(1.275, 1.275, 0.0531)`` about a centroid on
z7).  Euler's equation of that body about its centroid, along n (body axes):
``I_n d/dt(omega . n) + (I_2 - I_1) omega_1 omega_2 = tau . n``.  The joint transmits no
torque along n (free-swinging), its constraint torques are normal to n, and its reaction
force acts at a point of the axis, which passes through the centroid, so it has no moment
along n either; with ``I_1 = I_2`` the body's spin ``omega . n`` (inertial angular velocity
of the body along its own axis) is constant, whatever the other joints' torques and the
base do.  From rest it stays 0: the ee can never turn about n relative to inertial space.
(It assumes the joint truly free: no friction, stop or disturbance torque on it, as in
fsjf's zero-torque physics.)
:func:`conserved_spin_axis` finds such a joint; :func:`body_spin` evaluates the spin.

**What an orientation tube then needs.**  Let the ee follow a reference ``R_ref(t)`` with
body angular velocity ``w_ref``, within ``delta`` (angle of ``E = R_ref^T R``) at every
time, and let ``phi = log(E)``.  Then ``phi' = J_r(phi)^-1 (w - E^T w_ref)`` with ``w`` the
ee's body angular velocity, ``w . n = s0`` (the conserved spin), ``|E n - n| <= delta``
and ``||J_r^-1 - I|| <= k = delta / 2 + c(delta) delta^2``.  Integrating ``n . phi'``:

    |D| <= |phi_n(0)| + delta + delta V + k (W + V),   D = integral (w_ref . n) dt - s0 T,

with ``V = integral |w_ref| dt`` (the reference's own turning) and ``W = integral |w| dt``
(the ee's).  So any motion that stays in the tube turns the ee through at least

    W_min = (|D| - |phi_n(0)| - delta - delta V) / k - V    [rad]

in the run: a reference that turns about n by more than the tube can absorb is followed
only by chattering inside the tube (net turning about n comes from small loops about the
two other axes, second order in their size).  :func:`orientation_tube_turn_bound` gives
``W_min`` and its mean rate ``W_min / T``; this is a necessary condition for every planner,
proved, not measured.  It needs no rate limit, so it does not by itself make a task
infeasible; it says how fast the ee would have to turn.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import check_state
from fsjf.validation import as_finite_array

#: Relative tolerance of the axisymmetry test (centroid on the axis, equal moments).
AXISYMMETRY_RTOL = 1e-9


@dataclass(frozen=True)
class SpinAxis:
    """A passive joint whose body keeps its spin (module docstring).

    Attributes:
        joint: the joint's number (1-based).
        axis_joint: (3,) unit axis n in the joint's own frame.
        axis_ee: (3,) the same axis in the ee frame (constant: the ee rides on the body).
        axial_inertia_kg_m2: I_n, the body's moment about n through its centroid.
    """

    joint: int
    axis_joint: np.ndarray
    axis_ee: np.ndarray
    axial_inertia_kg_m2: float


def _joint_id(robot: Robot, joint: int) -> int:
    return int(robot.model.getJointId(robot.joint_names[joint - 1]))


def _axis_in_joint_frame(robot: Robot, joint_id: int) -> np.ndarray:
    model, data = robot.model, robot.data
    q = pin.neutral(model)
    jac = pin.computeJointJacobian(model, data, q, joint_id)  # LOCAL: the joint's own frame
    column = model.joints[joint_id].idx_v
    return jac[3:, column] / np.linalg.norm(jac[3:, column])


def conserved_spin_axis(robot: Robot, partition: Partition) -> SpinAxis | None:
    """The passive revolute joint whose body is the ee's, the chain's last, and axisymmetric
    about the joint axis with its centroid on it; ``None`` when no passive joint is one."""
    model = robot.model
    ee_parent = model.frames[robot.ee_frame_id].parentJoint
    for joint in partition.passive:
        jid = _joint_id(robot, joint)
        if jid != ee_parent or len(model.subtrees[jid]) != 1:
            continue  # not the last body, or the ee is elsewhere
        if robot.joint_types and robot.joint_types[joint - 1] == "prismatic":
            continue
        axis = _axis_in_joint_frame(robot, jid)
        inertia = model.inertias[jid]
        lever = np.asarray(inertia.lever, float)
        about_com = np.asarray(inertia.inertia, float)
        scale = max(float(np.abs(about_com).max()), 1e-300)
        off_axis = np.linalg.norm(lever - axis * float(lever @ axis))
        axial = float(axis @ about_com @ axis)
        spread = about_com @ axis - axial * axis  # zero when n is a principal axis
        normal = about_com - axial * np.outer(axis, axis)  # the moments normal to n, on the plane
        plane = np.eye(3) - np.outer(axis, axis)
        moments = np.linalg.eigvalsh(plane @ normal @ plane)[1:]  # drop the 0 along n
        if (
            off_axis > AXISYMMETRY_RTOL * max(1.0, float(np.linalg.norm(lever)))
            or np.linalg.norm(spread) > AXISYMMETRY_RTOL * scale
            or abs(moments[1] - moments[0]) > AXISYMMETRY_RTOL * scale
        ):
            continue
        ee_rotation = np.asarray(model.frames[robot.ee_frame_id].placement.rotation, float)
        return SpinAxis(joint, axis, ee_rotation.T @ axis, axial)
    return None


def body_spin(robot: Robot, spin_axis: SpinAxis, q, v) -> float:
    """The body's spin ``omega . n`` [rad/s] at state ``(q, v)``: its inertial angular
    velocity along its own axis."""
    q, v = check_state(robot, q, v)
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q, v)
    jid = _joint_id(robot, spin_axis.joint)
    return float(np.asarray(data.v[jid].angular) @ spin_axis.axis_joint)  # LOCAL velocity


def inverse_right_jacobian_bound(delta_rad: float) -> float:
    """``k(delta) = delta / 2 + c(delta) delta^2`` [-]: a bound of ``||J_r(phi)^-1 - I||`` over
    ``|phi| <= delta`` (``J_r^-1 = I + [phi]/2 + c [phi]^2``, ``c(x) = 1/x^2 - (1 + cos x) /
    (2 x sin x)``, increasing from 1/12; ``||[phi]|| = |phi|``).  ``delta`` in (0, pi/2]."""
    x = float(delta_rad)
    if not 0.0 < x <= math.pi / 2:
        raise InvalidArgumentError("delta_rad", delta_rad, "an angle in (0, pi/2] rad")
    c = 1.0 / 12.0 + x * x / 720.0 if x < 1e-3 else 1.0 / x**2 - (1.0 + math.cos(x)) / (2.0 * x * math.sin(x))
    return x / 2.0 + c * x * x


@dataclass(frozen=True)
class TurnBound:
    """What an orientation tube needs from an ee that keeps its spin (module docstring).

    Attributes:
        joint: the passive joint whose body keeps its spin.
        spin_rad_s: s0, the conserved spin [rad/s].
        reference_turn_about_axis_rad: D [rad], the reference's turning about n less s0 T.
        reference_turn_rad: V [rad], the reference's whole turning.
        tolerance_rad: delta [rad].
        least_turn_rad: W_min [rad] (0 when the tube absorbs D).
        least_mean_rate_rad_s: W_min / T [rad/s].
        duration_s: T [s].
    """

    joint: int
    spin_rad_s: float
    reference_turn_about_axis_rad: float
    reference_turn_rad: float
    tolerance_rad: float
    least_turn_rad: float
    least_mean_rate_rad_s: float
    duration_s: float

    def as_dict(self) -> dict:
        return asdict(self)

    def in_words(self) -> str:
        """One sentence with the numbers."""
        return (
            f"passive joint {self.joint} keeps the ee's spin about its axis at {self.spin_rad_s:.3g} rad/s "
            f"(a free-swinging, axisymmetric last body), while the reference turns about that axis by "
            f"{math.degrees(abs(self.reference_turn_about_axis_rad)):.1f} deg: staying within "
            f"{math.degrees(self.tolerance_rad):.3g} deg of it needs the ee to turn through at least "
            f"{self.least_turn_rad:.4g} rad in {self.duration_s:g} s (a mean of "
            f"{self.least_mean_rate_rad_s:.3g} rad/s, {math.degrees(self.least_mean_rate_rad_s):.4g} deg/s), "
            "chattering inside the tolerance"
        )


def orientation_tube_turn_bound(
    spin_axis: SpinAxis,
    reference_rotations,
    times_s,
    tolerance_rad: float,
    *,
    spin_rad_s: float = 0.0,
    start_error_rad: float = 0.0,
) -> TurnBound:
    """``W_min`` of the module docstring for the ee reference ``reference_rotations`` (N, 3, 3)
    (ee -> inertial) at ``times_s`` (N,) [s], tolerance ``tolerance_rad`` in (0, pi/2].

    The reference's body angular velocity is integrated by its increments ``log(R_i^T
    R_i+1)``: exact for a geodesic (its increments share one axis) and for any reference that
    is geodesic between its samples; for another smooth reference V is then a sum of chords,
    a little short, and ``W_min`` a little high.  ``start_error_rad``: ``|phi(0)|``, the ee's
    start off the reference [rad] (at most ``tolerance_rad`` for a motion in the tube)."""
    rotations = as_finite_array("reference_rotations", reference_rotations, (-1, 3, 3))
    times = as_finite_array("times_s", times_s, (len(rotations),))
    if len(times) < 2 or np.any(np.diff(times) <= 0.0):
        raise InvalidArgumentError("times_s", times_s, "at least 2 increasing times [s]")
    delta = float(tolerance_rad)
    k = inverse_right_jacobian_bound(delta)
    steps = np.array([pin.log3(a.T @ b) for a, b in zip(rotations[:-1], rotations[1:], strict=True)])
    duration = float(times[-1] - times[0])
    about = float(steps.sum(axis=0) @ spin_axis.axis_ee) - float(spin_rad_s) * duration
    turn = float(np.linalg.norm(steps, axis=1).sum())
    least = max((abs(about) - float(start_error_rad) - delta - delta * turn) / k - turn, 0.0)
    return TurnBound(
        spin_axis.joint, float(spin_rad_s), about, turn, delta, least, least / duration, duration
    )


__all__ = [
    "AXISYMMETRY_RTOL",
    "SpinAxis",
    "TurnBound",
    "body_spin",
    "conserved_spin_axis",
    "inverse_right_jacobian_bound",
    "orientation_tube_turn_bound",
]
