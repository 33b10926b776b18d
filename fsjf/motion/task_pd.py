"""Second-order task control: a PD law on any stack of task rows through eqs 60, 63 and 76.

Row blocks (any stack, in this order of the caller's choosing):

- ``ee_linear`` (3): the classical acceleration of the ``ee`` origin, inertial axes
  (rows of ``M_etau``, eq 63; ``C_etau``'s linear part is the classical acceleration too);
- ``ee_angular`` (3): the ee angular acceleration, inertial axes (``M_etau``'s angular rows);
- ``passive`` (p): the passive joint accelerations (``M_ptau``, eq 60);
- ``base_angular`` (3, alias ``base_attitude``): the base angular acceleration, inertial
  axes (``M_btau``'s angular rows, eq 60), the attitude held at a reference.

Per block, the PD law gives the desired task acceleration::

    a_k* = a_ref + K_D,k (rate_ref - rate) + K_P,k e,    e = ref - actual

with ``e = log3(R_ref R^T)`` (inertial axes) for the orientation blocks.  Stacked as in
eq 76, ``a = M_task tau_A + C_task`` (exact form, eq 56).  With eq 57, ``tau_A = M_tauA
thetaddot_A + C_tauA``, the rows read ``a = A thetaddot_A + b`` with ``A = M_task M_tauA``
(for the passive rows ``A = M_PA``, eq 49/56) and ``b = C_task + M_task C_tauA``; the
controller solves, like eq 78, for the active accelerations by damped least squares on
the weighted rows (W = diag of the block weights) and maps them to torques::

    thetaddot_A = (W A)^T [(W A)(W A)^T + lambda^2 E]^-1 W (a* - b) + (E - A^+ A) zeta
    tau_A = M_tauA thetaddot_A + C_tauA

Why accelerations and not the minimum-norm torque of ``M_task``: A has the same rank as
``M_task`` (``M_tauA`` is SPD), but the minimum-norm *torque* favours the joints of
smallest inertia.  Measured on track-ee-and-regulate with joint 4 passive (-135 deg) it
met the task and spun joint 7 by 1e7 deg at 1e7 N m, null-space damping or not.

**Null-space term (eq 78).**  ``zeta = acc_r + d (rate_r - thetadot_A) + k_q (theta_r -
theta_A) - k_l excess(theta_A)``.  With no active reference (``theta_r`` the initial active
angles, ``rate_r = acc_r = 0``): a damping ``d`` [1/s] of the self-motion and a pull ``k_q``
[1/s^2] back to the initial angles; with an active reference (an optimal-control plan's
joint motion) the self-motion follows the plan.  The last term pushes each joint back
from within ``limit_margin_rad`` of ``+-limit_rad`` (``limit_gain`` k_l [1/s^2]).
``E - A^+ A`` is the exact orthogonal projector onto the null space of ``W A`` (from its
SVD), so zeta never changes the task accelerations, whatever the damping.

**Damping rule (Nakamura and Hanafusa 1986; Maciejewski and Klein 1988).**  With sigma the
smallest singular value of ``W A`` and sigma_0 the ``singular_threshold``::

    lambda^2 = damping^2 + max_damping^2 (1 - (sigma / sigma_0)^2)   if sigma < sigma_0
    lambda^2 = damping^2                                                  otherwise

so the command stays bounded through a dynamic singularity (``|thetaddot_A| <= |W (a* -
b)| / (2 lambda)``) at the price of a task error there.  Every call records sigma; a sigma below
sigma_0 is a near-singularity: the monitor (:class:`SingularityMonitor`) keeps the
minimum and the times, and the scenario summary warns.

**Closed form.**  With the exact model, ``W A`` of full row rank and ``lambda = 0``, the
zero-torque physics gives every row its ``a*`` exactly, so the error of each position and
joint row obeys ``e'' + K_D e' + K_P e = 0`` (:func:`fsjf.motion.passive_pd.pd_error_closed_form`);
the orientation rows obey it to first order in the error (their rate error is exact).
With ``lambda > 0`` the weights decide which rows give way.

**Where it fails (measured).**  Every row's acceleration is prescribed at every instant,
so a passive row whose coupling vanishes needs unbounded torque.  On track-ee-and-regulate
with joint 4 passive (to -135 deg, feasible: the OCP meets it) the stack
``[ee_linear; passive]`` falls to sigma_min = 1.3e-4 at t = 7.6 s; damped or weighted or
tracking the OCP plan, the run then diverges.  An optimal-control plan is free to let the
passive joint coast through such points; task-pd is not.

The controller is a callable ``tau_active(t, q, v) -> (a,)`` for
:func:`fsjf.sim.simulate.simulate_torque`.  SI units, radians; q, v in Pinocchio's layout.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import TorqueMaps
from fsjf.errors import InvalidArgumentError
from fsjf.motion.joint_range import band_excess
from fsjf.motion.passive_pd import Reference
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation
from fsjf.validation import as_finite_array

#: The task row blocks, and their aliases.
TASK_BLOCKS = ("ee_linear", "ee_angular", "passive", "base_angular")
_ALIASES = {"base_attitude": "base_angular"}
#: Default gains [1/s^2], [1/s]: critically damped, time constant 1 s.
DEFAULT_KP, DEFAULT_KD = 1.0, 2.0
#: Times kept in the monitor (the first ones below the threshold).
MAX_SINGULAR_TIMES = 50


def _finite(name: str, value: Any, *, positive: bool = False) -> float:
    try:
        x = float(value)
        ok = np.isfinite(x) and (x > 0 if positive else x >= 0)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidArgumentError(name, value, "a finite number > 0" if positive else "a finite number >= 0")
    return x


def task_blocks(rows) -> tuple[str, ...]:
    """The row block names (aliases resolved); :class:`InvalidArgumentError` on an unknown,
    repeated or empty list."""
    if isinstance(rows, str):
        rows = (rows,)
    out = tuple(_ALIASES.get(r, r) for r in rows)
    allowed = ", ".join(TASK_BLOCKS + tuple(_ALIASES))
    for r in out:
        if r not in TASK_BLOCKS:
            raise InvalidArgumentError("rows", r, f"task rows among {allowed}")
    if not out or len(set(out)) != len(out):
        raise InvalidArgumentError("rows", list(rows), f"a non-empty list of distinct rows among {allowed}")
    return out


def per_block(name: str, value, blocks: tuple[str, ...], default: float, positive: bool) -> dict[str, float]:
    if value is None:
        value = default
    if isinstance(value, Mapping):
        resolved = {_ALIASES.get(k, k): v for k, v in value.items()}
        for k in resolved:
            if k not in blocks:
                raise InvalidArgumentError(f"{name} block", k, f"one of the task rows {', '.join(blocks)}")
        return {b: _finite(f"{name}[{b}]", resolved.get(b, default), positive=positive) for b in blocks}
    x = _finite(name, value, positive=positive)
    return dict.fromkeys(blocks, x)


@dataclass
class SingularityMonitor:
    """What the controller saw of its task matrix: ``sigma_min`` (smallest sigma over every
    call), ``calls``, and the (first :data:`MAX_SINGULAR_TIMES`) times [s] with sigma below
    the threshold, ``singular_calls`` counting all of them; ``peak_torque_Nm`` the largest
    commanded |tau_A|."""

    sigma_min: float = np.inf
    calls: int = 0
    singular_calls: int = 0
    singular_times_s: list = field(default_factory=list)
    peak_torque_Nm: float = 0.0

    def record(self, t: float, sigma: float, singular: bool, tau: np.ndarray) -> None:
        self.calls += 1
        self.sigma_min = min(self.sigma_min, sigma)
        self.peak_torque_Nm = max(self.peak_torque_Nm, float(np.abs(tau).max(initial=0.0)))
        if singular:
            self.singular_calls += 1
            if len(self.singular_times_s) < MAX_SINGULAR_TIMES:
                self.singular_times_s.append(float(t))


@dataclass(frozen=True)
class TaskReference:
    """What the rows track.  ``ee(t)`` returns an object with ``position``, ``velocity``,
    ``acceleration`` (3,) [m, m/s, m/s^2] and, for ``ee_angular``, ``rotation`` (3, 3),
    ``angular_velocity``, ``angular_acceleration`` (3,) [rad/s, rad/s^2], inertial axes
    (a :class:`fsjf.motion.trajectories.Trajectory` does); ``passive(t) -> (theta, rate,
    acc)`` (p,) [rad, rad/s, rad/s^2]; ``base_rotation`` (3, 3) the base attitude held;
    ``active(t) -> (theta, rate, acc)`` (a,) the active joints' motion that eq 78's
    null-space term follows (e.g. an optimal-control plan's), ``None``: hold the angles of
    the first call (:class:`TaskPD`)."""

    ee: Callable | None = None
    passive: Reference | None = None
    base_rotation: np.ndarray | None = None
    active: Reference | None = None


@dataclass(frozen=True)
class TaskPD:
    """The task-space PD law (module docstring) as a torque controller.

    Attributes:
        robot, partition: the model and its failure set.
        rows: the stacked row blocks (:data:`TASK_BLOCKS`).
        reference: a :class:`TaskReference` with what the rows need.
        kp, kd: K_P [1/s^2], K_D [1/s]: a number for every block or ``{block: gain}``.
        weights: row-block weights (> 0), a number or ``{block: weight}``; matter only
            where damping (or a singular stack) forces a compromise.
        damping: lambda_0 of the damping rule, >= 0 [units of W A: task acceleration per
            active joint acceleration, m/rad for ee_linear rows, 1 for angular rows].
        singular_threshold: sigma_0 [units of W A], > 0; max_damping: lambda_max, >= 0.
        null_space_damping: d [1/s] of eq 78's zeta, >= 0.
        posture_gain: k_q [1/s^2] of eq 78's zeta, >= 0.
        limit_gain: k_l [1/s^2], >= 0: zeta also pushes each active joint back from within
            ``limit_margin_rad`` of ``+-limit_rad`` (default 179 deg, inside the paper's
            [-180, 180] deg range, like the OCP's barrier), ``-k_l`` times the excess.
        metric: ``"acceleration"`` (default: minimum-norm thetaddot_A) or ``"inertia"``
            (minimum thetaddot_A^T M_tauA thetaddot_A, the dynamically consistent inverse).
        monitor: the :class:`SingularityMonitor` this controller writes to.
    """

    robot: Robot
    partition: Partition
    rows: tuple
    reference: TaskReference
    kp: Any = DEFAULT_KP
    kd: Any = DEFAULT_KD
    weights: Any = 1.0
    damping: float = 0.0
    singular_threshold: float = 1e-3
    max_damping: float = 1e-2
    null_space_damping: float = 0.0
    posture_gain: float = 0.0
    metric: str = "acceleration"
    limit_gain: float = 0.0
    limit_rad: float = float(np.radians(179.0))
    limit_margin_rad: float = float(np.radians(20.0))
    monitor: SingularityMonitor = field(default_factory=SingularityMonitor)

    def __post_init__(self) -> None:
        self.partition.check_robot(self.robot)
        blocks = task_blocks(self.rows)
        object.__setattr__(self, "rows", blocks)
        for name, default, positive in (
            ("kp", DEFAULT_KP, False),
            ("kd", DEFAULT_KD, False),
            ("weights", 1.0, True),
        ):
            object.__setattr__(self, name, per_block(name, getattr(self, name), blocks, default, positive))
        for name in ("damping", "max_damping", "null_space_damping", "posture_gain", "limit_gain"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        object.__setattr__(
            self, "singular_threshold", _finite("singular_threshold", self.singular_threshold, positive=True)
        )
        p, a = len(self.partition.passive), len(self.partition.active)
        if "passive" in blocks and p == 0:
            raise InvalidArgumentError("rows", "passive", "passive rows only with a passive joint")
        if self.n_rows > a:
            raise InvalidArgumentError(
                "rows",
                f"{self.n_rows} task rows ({', '.join(blocks)}), {a} active joints",
                "fewer active joints than task rows: at least as many active joints as task rows",
            )
        if self.metric not in ("acceleration", "inertia"):
            raise InvalidArgumentError("metric", self.metric, "'acceleration' or 'inertia'")
        object.__setattr__(self, "_hold", [])  # the held active angles (first call), when no reference
        object.__setattr__(self, "_maps", TorqueMaps(self.robot, self.partition))
        object.__setattr__(self, "_active_q", [self.robot.q_index(j) for j in self.partition.active])
        object.__setattr__(self, "_passive_q", [self.robot.q_index(j) for j in self.partition.passive])
        ref = self.reference
        needs = {"ee_linear": ref.ee, "ee_angular": ref.ee, "passive": ref.passive}
        for block, value in needs.items():
            if block in blocks and value is None:
                raise InvalidArgumentError(
                    "reference", f"no reference for {block}", "a reference for every row"
                )
        if "base_angular" in blocks:
            if ref.base_rotation is None:
                raise InvalidArgumentError("reference", "no base_rotation", "the base attitude to hold")
            as_finite_array("reference.base_rotation", ref.base_rotation, (3, 3))

    @property
    def n_rows(self) -> int:
        """The number of stacked task rows."""
        return sum(len(self.partition.passive) if b == "passive" else 3 for b in self.rows)

    def _block_terms(self, maps, t: float, q, v):
        """Per block: (M rows (k, a), C rows (k,), a* (k,), block name)."""
        return [
            (m, c, self.row_law(b, acc, e, edot), b)
            for m, c, acc, e, edot, b in self.block_errors(maps, t, q, v)
        ]

    def block_errors(self, maps, t: float, q, v):
        """Per block: (M rows (k, a), C rows (k,), reference acceleration (k,), error e (k,),
        its rate e' (k,), block name), with ``maps`` the :class:`TorqueMaps` at (q, v)."""
        p = len(self.partition.passive)
        ref = self.reference
        point = ref.ee(t) if {"ee_linear", "ee_angular"} & set(self.rows) else None
        ee_rate = maps.J_ee @ v
        out = []
        for b in self.rows:
            if b == "ee_linear":
                e, edot = point.position - maps.ee_position, point.velocity - ee_rate[:3]
                acc, m, c = point.acceleration, maps.M_etau[:3], maps.C_etau[:3]
            elif b == "ee_angular":
                e = pin.log3(point.rotation @ maps.ee_rotation.T)
                edot, acc = point.angular_velocity - ee_rate[3:], point.angular_acceleration
                m, c = maps.M_etau[3:], maps.C_etau[3:]
            elif b == "passive":
                theta_d, rate_d, acc = (
                    as_finite_array(f"reference.passive(t={t:.6g})[{k}]", x, (p,))
                    for k, x in enumerate(ref.passive(t))
                )
                e, edot = theta_d - q[self._passive_q], rate_d - v[self.partition.passive_indices]
                m, c = maps.M_ptau, maps.C_ptau
            else:  # base_angular, inertial
                rot0 = base_rotation(q)
                e, edot, acc = pin.log3(ref.base_rotation @ rot0.T), -(rot0 @ v[3:6]), np.zeros(3)
                m, c = maps.M_btau[3:], maps.C_btau[3:]
            out.append((m, c, acc, e, edot, b))
        return out

    def row_law(self, block: str, acc_ref, e, edot) -> np.ndarray:
        """The desired acceleration a_k* of one row block from its reference acceleration,
        error and error rate (module docstring): here the PD law."""
        return acc_ref + self.kd[block] * edot + self.kp[block] * e

    def zeta(self, t: float, q, v) -> np.ndarray:
        """(a,) eq 78's zeta [rad/s^2]: ``acc_ref + d (rate_ref - rate) + k_q (theta_ref - theta)``
        of the active joints, with ``reference.active`` or else the held first angles."""
        a = len(self.partition.active)
        theta, rate = q[self._active_q], v[self.partition.active_indices]
        if self.reference.active is not None:
            theta_r, rate_r, acc_r = (
                as_finite_array(f"reference.active(t={t:.6g})[{k}]", x, (a,))
                for k, x in enumerate(self.reference.active(t))
            )
        else:
            if not self._hold:
                self._hold.append(theta.copy())
            theta_r, rate_r, acc_r = self._hold[0], np.zeros(a), np.zeros(a)
        zeta = acc_r + self.null_space_damping * (rate_r - rate) + self.posture_gain * (theta_r - theta)
        if self.limit_gain > 0.0:  # push back from within limit_margin of +-limit
            excess = band_excess(theta, -self.limit_rad, self.limit_rad, self.limit_margin_rad)
            zeta = zeta - self.limit_gain * excess
        return zeta

    def _metric_map(self, m_tau: np.ndarray) -> np.ndarray:
        if self.metric == "acceleration":
            return np.eye(len(m_tau))
        return np.linalg.inv(np.linalg.cholesky(m_tau)).T

    def command(self, t: float, q, v) -> dict:
        """Everything of one call at time t [s], state (q (nq,), v (nv,)): ``tau`` (a,) [N m],
        ``acc_active`` (a,) thetaddot_A [rad/s^2], ``M`` (f, a) M_task, ``C`` (f,) C_task,
        ``A`` (f, a) = M_task M_tauA, ``desired`` (f,) a*, ``sigma_min`` of W A, ``lambda2``,
        ``null_projector`` (a, a) E - A^+ A."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        maps = self._maps(q, v)
        blocks = self._block_terms(maps, t, q, v)
        m = np.vstack([blk[0] for blk in blocks])
        c = np.concatenate([blk[1] for blk in blocks])
        desired = np.concatenate([blk[2] for blk in blocks])
        w = np.concatenate([np.full(len(blk[1]), self.weights[blk[3]]) for blk in blocks])
        a_mat = m @ maps.M_tauA
        b_vec = c + m @ maps.C_tauA
        # metric: thetaddot_A = T y with T = E (acceleration) or L^-T, M_tauA = L L^T (inertia)
        t_map = self._metric_map(maps.M_tauA)
        u, s, vt = np.linalg.svd(w[:, None] * a_mat @ t_map)  # (f, a), f <= a: s (f,), vt (a, a)
        sigma = float(s[-1])
        singular = sigma < self.singular_threshold
        lambda2 = self.damping**2
        if singular:
            lambda2 += self.max_damping**2 * (1.0 - (sigma / self.singular_threshold) ** 2)
        row_space = vt[: len(s)]
        acc = t_map @ (row_space.T @ (s / (s * s + lambda2) * (u.T @ (w * (desired - b_vec)))))
        null = t_map @ (np.eye(len(acc)) - row_space.T @ row_space) @ np.linalg.inv(t_map)
        if (
            self.null_space_damping
            or self.posture_gain
            or self.limit_gain
            or self.reference.active is not None
        ):
            acc = acc + null @ self.zeta(t, q, v)
        tau = maps.M_tauA @ acc + maps.C_tauA
        self.monitor.record(t, sigma, singular, tau)
        return {
            "tau": tau, "acc_active": acc, "M": m, "C": c, "A": a_mat, "desired": desired,
            "sigma_min": sigma, "lambda2": lambda2, "null_projector": null,
        }  # fmt: skip

    def __call__(self, t: float, q, v) -> np.ndarray:
        """tau_A (a,) [N m] at time t [s] and state (q, v)."""
        return self.command(t, q, v)["tau"]

    def summary(self) -> dict:
        """The ``summary["task_pd"]`` block: gains, weights, damping rule, what was monitored."""
        mon = self.monitor
        return {
            "rows": list(self.rows),
            "gains": {b: {"kp": self.kp[b], "kd": self.kd[b]} for b in self.rows},
            "weights": dict(self.weights),
            "damping": {
                "lambda0": self.damping,
                "singular_threshold": self.singular_threshold,
                "max_damping": self.max_damping,
                "rule": "lambda^2 = lambda0^2 + max_damping^2 (1 - (sigma/threshold)^2) below the threshold",
            },
            "null_space": {
                "damping_per_s": self.null_space_damping,
                "posture_gain_per_s2": self.posture_gain,
                "limit_gain_per_s2": self.limit_gain,
                "limit_deg": float(np.degrees(self.limit_rad)),
                "limit_margin_deg": float(np.degrees(self.limit_margin_rad)),
                "zeta": "acc_ref + d (rate_ref - thetadot_A) + k_q (theta_ref - theta_A) - k_l excess, "
                "on the null space of W A",
                "follows": "the active reference"
                if self.reference.active is not None
                else "the initial angles",
            },
            "sigma_min": float(mon.sigma_min),
            "near_singularity": mon.singular_calls > 0,
            "singular_calls": mon.singular_calls,
            "singular_times_s": list(mon.singular_times_s),
            "singular_times_truncated": mon.singular_calls > len(mon.singular_times_s),
            "calls": mon.calls,
            "peak_commanded_torque_Nm": mon.peak_torque_Nm,
        }


__all__ = [
    "DEFAULT_KD",
    "DEFAULT_KP",
    "TASK_BLOCKS",
    "SingularityMonitor",
    "TaskPD",
    "TaskReference",
    "per_block",
    "task_blocks",
]
