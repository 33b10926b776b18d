"""Eq 78's null-space term that keeps the active joints inside their position ranges.

The PD law of eq 82 fixes only the passive rows: ``thetaddot_A = M_PA^+ (thetaddot_P* - C_PA)
+ (E - M_PA^+ M_PA) zeta`` (eqs 56, 78) leaves ``a - p`` directions of the active
accelerations free.  The paper sets ``zeta = 0``; this module's ``zeta`` (a,) [rad/s^2] is::

    zeta(t, q, v) = -k_H dH/dtheta_A (theta_A) - c thetadot_A

with ``H`` Chan and Dubey's joint-range criterion (:mod:`fsjf.motion.joint_range`, 1 at
mid-range, infinite at a limit; its gradient :func:`~fsjf.motion.joint_range.criterion_gradient`
[1/rad]), ``theta_A`` (a,) [rad] and ``thetadot_A`` (a,) [rad/s] the active joints' angles
and rates (``q`` and ``v`` in Pinocchio's layout), ``k_H`` [rad^2/s^2] the push toward
mid-range and ``c`` [1/s] a damping so that the null-space motion settles instead of winding
up.  Near mid-range (``H ~ 1 + theta^2/pi^2`` on a [-180, 180] deg joint) each joint's
null-space motion is ``theta'' = -(2 k_H / pi^2) theta - c theta'``, over-damped for these
gains; near a limit the push grows as the inverse square of the distance.

With the exact coupling (eq 56) the projector keeps ``M_PA thetaddot_A`` unchanged, so the
passive joints still follow ``e'' + K_D e' + K_P e = 0`` whatever ``zeta`` is: the term moves
only the active joints, and the torques (eq 57).

Gains, measured on ``pd-regulate`` (joint 1 passive from -50 to -30 deg, K_P = 0.1, K_D = 0.5,
40 s, Table 2 base; every joint's range [-180, 180] deg; q0 has joint 2 at -170 deg and
joint 6 at 170 deg, 10 deg from their limits, limit use 0.944).  Every run below ends with
joint 1 at -30.0013 deg and settles into the 0.1 deg band at 22.9 s, as the closed form:

==========  =====  ==========================  =====  =================  ============
k_H         c      worst joint: extreme [deg]  use    peak torque [N m]  peak rate
==========  =====  ==========================  =====  =================  ============
0 (paper)   0      joint 2: -361.1             2.006  302                5.9 deg/s
0           0.5    joint 2: -201.5             1.119  284                5.0 deg/s
0.001       1      joint 2: -179.2             0.996  27374              27.3 deg/s
0.003       1      joint 2: -178.5             0.992  5748               29.1 deg/s
0.005       1      joint 2: -176.0             0.978  6829               19.6 deg/s
0.007       1      joint 2: -171.7             0.954  2844               9.9 deg/s
**0.01**    **1**  joint 2: -170.0 (q0)        0.944  2594 (at t = 0)    12.0 deg/s
0.01        0.5    joint 2: -170.0 (q0)        0.944  2594 (at t = 0)    15.2 deg/s
0.02        1      joint 2: -170.0 (q0)        0.944  4904 (at t = 0)    19.0 deg/s
==========  =====  ==========================  =====  =================  ============

Damping alone slows the winding but does not stop it; a weak push lets joint 2 drift to
within a degree of its limit, where the steep barrier throws it back with large torques; from
``k_H = 0.01`` no joint comes closer to a limit than it starts.  The peak torque then is the
push at t = 0 (linear in ``k_H``: 4904 N m at 0.02), so the defaults are the smallest push
measured to hold every joint at or inside its start, with damping ``c = 1 /s`` (lower peak
rate than 0.5 at the same peak torque).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.joint_range import criterion_gradient
from fsjf.robot.model import Robot
from fsjf.validation import check_gain

#: k_H [rad^2/s^2], the default push toward mid-range (module docstring: measured).
LIMIT_GAIN = 0.01
#: c [1/s], the default damping of the null-space motion.
LIMIT_DAMPING = 1.0


@dataclass(frozen=True)
class JointRangeNullSpace:
    """``zeta(t, q, v) = -gain dH/dtheta_A - damping thetadot_A`` (a,) [rad/s^2], eq 78's term
    for :class:`fsjf.motion.passive_pd.PassivePD` ``(null_space=...)``.

    Attributes:
        robot, partition: the arm (its position limits) and its failure set.
        gain: k_H [rad^2/s^2] >= 0.  damping: c [1/s] >= 0.
    """

    robot: Robot
    partition: Partition
    gain: float = LIMIT_GAIN
    damping: float = LIMIT_DAMPING
    _lower: np.ndarray = field(init=False, repr=False, compare=False)
    _upper: np.ndarray = field(init=False, repr=False, compare=False)
    _active_q: list = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.partition.check_robot(self.robot)
        for name in ("gain", "damping"):
            object.__setattr__(self, name, check_gain(name, getattr(self, name)))
        ranges = [self.robot.limits.position_range_rad(j) for j in self.partition.active]
        object.__setattr__(self, "_lower", np.array([r[0] for r in ranges]))
        object.__setattr__(self, "_upper", np.array([r[1] for r in ranges]))
        object.__setattr__(self, "_active_q", [self.robot.q_index(j) for j in self.partition.active])

    def __call__(self, t: float, q, v) -> np.ndarray:
        """zeta (a,) [rad/s^2] at time t [s] (unused) and state (q (nq,), v (nv,))."""
        theta, rate = np.asarray(q)[self._active_q], np.asarray(v)[self.partition.active_indices]
        return -self.gain * criterion_gradient(theta, self._lower, self._upper) - self.damping * rate

    def describe(self) -> str:
        """One line for a summary: the formula and the gains."""
        return (
            f"eq 78's joint-range null-space term zeta = -k_H dH/dtheta_A - c thetadot_A "
            f"(Chan-Dubey H), k_H = {self.gain:g} rad^2/s^2, c = {self.damping:g} /s"
        )

    def to_dict(self) -> dict:
        """``{"law", "gain_rad2_s2", "damping_per_s", "criterion"}`` for a summary."""
        return {
            "law": "zeta = -k_H dH/dtheta_A - c thetadot_A",
            "gain_rad2_s2": self.gain,
            "damping_per_s": self.damping,
            "criterion": "Chan-Dubey H = sum (u - l)^2 / (4 (u - theta)(theta - l)) (fsjf.motion.joint_range)",
        }


__all__ = ["LIMIT_DAMPING", "LIMIT_GAIN", "JointRangeNullSpace"]
