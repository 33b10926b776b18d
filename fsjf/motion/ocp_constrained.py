"""Optimal control with hard constraints: mim-solvers' CSQP, warm-started by a soft FDDP plan.

:func:`plan_ocp_constrained` solves the problem of :func:`fsjf.motion.ocp_costs.build_problem`
(RK4 knots, the selection actuation, the task's costs) with the hard constraints of a
:class:`~fsjf.motion.ocp_constraints.HardConstraints` at every knot, by ``SolverCSQP``
(sequential quadratic programming, each QP solved by ADMM; it stops on a KKT test), from a
warm start: CSQP from rest fails (the filter line search lets the gaps grow to 1e7; the
merit one crawls with every QP at its cap).  :mod:`fsjf.motion.ocp_two_stage` is the whole
recipe of issue 23 (a soft FDDP warm start, CSQP, the merit rescue).

It returns an :class:`~fsjf.motion.ocp.OcpPlan` (its ``status`` a :class:`CsqpStatus`), so
:meth:`OcpPlan.control` and :func:`fsjf.sim.ocp_execution.execute_ocp` run it with feedback
gains ``K`` as they run an FDDP plan: the solver's where it met its KKT test, else those of
an FDDP backward pass about the plan (:mod:`fsjf.motion.ocp_gains`).  The solver's ``xs``,
``us`` and ``K`` are copied to numpy right after ``solve()``: reading ``solver.us`` later
once gave a torque above 1e4 N m at knot 0.

State ``x = [q (nq), v (nv)]`` (free-flyer layout, base twist LOCAL); torques [N m];
times [s]; angles [rad].
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.child_call import call_in_child
from fsjf.motion.csqp_import import import_mim_solvers
from fsjf.motion.ocp import OcpPlan, OcpStatus, OcpTask, check_ocp_inputs, torque_bounds
from fsjf.motion.ocp_constraints import HardConstraints, constraint_builder, plan_violations
from fsjf.motion.ocp_costs import build_problem
from fsjf.motion.ocp_gains import riccati_gains
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

#: Penalty of CSQP's merit line search on the dynamics gaps and on the constraint violations
#: (mim-solvers' ``mu_dynamic`` and ``mu_constraint``, default 10; module docstring).
MERIT_PENALTY = 1e5
#: A CSQP plan whose largest violation (:func:`plan_violations`, SI units) is above this is infeasible:
#: ADMM meets bounds to about its ``eps_abs`` (measured 1.1e-6 m on the ee box at 2e-6, 8e-7 m
#: at 1e-6); 1e-5 (10 um, 6e-4 deg) is far inside every margin (0.1 deg on the range, 45 % of
#: the tube).
FEASIBILITY_TOLERANCE = 1e-5
#: A CSQP iterate whose dynamics gap norm (L1 over the knots) is above this is not a
#: trajectory of the dynamics, so it is not feasible, whatever its states meet (measured: a
#: feasible plan's is ~1e-11; a failed 30-knot solve of track-ee-and-regulate stopped at
#: 0.18, and its execution left it; regulate-fixed-attitude with joint 5 stopped with every
#: state bound met but gaps of 1.6, and its execution crossed joint 2's limit).
GAP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class CsqpOptions:
    """CSQP settings.

    Attributes:
        termination_tolerance: stop when the KKT residual is below it.
        max_iterations: SQP iteration cap (passed to ``solve``).
        max_qp_iterations: ADMM iteration cap of each QP.
        eps_abs, eps_rel: the QP's (ADMM's) absolute and relative tolerances.  mim-solvers'
            defaults (1e-4, 1e-4) stop each QP after 25 ADMM iterations with bounds met to
            ~1e-5 only, and the KKT residual then stalls near 1e-2 (measured on
            track-ee-and-regulate, 50 knots).  With eps_rel = 0, eps_abs = 1e-6 converges in
            17 SQP iterations and 12336 ADMM iterations in all (the first 11 QPs stop at the
            1000 cap), 2e-6 in 17 and 9433 (KKT 8.3e-4), 3e-6 in 17 and 8632 (KKT 9.1e-4,
            close to the 1e-3 test); the ADMM iterations are most of CSQP's time (about
            0.17 ms each, against 50 ms per SQP iteration for the rest), so 2e-6.
        filter_line_search: the filter line search (else the merit function's).
        merit_penalty: the merit function's weight on the gap and constraint norms (> 0;
            used with ``filter_line_search=False``), default :data:`MERIT_PENALTY`.
        max_wall_s: wall-time budget [s] (``max_solve_time``), or ``None``.
    """

    termination_tolerance: float = 1e-3
    max_iterations: int = 50
    max_qp_iterations: int = 1000
    eps_abs: float = 2e-6
    eps_rel: float = 0.0
    filter_line_search: bool = True
    merit_penalty: float = MERIT_PENALTY
    max_wall_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("termination_tolerance", "eps_abs", "merit_penalty"):
            if not float(as_finite_array(name, getattr(self, name), ())) > 0.0:
                raise InvalidArgumentError(name, getattr(self, name), "a finite number > 0")
        if not float(as_finite_array("eps_rel", self.eps_rel, ())) >= 0.0:
            raise InvalidArgumentError("eps_rel", self.eps_rel, "a finite number >= 0")
        for name in ("max_iterations", "max_qp_iterations"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise InvalidArgumentError(name, n, "a whole number >= 1")
        if self.max_wall_s is not None and not float(as_finite_array("max_wall_s", self.max_wall_s, ())) > 0:
            raise InvalidArgumentError("max_wall_s", self.max_wall_s, "a time > 0 s, or None")
        if not isinstance(self.filter_line_search, (bool, np.bool_)):
            raise InvalidArgumentError("filter_line_search", self.filter_line_search, "True or False")


@dataclass(frozen=True)
class CsqpStatus(OcpStatus):
    """:class:`OcpStatus` of a CSQP solve, plus its own measures.

    ``converged``: the KKT test passed *and* the plan is ``feasible``: it meets every
    constraint (:data:`FEASIBILITY_TOLERANCE`) and its dynamics gaps are closed
    (:data:`GAP_TOLERANCE`).  ``iterations``: SQP iterations; ``qp_iterations``: ADMM iterations
    of the last QP; ``kkt``: the KKT residual; ``constraint_norm`` and ``gap_norm``: the
    solver's constraint-violation and dynamics-gap norms (L1 sums over the knots);
    ``violations``: :func:`~fsjf.motion.ocp_constraints.plan_violations` of the plan;
    ``stop`` repeats ``kkt`` (OcpStatus's stopping value); ``aborted``: how the solver's
    process died (:meth:`~fsjf.motion.child_call.ChildOutcome.describe`), ``""`` when it
    returned.  The solve runs in a forked child (:func:`~fsjf.motion.child_call.call_in_child`):
    an abort there (mim-solvers' NaN trial step) leaves the warm start as the plan, with
    NaN solver measures and ``converged = False``.  ``gains``: where the plan's feedback
    gains come from, ``"csqp"`` (the solver's) or ``"fddp"`` (a feasible plan short of its
    KKT test: :func:`~fsjf.motion.ocp_gains.riccati_gains`).
    """

    kkt: float = float("nan")
    constraint_norm: float = float("nan")
    gap_norm: float = float("nan")
    qp_iterations: int = 0
    feasible: bool = False
    violations: dict = field(default_factory=dict)
    aborted: str = ""
    gains: str = "csqp"

    def as_dict(self) -> dict:
        """:meth:`OcpStatus.as_dict`, with a measure the solver never gave (NaN, after an
        abort) as ``None`` (JSON null: not measured)."""
        facts = super().as_dict()
        return {k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in facts.items()}


def _warm(warm_start, task: OcpTask, x0: np.ndarray, nu: int):
    if isinstance(warm_start, OcpPlan):
        warm_start = (warm_start.xs, warm_start.us)
    if warm_start is None:
        raise InvalidArgumentError(
            "warm_start", None, "a plan or (xs, us): CSQP from rest fails (use plan_two_stage)"
        )
    xs = as_finite_array("warm_start xs", warm_start[0], (task.knots + 1, x0.size))
    us = as_finite_array("warm_start us", warm_start[1], (task.knots, nu))
    xs0, us0 = [x.copy() for x in xs], [u.copy() for u in us]
    xs0[0] = x0.copy()
    return xs0, us0


def plan_ocp_constrained(
    robot: Robot,
    partition: Partition,
    q0,
    v0,
    task: OcpTask,
    hard: HardConstraints,
    *,
    warm_start: OcpPlan | tuple[Any, Any],
    options: CsqpOptions | None = None,
) -> OcpPlan:
    """Solve ``task`` with the hard constraints ``hard`` by CSQP, from ``warm_start``.

    ``q0`` (nq,), ``v0`` (nv,): the start.  ``warm_start``: an :class:`OcpPlan` of the same
    knots (e.g. :func:`plan_ocp`'s) or ``(xs (K+1, nx), us (K, a))``.  The costs are the
    task's (:func:`build_problem`); the task's torque bounds become constraints where finite.

    Returns an :class:`OcpPlan` whose ``status`` is a :class:`CsqpStatus`; a solve that does
    not converge, or whose plan breaks a constraint, returns its last iterate with
    ``converged = False`` and the violations in ``status.violations``.

    Raises:
        InvalidArgumentError: bad inputs (those of :func:`check_ocp_inputs`), no warm start,
            a tolerance the task has nothing to apply to
            (:func:`~fsjf.motion.ocp_constraints.constraint_builder`).
        ImportError: mim-solvers missing (with the install hint).
    """
    if not isinstance(hard, HardConstraints):
        raise InvalidArgumentError("hard", hard, "a HardConstraints")
    options = CsqpOptions() if options is None else options
    q0, v0 = check_ocp_inputs(robot, partition, q0, v0, task)
    tau_lb, tau_ub = torque_bounds(robot, partition, task)
    x0 = np.concatenate([q0, v0])
    nu = len(partition.active)
    xs0, us0 = _warm(warm_start, task, x0, nu)
    builder = constraint_builder(robot, task, hard, x0, tau_lb, tau_ub)
    problem, state = build_problem(robot, partition, x0, task, tau_lb, tau_ub, constraints=builder)
    mim_solvers = import_mim_solvers()
    solver = mim_solvers.SolverCSQP(problem)
    solver.termination_tolerance = options.termination_tolerance
    solver.max_qp_iters = options.max_qp_iterations
    solver.eps_abs, solver.eps_rel = options.eps_abs, options.eps_rel
    solver.use_filter_line_search = bool(options.filter_line_search)
    solver.mu_dynamic = solver.mu_constraint = float(options.merit_penalty)
    if options.max_wall_s is not None:
        solver.max_solve_time = float(options.max_wall_s)
    solver.setCallbacks([])

    def solve_and_copy() -> dict:
        # copy at once: the solver's buffers are not to be read later (module docstring)
        kkt_met = bool(solver.solve(xs0, us0, options.max_iterations, False))
        return {
            "kkt_met": kkt_met, "xs": np.array(solver.xs, dtype=float),
            "us": np.array(solver.us, dtype=float).reshape(task.knots, nu),
            "K": np.array(solver.K, dtype=float).reshape(task.knots, nu, 2 * robot.nv),
            "kkt": float(solver.KKT), "iter": int(solver.iter), "cnorm": float(solver.constraint_norm),
            "gnorm": float(solver.gap_norm), "qp": int(solver.qp_iters), "cost": float(solver.cost),
            "timed_out": bool(solver.max_solve_time_reached),
        }  # fmt: skip

    start = time.perf_counter()
    outcome = call_in_child(solve_and_copy)  # an abort in mim-solvers ends the child only
    wall = time.perf_counter() - start
    aborted = outcome.describe()
    if outcome.died:  # nothing came back: the plan is the warm start, judged as such
        nan = float("nan")
        raw = {
            "kkt_met": False, "xs": np.array(xs0), "us": np.array(us0).reshape(task.knots, nu),
            "K": np.zeros((task.knots, nu, 2 * robot.nv)), "kkt": nan, "iter": 0, "cnorm": nan,
            "gnorm": nan, "qp": 0, "cost": nan, "timed_out": False,
        }  # fmt: skip
    else:
        raw = outcome.value
    kkt_met, xs, us, gains = raw["kkt_met"], raw["xs"], raw["us"], raw["K"]
    kkt, iters, cnorm, gnorm, qp = raw["kkt"], raw["iter"], raw["cnorm"], raw["gnorm"], raw["qp"]
    cost, timed_out = raw["cost"], raw["timed_out"]
    violations = plan_violations(robot, xs, us, task, hard, tau_lb, tau_ub)
    worst_name = max((k for k in violations if k != "ee_path_norm_m"), key=violations.get)
    worst = violations[worst_name]
    feasible = worst <= FEASIBILITY_TOLERANCE and gnorm <= GAP_TOLERANCE
    # the solver's flag can be set at the last iteration too: a stop by the budget is one before the cap
    budget_stop = not aborted and not kkt_met and timed_out and iters < options.max_iterations
    facts = f"KKT {kkt:.2e}, constraint norm {cnorm:.2e}, gap norm {gnorm:.2e}, {qp} QP iterations"
    if aborted:
        message = f"CSQP aborted the process it ran in ({aborted}); the plan is its warm start"
    elif kkt_met and feasible:
        message = f"CSQP converged in {iters} iterations ({facts})"
    elif kkt_met and worst > FEASIBILITY_TOLERANCE:
        message = f"CSQP met its KKT test in {iters} iterations but the plan breaks {worst_name} by {worst:.3g} ({facts})"
    elif kkt_met:
        message = f"CSQP met its KKT test in {iters} iterations but its dynamics gaps are open ({facts})"
    elif budget_stop:
        message = f"CSQP stopped by the wall-time budget {options.max_wall_s:g} s after {iters} iterations ({facts})"
    else:
        message = f"CSQP did not converge in {iters} iterations ({facts}; tolerance {options.termination_tolerance:g})"
    status = CsqpStatus(
        converged=kkt_met and feasible, iterations=iters, cost=cost, stop=kkt, wall_s=wall, message=message,
        solver="CSQP", kkt=kkt, constraint_norm=cnorm, gap_norm=gnorm, qp_iterations=qp, feasible=feasible,
        violations=violations, aborted=aborted,
        stopped_by_budget=budget_stop,
    )  # fmt: skip
    plan = OcpPlan(
        t=task.times, xs=xs, us=us, K=gains, status=status, task=task, tau_lb=tau_lb, tau_ub=tau_ub,
        bounded=True, active_v=partition.active_indices.copy(), state=state,
    )  # fmt: skip
    if feasible and not kkt_met:  # the last QP's gains are not the plan's (fsjf.motion.ocp_gains)
        status = dataclasses.replace(status, gains="fddp")
        plan = dataclasses.replace(plan, K=riccati_gains(robot, partition, plan), status=status)
    return plan


__all__ = [
    "FEASIBILITY_TOLERANCE",
    "GAP_TOLERANCE",
    "MERIT_PENALTY",
    "CsqpOptions",
    "CsqpStatus",
    "plan_ocp_constrained",
]
