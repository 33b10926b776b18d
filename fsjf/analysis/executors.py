"""Where the tasks of a global evaluation run: in-process, a local process pool, or any
:class:`concurrent.futures.Executor`.

By default every local core (a :class:`~concurrent.futures.ProcessPoolExecutor`);
``jobs=1`` runs in-process; any executor can be passed instead, e.g. a Dask cluster's
``Client.get_executor()``.  Results always come back in task order, whatever the order in
which the tasks complete, so that what is computed from them does not depend on where they
ran.

With ``on_error`` a task that raises, or whose worker process dies, gives
``on_error(task, exc)`` in its place and the other tasks go on (see :func:`run_tasks`).
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from fsjf.errors import InvalidArgumentError


def resolve_jobs(jobs: int | None) -> int:
    """``jobs`` validated (an integer >= 1); ``None`` means every local core."""
    if jobs is None:
        return os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise InvalidArgumentError("jobs", jobs, "an integer >= 1")
    return int(jobs)


def run_tasks(
    tasks: list,
    fn,
    *,
    executor: Executor | None = None,
    jobs: int | None = None,
    progress=None,
    on_error=None,
):
    """``[fn(t) for t in tasks]`` on ``executor`` (or a process pool of ``jobs``; in-process
    for one job or one task), results in task order.  ``progress(task)`` is called as each
    task completes.

    ``on_error(task, exc) -> result``, when given, stands in for a task that raised ``exc``
    (anywhere) or whose worker died; the others still run.  With ``on_error`` and
    ``jobs > 1`` even a single task runs in a worker process, so that its death is reported
    and not fatal (with ``jobs=1`` everything runs in-process, and a task that aborts the
    process takes it down).  A dead worker breaks a local
    pool: the tasks it had not finished are run again, the ones that were in flight
    (at most ``jobs + 1``, the pool's dispatch window) each alone in a pool of its own, so
    the one that kills its worker is found and reported (``BrokenProcessPool``), and the
    rest in a fresh pool.  Without ``on_error`` the first error propagates.
    """
    jobs = resolve_jobs(jobs)
    out = [None] * len(tasks)

    def done(i: int, value) -> None:
        out[i] = value
        if progress is not None:
            progress(tasks[i])

    # one task runs in-process too, unless on_error asks for isolation on several jobs: a
    # task can kill its process (measured: mim-solvers' CSQP aborted in tryStep with
    # "terminate called" on an atlas cell, and a re-run of that one cell took fsjf with it)
    lone = len(tasks) <= 1 and on_error is None
    if executor is None and (jobs == 1 or lone or not tasks):
        for i, task in enumerate(tasks):
            if on_error is None:
                done(i, fn(task))
                continue
            try:
                value = fn(task)
            except Exception as exc:  # noqa: BLE001 - on_error reports it in the task's place
                value = on_error(task, exc)
            done(i, value)
        return out
    if executor is not None:
        for i in _collect(executor, tasks, range(len(tasks)), fn, on_error, done):
            done(i, on_error(tasks[i], BrokenProcessPool("the executor's worker process died")))
        return out
    pending = list(range(len(tasks)))
    while pending:
        lost = _in_pool(min(jobs, len(pending)), tasks, pending, fn, on_error, done)
        if on_error is None or not lost:
            break
        suspects, pending = lost[: jobs + 1], lost[jobs + 1 :]
        for i in suspects:  # alone: a death here is the task's own
            if _in_pool(1, tasks, [i], fn, on_error, done):
                done(i, on_error(tasks[i], BrokenProcessPool("the worker process running this task died")))
    return out


def _collect(pool: Executor, tasks: list, indices, fn, on_error, done) -> list[int]:
    """Run ``tasks[i]`` for ``i`` in ``indices`` on ``pool``; the indices lost to a broken pool."""
    futures = {pool.submit(fn, tasks[i]): i for i in indices}
    lost = []
    for future in as_completed(futures):
        i = futures[future]
        if on_error is None:
            done(i, future.result())
            continue
        try:
            value = future.result()
        except BrokenProcessPool:
            lost.append(i)
            continue
        except Exception as exc:  # noqa: BLE001 - on_error reports it in the task's place
            value = on_error(tasks[i], exc)
        done(i, value)
    return sorted(lost)


def _in_pool(workers: int, tasks: list, indices, fn, on_error, done) -> list[int]:
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        return _collect(pool, tasks, indices, fn, on_error, done)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def progress_bar(total: int, enabled: bool, desc: str):
    """A tqdm bar on stderr counting states (a no-op one when disabled)."""
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="state", desc=desc, leave=False)


__all__ = ["progress_bar", "resolve_jobs", "run_tasks"]
