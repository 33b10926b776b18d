"""Where the tasks run: in-process, a process pool or any Executor, results in task order."""

from __future__ import annotations

import os
import signal
from concurrent.futures import ThreadPoolExecutor

import pytest

from fsjf.analysis.executors import progress_bar, resolve_jobs, run_tasks
from fsjf.analysis.sampling import global_indices
from fsjf.errors import InvalidArgumentError
from fsjf.robot.robot_spec import RobotSpec

LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def _square(x: int) -> int:
    return x * x


def test_run_tasks_keeps_task_order_everywhere():
    tasks = list(range(12))
    want = [x * x for x in tasks]
    done = []
    assert run_tasks(tasks, _square, jobs=1, progress=done.append) == want
    assert done == tasks  # in-process: in order
    assert run_tasks(tasks, _square, jobs=2) == want
    with ThreadPoolExecutor(3) as pool:
        done = []
        assert run_tasks(tasks, _square, executor=pool, progress=done.append) == want
    assert sorted(done) == tasks


def test_resolve_jobs():
    assert resolve_jobs(None) == (os.cpu_count() or 1)
    assert resolve_jobs(3) == 3
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidArgumentError):
            resolve_jobs(bad)


def test_disabled_progress_bar_is_silent(capsys):
    with progress_bar(10, False, "x") as bar:
        bar.update(10)
    assert capsys.readouterr().err == ""


def test_dask_local_cluster_gives_the_serial_numbers():
    distributed = pytest.importorskip("distributed")
    kwargs = dict(samples=2048, sampler="sobol", seed=9, chunk_size=512)
    serial = global_indices(LIGHT, [1, 4], jobs=1, **kwargs)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_cluster = global_indices(LIGHT, [1, 4], executor=client.get_executor(), **kwargs)
    assert on_cluster.to_dict() == serial.to_dict()


def _square_or_fail(x: int) -> int:
    """x * x; raises on 3; its worker dies on 5 (SIGKILL)."""
    if x == 3:
        raise ValueError("three")
    if x == 5:
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def _report(task, exc) -> str:
    return f"{task}: {type(exc).__name__}"


def test_on_error_stands_in_for_a_raising_task_everywhere():
    tasks = [0, 1, 2, 3, 4]
    want = [0, 1, 4, "3: ValueError", 16]
    assert run_tasks(tasks, _square_or_fail, jobs=1, on_error=_report) == want
    assert run_tasks(tasks, _square_or_fail, jobs=2, on_error=_report) == want
    with ThreadPoolExecutor(2) as pool:
        assert run_tasks(tasks, _square_or_fail, executor=pool, on_error=_report) == want
    with pytest.raises(ValueError, match="three"):
        run_tasks(tasks, _square_or_fail, jobs=2)  # without on_error the error propagates


@pytest.mark.parametrize("jobs", [2, 3])
def test_a_dead_worker_fails_only_its_task(jobs):
    tasks = list(range(10))
    done = []
    got = run_tasks(tasks, _square_or_fail, jobs=jobs, on_error=_report, progress=done.append)
    assert got == [0, 1, 4, "3: ValueError", 16, "5: BrokenProcessPool", 36, 49, 64, 81]
    assert sorted(done) == tasks  # each task reported once


def test_a_lone_task_whose_process_dies_is_reported_with_on_error_and_jobs():
    """One task left (e.g. an atlas re-run over its cache) still runs in a worker."""
    assert run_tasks([5], _square_or_fail, jobs=2, on_error=_report) == ["5: BrokenProcessPool"]
    assert run_tasks([4], _square_or_fail, jobs=2, on_error=_report) == [16]
    assert run_tasks([], _square_or_fail, jobs=2, on_error=_report) == []
