"""Ctrl-C deferred while C++ code calls back into Python, delivered at a safe point.

Crocoddyl calls the Python methods of :class:`fsjf.motion.ocp_actuation.SelectionActuation`
(``calc``, ``calcDiff``, ``createData``) from inside its C++ solve.  Python runs a signal
handler at the next bytecode, so Ctrl-C raises ``KeyboardInterrupt`` *inside* such a
callback; boost::python turns it into a C++ exception that unwinds through Crocoddyl and can
end in ``std::terminate`` (measured on ``fsjf run regulate-passive --passive 2,5``: "terminate
called after throwing an instance of 'boost::python::error_already_set'", exit 134, for 4 of 8
interrupts sent 3-7.5 s after the start).  :class:`DeferredInterrupts` wraps such calls::

    with DeferredInterrupts() as interrupts:
        while ...:
            solver.solve(xs, us, chunk)   # C++ that calls Python: a Ctrl-C here is recorded
            interrupts.deliver()          # ... and delivered here, between the C++ calls

Inside the block a handler only records the signal.  :meth:`DeferredInterrupts.deliver`
(inside the block) and leaving the block (after restoring the handlers) hand each recorded
signal to the handler that was installed before the block: with Python's default handler,
``KeyboardInterrupt`` raised in Python code, where every ``except``/``finally`` sees it.
Blocks nest: an inner block's recorded signal goes to the outer block's recorder, which
delivers it at its own next safe point.

Decisions:

- Only ``SIGINT`` by default.  ``SIGTERM``'s default action ends the process without running
  Python, so it cannot unwind through C++; pass ``signals=`` to defer others.
- A second Ctrl-C while one is pending is merged into it (as POSIX merges pending signals):
  the caller delivers at its next safe point (the OCP solve checks after every chunk of
  iterations, about 0.5 s).  A signal whose handler is ``SIG_IGN`` or not a Python handler
  (``signal.getsignal`` gives ``None``) is left alone.
- Only in the main thread, where Python runs signal handlers (and only there may they be
  installed); in any other thread the block does nothing, which is safe: a signal never
  raises in that thread's callbacks.  A worker process of a pool runs its tasks in its own
  main thread, so the deferral works there too (a Ctrl-C reaches the whole process group).
"""

from __future__ import annotations

import signal
import threading


class DeferredInterrupts:
    """Defer ``signals`` (default ``SIGINT``) inside the ``with`` block (module docstring).

    Attributes:
        active: whether handlers were installed (main thread only).
        pending: the signal numbers recorded and not yet delivered, in arrival order.
    """

    def __init__(self, signals: tuple[int, ...] = (signal.SIGINT,)):
        self.signals = tuple(signals)
        self.active = False
        self.pending: list[int] = []
        self._previous: dict[int, object] = {}

    def __enter__(self) -> DeferredInterrupts:
        if threading.current_thread() is not threading.main_thread():
            return self
        for signum in self.signals:
            previous = signal.getsignal(signum)
            if previous is None or previous == signal.SIG_IGN:
                continue  # not ours to restore, or ignored anyway
            self._previous[signum] = previous
            signal.signal(signum, self._record)
        self.active = bool(self._previous)
        return self

    def _record(self, signum: int, frame) -> None:
        if signum not in self.pending:
            self.pending.append(signum)

    def deliver(self) -> None:
        """Hand the recorded signals to the handlers from before the block (a safe point:
        call it between C++ calls).  With Python's default ``SIGINT`` handler this raises
        ``KeyboardInterrupt``; a no-op when nothing is pending."""
        while self.pending:
            signum = self.pending.pop(0)
            previous = self._previous[signum]
            if callable(previous):
                previous(signum, None)
            else:  # SIG_DFL: the default action, now, from a safe point
                self._restore()
                signal.raise_signal(signum)

    def _restore(self) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self.active = False

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.active:
            self._restore()
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.pending.clear()  # already interrupting
        self.deliver()


__all__ = ["DeferredInterrupts"]
