"""Keeping redundant motion inside the joints' position ranges.

Three tools, both on the active joints' angles ``theta`` (a,) [rad] and their ranges
``lower``/``upper`` (a,) [rad] (``-inf``/``inf`` where a joint is unbounded):

- :func:`limit_weights`: the weights of the weighted least-norm solution of Chan and Dubey
  (IEEE Trans. Robotics and Automation 11(2), 1995).  With the performance criterion::

      H(theta) = sum_i (u_i - l_i)^2 / (4 (u_i - theta_i) (theta_i - l_i))

  (1 at mid-range, infinite at a limit), joint i gets the weight ``w_i = 1 + |dH/dtheta_i|``
  and the task is solved by ``thetadot = W^-1 J^T (J W^-1 J^T)^-1 v``
  (:func:`fsjf.motion.first_order_planner.solve_task` with ``weights``): still exact on the
  task rows, but a joint near a limit moves less and the others take over.  Unlike Chan and
  Dubey we do not reset the weight to 1 for a joint moving away from its limit (that needs
  the previous step's gradient); this is conservative: such a joint is slowed too.  A joint
  at or past a limit is evaluated ``LIMIT_CLIP_RAD`` inside it, where its weight is large
  (~1e6 for a 360 deg range) but finite, so the joint is nearly frozen, not undefined.
- :func:`criterion_gradient`: ``dH/dtheta`` itself, the push of a null-space term toward
  mid-range (:mod:`fsjf.motion.limit_avoidance`, eq 78's zeta under ``auto``).
- :func:`band_excess`: how far each angle has entered the band of width ``margin`` inside
  its range (0 outside the band), the push of task-space PD's null-space term.
"""

from __future__ import annotations

import numpy as np

#: How far inside a limit an angle at or past it is evaluated by :func:`limit_weights` [rad].
LIMIT_CLIP_RAD = 1e-3


def criterion_gradient(theta, lower, upper) -> np.ndarray:
    """(a,) ``dH/dtheta`` [1/rad] of Chan and Dubey's criterion H (module docstring)::

        dH/dtheta_i = (u_i - l_i)^2 (2 theta_i - u_i - l_i) / (4 (u_i - theta_i)^2 (theta_i - l_i)^2)

    0 at mid-range and for an unbounded joint; negative below mid-range, so ``-dH/dtheta``
    points toward mid-range.  A joint at or past a limit is evaluated ``LIMIT_CLIP_RAD``
    inside it (large but finite).  Angles and ranges [rad], (a,) each."""
    theta = np.asarray(theta, float)
    lower = np.broadcast_to(np.asarray(lower, float), theta.shape)
    upper = np.broadcast_to(np.asarray(upper, float), theta.shape)
    gradient = np.zeros_like(theta)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    if not bounded.any():
        return gradient
    lo, hi = lower[bounded], upper[bounded]
    x = np.clip(theta[bounded], lo + LIMIT_CLIP_RAD, hi - LIMIT_CLIP_RAD)
    span = hi - lo
    gradient[bounded] = span**2 * (2.0 * x - hi - lo) / (4.0 * (hi - x) ** 2 * (x - lo) ** 2)
    return gradient


def limit_weights(theta, lower, upper) -> np.ndarray:
    """(a,) weights ``1 + |dH/dtheta|`` >= 1 of Chan and Dubey's criterion (module docstring,
    :func:`criterion_gradient`); exactly 1 for an unbounded joint and at mid-range.  Angles
    and ranges [rad], (a,) each."""
    return 1.0 + np.abs(criterion_gradient(theta, lower, upper))


def band_excess(theta, lower, upper, margin) -> np.ndarray:
    """(a,) [rad]: ``theta - (upper - margin)`` where positive, ``theta - (lower + margin)``
    where negative, 0 in between (the band of width ``margin`` [rad] inside each limit)."""
    theta = np.asarray(theta, float)
    return np.clip(theta - (upper - margin), 0.0, None) + np.clip(theta - (lower + margin), None, 0.0)


__all__ = ["LIMIT_CLIP_RAD", "band_excess", "criterion_gradient", "limit_weights"]
