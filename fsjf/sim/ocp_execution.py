"""Run an optimal-control plan (:class:`fsjf.motion.ocp.OcpPlan`) on fsjf's own physics.

The plan is not trusted as Crocoddyl rolls it out: :func:`execute_ocp` applies its torques
in the zero-torque simulator (``pin.aba`` + DOP853, :func:`fsjf.sim.sampled.simulate_sampled`),
sampled at the knots and held, either with the solver's Riccati feedback
``u_k = us[k] - K[k] (x_k (-) xs[k])`` (:meth:`OcpPlan.control`, default) or open loop
(``u_k = us[k]``), for comparison.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpPlan
from fsjf.robot.model import Robot
from fsjf.sim.results import SimulationResult
from fsjf.sim.sampled import simulate_sampled


def plan_metadata(plan: OcpPlan) -> dict:
    """JSON-ready facts of the plan: knots, integrator, solver status, bounds."""
    return {
        "knots": int(plan.task.knots),
        "knot_interval_s": float(plan.task.knot_interval_s),
        "integrator": plan.task.integrator,
        "bounded": bool(plan.bounded),
        "tau_bound_Nm": np.asarray(plan.tau_ub, float).tolist(),
        **plan.status.as_dict(),
    }


def execute_ocp(
    robot: Robot,
    partition: Partition,
    plan: OcpPlan,
    *,
    feedback: bool = True,
    q0: Any = None,
    v0: Any = None,
    t_eval: Any = None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    scenario: str | None = None,
    max_wall_s: float | None = None,
) -> SimulationResult:
    """Simulate ``plan`` from ``(q0, v0)`` (default: the plan's start) under the zero-torque physics.

    ``feedback``: the held Riccati law (clipped to the plan's torque bounds) or the
    feed-forward torques alone.  ``t_eval`` (N,): output times (default: the knots).
    The result's metadata adds ``ocp`` (:func:`plan_metadata`) and ``feedback``.
    """
    q0 = plan.q[0] if q0 is None else q0
    v0 = plan.v[0] if v0 is None else v0
    control = plan.control if feedback else plan.feedforward
    result = simulate_sampled(
        robot,
        partition,
        q0,
        v0,
        plan.t,
        control,
        rtol=rtol,
        atol=atol,
        t_eval=plan.t if t_eval is None else t_eval,
        scenario=scenario,
        max_wall_s=max_wall_s,
    )
    result.metadata["ocp"] = plan_metadata(plan)
    result.metadata["feedback"] = bool(feedback)
    return result


__all__ = ["execute_ocp", "plan_metadata"]
