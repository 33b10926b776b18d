"""Where the tasks run: in-process, a process pool or any Executor, results in task order."""

from __future__ import annotations

import os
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
