"""Sliding-mode task control: :class:`~fsjf.motion.task_pd.TaskPD`'s rows with a
boundary-layer sliding-mode law in place of the PD law.

Per row block k (``ee_linear``, ``ee_angular``, ``passive``, ``base_angular``; errors
``e = ref - actual`` as in :mod:`fsjf.motion.task_pd`)::

    s = e' + lambda_k e,    u_n = a_ref + lambda_k e' + k_k s,
    a_k* = u_n + K_k sat(s / phi_k),    K_k = (eps ||u_n||_inf + D_k + eta_k) / (1 - eps)

(:func:`fsjf.motion.sliding_mode.sliding_acceleration`, the law of
:class:`~fsjf.motion.sliding_mode.PassiveSlidingMode` on any rows).  The stacking, the
damped solve for the active accelerations, eq 78's null-space term and the sigma_min
monitor are TaskPD's (this class only replaces :meth:`TaskPD.row_law`).

**Design rule (Slotine and Li 1991, sec. 7.2; Bergerman and Xu 1996), per block.**
Assume that on the plant the stacked rows get ``a = (E + Delta_G) a* + d`` with
``||Delta_G_k||_inf <= eps`` on each block's rows (``gain_error``: the relative error of
the nominal ``A = M_task M_tauA`` solve, from mass, inertia and payload errors; the rows
of other blocks' a* entering a block are counted in D) and ``|d_i| <= D_k`` on block k
(unmodelled accelerations: the error in ``C_task``, disturbances through ``M^-1``).  With
``switching_gain = D_k + eta_k``, every row outside its layer obeys ``s_i s_i' <= -eta_k
|s_i| - k_k s_i^2``: the layer ``|s_i| <= phi_k`` is reached within ``(|s_i(0)| - phi_k) /
eta_k`` and never left; inside it ``|e_i| <= phi_k / lambda_k``.  It needs what TaskPD's
closed form needs: the nominal ``W A`` of full row rank and no damping (``lambda = 0``,
sigma above the threshold); where damping acts, it is part of Delta_G.

**Inside the layer** (exact model, eps = 0) the law is linear: ``a* = a_ref + lambda e' +
c s`` with ``c = k + K/phi``, so each position or joint row obeys ``e'' + (lambda + c) e' +
lambda c e = 0`` (:func:`fsjf.motion.passive_pd.pd_error_closed_form` with ``kp = lambda
c``, ``kd = lambda + c``); orientation rows to first order.  The boundary layer keeps the
law Lipschitz (slope c), so the torques do not switch (no chattering beyond the state's).

Units per block: ``ee_linear`` [m, m/s, m/s^2], the others [rad, rad/s, rad/s^2];
``lam``, ``k`` [1/s]; ``switching_gain`` in the block's acceleration unit;
``boundary_layer`` in its rate unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from fsjf.motion.sliding_mode import check_gain, sliding_acceleration
from fsjf.motion.task_pd import TaskPD, per_block

#: Default sliding-mode gains of a block: lam = k = 1 /s (the PD defaults K_D = 2 /s
#: split as in :func:`fsjf.motion.sliding_mode.smc_from_pd_gains`), no switching term.
DEFAULT_LAM, DEFAULT_K = 1.0, 1.0


@dataclass(frozen=True)
class TaskSlidingMode(TaskPD):
    """The boundary-layer sliding-mode law (module docstring) on TaskPD's rows.

    Attributes (besides :class:`TaskPD`'s; ``kp``, ``kd`` are unused):
        lam: lambda [1/s], > 0, a number or ``{block: value}``.
        k: the linear reaching gain [1/s], >= 0, number or per block.
        switching_gain: D + eta, >= 0 [block's acceleration unit], number or per block.
        boundary_layer: phi, > 0 [block's rate unit], number or per block.
        gain_error: eps in [0, 1), one number for every row.
    """

    lam: Any = DEFAULT_LAM
    k: Any = DEFAULT_K
    switching_gain: Any = 0.0
    boundary_layer: Any = 1.0
    gain_error: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, default, positive in (
            ("lam", DEFAULT_LAM, True),
            ("k", DEFAULT_K, False),
            ("switching_gain", 0.0, False),
            ("boundary_layer", 1.0, True),
        ):
            object.__setattr__(self, name, per_block(name, getattr(self, name), self.rows, default, positive))
        check_gain("gain_error", self.gain_error, below_one=True)
        object.__setattr__(self, "gain_error", float(self.gain_error))

    def row_law(self, block: str, acc_ref, e, edot):
        """a_k* of block ``block``: the boundary-layer sliding-mode law (module docstring)."""
        return sliding_acceleration(
            acc_ref,
            e,
            edot,
            self.lam[block],
            self.k[block],
            self.switching_gain[block],
            self.boundary_layer[block],
            self.gain_error,
        )

    def sliding_variables(self, t: float, q, v) -> dict:
        """``{block: s (k,)}`` at time t [s] and state (q, v): ``s = e' + lambda e``."""
        errors = self.block_errors(self._maps(q, v), t, q, v)
        return {b: edot + self.lam[b] * e for _, _, _, e, edot, b in errors}

    def summary(self) -> dict:
        """TaskPD's summary, with the sliding-mode gains in place of the PD gains."""
        out = super().summary()
        out["gains"] = {
            b: {
                "lam_per_s": self.lam[b],
                "k_per_s": self.k[b],
                "switching_gain": self.switching_gain[b],
                "boundary_layer": self.boundary_layer[b],
            }
            for b in self.rows
        }
        out["gain_error"] = self.gain_error
        out["law"] = (
            "a* = u_n + K sat(s/phi), s = e' + lam e, u_n = a_ref + lam e' + k s, K = (eps|u_n| + D + eta)/(1 - eps)"
        )
        return out


__all__ = ["DEFAULT_K", "DEFAULT_LAM", "TaskSlidingMode"]
