"""A wall-time budget and a progress hook for the simulators' integrations.

:class:`IntegrationWatch` hands :func:`scipy.integrate.solve_ivp` an event function that
solve_ivp evaluates once after every accepted step (a few right-hand side evaluations
apart): it reports the simulated time [s] to ``progress`` and, once ``max_wall_s`` [s] of
wall time have passed since the watch was made, stops the integration cleanly as a
terminal event at the end of that step.  The samples up to there are kept; the
simulator then marks the result with :data:`BUDGET_STATUS` and a message that says so.

With neither a budget nor a hook, :meth:`IntegrationWatch.events` is ``None`` and the
integration is exactly what it was without the watch (bit-identical results).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from fsjf.errors import InvalidArgumentError

#: ``SimulationResult.status`` of a run stopped by its wall-time budget (solve_ivp uses -1, 0, 1).
BUDGET_STATUS = -2
#: ``progress(t)`` with the simulated time t [s] reached.
ProgressHook = Callable[[float], None]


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
    """Progress and wall-time budget of one integration (see the module docstring).

    Args:
        max_wall_s: wall-time budget [s] from now, or ``None`` (unbounded).
        progress: ``progress(t)`` called with the simulated time [s] after each step, or ``None``.
    """

    def __init__(self, max_wall_s: float | None = None, progress: ProgressHook | None = None):
        self.max_wall_s = check_budget(max_wall_s)
        if progress is not None and not callable(progress):
            raise InvalidArgumentError("progress", progress, "a callable progress(t) or None")
        self.progress = progress
        self.start = time.perf_counter()
        #: simulated time [s] at which the budget ran out, or ``None``.
        self.stopped_at: float | None = None

    def _event(self, t: float, y) -> float:
        if self.stopped_at is not None:  # latched: solve_ivp locates the root at the step's end
            return self.stopped_at - t
        if self.progress is not None:
            self.progress(float(t))
        if self.max_wall_s is not None and time.perf_counter() - self.start > self.max_wall_s:
            self.stopped_at = float(t)
            return 0.0
        return 1.0

    def events(self):
        """The ``events`` argument of solve_ivp: ``None`` when there is nothing to watch."""
        if self.max_wall_s is None and self.progress is None:
            return None

        def event(t, y):
            return self._event(t, y)

        event.terminal = True
        return event

    @property
    def expired(self) -> bool:
        """True when the budget stopped the integration."""
        return self.stopped_at is not None

    def message(self) -> str:
        """The result's message when the budget stopped it."""
        return f"wall-time budget of {self.max_wall_s:.4g} s ran out at t = {self.stopped_at:.6g} s"


__all__ = ["BUDGET_STATUS", "IntegrationWatch", "ProgressHook", "check_budget"]
