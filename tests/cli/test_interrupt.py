"""Ctrl-C on ``fsjf run`` of an OCP scenario ends the same way wherever it lands in
:func:`fsjf.cli.main`: exit 130, "fsjf run: interrupted" as the last line, no C++ abort, no
traceback, no partial output or temporary left in the output's folder.

Before the deferral (:mod:`fsjf.interrupts`) a SIGINT during the Crocoddyl solve often
ended in "terminate called after throwing an instance of 'boost::python::error_already_set'"
(exit 134), and one during the subcommands' imports in a traceback, an ImportError or no
interrupt at all.

Where a signal lands depends on the machine, so nothing here depends on it: the child
prints "ready" once ``import fsjf`` is done (a Ctrl-C inside that import is Python's own
KeyboardInterrupt, before any fsjf code can catch it) and calls ``main``; the signals go at
offsets after that, which only spread them over the subcommands' imports, the set-up and
the solve.  A run that ended before its signal (a fast machine) is checked as a finished run.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

#: Seconds after "ready": the subcommands' imports (1-4 s), then set-up and the solve (>= 5 s).
#: Not 0: the few statements between "ready" and main's ``try`` are not covered.
OFFSETS_S = (0.3, 1.5, 3.0)
INTERRUPTED = "fsjf run: interrupted"
#: The fsjf entry point (``fsjf.cli:main``) with a line on stdout once ``import fsjf`` is done.
#: It first restores Python's own SIGINT handler: a test run started in the background by a
#: non-interactive shell (``make test-slow &``, nohup) passes SIGINT on as ignored, and fsjf
#: leaves an ignored signal ignored (:mod:`fsjf.interrupts`), so every run would just finish.
_CHILD = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from fsjf.cli import main; print('ready', flush=True); sys.exit(main(sys.argv[1:]))"
)


@pytest.mark.slow  # SIGINT at many moments of a CLI OCP run: ~10 s; make test-slow (and .ci/run) runs it
def test_sigint_at_any_moment_of_an_ocp_run_exits_130_with_one_line(tmp_path):
    sent, stopped = [], []
    for offset in OFFSETS_S:
        folder = tmp_path / f"at-{offset:g}s"
        folder.mkdir()
        args = ["run", "regulate-passive", "--passive", "2,5", "--quiet", "--out", str(folder / "out")]
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert proc.stdout.readline() == "ready\n"
            time.sleep(offset)
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                sent.append(offset)
            _, stderr = proc.communicate(timeout=120)
        finally:
            proc.kill()  # a no-op once it has ended
            proc.wait()
        assert "terminate called" not in stderr and "Traceback" not in stderr, (offset, stderr)
        left = sorted(p.name for p in folder.iterdir())
        if proc.returncode == 0:  # ended before the signal could act: a finished run
            assert left == ["out"] and (folder / "out" / "summary.json").is_file(), (offset, left)
            continue
        assert proc.returncode == 130, (offset, proc.returncode, stderr)
        assert stderr.strip().splitlines()[-1] == INTERRUPTED, (offset, stderr)
        assert left == [], (offset, left)  # no output, no temporary left behind
        stopped.append(offset)
    assert len(stopped) >= 2, (sent, stopped)
