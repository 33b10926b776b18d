"""An excitation motion of the active joints, for identification from momentum.

Each active joint ``j`` follows a finite Fourier series in the cosines of the harmonics of
``omega_0 = 2 pi / T`` (``T`` the duration [s])::

    theta_j(t) = theta_j(0) + sum_h a_jh (1 - cos(h omega_0 t)),       h = 1..H

so it starts and ends at its initial angle with zero rate (``sin(h omega_0 t) = 0`` at 0
and T): a motion from rest back to the start, which leaves the total momentum zero.  Its
rate is ``sum_h a_jh h omega_0 sin(h omega_0 t)`` and its acceleration ``sum_h a_jh
(h omega_0)^2 cos(h omega_0 t)``.

The amplitudes ``a_jh`` [rad] are drawn from a seeded generator and scaled so that the
motion stays within a largest excursion from the start and a largest rate (and within the
robot's position and rate limits where it has finite ones); :func:`check_excitation`
refuses one that would not.  Which draw is best for identification is chosen by
:mod:`fsjf.scenarios.studies.identification` (the conditioning of the regressor along a simulated run).

The active joints track it through the NOMINAL model (:class:`ExcitationTracker`, eq 57)::

    f = kd (thetadot_d - thetadot_A) + kp (theta_d - theta_A)                 [rad/s^2]
    tau_A = M_tauA (thetaddot_d + f) + C_tauA + J_floor f                      [N m]

with ``J_floor = diag(max(0, inertia_floor_kg_m2 - (M_tauA)_jj))``: each joint's feedback acts
on at least ``inertia_floor_kg_m2``, whatever the model says.  Without it a joint whose nominal inertia is small (the wrist's, joint 7 of SSRMS)
has almost no feedback on a plant whose unknown payload multiplies that inertia by 13-109:
measured on the light base with a 20 kg payload, joint 7 then lagged its reference by 15-39
deg and turned at up to 0.35 rad/s against a 0.05 rad/s reference (its nominal inertia
(M_tauA)_77 is 0.05 kg m^2, the plant's 1.5-2.4).  A floor far above the plant's makes the
loop stiff on the nominal model.  Measured there (light base, 20 kg payload, kp = kd = 4,
joint 7's largest tracking error and rate): floor 2 kg m^2, 2.9 deg and 0.10 rad/s; 10 kg m^2
(the default), 0.31 deg and 0.05 rad/s; 25 kg m^2, 0.12 deg, but its runs took 2.4 times as
long; 50 kg m^2 slowed them a hundredfold.  The passive joints swing
free and the base floats, so their motion comes from the plant's physics, which is what
identification needs.

Angles [rad], rates [rad/s], accelerations [rad/s^2], torques [N m], times [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import active_elimination
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array, check_gain, check_positive

#: Samples per harmonic period used to bound the excursion and rate of a series.
_CHECK_SAMPLES_PER_PERIOD = 64


@dataclass(frozen=True, eq=False)
class Excitation:
    """A periodic excitation of the active joints (module docstring).

    Attributes:
        joints: (a,) the active joint numbers (1-based) it moves, in the partition's order.
        start_rad: (a,) their angles at t = 0 and t = T [rad].
        amplitudes_rad: (a, H) the cosine amplitudes ``a_jh`` [rad].
        duration_s: T [s] > 0.
    """

    joints: tuple[int, ...]
    start_rad: np.ndarray
    amplitudes_rad: np.ndarray
    duration_s: float

    def __post_init__(self) -> None:
        check_positive("duration_s", self.duration_s, "a duration > 0 s")
        a = len(self.joints)
        start = as_finite_array("start_rad", self.start_rad, (a,))
        amplitudes = as_finite_array("amplitudes_rad", self.amplitudes_rad, (a, -1))
        if amplitudes.shape[1] < 1:
            raise InvalidArgumentError("amplitudes_rad", amplitudes.shape, "at least one harmonic per joint")
        for name, array in (("start_rad", start), ("amplitudes_rad", amplitudes)):
            array = array.copy()
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    @property
    def harmonics(self) -> int:
        return int(self.amplitudes_rad.shape[1])

    def _phases(self, t) -> tuple[np.ndarray, np.ndarray]:
        """((H,) h omega_0, (N, H) h omega_0 t) at times ``t`` (N,)."""
        omega = 2.0 * math.pi / self.duration_s * np.arange(1, self.harmonics + 1)
        return omega, np.multiply.outer(np.atleast_1d(np.asarray(t, dtype=float)), omega)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(theta_d (a,), thetadot_d (a,), thetaddot_d (a,)) at time ``t`` [s]; held at the
        start (rest) outside [0, T]."""
        if not np.isfinite(t):
            raise InvalidArgumentError("t", t, "a finite time [s]")
        if not 0.0 <= t <= self.duration_s:
            zero = np.zeros(len(self.joints))
            return self.start_rad.copy(), zero, zero.copy()
        angle, rate, acc = self.series(np.array([t]))
        return angle[0], rate[0], acc[0]

    def series(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, rate, acceleration), each (N, a), at the times ``t`` (N,) in [0, T]."""
        omega, phase = self._phases(t)
        a = self.amplitudes_rad
        angle = self.start_rad + (1.0 - np.cos(phase)) @ a.T
        rate = np.sin(phase) @ (a * omega).T
        acc = np.cos(phase) @ (a * omega**2).T
        return angle, rate, acc

    def extremes(self) -> dict:
        """Sampled extremes over [0, T]: ``lowest_rad``, ``highest_rad`` (a,) angles and
        ``peak_rate_rad_s`` (a,), on a grid of 64 samples per period of the top harmonic."""
        t = np.linspace(0.0, self.duration_s, _CHECK_SAMPLES_PER_PERIOD * self.harmonics + 1)
        angle, rate, _ = self.series(t)
        return {
            "lowest_rad": angle.min(axis=0),
            "highest_rad": angle.max(axis=0),
            "peak_rate_rad_s": np.abs(rate).max(axis=0),
        }


def draw_excitation(
    robot: Robot,
    partition: Partition,
    q0,
    rng: np.random.Generator,
    *,
    duration_s: float = 15.0,
    harmonics: int = 3,
    max_excursion_rad: float = math.radians(20.0),
    max_rate_rad_s: float = 0.05,
    range_margin_rad: float = math.radians(1.0),
) -> Excitation:
    """One excitation with random amplitudes, scaled into the bounds.

    Amplitudes ``a_jh`` are drawn uniform in [-1, 1] / h (a falling spectrum, so the rates
    of the harmonics are of one size), then each joint's series is scaled by the largest
    factor that keeps ``|theta_j - theta_j(0)| <= max_excursion_rad``, ``|thetadot_j| <=
    max_rate_rad_s`` (and the robot's rate limit) and the angle ``range_margin_rad`` inside
    the joint's position range, on the sampled grid (:meth:`Excitation.extremes`).

    Args:
        robot, partition: the (nominal) robot and the failure set; the active joints are excited.
        q0: (nq,) the configuration at rest where the motion starts and ends.
        rng: the generator of the amplitudes.
        duration_s: T [s]; harmonics: H >= 1; max_excursion_rad [rad] > 0; max_rate_rad_s
            [rad/s] > 0; range_margin_rad [rad] >= 0.

    Raises InvalidArgumentError when a start angle lies within ``range_margin_rad`` of its
    range's end (no motion would fit).
    """
    check_positive("max_excursion_rad", max_excursion_rad, "an excursion > 0 rad")
    check_positive("max_rate_rad_s", max_rate_rad_s, "a rate > 0 rad/s")
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise InvalidArgumentError("harmonics", harmonics, "an integer >= 1")
    margin = check_gain("range_margin_rad", range_margin_rad)
    partition.check_robot(robot)
    joints = tuple(partition.active)
    start = as_finite_array("q0", q0, (robot.nq,))[[robot.q_index(j) for j in joints]]
    lower, upper = (np.array([robot.limits.position_range_rad(j)[k] for j in joints]) for k in (0, 1))
    room_down, room_up = start - (lower + margin), (upper - margin) - start
    if np.any(room_down <= 0.0) or np.any(room_up <= 0.0):
        k = int(np.argmin(np.minimum(room_down, room_up)))
        raise InvalidArgumentError(
            f"start of joint {joints[k]}",
            f"{math.degrees(start[k]):.4g} deg",
            f"an angle more than {math.degrees(margin):.3g} deg inside its range "
            f"[{math.degrees(lower[k]):.4g}, {math.degrees(upper[k]):.4g}] deg",
        )
    rate_limit = np.minimum(
        max_rate_rad_s, robot.limits.velocity_rad_s[[robot.limits.index(j) for j in joints]]
    )
    if np.any(rate_limit <= 0.0):
        k = int(np.argmin(rate_limit))
        raise InvalidArgumentError(
            f"rate limit of joint {joints[k]}",
            f"{rate_limit[k]:.4g} rad/s",
            "a limit > 0 rad/s (an active joint that can move)",
        )
    raw = rng.uniform(-1.0, 1.0, (len(joints), int(harmonics))) / np.arange(1, harmonics + 1)
    probe = Excitation(joints, start, raw, duration_s).extremes()
    down, up = start - probe["lowest_rad"], probe["highest_rad"] - start
    tiny = 1e-300
    scale = np.minimum.reduce(
        [
            max_excursion_rad / np.maximum(np.maximum(down, up), tiny),
            room_down / np.maximum(down, tiny),
            room_up / np.maximum(up, tiny),
            rate_limit / np.maximum(probe["peak_rate_rad_s"], tiny),
        ]
    )
    # 1 - 1e-9: scaled exactly onto a bound, rounding can put the sampled extreme an ulp beyond
    # it, which check_excitation would refuse (20 of 100 seeds against a 0.02 rad/s limit)
    return Excitation(joints, start, raw * (scale * (1.0 - 1e-9))[:, None], duration_s)


def check_excitation(robot: Robot, excitation: Excitation) -> None:
    """Raise InvalidArgumentError when ``excitation`` would leave a joint's position range or
    exceed its rate limit (the robot's finite limits), naming the joint and the numbers."""
    ext = excitation.extremes()
    for k, joint in enumerate(excitation.joints):
        lower, upper = robot.limits.position_range_rad(joint)
        low, high = float(ext["lowest_rad"][k]), float(ext["highest_rad"][k])
        if low < lower or high > upper:
            raise InvalidArgumentError(
                f"excitation of joint {joint}",
                f"[{math.degrees(low):.4g}, {math.degrees(high):.4g}] deg",
                f"angles within the joint range [{math.degrees(lower):.4g}, {math.degrees(upper):.4g}] deg",
            )
        limit = float(robot.limits.velocity_rad_s[robot.limits.index(joint)])
        if ext["peak_rate_rad_s"][k] > limit:
            raise InvalidArgumentError(
                f"excitation of joint {joint}",
                f"{ext['peak_rate_rad_s'][k]:.4g} rad/s",
                f"rates within the joint's limit {limit:.4g} rad/s",
            )


@dataclass(frozen=True)
class ExcitationTracker:
    """Computed-torque tracking of an :class:`Excitation` on the NOMINAL model (module docstring).

    Attributes:
        robot, partition: the controller's model and the failure set.
        excitation: the motion of the active joints.
        kp [1/s^2], kd [1/s]: tracking gains, >= 0.
        inertia_floor_kg_m2: the smallest inertia [kg m^2] >= 0 a joint's feedback acts on.
    """

    robot: Robot
    partition: Partition
    excitation: Excitation
    kp: float = 4.0
    kd: float = 4.0
    inertia_floor_kg_m2: float = 10.0

    def __post_init__(self) -> None:
        self.partition.check_robot(self.robot)
        check_gain("kp", self.kp)
        check_gain("kd", self.kd)
        check_gain("inertia_floor_kg_m2", self.inertia_floor_kg_m2)
        if tuple(self.excitation.joints) != tuple(self.partition.active):
            raise InvalidArgumentError(
                "excitation joints",
                list(self.excitation.joints),
                f"the active joints {list(self.partition.active)}",
            )

    def __call__(self, t: float, q, v) -> np.ndarray:
        """tau_A (a,) [N m] at time t [s] and state (q (nq,), v (nv,))."""
        angle_d, rate_d, acc_d = self.excitation.reference(t)
        angle = np.asarray(q)[[self.robot.q_index(j) for j in self.partition.active]]
        rate = np.asarray(v)[self.partition.active_indices]
        feedback = self.kd * (rate_d - rate) + self.kp * (angle_d - angle)
        coupling = active_elimination(self.robot, self.partition, q, v)
        floor = np.maximum(self.inertia_floor_kg_m2 - np.diag(coupling.M_tauA), 0.0)
        return coupling.M_tauA @ (acc_d + feedback) + coupling.C_tauA + floor * feedback


__all__ = ["Excitation", "ExcitationTracker", "check_excitation", "draw_excitation"]
