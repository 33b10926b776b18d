"""Sliding-mode control of the passive joints, robust to a bounded model error.

Passive error and sliding variable, per passive joint (p of them)::

    e = theta_d - theta_P,      s = e' + lambda e                      [rad/s]

Desired passive acceleration (equivalent control + linear reaching term + switching term
with a boundary layer)::

    thetaddot_P* = thetaddot_d + lambda e' + k s + K sat(s / phi)

realised, like eq 82 in :class:`fsjf.motion.passive_pd.PassivePD`, through the exact
second-order coupling of the NOMINAL model (eq 56: ``thetaddot_A = M_PA^+ (thetaddot_P* -
C_PA)``, with eq 78's null-space term when given; eq 57: ``tau_A = M_tauA thetaddot_A +
C_tauA``).  ``sat(x) = clip(x, -1, 1)``.

**On the nominal model** the passive joints get ``thetaddot_P*`` exactly, so
``s' = -k s - K sat(s/phi)``: s reaches the layer ``|s| <= phi`` in at most
``(|s(0)| - phi) / K`` and then decays, and ``e`` follows ``e' = -lambda e + s``.

**Design rule (Slotine and Li, Applied Nonlinear Control, 1991, sec. 7.2; for passive
joints, Bergerman and Xu, ASME JDSMC 1996).**  Assume that on the plant the passive
joints get ``thetaddot_P = (E + Delta_G) thetaddot_P* + d`` with ``||Delta_G||_inf <=
eps`` (``gain_error``, the relative error of the nominal ``M_ptau`` map, e.g. from mass,
inertia and payload errors) and ``|d_i| <= D`` [rad/s^2] (unmodelled accelerations: the
error in ``C_PA``, external wrenches and joint torque disturbances through ``M^-1``).
With ``u_n = thetaddot_d + lambda e' + k s`` and the switching gain

    K = (eps ||u_n||_inf + D + eta) / (1 - eps),      eta > 0,

every ``s_i`` outside the layer obeys ``s_i s_i' <= -eta |s_i| - k s_i^2``: the layer is
reached in finite time, at most ``(|s_i(0)| - phi) / eta``, and never left.  Here
``switching_gain = D + eta`` and ``gain_error = eps``; the rule covers exactly the model
errors within (eps, D), no more.  Inside the layer the law is linear in s with slope
``k + K/phi``, so ``|s| <= phi`` from the reaching time t_r on, and then ``|e(t)| <=
phi/lambda + |e(t_r)| exp(-lambda (t - t_r))`` (the filter ``e' = -lambda e + s`` has DC
gain ``1/lambda``): the final error is within ``phi / lambda``, approached at the rate lambda.

**Layer and lambda for a band** (:func:`layer_for_band`).  Two conditions fix phi: the
band, ``phi / lambda <= band / 2`` (half the band, so that e enters the band in finite
time), and the bandwidth of the loop inside the layer, ``(D + eta) / ((1 - eps) phi) <=
bandwidth`` (the slope of the switching term where ``u_n`` is small, i.e. near the end).
Both hold iff ``lambda >= 2 (D + eta) / ((1 - eps) bandwidth band)``: lambda is raised to
that when the scenario's is smaller (a stiffer sliding surface, faster error decay), if
that is at most ``lam_max``; else lambda stays, the band is not covered and the rule says
so (``band_covered`` false).  k is lowered as lambda is raised, keeping ``k lambda`` (the
stiffness of the linear part ``e'' + (lambda + k) e' + lambda k e``), so a set-point step
``s(0) = lambda e(0)`` asks for no larger a first acceleration ``k s(0)`` than before: the
stiffer surface adds damping, not stiffness.  The slope ``eps ||u_n|| / ((1 - eps) phi)``
of the gain-error part is not capped: it is large only while ``u_n`` is, far from the target.

**Settling** (:func:`settling_bound`).  Outside the layer ``d|s|/dt <= -k |s| - eta``, so
``|s(t)| <= sigma(t) = (|s(0)| + eta/k) exp(-k t) - eta/k`` until it reaches phi at
``t_r = ln((|s(0)| + eta/k) / (phi + eta/k)) / k`` (``(|s(0)| - phi)/eta`` for k = 0), and
``|e(t)| <= beta(t)``, the solution of ``beta' = -lambda beta + sigma``, ``beta(0) =
|e(0)|`` (closed form); after t_r, ``|e(t)| <= phi/lambda + (beta(t_r) - phi/lambda)
exp(-lambda (t - t_r))``.  So on every plant within (eps, D) the band holds from ``t_r +
ln((beta(t_r) - phi/lambda) / (band - phi/lambda)) / lambda`` on (from t_r if ``beta(t_r)
<= band``).

**Self-motion** (:func:`self_motion_damping`).  With fewer passive rows than active joints
the law leaves the active joints a self-motion; eq 78's ``zeta = -d thetadot_A`` damps it.
An active joint j that the passive rows do not see (``M_PA[:, j] = 0``: SSRMS's wrist roll,
joint 7, ``|M_PA[:, 7]| ~ 1e-5 |M_PA|``) then obeys, on the nominal model, ``thetaddot_j =
-d thetadot_j + delta_j`` with ``delta_j`` the acceleration the disturbance causes there;
so from rest ``|thetadot_j| <= A_j / d`` when ``|delta_j| <= A_j``.  On SSRMS that joint is
also the lightest (0.053 kg m^2: 9.4 rad/s^2 per 0.5 N m), so ``d = A / rate_bound`` keeps it
below ``rate_bound``; for joints the passive rows do see, the bound is a guide only.

**Chattering.**  ``K sign(s)`` would switch the torques at the integrator's rate.  The
boundary layer replaces it by a continuous, Lipschitz law (slope ``K/phi``), so the
torques are as smooth as the state: their total variation per second is bounded by
``(k + K/phi) |s'|`` times the gain from passive accelerations to torques
(``||M_tauA M_PA^+||``), no switching at all.  The price: the error is only driven into
``|e| <= phi/lambda``, not to zero.

Angles [rad], rates [rad/s], accelerations [rad/s^2], torques [N m]; q, v in Pinocchio's layout.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.forms import check_form
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import Reference, active_for_passive_acceleration
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array


def check_gain(name: str, value, *, positive: bool = False, below_one: bool = False) -> None:
    try:
        x = float(value)
        ok = np.isfinite(x) and (x > 0 if positive else x >= 0) and (not below_one or x < 1)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        allowed = (
            "a number in [0, 1)" if below_one else "a finite gain > 0" if positive else "a finite gain >= 0"
        )
        raise InvalidArgumentError(name, value, allowed)


def switching_gain_rule(u_n: np.ndarray, gain_error: float, switching_gain: float) -> float:
    """K = (eps ||u_n||_inf + D + eta) / (1 - eps) of the design rule (module docstring), for
    the nominal part ``u_n`` (k,) of the law, ``gain_error`` eps in [0, 1) and
    ``switching_gain`` = D + eta >= 0 (in the units of ``u_n``)."""
    eps = float(gain_error)
    return (eps * float(np.max(np.abs(u_n), initial=0.0)) + float(switching_gain)) / (1.0 - eps)


def sliding_acceleration(acc_d, e, edot, lam, k, switching_gain, boundary_layer, gain_error) -> np.ndarray:
    """The boundary-layer law (module docstring) on rows of one unit: desired acceleration
    ``u_n + K sat(s / phi)`` with ``s = e' + lam e``, ``u_n = acc_d + lam e' + k s`` and K from
    :func:`switching_gain_rule`; ``acc_d, e, edot`` (k,) (e.g. [rad/s^2, rad, rad/s] or
    [m/s^2, m, m/s]), gains as in :class:`PassiveSlidingMode`."""
    s = edot + lam * e
    u_n = acc_d + lam * edot + k * s
    return u_n + switching_gain_rule(u_n, gain_error, switching_gain) * np.clip(s / boundary_layer, -1.0, 1.0)


@dataclass(frozen=True)
class PassiveSlidingMode:
    """Boundary-layer sliding-mode control of the passive joints, as a torque controller.

    Attributes:
        robot, partition: the NOMINAL system and its failure set.
        reference: ``t -> (theta_d (p,), thetadot_d (p,), thetaddot_d (p,))`` [rad, rad/s, rad/s^2].
        lam: lambda, the slope of the sliding surface [1/s], > 0.
        k: linear reaching gain [1/s], >= 0.
        switching_gain: ``D + eta`` [rad/s^2], >= 0 (module docstring).
        boundary_layer: phi [rad/s], > 0.
        gain_error: eps, the bound of the relative error of the passive gain, in [0, 1).
        form: ``"exact"`` (eq 56) or ``"paper"`` (eq 49) for the nominal M_PA, C_PA.
        null_space: optional ``(t, q, v) -> zeta (a,)`` for eq 78's redundancy term.
    """

    robot: Robot
    partition: Partition
    reference: Reference
    lam: float
    k: float
    switching_gain: float
    boundary_layer: float
    gain_error: float = 0.0
    form: str = "exact"
    null_space: Callable | None = None

    def __post_init__(self) -> None:
        check_form(self.form)
        self.partition.check_robot(self.robot)
        check_gain("lam", self.lam, positive=True)
        check_gain("k", self.k)
        check_gain("switching_gain", self.switching_gain)
        check_gain("boundary_layer", self.boundary_layer, positive=True)
        check_gain("gain_error", self.gain_error, below_one=True)
        p, a = len(self.partition.passive), len(self.partition.active)
        if p > a:
            raise InvalidArgumentError(
                "partition", f"{p} passive, {a} active", "at least as many active joints as passive ones"
            )

    def errors(self, t: float, q, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, e', thetaddot_d), each (p,): passive error [rad], its rate [rad/s], the
        reference acceleration [rad/s^2]."""
        p = len(self.partition.passive)
        theta_d, rate_d, acc_d = (
            as_finite_array(f"reference(t={t:.6g})[{k}]", x, (p,)) for k, x in enumerate(self.reference(t))
        )
        theta = np.asarray(q)[[self.robot.q_index(j) for j in self.partition.passive]]
        rate = np.asarray(v)[self.partition.passive_indices]
        return theta_d - theta, rate_d - rate, acc_d

    def sliding_variable(self, t: float, q, v) -> np.ndarray:
        """(p,) s = e' + lambda e [rad/s]."""
        e, edot, _ = self.errors(t, q, v)
        return edot + self.lam * e

    def switching(self, u_n: np.ndarray) -> float:
        """K [rad/s^2] of the design rule for the nominal part ``u_n`` (p,)."""
        return switching_gain_rule(u_n, self.gain_error, self.switching_gain)

    def desired_passive_acceleration(self, t: float, q, v) -> np.ndarray:
        """(p,) thetaddot_P* [rad/s^2] (module docstring)."""
        e, edot, acc_d = self.errors(t, q, v)
        return sliding_acceleration(
            acc_d, e, edot, self.lam, self.k, self.switching_gain, self.boundary_layer, self.gain_error
        )

    def active_acceleration(self, t: float, q, v) -> tuple[np.ndarray, np.ndarray]:
        """(thetaddot_A (a,), tau_A (a,)) on the nominal model."""
        return active_for_passive_acceleration(
            self.robot, self.partition, self.form, self.null_space, t, q, v, self.desired_passive_acceleration
        )

    def __call__(self, t: float, q, v) -> np.ndarray:
        """tau_A (a,) [N m] at time t [s] and state (q, v)."""
        return self.active_acceleration(t, q, v)[1]


