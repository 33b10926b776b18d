"""Riccati feedback gains about a given plan: one FDDP backward pass of the task's soft costs.

A CSQP solve that stops before its KKT test (the merit rescue of
:mod:`fsjf.motion.ocp_two_stage` usually does: its plan meets every constraint with the
gaps closed while the KKT residual is still 0.1-4) leaves in ``solver.K`` the gains of its
last QP, whose Hessians carry ADMM's penalty terms for that iterate.  Executed with those
gains, such plans left the physics within seconds; the gains of an FDDP backward pass about
the same plan kept the execution on it (measured on track-ee-and-regulate with joint 2
passive, 50 knots, a plan meeting every constraint with gaps of 5.5e-8: CSQP's gains left
the plan by 283 deg on joint 3 at t = 5.6 s; open loop the physics reached t = 40 s 7.6 deg
off the plan; with these gains, 40 s and joint 2 0.11 deg from its target).

:func:`riccati_gains` builds the plan's problem without constraints
(:func:`fsjf.motion.ocp_costs.build_problem`), sets the plan as the candidate and runs one
backward pass; the torque bounds stay with the execution, which clips to them.
"""

from __future__ import annotations

import crocoddyl
import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp_costs import build_problem
from fsjf.robot.model import Robot


def riccati_gains(robot: Robot, partition: Partition, plan) -> np.ndarray:
    """(K, a, 2 nv) feedback gains of an FDDP backward pass of ``plan.task``'s costs about
    ``plan.xs`` (K + 1, nq + nv; free-flyer layout, base pose in the inertial frame, base
    twist LOCAL) and ``plan.us`` (K, a) [N m], for ``u = us[k] - K[k] (x (-) xs[k])`` with
    the state difference in the tangent space (nv positions, nv rates); units of K are
    N m per rad, m, rad/s or m/s of the state entry.

    ``plan``: an :class:`~fsjf.motion.ocp.OcpPlan` (its ``xs[0]`` is the start)."""
    problem, _ = build_problem(robot, partition, np.asarray(plan.xs[0]), plan.task, plan.tau_lb, plan.tau_ub)
    solver = crocoddyl.SolverFDDP(problem)
    solver.setCandidate([np.asarray(x) for x in plan.xs], [np.asarray(u) for u in plan.us], True)
    solver.computeDirection(True)
    nu = np.asarray(plan.us).shape[1]
    return np.array(solver.K, dtype=float).reshape(plan.task.knots, nu, 2 * robot.nv)


__all__ = ["riccati_gains"]
