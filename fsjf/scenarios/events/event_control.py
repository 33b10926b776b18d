"""Controllers of a scenario run with joint-mode events (``tau_active(t, q, v, modes)``).

- :class:`PlanTracker`: computed-torque tracking of a first-order plan's active motion
  under the CURRENT modes (:func:`mode_torques`), and the plan's own torques open loop
  (``pin.rnea`` along the plan, :func:`fsjf.sim.replay.planned_torques`): what "the old
  plan's active torques continue" means after an event; a joint that is no longer active
  simply loses its torque.
- :class:`PDLaw`: eq 82's PD on the passive joints (:class:`~fsjf.motion.passive_pd.PassivePD`),
  its torques on the joints still active.

Torques are ``{joint number: N m}`` over the joints active now (the event simulator's
convention, :func:`fsjf.sim.events.simulate_with_events`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.interpolate import CubicSpline

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import bias_forces, mass_matrix
from fsjf.motion.first_order_planner import Plan
from fsjf.motion.passive_pd import PassivePD
from fsjf.robot.model import Robot
from fsjf.sim.replay import planned_torques


def mode_torques(
    robot: Robot, q: np.ndarray, v: np.ndarray, modes: Mapping[int, str], acceleration: Mapping[int, float]
) -> dict[int, float]:
    """``{joint: tau [N m]}`` on the joints active in ``modes`` that give them the
    accelerations ``acceleration`` ``{joint: rad/s^2}``, with the base and free joints
    unactuated (tau = 0) and the locked joints rigid (a = 0)::

        a_U = -M_UU^-1 (M_UA a_A + c_U),   tau_A = M_A: a + c_A

    (U: base and free rows; the locked rows' brake torques do not enter these rows).
    ``q`` (nq,), ``v`` (nv,) in Pinocchio's layout.
    """
    act = [k for k in robot.joint_numbers if modes[k] == "active"]
    a_idx = [robot.v_index(k) for k in act]
    u_idx = list(range(6)) + [robot.v_index(k) for k in robot.joint_numbers if modes[k] == "free"]
    m, c = mass_matrix(robot, q), bias_forces(robot, q, v)
    a = np.zeros(robot.nv)
    a[a_idx] = [acceleration[k] for k in act]
    a[u_idx] = -np.linalg.solve(m[np.ix_(u_idx, u_idx)], m[np.ix_(u_idx, a_idx)] @ a[a_idx] + c[u_idx])
    tau = m[a_idx] @ a + c[a_idx]
    return dict(zip(act, tau.tolist(), strict=True))


class PlanTracker:
    """Track ``plan``'s active joint motion (computed torque, gains ``kp`` [1/s^2], ``kd``
    [1/s]: ``a_A = a_ref + kd (v_ref - v_A) + kp (q_ref - q_A)``), or replay its torques.

    Args:
        robot, partition: the arm and the failure set the plan was made for.
        plan: a :class:`~fsjf.motion.first_order_planner.Plan` (t (N,), q (N, nq), v (N, nv)).
    """

    def __init__(self, robot: Robot, partition: Partition, plan: Plan, kp: float = 1.0, kd: float = 2.0):
        self.robot, self.kp, self.kd = robot, float(kp), float(kd)
        self.joints = tuple(partition.active)
        cols = [robot.q_index(k) for k in self.joints]
        self.position = CubicSpline(plan.t, plan.q[:, cols], axis=0)
        self.rate, self.accel = self.position.derivative(), self.position.derivative(2)
        self.torque = CubicSpline(plan.t, planned_torques(robot, plan)[:, partition.active_indices], axis=0)
        self.t_end = float(plan.t[-1])

    def closed_loop(self, t: float, q, v, modes) -> dict[int, float]:
        """Computed torque toward the plan on the joints active now."""
        s = min(t, self.t_end)
        qr, vr, ar = self.position(s), self.rate(s), self.accel(s)
        want = {}
        for i, k in enumerate(self.joints):
            if modes[k] == "active":
                e, de = qr[i] - q[self.robot.q_index(k)], vr[i] - v[self.robot.v_index(k)]
                want[k] = ar[i] + self.kd * de + self.kp * e
        others = {k: 0.0 for k in self.robot.joint_numbers if modes[k] == "active" and k not in want}
        return mode_torques(self.robot, q, v, modes, {**want, **others})

    def open_loop(self, t: float, q, v, modes) -> dict[int, float]:
        """The plan's torques at ``t`` on the plan's joints still active (open loop)."""
        tau = self.torque(min(t, self.t_end))
        return {k: float(tau[i]) for i, k in enumerate(self.joints) if modes[k] == "active"}


class PDLaw:
    """Eq 82 on ``partition``'s passive joints toward ``reference``; torques on the joints
    of ``partition.active`` still active (the law is the same before and after an event)."""

    def __init__(
        self, robot: Robot, partition: Partition, reference, kp: float, kd: float, form: str, null_space=None
    ):
        self.pd = PassivePD(robot, partition, reference, kp=kp, kd=kd, form=form, null_space=null_space)
        self.joints = tuple(partition.active)

    def closed_loop(self, t: float, q, v, modes) -> dict[int, float]:
        tau = self.pd(t, q, v)
        return {k: float(tau[i]) for i, k in enumerate(self.joints) if modes[k] == "active"}

    open_loop = closed_loop


def switching(controller, armed_modes: Mapping[int, str]):
    """``tau_active(t, q, v, modes)``: ``controller.closed_loop`` while the modes are
    ``armed_modes`` (those after the run's first instant), ``controller.open_loop`` once an
    event has changed them (the run without recovery)."""
    armed = dict(armed_modes)

    def tau_active(t, q, v, modes):
        law = controller.closed_loop if dict(modes) == armed else controller.open_loop
        return law(t, q, v, modes)

    return tau_active


__all__ = ["PDLaw", "PlanTracker", "mode_torques", "switching"]