def smc_from_pd_gains(kd: float, settle_band_rad: float) -> dict:
    """Default SMC gains for a scenario tuned for PD with ``kd`` [1/s]: ``lam = k = kd/2``
    (the linear part is then the critically damped PD ``e'' + kd e' + kd^2/4 e``) and the
    boundary layer ``phi = lam * band / 2``, so that ``|e| <= band / 2`` once in the layer."""
    check_gain("kd", kd, positive=True)
    check_gain("settle_band_rad", settle_band_rad, positive=True)
    lam = 0.5 * float(kd)
    return {"lam": lam, "k": lam, "boundary_layer": 0.5 * lam * float(settle_band_rad)}


def layer_for_band(lam, k, switching_gain, gain_error, band, bandwidth, lam_max) -> dict:
    """lambda, k and phi for a final error within ``band`` (module docstring, "Layer and
    lambda for a band"): ``lam, k`` the scenario's [1/s], ``switching_gain`` D + eta
    [rad/s^2], ``gain_error`` eps in [0, 1), ``band`` [rad], ``bandwidth``, ``lam_max`` [1/s].

    Returns ``{"lam", "k", "boundary_layer", "band_covered"}``: ``lam`` raised to ``2 (D +
    eta) / ((1 - eps) bandwidth band)`` when larger, unless that exceeds ``lam_max`` (then
    ``lam`` stays: the band is out of reach, no gain is stiffened for nothing), ``k``
    lowered so that ``k lam`` stays, ``boundary_layer`` phi = ``max(lam band / 2, (D + eta) /
    ((1 - eps) bandwidth))``, and ``band_covered`` whether ``phi / lam <= band / 2``.
    """
    for name, value in (("lam", lam), ("band", band), ("bandwidth", bandwidth), ("lam_max", lam_max)):
        check_gain(name, value, positive=True)
    check_gain("k", k)
    check_gain("switching_gain", switching_gain)
    check_gain("gain_error", gain_error, below_one=True)
    reach = float(switching_gain) / (1.0 - float(gain_error))
    least = 2.0 * reach / (float(bandwidth) * float(band))
    raised = max(float(lam), least) if least <= float(lam_max) else float(lam)
    layer = max(0.5 * raised * float(band), reach / float(bandwidth))
    return {
        "lam": raised,
        "k": float(k) * float(lam) / raised,
        "boundary_layer": layer,
        "band_covered": bool(layer <= 0.5 * raised * band * (1 + 1e-12)),
    }


