"""Second-order control of passive joints: the PD law of eq 82 through eqs 49/56 and 57.

Desired passive acceleration (eq 82), per passive joint::

    thetaddot_P* = thetaddot_d + K_D (thetadot_d - thetadot_P) + K_P (theta_d - theta_P)

then ``thetaddot_A = M_PA^+ (thetaddot_P* - C_PA) [+ (E - M_PA^+ M_PA) zeta]`` (eq 78 adds
the optional null-space term) and ``tau_A = M_tauA thetaddot_A + C_tauA`` (eq 57).

With ``form="exact"`` (M_PA, C_PA from eq 56) and ``M_PA`` of full row rank, the true
zero-torque dynamics then give ``thetaddot_P = thetaddot_P*`` exactly, so the error
``e = theta_d - theta_P`` obeys ``e'' + K_D e' + K_P e = 0``.  With ``form="paper"``
(eq 49) the same law is applied to the wrong model and the physics shows by how much.

The controller is a callable ``tau_active(t, q, v) -> (a,)`` for
:func:`fsjf.sim.simulate.simulate_torque`, i.e. it runs closed loop on the true physics.
Angles [rad], rates [rad/s], torques [N m]; q, v in Pinocchio's layout.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.forms import check_form
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import active_elimination
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array, check_gain

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def constant_reference(theta_des_rad) -> Reference:
    """A set-point reference: theta_d constant, zero rate and acceleration."""
    target = np.atleast_1d(np.asarray(theta_des_rad, dtype=float))
    zero = np.zeros_like(target)
    return lambda t: (target, zero, zero)


@dataclass(frozen=True)
class PassivePD:
    """The PD law of eq 82 on the passive joints, as a torque controller.

    Attributes:
        robot, partition: the system and its failure set.
        reference: ``t -> (theta_d (p,), thetadot_d (p,), thetaddot_d (p,))`` [rad, rad/s, rad/s^2].
        kp: K_P [1/s^2];  kd: K_D [1/s]  (scalars, the same for every passive joint).
        form: ``"exact"`` (eq 56) or ``"paper"`` (eq 49) for M_PA and C_PA.
        null_space: optional ``(t, q, v) -> zeta (a,)`` for eq 78's redundancy term.
    """

    robot: Robot
    partition: Partition
    reference: Reference
    kp: float
    kd: float
    form: str = "exact"
    null_space: Callable | None = None

    def __post_init__(self) -> None:
        check_form(self.form)
        self.partition.check_robot(self.robot)
        for name in ("kp", "kd"):
            check_gain(name, getattr(self, name))
        p, a = len(self.partition.passive), len(self.partition.active)
        if p > a:
            raise InvalidArgumentError(
                "partition",
                f"{p} passive, {a} active",
                "at least as many active joints as passive ones (eq 49)",
            )

    def desired_passive_acceleration(self, t: float, q, v) -> np.ndarray:
        """(p,) thetaddot_P* of eq 82 [rad/s^2]."""
        p = len(self.partition.passive)
        theta_d, rate_d, acc_d = (
            as_finite_array(f"reference(t={t:.6g})[{k}]", x, (p,)) for k, x in enumerate(self.reference(t))
        )
        theta = q[[self.robot.q_index(j) for j in self.partition.passive]]
        rate = v[self.partition.passive_indices]
        return acc_d + self.kd * (rate_d - rate) + self.kp * (theta_d - theta)

    def active_acceleration(self, t: float, q, v) -> tuple[np.ndarray, np.ndarray]:
        """(thetaddot_A (a,), tau_A (a,)) from eqs 82, 49/56 (or 78) and 57."""
        return active_for_passive_acceleration(
            self.robot, self.partition, self.form, self.null_space, t, q, v, self.desired_passive_acceleration
        )

    def __call__(self, t: float, q, v) -> np.ndarray:
        """tau_A (a,) [N m] at time t [s] and state (q, v)."""
        return self.active_acceleration(t, q, v)[1]


def active_for_passive_acceleration(
    robot: Robot, partition: Partition, form: str, null_space, t: float, q, v, passive_acceleration
) -> tuple[np.ndarray, np.ndarray]:
    """(thetaddot_A (a,) [rad/s^2], tau_A (a,) [N m]) that give the passive joints the
    acceleration ``passive_acceleration(t, q, v) -> (p,)`` [rad/s^2] on the model ``robot``.

    ``thetaddot_A = M_PA^+ (thetaddot_P* - C_PA) [+ (E - M_PA^+ M_PA) zeta]`` (eqs 49/56 in
    ``form``, eq 78 with ``zeta = null_space(t, q, v)`` when given) and
    ``tau_A = M_tauA thetaddot_A + C_tauA`` (eq 57).  ``passive_acceleration`` is called
    once, after the elimination at (q, v).
    """
    coupling = active_elimination(robot, partition, q, v, form)
    pinv = np.linalg.pinv(coupling.M_PA)
    acc_a = pinv @ (passive_acceleration(t, q, v) - coupling.C_PA)
    if null_space is not None:
        zeta = as_finite_array("zeta", null_space(t, q, v), (len(partition.active),))
        acc_a = acc_a + (np.eye(len(acc_a)) - pinv @ coupling.M_PA) @ zeta
    tau_a = coupling.M_tauA @ acc_a + coupling.C_tauA
    return acc_a, tau_a


def pd_error_closed_form(t, e0: float, edot0: float, kp: float, kd: float) -> np.ndarray:
    """Solution of ``e'' + kd e' + kp e = 0`` with e(0) = e0, e'(0) = edot0, at times ``t``.

    All three damping regimes; ``t`` (N,) [s], result (N,) in the unit of ``e0``.
    """
    t = np.asarray(t, dtype=float)
    disc = kd * kd - 4.0 * kp
    if disc < -1e-14:  # under-damped
        sigma, omega = -0.5 * kd, 0.5 * np.sqrt(-disc)
        b = (edot0 - sigma * e0) / omega
        return np.exp(sigma * t) * (e0 * np.cos(omega * t) + b * np.sin(omega * t))
    if disc > 1e-14:  # over-damped
        r1, r2 = 0.5 * (-kd + np.sqrt(disc)), 0.5 * (-kd - np.sqrt(disc))
        c1 = (edot0 - r2 * e0) / (r1 - r2)
        return c1 * np.exp(r1 * t) + (e0 - c1) * np.exp(r2 * t)
    r = -0.5 * kd  # critically damped
    return (e0 + (edot0 - r * e0) * t) * np.exp(r * t)


def settling_time(t, error, band: float) -> float | None:
    """First time [s] after which ``|error|`` stays within ``band`` (None if it never does)."""
    t = np.asarray(t, dtype=float)
    outside = np.flatnonzero(np.abs(np.asarray(error, dtype=float)) > band)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    if last + 1 >= t.size:
        return None
    return float(t[last + 1])
