"""Where the tasks of a global evaluation run: in-process, a local process pool, or any
:class:`concurrent.futures.Executor`.

By default every local core (a :class:`~concurrent.futures.ProcessPoolExecutor`);
``jobs=1`` runs in-process; any executor can be passed instead, e.g. a Dask cluster's
``Client.get_executor()``.  Results always come back in task order, whatever the order in
which the tasks complete, so that what is computed from them does not depend on where they
ran.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed

import numpy as np

from fsjf.errors import InvalidArgumentError


def resolve_jobs(jobs: int | None) -> int:
    """``jobs`` validated (an integer >= 1); ``None`` means every local core."""
    if jobs is None:
        return os.cpu_count() or 1
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise InvalidArgumentError("jobs", jobs, "an integer >= 1")
    return int(jobs)


def run_tasks(tasks: list, fn, *, executor: Executor | None = None, jobs: int | None = None, progress=None):
    """``[fn(t) for t in tasks]`` on ``executor`` (or a process pool of ``jobs``; in-process
    for one job or one task), results in task order.  ``progress(task)`` is called as each
    task completes."""
    jobs = resolve_jobs(jobs)
    if executor is None and (jobs == 1 or len(tasks) <= 1):
        out = []
        for task in tasks:
            out.append(fn(task))
            if progress is not None:
                progress(task)
        return out
    own = executor is None
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) if own else executor
    try:
        futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
        out = [None] * len(tasks)
        for future in as_completed(futures):
            i = futures[future]
            out[i] = future.result()
            if progress is not None:
                progress(tasks[i])
        return out
    finally:
        if own:
            pool.shutdown(wait=True, cancel_futures=True)


def progress_bar(total: int, enabled: bool, desc: str):
    """A tqdm bar on stderr counting states (a no-op one when disabled)."""
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="state", desc=desc, leave=False)


__all__ = ["progress_bar", "resolve_jobs", "run_tasks"]
