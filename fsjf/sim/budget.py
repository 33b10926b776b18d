"""A wall-time budget, a progress hook and a state guard for the simulators' integrations.

:class:`IntegrationWatch` hands :func:`scipy.integrate.solve_ivp` an event function that
solve_ivp evaluates once after every accepted step (a few right-hand side evaluations
apart): it reports the simulated time [s] to ``progress`` and, once ``max_wall_s`` [s] of
wall time have passed since the watch was made, stops the integration cleanly as a
terminal event at the end of that step.  The samples up to there are kept; the
simulator then marks the result with :data:`BUDGET_STATUS` and a message that says so.

A ``guard(t, q, v) -> reason or None``, asked after every accepted step too, stops the
integration the same way when it gives a reason (e.g. a joint rate no real run reaches: a
diverging controller), with :data:`GUARD_STATUS`.  Unlike the budget it depends on the state
alone, so it stops a run at the same step on any machine.

With neither a budget, a hook nor a guard, :meth:`IntegrationWatch.events` is ``None`` and
the integration is exactly what it was without the watch (bit-identical results).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from fsjf.errors import InvalidArgumentError

#: ``SimulationResult.status`` of a run stopped by its wall-time budget (solve_ivp uses -1, 0, 1).
BUDGET_STATUS = -2
#: ``SimulationResult.status`` of a run stopped by a state guard.
GUARD_STATUS = -3
#: ``progress(t)`` with the simulated time t [s] reached.
ProgressHook = Callable[[float], None]
#: ``guard(t [s], q (nq,), v (nv,)) -> reason (str) or None``; ``q`` as integrated (the
#: quaternion not normalized).
StateGuard = Callable[[float, np.ndarray, np.ndarray], "str | None"]


def check_budget(max_wall_s) -> float | None:
    """``max_wall_s`` as a float > 0 [s], or ``None`` for no budget (``None`` or ``inf``)."""
    if max_wall_s is None:
        return None
    try:
        value = float(max_wall_s)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError("max_wall_s", max_wall_s, "a wall time > 0 [s], inf or None") from exc
    if math.isnan(value) or not value > 0.0:
        raise InvalidArgumentError("max_wall_s", max_wall_s, "a wall time > 0 [s], inf or None")
    return None if math.isinf(value) else value


class IntegrationWatch:
    """Progress, wall-time budget and state guard of one integration (module docstring).

    Args:
        max_wall_s: wall-time budget [s] from now, or ``None`` (unbounded).
        progress: ``progress(t)`` called with the simulated time [s] after each step, or ``None``.
        guard: ``guard(t, q, v) -> reason or None`` after each step (:data:`StateGuard`), or
            ``None``; ``nq`` splits the state ``y = [q, v]`` for it.
    """

    def __init__(
        self,
        max_wall_s: float | None = None,
        progress: ProgressHook | None = None,
        guard: StateGuard | None = None,
        nq: int | None = None,
    ):
        self.max_wall_s = check_budget(max_wall_s)
        if progress is not None and not callable(progress):
            raise InvalidArgumentError("progress", progress, "a callable progress(t) or None")
        if guard is not None and (not callable(guard) or nq is None):
            raise InvalidArgumentError("guard", guard, "a callable guard(t, q, v) -> reason or None, with nq")
        self.progress = progress
        self.guard, self.nq = guard, nq
        self.start = time.perf_counter()
        #: simulated time [s] at which the budget ran out or the guard stopped, or ``None``.
        self.stopped_at: float | None = None
        #: the guard's reason, or ``None`` (also when the budget stopped the run).
        self.guard_reason: str | None = None

    def _event(self, t: float, y) -> float:
        if self.stopped_at is not None:  # latched: solve_ivp locates the root at the step's end
            return self.stopped_at - t
        if self.progress is not None:
            self.progress(float(t))
        if self.guard is not None:
            reason = self.guard(float(t), np.asarray(y[: self.nq]), np.asarray(y[self.nq :]))
            if reason is not None:
                self.stopped_at, self.guard_reason = float(t), str(reason)
                return 0.0
        if self.max_wall_s is not None and time.perf_counter() - self.start > self.max_wall_s:
            self.stopped_at = float(t)
            return 0.0
        return 1.0

    def events(self):
        """The ``events`` argument of solve_ivp: ``None`` when there is nothing to watch."""
        if self.max_wall_s is None and self.progress is None and self.guard is None:
            return None

        def event(t, y):
            return self._event(t, y)

        event.terminal = True
        return event

    @property
    def expired(self) -> bool:
        """True when the budget or the guard stopped the integration."""
        return self.stopped_at is not None

    @property
    def status(self) -> int:
        """:data:`GUARD_STATUS` or :data:`BUDGET_STATUS` once stopped (check :attr:`expired`)."""
        return GUARD_STATUS if self.guard_reason is not None else BUDGET_STATUS

    def message(self) -> str:
        """The result's message when the budget or the guard stopped it."""
        if self.guard_reason is not None:
            return f"stopped at t = {self.stopped_at:.6g} s: {self.guard_reason}"
        return f"wall-time budget of {self.max_wall_s:.4g} s ran out at t = {self.stopped_at:.6g} s"


def stop_reason_in_words(physics, budget_s: float | None) -> str:
    """Why ``physics`` (a :class:`~fsjf.sim.results.SimulationResult`) stopped before its end,
    in words, never the integrator's message alone: the wall-time budget ``budget_s`` [s], a
    guard (its message), or the integrator's failure with the time."""
    if physics.status == BUDGET_STATUS and budget_s is not None:
        return f"the run's wall-time budget of {budget_s:g} s ran out; raise --max-wall-s to go further"
    if physics.status == GUARD_STATUS:
        return physics.message
    return (
        f"the integrator failed at t = {float(physics.t[-1]):.4g} s: {physics.message} (the dynamics "
        "became too stiff to integrate, e.g. near a singular configuration or under very large torques)"
    )


__all__ = [
    "BUDGET_STATUS",
    "GUARD_STATUS",
    "IntegrationWatch",
    "ProgressHook",
    "StateGuard",
    "check_budget",
    "stop_reason_in_words",
]
