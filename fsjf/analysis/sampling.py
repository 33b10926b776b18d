"""Global coupling indices (eq 79): state-space averages by sampling, on any executor.

Eq 79 defines a global index as the mean of the local index over the state space.  This
module plans and runs that evaluation; its parts live in their own modules:

- the sampled box and the seeded samplers: :mod:`fsjf.analysis.domain`;
- the robot as picklable data, rebuilt once per worker thread: :mod:`fsjf.robot.robot_spec`;
- where the tasks run (in-process, a process pool, any executor): :mod:`fsjf.analysis.executors`;
- the statistics and the Table 3 report, with the standard errors: :mod:`fsjf.analysis.global_report`.

Their public names are importable from here too.

A :class:`GlobalRequest` (validated before any work starts) is cut into chunks of
``chunk_size`` states.  The point with index i of replicate r is a function of
(sampler, seed, r, i) only: every chunk regenerates its own points.  So the samples, and the
counts, maxima, minima and their states, are bit-for-bit independent of the executor, the
number of workers and the chunk size; the means and standard errors depend on the chunk size
only through floating-point rounding of the merge (chunks are merged in a fixed order).

Exact form: where no exact first-order relation exists (a passive joint that does not
conserve its generalized momentum), the first-order indices ``w_eA``, ``w_pA``, ``w_bA``
are undefined.  Such states are left out of those indices' statistics (never replaced by
the paper's value); ``count`` says how many states had the index, and every statistic is
``None`` when none did.

Parallelism: by default every local core; ``jobs=1`` runs in-process; any
:class:`concurrent.futures.Executor` can be passed, e.g. a Dask cluster's
``Client.get_executor()``.  Workers rebuild the robot from a picklable :class:`RobotSpec`
(never pickled Pinocchio objects) and keep one robot, with its one ``pin.Data``, per thread.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fsjf.analysis.domain import (
    DEFAULT_BASE_ATTITUDE_BOUND_DEG,
    DEFAULT_BASE_POSITION_BOUND_M,
    DEFAULT_JOINT_RANGE_DEG,
    SAMPLERS,
    SamplingDomain,
    check_int,
    check_sampler,
    quaternion_from_rpy,
    unit_samples,
)
from fsjf.analysis.executors import progress_bar, resolve_jobs, run_tasks
from fsjf.analysis.global_report import GlobalReport, IndexSummary, Moments
from fsjf.coupling.batch import batch_indices
from fsjf.coupling.forms import FORMS, check_form
from fsjf.coupling.indices import FIRST_ORDER, INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.resolve import as_robot_spec
from fsjf.robot.robot_spec import RobotSpec, cached_robot
from fsjf.robot.summary import fsjf_version, robot_identity
from fsjf.validation import joint_numbers_arg

#: States per task sent to a worker.
DEFAULT_CHUNK_SIZE = 4096


@dataclass(frozen=True)
class GlobalRequest:
    """One global evaluation (the arguments of :func:`global_indices` but the executor).

    Build it with :meth:`create`, which validates everything before any work starts.
    """

    spec: RobotSpec
    passive: tuple[int, ...]
    active: tuple[int, ...]
    domain: SamplingDomain
    samples: int
    sampler: str
    seed: int
    replicates: int
    forms: tuple[str, ...]
    chunk_size: int
    single_q: tuple[float, ...] | None = None

    @classmethod
    def create(
        cls,
        spec: RobotSpec | Robot | str | Path | None,
        passive: int | Sequence[int],
        active: Sequence[int] | None = None,
        *,
        samples: int,
        domain: SamplingDomain | None = None,
        sampler: str = "sobol",
        seed: int = 0,
        replicates: int = 1,
        forms: Sequence[str] = FORMS,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        single_q=None,
    ) -> GlobalRequest:
        """Validated request.

        Args:
            spec: the robot (locked joints included): a :class:`RobotSpec`, a
                :class:`~fsjf.robot.model.Robot` (rebuilt from its recipe in the workers), a
                robot name or a URDF path (:func:`fsjf.robot.resolve.as_robot_spec`).
            passive, active: joint numbers, an int or a list (``active=None``: every healthy
                joint); at least one passive joint.
            samples: number of states (>= 1).
            domain: the sampled box (default :meth:`SamplingDomain.for_robot`: each joint's
                position limits, Section 5.2.1's base bounds).
            sampler: ``"random"`` or ``"sobol"``; ``seed`` (>= 0) makes it reproducible.
            replicates: independent streams for the standard error (1 <= R <= samples;
                :mod:`fsjf.analysis.global_report`).
            forms: ``"exact"`` and/or ``"paper"``.
            chunk_size: states per task (>= 1).
            single_q: (nq,) Pinocchio q for the ``single`` column, or ``None``.

        Raises:
            InvalidArgumentError: naming the bad argument.
        """
        spec = as_robot_spec(spec)
        passive = joint_numbers_arg("passive", passive)
        active = joint_numbers_arg("active", active)
        samples = check_int("samples", samples, 1)
        seed = check_int("seed", seed, 0)
        replicates = check_int("replicates", replicates, 1)
        if replicates > samples:
            raise InvalidArgumentError("replicates", replicates, f"at most the number of samples ({samples})")
        chunk_size = check_int("chunk_size", chunk_size, 1)
        check_sampler(sampler)
        forms = tuple(check_form(f) for f in dict.fromkeys(forms))
        if not forms:
            raise InvalidArgumentError("forms", forms, "at least one of 'exact', 'paper'")
        robot = cached_robot(spec)
        partition = Partition.for_robot(robot, passive, active)
        if not partition.passive:
            raise InvalidArgumentError("passive", [], "at least one passive (free-swinging) joint")
        if domain is None:
            domain = SamplingDomain.for_robot(robot)
        if domain.n_joints != robot.n_joints:
            raise InvalidArgumentError("domain", domain.n_joints, f"ranges for {robot.n_joints} joints")
        if single_q is not None:
            from fsjf.robot.state import check_state

            single_q = tuple(float(x) for x in check_state(robot, single_q)[0])
        return cls(
            spec,
            partition.passive,
            partition.active,
            domain,
            samples,
            sampler,
            seed,
            replicates,
            forms,
            chunk_size,
            single_q,
        )

    def tasks(self) -> list[_Task]:
        """The chunks (replicate r gets ``samples // R`` points, the first ``samples % R``
        replicates one more)."""
        out = []
        for r in range(self.replicates):
            size = self.samples // self.replicates + (1 if r < self.samples % self.replicates else 0)
            for start in range(0, size, self.chunk_size):
                out.append(_Task(self, r, start, min(self.chunk_size, size - start)))
        return out


@dataclass(frozen=True)
class _Task:
    """Points ``start .. start + count - 1`` of stream ``replicate`` of ``request``."""

    request: GlobalRequest
    replicate: int
    start: int
    count: int


def _run_task(task: _Task) -> dict:
    """Worker: regenerate the chunk's points, evaluate, reduce.  Returns plain data,
    ``{form: {name: Moments}}``."""
    req = task.request
    robot = cached_robot(req.spec)
    partition = Partition.for_robot(robot, req.passive, req.active)
    d = req.domain.dimension(robot.joint_numbers)
    unit = unit_samples(req.sampler, d, req.seed, task.start, task.count, task.replicate)
    qs = req.domain.configurations(unit, robot.joint_numbers)
    result = batch_indices(robot, partition, qs, req.forms)
    return {f: {name: Moments.of(result.values[f][name], qs) for name in INDEX_NAMES} for f in req.forms}


def evaluate_requests(
    requests: Sequence[GlobalRequest],
    *,
    executor: Executor | None = None,
    jobs: int | None = None,
    progress: bool = False,
    desc: str = "fsjf",
) -> list[GlobalReport]:
    """Run several global evaluations as one pool of tasks (one progress bar); reports in
    request order.  ``executor``/``jobs`` as in :func:`global_indices`."""
    if executor is None:
        resolve_jobs(jobs)
    if any(req.sampler == "sobol" for req in requests):
        import scipy.stats.qmc  # noqa: F401  (imported once here, inherited by forked workers)
    plans = [(req, req.tasks()) for req in requests]
    tasks = [t for _, ts in plans for t in ts]
    with progress_bar(sum(t.count for t in tasks), progress, desc) as bar:
        partials = run_tasks(
            tasks, _run_task, executor=executor, jobs=jobs, progress=lambda t: bar.update(t.count)
        )
    reports = []
    offset = 0
    for req, ts in plans:
        reports.append(_report(req, ts, partials[offset : offset + len(ts)]))
        offset += len(ts)
    return reports


def global_indices(
    robot: RobotSpec | Robot | str | Path | None,
    passive: int | Sequence[int],
    active: Sequence[int] | None = None,
    *,
    executor: Executor | None = None,
    jobs: int | None = None,
    progress: bool = False,
    **sampling,
) -> GlobalReport:
    """Global coupling indices (eq 79): every local index, both forms, averaged over sampled states.

    Args:
        robot: a :class:`~fsjf.robot.model.Robot`, a robot name (``"ur5"``), a URDF path or
            a :class:`RobotSpec` (locked joints included).
        passive: the free-swinging joints (1-based): an int or a list; at least one.
        active: the active joints (default: every other healthy joint).
        executor: any :class:`concurrent.futures.Executor` (e.g. Dask's
            ``Client.get_executor()``); overrides ``jobs``.
        jobs: local worker processes (default every core; 1 runs in-process).
        progress: show a tqdm bar on stderr.
        **sampling: the other keyword arguments of :meth:`GlobalRequest.create`:
            ``samples`` (required, number of states), ``domain`` (the sampled box: joint
            ranges [deg], base position [m] and attitude [deg] bounds), ``sampler``
            (``"sobol"`` | ``"random"``), ``seed``, ``replicates``, ``forms``,
            ``chunk_size``, ``single_q`` ((nq,) Pinocchio q of the ``single`` column).

    Returns:
        :class:`GlobalReport`: per form and index the global value (mean), its standard
        error, maximum and minimum (with their states) and the count; ``to_dict()`` also
        carries the robot's identity and the fsjf version.

    Raises:
        InvalidArgumentError, JointNumberError, PartitionError: naming the bad argument,
        before any work starts.

    Example::

        report = global_indices("ur5", passive=[2], samples=256, jobs=2)
        report.value("exact", "w_pA")
    """
    request = GlobalRequest.create(robot, passive, active, **sampling)
    return evaluate_requests([request], executor=executor, jobs=jobs, progress=progress, desc="fsjf global")[
        0
    ]


def _report(req: GlobalRequest, tasks: list[_Task], partials: list[dict]) -> GlobalReport:
    """Merge the chunks' statistics (in task order) into the report of ``req``."""
    robot = cached_robot(req.spec)
    partition = Partition.for_robot(robot, req.passive, req.active)
    single = None
    if req.single_q is not None:
        single = batch_indices(robot, partition, np.asarray(req.single_q)[None, :], req.forms)
    indices: dict = {}
    for f in req.forms:
        single_values = {} if single is None else single.at(0, f)
        indices[f] = {}
        for name in INDEX_NAMES:
            total = Moments()
            per_replicate = [Moments() for _ in range(req.replicates)]
            for task, part in zip(tasks, partials, strict=True):
                total.merge(part[f][name])
                per_replicate[task.replicate].merge(part[f][name])
            indices[f][name] = IndexSummary.of(robot, total, per_replicate, single_values.get(name))
    notes = []
    if "exact" in req.forms:
        count = indices["exact"][FIRST_ORDER[0]].count
        if count < req.samples:
            notes.append(
                f"exact form: the exact first-order relation exists at {count} of {req.samples} "
                "states (elsewhere a passive joint does not conserve its generalized momentum); "
                "w_eA, w_pA, w_bA are over those states only"
            )
    return GlobalReport(
        samples=req.samples,
        sampler=req.sampler,
        seed=req.seed,
        replicates=req.replicates,
        passive=partition.passive,
        active=partition.active,
        locked=partition.locked,
        forms=req.forms,
        indices=indices,
        stderr_method="iid" if req.replicates == 1 else "replicates",
        domain=req.domain,
        base_mass_kg=robot.base_mass_kg,
        notes=tuple(notes),
        robot=robot_identity(robot),
        fsjf_version=fsjf_version(),
    )


__all__ = [
    "DEFAULT_BASE_ATTITUDE_BOUND_DEG",
    "DEFAULT_BASE_POSITION_BOUND_M",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_JOINT_RANGE_DEG",
    "SAMPLERS",
    "GlobalReport",
    "IndexSummary",
    "RobotSpec",
    "SamplingDomain",
    "cached_robot",
    "check_sampler",
    "GlobalRequest",
    "evaluate_requests",
    "global_indices",
    "progress_bar",
    "quaternion_from_rpy",
    "resolve_jobs",
    "run_tasks",
    "unit_samples",
]