def settling_bound(e0, edot0, lam, k, eta, boundary_layer, band) -> float:
    """The time [s] after which ``|e| <= band`` on every plant within the design rule's (eps,
    D), from ``|e(0)| <= e0`` [rad] and ``|e'(0)| <= edot0`` [rad/s] (module docstring,
    "Settling"); ``eta`` = switching_gain - D > 0 [rad/s^2]; ``inf`` when phi/lam >= band."""
    lam, k, eta, phi, e0 = float(lam), float(k), float(eta), float(boundary_layer), float(e0)
    floor = phi / lam
    if floor >= band:
        return math.inf
    s0 = float(edot0) + lam * float(e0)
    if s0 <= phi:
        t_r, e_r = 0.0, max(e0, s0 / lam)
    else:
        c = eta / k if k > 0 else 0.0
        t_r = math.log((s0 + c) / (phi + c)) / k if k > 0 else (s0 - phi) / eta
        decay = math.exp(-lam * t_r)
        if k <= 0:  # sigma = s0 - eta t
            e_r = e0 * decay + (s0 + eta / lam) * (1 - decay) / lam - eta * t_r / lam
        elif abs(lam - k) > 1e-9 * lam:
            e_r = e0 * decay + (s0 + c) * (math.exp(-k * t_r) - decay) / (lam - k) - c * (1 - decay) / lam
        else:
            e_r = e0 * decay + (s0 + c) * t_r * decay - c * (1 - decay) / lam
    if e_r <= band:
        return t_r
    return t_r + math.log((e_r - floor) / (band - floor)) / lam


def self_motion_damping(accel_bound, rate_bound, floor, bandwidth) -> tuple[float, float]:
    """(d [1/s], A / d [rad/s]) for eq 78's ``zeta = -d thetadot_A`` (module docstring,
    "Self-motion"): ``d = A / rate_bound`` within ``[floor, bandwidth]``, for ``accel_bound``
    A [rad/s^2] the largest acceleration the unmodelled forces cause on an active joint and
    ``rate_bound`` [rad/s]; the second value is the rate bound that d gives."""
    check_gain("accel_bound", accel_bound)
    for name, value in (("rate_bound", rate_bound), ("floor", floor), ("bandwidth", bandwidth)):
        check_gain(name, value, positive=True)
    d = min(max(float(accel_bound) / float(rate_bound), float(floor)), max(float(bandwidth), float(floor)))
    return d, float(accel_bound) / d


__all__ = [
    "PassiveSlidingMode",
    "check_gain",
    "layer_for_band",
    "self_motion_damping",
    "settling_bound",
    "sliding_acceleration",
    "smc_from_pd_gains",
    "switching_gain_rule",
]
