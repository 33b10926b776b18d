"""Optimal-control planning for any failure set (Crocoddyl, FDDP / BoxFDDP).

:func:`plan_ocp` plans the active torques of a free-floating arm with free-swinging joints
over K knots of the exact zero-torque dynamics (:mod:`fsjf.motion.ocp_costs` builds the
problem; :mod:`fsjf.motion.ocp_actuation` keeps ``tau_b = tau_P = 0`` exactly).  It needs
no first-order relation, so it works where passive joints do not conserve their
generalized momentum.

The plan carries the solver's time-varying Riccati gains; :meth:`OcpPlan.control` is the
sampled-and-held feedback law ``u_k = us[k] - K[k] (x_k (-) xs[k])`` (clipped to the torque
bounds), to be applied at knot k and held over the interval (what the gains are designed
for; :func:`fsjf.sim.ocp_execution.execute_ocp` runs it on fsjf's own physics).

State ``x = [q (nq), v (nv)]`` in Pinocchio's free-flyer layout (base twist LOCAL);
``x (-) y`` is the tangent difference (2 nv).  Torques [N m], times [s], angles [rad].
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import crocoddyl
import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.interrupts import DeferredInterrupts
from fsjf.motion.ocp_costs import build_problem
from fsjf.motion.ocp_spec import INTEGRATORS, OcpTask, OcpWeights
from fsjf.motion.reachability import require_within_reach
from fsjf.robot.model import Robot
from fsjf.robot.state import check_state
from fsjf.validation import as_finite_array

#: Most solver iterations between wall-time (and Ctrl-C) checks.
ITERATION_CHUNK = 10
#: Target wall time [s] of one chunk of iterations: a Ctrl-C is answered within about this.
#: Chunking does not change the iterates (measured: FDDP and BoxFDDP, chunks of 1, 3 and 10
#: against one call, identical torques to the last bit).
CHUNK_WALL_S = 0.5


@dataclass(frozen=True)
class OcpStatus:
    """The solver's outcome.  ``converged`` is Crocoddyl's own test (``stop < th_stop``);
    ``stopped_by_budget``: the wall-time budget stopped the solve (its message says so too)."""

    converged: bool
    iterations: int
    cost: float
    stop: float
    wall_s: float
    message: str
    solver: str
    stopped_by_budget: bool = False

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class OcpPlan:
    """A solved plan.

    Attributes:
        t: (K + 1,) knot times [s].
        xs: (K + 1, nq + nv) planned states.
        us: (K, a) feed-forward active torques [N m] (partition's active order).
        K: (K, a, 2 nv) Riccati feedback gains.
        status: :class:`OcpStatus`.
        task: the :class:`OcpTask`.
        tau_lb, tau_ub: (a,) the torque bounds applied [N m].
        bounded: whether the solver enforced them (BoxFDDP).
        active_v: (a,) v indices of the active joints.
    """

    t: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    K: np.ndarray
    status: OcpStatus
    task: OcpTask
    tau_lb: np.ndarray
    tau_ub: np.ndarray
    bounded: bool
    active_v: np.ndarray
    state: Any = field(repr=False, default=None)  # crocoddyl.StateMultibody for (-)

    #: the figures' label of the planned track (first-order plans say their form here)
    form = "optimal-control"

    @property
    def label(self) -> str:
        """A figure label: ``plan (optimal control, K RK4 knots)``."""
        return f"plan (optimal control, {self.task.knots} {self.task.integrator.upper()} knots)"

    @property
    def nq(self) -> int:
        return self.xs.shape[1] - self.K.shape[2] // 2

    @property
    def q(self) -> np.ndarray:
        """(K + 1, nq) planned configurations."""
        return self.xs[:, : self.nq]

    @property
    def v(self) -> np.ndarray:
        """(K + 1, nv) planned velocities (base twist LOCAL)."""
        return self.xs[:, self.nq :]

    def control(self, k: int, q, v) -> np.ndarray:
        """(a,) torques [N m] at knot ``k`` from the measured ``q`` (nq,), ``v`` (nv,):
        ``us[k] - K[k] (x (-) xs[k])``, clipped to ``[tau_lb, tau_ub]``; held over interval k."""
        x = np.concatenate([np.asarray(q, float), np.asarray(v, float)])
        u = self.us[k] - self.K[k] @ self.state.diff(self.xs[k], x)
        return np.clip(u, self.tau_lb, self.tau_ub)

    def feedforward(self, k: int, q=None, v=None) -> np.ndarray:
        """(a,) the open-loop torque ``us[k]`` [N m] (same signature as :meth:`control`)."""
        return self.us[k].copy()


def time_left_s(deadline: float | None, least_s: float) -> float | None:
    """Wall time [s] left until ``deadline`` (a ``time.perf_counter()`` value): ``None``
    without a deadline, ``0.0`` where less than ``least_s`` [s] is left (too little to start
    another solve: the caller stops and says so), else what is left."""
    if deadline is None:
        return None
    left = deadline - time.perf_counter()
    return left if left >= least_s else 0.0


def torque_bounds(robot: Robot, partition: Partition, task: OcpTask) -> tuple[np.ndarray, np.ndarray]:
    """``(tau_lb, tau_ub)`` (a,) [N m]: ``task.tau_max_Nm`` or the robot's effort limits (capped at 1e12)."""
    act = partition.active_indices
    if task.tau_max_Nm is None:
        limit = np.asarray(robot.model.effortLimit, float)[act]
    else:
        limit = np.broadcast_to(task.tau_max_Nm, act.shape) if task.tau_max_Nm.size in (1, act.size) else None
        if limit is None:
            raise InvalidArgumentError(
                "tau_max_Nm", task.tau_max_Nm.tolist(), f"a scalar or {act.size} bounds [N m]"
            )
    limit = np.minimum(np.asarray(limit, float), 1e12)  # URDFs without limits say 1.8e308
    return -limit, limit.copy()


def _solve(problem, task: OcpTask, bounded: bool, xs0, us0):
    # Crocoddyl runs our Python actuation inside its C++ solve: a Ctrl-C is deferred there
    # and delivered between chunks of iterations (fsjf.interrupts), sized to CHUNK_WALL_S.
    with DeferredInterrupts() as interrupts:
        solver = crocoddyl.SolverBoxFDDP(problem) if bounded else crocoddyl.SolverFDDP(problem)
        solver.th_stop = task.th_stop
        start = time.perf_counter()
        budget = task.max_wall_s
        chunk = 1  # the first chunk times an iteration
        done, converged, feasible, reg, out_of_time = 0, False, False, 1e-9, False
        while done < task.max_iterations:
            n = min(chunk, task.max_iterations - done)
            chunk_start = time.perf_counter()
            converged = bool(solver.solve(xs0, us0, n, feasible, reg))
            interrupts.deliver()
            done += int(solver.iter) if converged else n
            if converged:
                break
            xs0, us0, feasible, reg = (
                list(solver.xs),
                list(solver.us),
                bool(solver.isFeasible),
                float(solver.preg),
            )
            if budget is not None and time.perf_counter() - start > budget:
                out_of_time = True
                break
            per_iteration = (time.perf_counter() - chunk_start) / n
            chunk = int(min(ITERATION_CHUNK, max(1, CHUNK_WALL_S // max(per_iteration, 1e-9))))
    wall = time.perf_counter() - start
    name = "BoxFDDP" if bounded else "FDDP"
    if converged:
        message = f"{name} converged in {done} iterations (stop {solver.stop:.2e} < {task.th_stop:g})"
    elif out_of_time:
        message = f"{name} stopped by the wall-time budget {budget:g} s after {done} iterations (stop {solver.stop:.2e})"
    else:
        message = f"{name} did not converge in {done} iterations (stop {solver.stop:.2e} >= {task.th_stop:g})"
    status = OcpStatus(
        converged, done, float(solver.cost), float(solver.stop), wall, message, name, out_of_time
    )
    return solver, status


def check_ocp_inputs(
    robot: Robot, partition: Partition, q0, v0, task: OcpTask
) -> tuple[np.ndarray, np.ndarray]:
    """The checks every OCP planner makes at its public edge; returns the validated ``(q0, v0)``.

    Raises:
        InvalidArgumentError: no active joint, a passive target on a joint that is not
            passive, an ee target beyond the arm's reach.
        PartitionError / ShapeError / NonFiniteError: a partition or state that does not fit.
    """
    partition.check_robot(robot)
    q0, v0 = check_state(robot, q0, v0)
    if len(partition.active) == 0:
        raise InvalidArgumentError("partition", list(partition.passive), "at least one active joint")
    for joint in task.passive_targets_rad:
        if joint not in partition.passive:
            raise InvalidArgumentError(
                "passive_targets_rad", joint, f"a passive joint of {list(partition.passive)}"
            )
    if task.ee_target_m is not None:
        require_within_reach(robot, q0, v0, task.duration_s, task.ee_target_m)
    return q0, v0


def plan_ocp(
    robot: Robot, partition: Partition, q0, v0, task: OcpTask, warm_start: tuple[Any, Any] | None = None
) -> OcpPlan:
    """Plan ``task`` from ``(q0 (nq,), v0 (nv,))``.

    ``warm_start``: ``(xs (K+1, nx), us (K, a))`` initial guess (e.g. a first-order plan
    sampled at the knots; infeasible guesses are fine for FDDP), else rest at ``x0``.

    A solve that does not converge returns its last iterate with ``status.converged =
    False`` (never reported as a success).

    Raises:
        InvalidArgumentError: a passive target on a joint that is not passive, bad torque
            bounds, an ee target beyond the arm's reach (with the distances), a bad warm start.
        PartitionError / ShapeError / NonFiniteError: a partition or state that does not fit.
    """
    q0, v0 = check_ocp_inputs(robot, partition, q0, v0, task)
    tau_lb, tau_ub = torque_bounds(robot, partition, task)
    x0 = np.concatenate([q0, v0])
    problem, state = build_problem(robot, partition, x0, task, tau_lb, tau_ub)
    nu = len(partition.active)
    if warm_start is None:
        xs0, us0 = [x0.copy() for _ in range(task.knots + 1)], [np.zeros(nu) for _ in range(task.knots)]
    else:
        xs_w = as_finite_array("warm_start xs", warm_start[0], (task.knots + 1, x0.size))
        us_w = as_finite_array("warm_start us", warm_start[1], (task.knots, nu))
        xs0, us0 = [x.copy() for x in xs_w], [u.copy() for u in us_w]
        xs0[0] = x0.copy()
    bounded = task.tau_max_Nm is not None
    solver, status = _solve(problem, task, bounded, xs0, us0)
    if not bounded and (np.abs(np.array(solver.us)) > tau_ub).any():
        # the unbounded plan exceeds the robot's effort limits: enforce them
        first = status
        solver, status = _solve(problem, task, True, list(solver.xs), list(solver.us))
        status = OcpStatus(
            status.converged, first.iterations + status.iterations, status.cost, status.stop,
            first.wall_s + status.wall_s, f"effort limits exceeded by FDDP; {status.message}", status.solver,
            status.stopped_by_budget,
        )  # fmt: skip
        bounded = True
    return OcpPlan(
        t=task.times,
        xs=np.array(solver.xs),
        us=np.array(solver.us).reshape(task.knots, nu),
        K=np.array(solver.K).reshape(task.knots, nu, 2 * robot.nv),
        status=status,
        task=task,
        tau_lb=tau_lb,
        tau_ub=tau_ub,
        bounded=bounded,
        active_v=partition.active_indices.copy(),
        state=state,
    )


__all__ = [
    "INTEGRATORS",
    "OcpPlan",
    "OcpStatus",
    "OcpTask",
    "OcpWeights",
    "check_ocp_inputs",
    "plan_ocp",
    "time_left_s",
    "torque_bounds",
]
