"""Run a call in a forked child process, so that native code that aborts ends the child only.

mim-solvers 0.3.0's ``SolverCSQP::tryStep`` throws ``step_error`` when a trial step's cost is
NaN, from inside an OpenMP ``parallel for``; an exception may not leave such a region, so the
C++ runtime calls ``std::terminate`` and the whole process dies with SIGABRT (measured:
``fsjf run regulate-fixed-attitude --passive 5,6`` exited 134 after 25 s with "terminate
called after throwing an instance of 'crocoddyl::Exception' ... tryStep ... step_error").
No ``try`` in Python or C++ outside that region can catch it.  :func:`call_in_child` runs the
call in a ``fork()`` of this process instead:

- the child inherits everything already built (models, problems, solvers: nothing is
  pickled on the way in), runs ``fn()``, pickles its return value (or the exception it
  raised) back through a pipe, and leaves with ``os._exit``;
- the parent gets a :class:`ChildOutcome`: the value, or how the child died (its signal or
  exit code) and the last lines it wrote to stderr.  An exception raised by ``fn`` is raised
  again in the parent, so a call behaves as it does in-process unless the process dies.

Decisions:

- The child ignores SIGINT: Ctrl-C reaches the whole process group, and the parent, which
  waits in Python, gets ``KeyboardInterrupt``; it then kills the child and raises it (a
  Ctrl-C inside a C++ solve calling back into Python can itself end in ``std::terminate``,
  see :mod:`fsjf.interrupts`).
- The child's stderr goes to a temporary file: on a death its tail is the diagnosis; on a
  normal end it is copied to the parent's stderr, so nothing it said is lost.
- Where ``os.fork`` does not exist (Windows), the call runs in-process; an abort then ends
  fsjf, as it would without this module.
- Cost: a fork of a process holding Pinocchio and Crocoddyl takes a few milliseconds
  (copy-on-write); the return value (e.g. a 100-knot plan with its gains, ~0.2 MB) is
  pickled once.
"""

from __future__ import annotations

import faulthandler
import os
import pickle
import signal
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: How many of the child's last stderr lines a :class:`ChildOutcome` keeps.
STDERR_TAIL_LINES = 6


@dataclass(frozen=True)
class ChildOutcome:
    """What became of a :func:`call_in_child` call.

    Attributes:
        value: ``fn()``'s return value (``None`` when the child died).
        died: the child ended without returning: killed by a signal or exited early.
        signal_number: the signal that killed it (e.g. 6, SIGABRT), or ``None``.
        exit_code: its exit status when it exited without a result, or ``None``.
        stderr_tail: the last :data:`STDERR_TAIL_LINES` lines it wrote to stderr (``""`` if none).
    """

    value: Any = None
    died: bool = False
    signal_number: int | None = None
    exit_code: int | None = None
    stderr_tail: str = ""

    def describe(self) -> str:
        """One line: how the child died and what it said last (``""`` if it did not die)."""
        if not self.died:
            return ""
        if self.signal_number is not None:
            how = f"killed by signal {self.signal_number} ({signal.Signals(self.signal_number).name})"
        else:
            how = f"exited with status {self.exit_code} before returning"
        said = " / ".join(line.strip() for line in self.stderr_tail.splitlines() if line.strip())
        return f"{how}: {said}" if said else how


def cpu_seconds() -> float:
    """CPU time [s], user + system, of this process and of its children that have ended and
    been waited for (:func:`call_in_child`'s forks among them, and a process pool's workers
    once they have been joined).

    ``time.process_time()`` counts this process only, so a solve run by :func:`call_in_child`
    is missing from it: take the difference of two calls of this function instead.  On
    Windows (no fork) the children's share is 0.
    """
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def _child(fn: Callable[[], Any], write_fd: int, stderr_fd: int) -> None:
    """The child's side: run, send ``("ok", value)`` or ``("raised", exception)``, leave."""
    try:
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # only a main thread may set handlers; CPython makes the forking one main
            pass
        faulthandler.disable()  # its dump (pytest enables it) would go to the parent's stderr
        os.dup2(stderr_fd, 2)
        try:
            payload = pickle.dumps(("ok", fn()))
        except BaseException as exc:  # noqa: BLE001 -- sent to the parent, raised there
            try:
                payload = pickle.dumps(("raised", exc))
            except Exception:  # an exception that does not pickle: its text only
                payload = pickle.dumps(("raised", RuntimeError(f"{type(exc).__name__}: {exc}")))
        with os.fdopen(write_fd, "wb") as pipe:
            pipe.write(payload)
        sys.stderr.flush()
    finally:
        os._exit(0)


def _read_back(stream) -> tuple[str, str]:
    """All the child wrote to ``stream`` and its last :data:`STDERR_TAIL_LINES` lines."""
    stream.seek(0)
    text = stream.read().decode("utf-8", "replace")
    return text, "\n".join(text.splitlines()[-STDERR_TAIL_LINES:])


def call_in_child(fn: Callable[[], Any]) -> ChildOutcome:
    """Run ``fn()`` (no arguments; close over what it needs) in a forked child (module docstring).

    Returns:
        :class:`ChildOutcome`: ``value`` set when the child returned, else ``died`` with its
        signal or exit code and stderr tail.

    Raises:
        whatever ``fn`` raised (raised again here); ``KeyboardInterrupt`` on Ctrl-C, after
        killing the child.
    """
    if not hasattr(os, "fork"):
        return ChildOutcome(value=fn())
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as child_stderr:
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover -- the child's side; its result is what the tests check
            os.close(read_fd)
            _child(fn, write_fd, child_stderr.fileno())
        os.close(write_fd)
        try:
            with os.fdopen(read_fd, "rb") as pipe:
                payload = pipe.read()
            _, status = os.waitpid(pid, 0)
        except BaseException:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
            raise
        text, tail = _read_back(child_stderr)
    if payload:
        if text:
            sys.stderr.write(text)
        kind, value = pickle.loads(payload)
        if kind == "raised":
            raise value
        return ChildOutcome(value=value)
    if os.WIFSIGNALED(status):
        return ChildOutcome(died=True, signal_number=os.WTERMSIG(status), stderr_tail=tail)
    return ChildOutcome(died=True, exit_code=os.WEXITSTATUS(status), stderr_tail=tail)


__all__ = ["STDERR_TAIL_LINES", "ChildOutcome", "call_in_child"]
