"""Run an optimal-control plan (:class:`fsjf.motion.ocp.OcpPlan`) on fsjf's own physics.

The plan is not trusted as Crocoddyl rolls it out: :func:`execute_ocp` applies its torques
in the zero-torque simulator (``pin.aba`` + DOP853, :func:`fsjf.sim.sampled.simulate_sampled`),
sampled at the knots and held, either with the solver's Riccati feedback
``u_k = us[k] - K[k] (x_k (-) xs[k])`` (:meth:`OcpPlan.control`, default) or open loop
(``u_k = us[k]``), for comparison.

**Departure guard.**  The Riccati gains linearize the dynamics about the planned states;
once the physics is far from them the law no longer means anything, and a diverging run
drives torques of 1e6-1e7 N m that make the integration stiff and slow (measured: 300 s of
wall time for one track-ee-and-regulate run with joint 6 passive).  So the execution stops
at the first knot where a joint angle is more than ``max_departure_deg`` (default
:data:`DEFAULT_MAX_DEPARTURE_DEG`) from the plan's, and says so (``status =
fsjf.sim.budget.GUARD_STATUS``, ``success`` False); the run is then judged as incomplete.  The test
depends on the state alone, so it stops the same run at the same knot on any machine.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpPlan
from fsjf.robot.model import Robot
from fsjf.sim.results import SimulationResult
from fsjf.sim.sampled import simulate_sampled
from fsjf.validation import as_finite_array

#: Largest joint-angle departure from the plan [deg] before the execution stops.
DEFAULT_MAX_DEPARTURE_DEG = 90.0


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
    max_departure_deg: float | None = DEFAULT_MAX_DEPARTURE_DEG,
) -> SimulationResult:
    """Simulate ``plan`` from ``(q0, v0)`` (default: the plan's start) under the zero-torque physics.

    ``feedback``: the held Riccati law (clipped to the plan's torque bounds) or the
    feed-forward torques alone.  ``t_eval`` (N,): output times (default: the knots).
    ``max_wall_s`` [s]: the simulation's wall-time budget (:func:`simulate_sampled`).
    ``max_departure_deg`` [deg]: the departure guard (module docstring); ``None``: off.
    The result's metadata adds ``ocp`` (:func:`plan_metadata`), ``feedback`` and
    ``max_departure_deg``.
    """
    q0 = plan.q[0] if q0 is None else q0
    v0 = plan.v[0] if v0 is None else v0
    control = plan.control if feedback else plan.feedforward
    stop = None
    if max_departure_deg is not None:
        bound = math.radians(float(as_finite_array("max_departure_deg", max_departure_deg, ())))
        if not bound > 0.0:
            raise InvalidArgumentError("max_departure_deg", max_departure_deg, "an angle > 0 deg, or None")
        joints = list(robot.joint_numbers)
        cols = np.array([robot.q_index(j) for j in joints])

        def stop(k, q, v):
            gap = np.abs(q[cols] - plan.q[k, cols])
            worst = int(np.argmax(gap))
            if gap[worst] <= bound:
                return None
            return (
                f"the physics left the plan by {math.degrees(gap[worst]):.1f} deg on joint {joints[worst]} "
                f"(more than {math.degrees(bound):g} deg): the feedback, linearized about the plan, no longer applies"
            )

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
        stop=stop,
    )
    result.metadata["ocp"] = plan_metadata(plan)
    result.metadata["feedback"] = bool(feedback)
    result.metadata["max_departure_deg"] = max_departure_deg
    return result


__all__ = ["DEFAULT_MAX_DEPARTURE_DEG", "execute_ocp", "plan_metadata"]
