"""call_in_child: a call that aborts its process ends the child only, and says how it died."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.motion.child_call import ChildOutcome, call_in_child, cpu_seconds


def test_a_value_comes_back_whole():
    data = np.arange(12.0).reshape(3, 4)
    outcome = call_in_child(lambda: {"sum": float(data.sum()), "data": data * 2})
    assert not outcome.died and outcome.describe() == ""
    assert outcome.value["sum"] == 66.0
    np.testing.assert_array_equal(outcome.value["data"], data * 2)


def test_a_large_value_is_not_cut_at_the_pipe_buffer():
    outcome = call_in_child(lambda: np.ones(400_000))  # 3.2 MB, far above a 64 kB pipe
    assert outcome.value.shape == (400_000,) and outcome.value.sum() == 400_000


def test_the_child_runs_in_another_process_on_what_was_built_here():
    built_here = {"pid": os.getpid(), "model": np.eye(3)}
    outcome = call_in_child(lambda: (os.getpid(), built_here["model"].trace()))
    child_pid, trace = outcome.value
    assert child_pid != os.getpid() and trace == 3.0


def test_an_abort_ends_the_child_and_is_described_with_what_it_said(capfd):
    def abort():
        os.write(2, b"terminate called after throwing an instance of 'crocoddyl::Exception'\n")
        os.write(2, b"step_error\n")
        os.abort()

    outcome = call_in_child(abort)
    assert outcome.died and outcome.value is None
    assert outcome.signal_number == signal.SIGABRT
    line = outcome.describe()
    assert "signal 6 (SIGABRT)" in line and "step_error" in line and "\n" not in line
    assert "terminate called" not in capfd.readouterr().err  # the child's stderr was its own


def test_an_early_exit_is_a_death_with_its_status():
    outcome = call_in_child(lambda: os._exit(3))
    assert outcome == ChildOutcome(died=True, exit_code=3)
    assert outcome.describe() == "exited with status 3 before returning"


def test_an_exception_is_raised_again_here():
    def bad():
        raise InvalidArgumentError("knots", -1, "a whole number >= 1")

    with pytest.raises(InvalidArgumentError, match="knots"):
        call_in_child(bad)


def test_an_exception_that_does_not_pickle_keeps_its_text():
    class Local(Exception):  # defined in a function: pickle cannot find it
        pass

    def bad():
        raise Local("cannot travel")

    with pytest.raises(RuntimeError, match="Local: cannot travel"):
        call_in_child(bad)


def test_what_a_returning_child_wrote_to_stderr_is_not_lost(capfd):
    outcome = call_in_child(lambda: os.write(2, b"a warning from C++\n"))
    assert outcome.value == len(b"a warning from C++\n")
    assert "a warning from C++" in capfd.readouterr().err


def test_a_call_from_a_worker_thread_comes_back_too():
    """A Dask worker runs its tasks in threads: the fork happens there."""
    import threading

    outcome = {}
    worker = threading.Thread(target=lambda: outcome.update(o=call_in_child(lambda: 6 * 7)))
    worker.start()
    worker.join()
    assert outcome["o"] == ChildOutcome(value=42)


def _spin_for(cpu_s: float) -> float:
    """Burn ``cpu_s`` of this process's CPU time [s]; returns the time burnt."""
    start = time.process_time()
    while time.process_time() - start < cpu_s:
        pass
    return time.process_time() - start


def test_cpu_seconds_counts_the_childs_work_that_process_time_misses():
    own, total = time.process_time(), cpu_seconds()
    outcome = call_in_child(lambda: _spin_for(0.3))
    own, total = time.process_time() - own, cpu_seconds() - total
    assert outcome.value >= 0.3  # the child burnt it, by its own clock
    # this process only waited (pickling a float); the child's 0.3 s is in cpu_seconds only
    # (os.times counts in clock ticks, 10 ms here)
    assert own < 0.1
    assert total >= 0.3 - 0.02 and total >= own + 0.25


def test_cpu_seconds_counts_this_process_too():
    before = cpu_seconds()
    burnt = _spin_for(0.2)
    assert cpu_seconds() - before >= burnt - 0.02
