"""Global coupling indices (eq 79): state-space averages by sampling, on any executor.

Eq 79 defines a global index as the mean of the local index over the state space.  The
domain (:class:`SamplingDomain`) is a box: joint ranges (default [-180, 180] deg each),
base position bounds (default +-1 m per axis) and base attitude bounds (roll, pitch, yaw,
default +-20 deg), as in Section 5.2.1.  The indices do not depend on the base pose, but it
is sampled anyway, so that the reported states are states of the whole system.

Samplers (both seeded): ``"random"`` (uniform, PCG64) and ``"sobol"`` (scrambled Sobol',
:class:`scipy.stats.qmc.Sobol`, LMS + digital shift; use a power of 2 samples for its
balance properties).  The point with index i of replicate r is a function of
(sampler, seed, r, i) only: every chunk regenerates its own points (``PCG64.advance``,
``Sobol.fast_forward``).  So the samples, and the counts, maxima, minima and their states,
are bit-for-bit independent of the executor, the number of workers and the chunk size; the
means and standard errors depend on the chunk size only through floating-point rounding
of the merge (chunks are merged in a fixed order).

Report per index, in Table 3's layout (:class:`IndexSummary`): the value at a given state
(``single``), the maximum and minimum over the samples with the states where they occur,
the global value (the mean) and its standard error:

- one replicate: ``std / sqrt(n)``, the i.i.d. formula.  For Sobol' points this is an
  upper estimate (their error falls faster than ``1/sqrt(n)``);
- ``replicates = R >= 2``: the samples are split into R independent streams (independent
  scrambles for Sobol') and the standard error is the spread of their R means,
  ``std(means) / sqrt(R)``: an honest estimate for both samplers.

Exact form: where no exact first-order relation exists (a passive joint that does not
conserve its generalized momentum), the first-order indices ``w_eA``, ``w_pA``, ``w_bA``
are undefined.  Such states are left out of those indices' statistics (never replaced by
the paper's value); ``count`` says how many states had the index, and every statistic is
``None`` when none did.

Parallelism: by default every local core (a :class:`~concurrent.futures.ProcessPoolExecutor`);
``jobs=1`` runs in-process; any :class:`concurrent.futures.Executor` can be passed, e.g. a
Dask cluster's ``Client.get_executor()``.  Workers rebuild the robot from a picklable
:class:`RobotSpec` (never pickled Pinocchio objects) and keep one robot, with its one
``pin.Data``, per thread.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import warnings
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.batch import batch_indices
from fsjf.dynamics import FORMS, check_form
from fsjf.errors import InvalidArgumentError
from fsjf.indices import FIRST_ORDER, INDEX_NAMES
from fsjf.model import Robot, load_robot
from fsjf.partition import Partition
from fsjf.state import base_rotation

SAMPLERS = ("random", "sobol")
#: Section 5.2.1's domain: joint range [deg], base position bound [m], attitude bound [deg].
DEFAULT_JOINT_RANGE_DEG = (-180.0, 180.0)
DEFAULT_BASE_POSITION_BOUND_M = (-1.0, 1.0)
DEFAULT_BASE_ATTITUDE_BOUND_DEG = (-20.0, 20.0)
#: States per task sent to a worker.
DEFAULT_CHUNK_SIZE = 4096


# -- inputs -----------------------------------------------------------------------------
def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InvalidArgumentError(name, value, f"an integer >= {minimum}")
    return int(value)


def _bounds(name: str, value, rows: int) -> tuple[tuple[float, float], ...]:
    """``rows`` (min, max) pairs from one pair (repeated) or ``rows`` pairs; min <= max."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (2,):
        arr = np.tile(arr, (rows, 1))
    if arr.shape != (rows, 2):
        raise InvalidArgumentError(name, value, f"a (min, max) pair or {rows} of them")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(name, value, "finite bounds")
    bad = np.flatnonzero(arr[:, 0] > arr[:, 1])
    if bad.size:
        raise InvalidArgumentError(
            name, value, f"min <= max in every (min, max) pair (row {int(bad[0]) + 1} has min > max)"
        )
    return tuple((float(lo), float(hi)) for lo, hi in arr)


@dataclass(frozen=True)
class SamplingDomain:
    """The box of states sampled (Section 5.2.1).  Build it with :meth:`create`.

    Attributes:
        joint_ranges_rad: (min, max) [rad] for every arm joint 1..n (locked joints' ranges
            are ignored: they stay at their locked angle).
        base_position_bounds_m: (min, max) [m] of r_0 along x, y, z (inertial frame).
        base_attitude_bounds_rad: (min, max) [rad] of roll, pitch, yaw (``pin.rpy``).
    """

    joint_ranges_rad: tuple[tuple[float, float], ...]
    base_position_bounds_m: tuple[tuple[float, float], ...]
    base_attitude_bounds_rad: tuple[tuple[float, float], ...]

    @classmethod
    def create(
        cls,
        n_joints: int,
        joint_range_rad=None,
        base_position_bounds_m=None,
        base_attitude_bounds_rad=None,
    ) -> SamplingDomain:
        """Validated domain.  Each bound is one (min, max) pair for all rows or one per row
        (n joints; 3 axes); defaults are Section 5.2.1's.  min > max raises
        :class:`InvalidArgumentError`."""
        n_joints = _check_int("n_joints", n_joints, 1)
        if joint_range_rad is None:
            joint_range_rad = np.radians(DEFAULT_JOINT_RANGE_DEG)
        if base_position_bounds_m is None:
            base_position_bounds_m = DEFAULT_BASE_POSITION_BOUND_M
        if base_attitude_bounds_rad is None:
            base_attitude_bounds_rad = np.radians(DEFAULT_BASE_ATTITUDE_BOUND_DEG)
        return cls(
            _bounds("joint_range_rad", joint_range_rad, n_joints),
            _bounds("base_position_bounds_m", base_position_bounds_m, 3),
            _bounds("base_attitude_bounds_rad", base_attitude_bounds_rad, 3),
        )

    @property
    def n_joints(self) -> int:
        return len(self.joint_ranges_rad)

    def dimension(self, joint_numbers: Sequence[int]) -> int:
        """Dimension of the unit cube sampled for a model with ``joint_numbers``."""
        return len(joint_numbers) + 6

    def configurations(self, unit: np.ndarray, joint_numbers: Sequence[int]) -> np.ndarray:
        """(N, 7 + n_model) Pinocchio ``q`` from points ``unit`` (N, n_model + 6) of [0, 1)^d.

        Columns of ``unit``: the model's joints (in ``joint_numbers`` order), then x, y, z,
        then roll, pitch, yaw: joints first, so that the best Sobol' coordinates go to the
        variables the indices depend on.
        """
        unit = np.asarray(unit, dtype=float)
        nj = len(joint_numbers)
        if unit.ndim != 2 or unit.shape[1] != nj + 6:
            raise InvalidArgumentError("unit", f"<array of shape {unit.shape}>", f"shape (N, {nj + 6})")
        joint = np.array([self.joint_ranges_rad[k - 1] for k in joint_numbers]).reshape(nj, 2)
        box = np.vstack([joint, self.base_position_bounds_m, self.base_attitude_bounds_rad])
        x = box[:, 0] + unit * (box[:, 1] - box[:, 0])
        out = np.empty((unit.shape[0], 7 + nj))
        out[:, :3] = x[:, nj : nj + 3]
        out[:, 3:7] = quaternion_from_rpy(x[:, nj + 3 :])
        out[:, 7:] = x[:, :nj]
        return out


def quaternion_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions (x, y, z, w) of ``R = Rz(yaw) Ry(pitch) Rx(roll)``; rpy (N, 3) [rad]."""
    half = 0.5 * np.asarray(rpy, dtype=float)
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def _seed_sequence(seed: int, replicate: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(replicate,))


def unit_samples(sampler: str, dimension: int, seed: int, start: int, count: int, replicate: int = 0):
    """(count, dimension) points ``start .. start + count - 1`` of stream ``replicate``, in [0, 1).

    Point i of a stream does not depend on how the stream is cut into calls.
    """
    check_sampler(sampler)
    if sampler == "random":
        bits = np.random.PCG64(_seed_sequence(seed, replicate))
        bits.advance(start * dimension)  # one 64-bit draw per double
        return np.random.Generator(bits).random((count, dimension))
    from scipy.stats import qmc

    engine = qmc.Sobol(dimension, scramble=True, rng=np.random.default_rng(_seed_sequence(seed, replicate)))
    if start:
        engine.fast_forward(start)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*balance properties of Sobol.*")
        return engine.random(count)


def check_sampler(sampler: str) -> str:
    if sampler not in SAMPLERS:
        raise InvalidArgumentError("sampler", sampler, " or ".join(SAMPLERS))
    return sampler


# -- the robot, rebuilt where it runs ----------------------------------------------------
@dataclass(frozen=True)
class RobotSpec:
    """Everything :func:`fsjf.model.load_robot` needs, picklable (no Pinocchio objects).

    Attributes:
        urdf: robot name or URDF path, as :func:`fsjf.model.load_robot` (``None``: SSRMS).
        base_mass_kg: m_0 override [kg] or ``None``.
        base_inertia_kg_m2: I_0 override, 9 values row-major [kg m^2], or ``None``.
        locked: ((joint number, angle [rad]), ...) joints locked out of the model.
        ee_frame: end-effector frame name (``None``: the robot's default).
    """

    urdf: str | None = None
    base_mass_kg: float | None = None
    base_inertia_kg_m2: tuple[float, ...] | None = None
    locked: tuple[tuple[int, float], ...] = ()
    ee_frame: str | None = None

    @classmethod
    def create(cls, urdf=None, base_mass_kg=None, base_inertia_kg_m2=None, locked=None, ee_frame=None):
        """Normalized spec: the inertia as a 3x3 (a 3-vector is its diagonal), locked sorted."""
        inertia = None
        if base_inertia_kg_m2 is not None:
            arr = np.asarray(base_inertia_kg_m2, dtype=float)
            arr = np.diag(arr) if arr.shape == (3,) else arr
            inertia = tuple(float(x) for x in np.ravel(arr))
        return cls(
            None if urdf is None else str(urdf),
            None if base_mass_kg is None else float(base_mass_kg),
            inertia,
            tuple(sorted((int(k), float(v)) for k, v in dict(locked or {}).items())),
            ee_frame,
        )

    def with_base(self, mass_kg: float, inertia_kg_m2) -> RobotSpec:
        """The same robot with another base (eq 81 uses ``m_c`` and ``m_c E``)."""
        return RobotSpec.create(self.urdf, mass_kg, inertia_kg_m2, dict(self.locked), self.ee_frame)

    def with_locked(self, locked: dict[int, float]) -> RobotSpec:
        inertia = None if self.base_inertia_kg_m2 is None else np.reshape(self.base_inertia_kg_m2, (3, 3))
        return RobotSpec.create(self.urdf, self.base_mass_kg, inertia, locked, self.ee_frame)

    def load(self) -> Robot:
        """A fresh :class:`~fsjf.model.Robot` (validates the overrides)."""
        inertia = None if self.base_inertia_kg_m2 is None else np.reshape(self.base_inertia_kg_m2, (3, 3))
        return load_robot(
            self.urdf,
            base_mass_kg=self.base_mass_kg,
            base_inertia_kg_m2=inertia,
            locked=dict(self.locked),
            ee_frame=self.ee_frame,
        )


_THREAD = threading.local()


def cached_robot(spec: RobotSpec) -> Robot:
    """The robot of ``spec`` for the calling thread: built once per (thread, spec), so each
    worker reuses one ``pin.Data``.  At most 16 robots are kept per thread."""
    cache = getattr(_THREAD, "robots", None)
    if cache is None:
        cache = _THREAD.robots = {}
    robot = cache.get(spec)
    if robot is None:
        if len(cache) >= 16:
            cache.pop(next(iter(cache)))
        robot = cache[spec] = spec.load()
    return robot


# -- statistics ---------------------------------------------------------------------------
@dataclass
class _Moments:
    """Running statistics of one index (Chan et al.'s parallel merge)."""

    count: int = 0
    mean: float = 0.0
    m2: float = 0.0
    max: float = -math.inf
    max_q: np.ndarray | None = None
    min: float = math.inf
    min_q: np.ndarray | None = None

    @classmethod
    def of(cls, values: np.ndarray, qs: np.ndarray) -> _Moments:
        keep = ~np.isnan(values)
        if not np.any(keep):
            return cls()
        v = values[keep]
        q = qs[keep]
        mean = float(np.mean(v))
        i_max, i_min = int(np.argmax(v)), int(np.argmin(v))
        return cls(
            int(v.size),
            mean,
            float(np.sum((v - mean) ** 2)),
            float(v[i_max]),
            q[i_max].copy(),
            float(v[i_min]),
            q[i_min].copy(),
        )

    def merge(self, other: _Moments) -> None:
        if other.count == 0:
            return
        if self.count == 0:
            self.__dict__.update(other.__dict__)
            return
        n = self.count + other.count
        delta = other.mean - self.mean
        self.mean += delta * other.count / n
        self.m2 += other.m2 + delta * delta * self.count * other.count / n
        self.count = n
        if other.max > self.max:  # ties keep the earlier state
            self.max, self.max_q = other.max, other.max_q
        if other.min < self.min:
            self.min, self.min_q = other.min, other.min_q


@dataclass(frozen=True)
class _Task:
    spec: RobotSpec
    passive: tuple[int, ...]
    active: tuple[int, ...]
    domain: SamplingDomain
    sampler: str
    seed: int
    replicate: int
    start: int
    count: int
    forms: tuple[str, ...]


def _run_task(task: _Task) -> dict:
    """Worker: regenerate the chunk's points, evaluate, reduce.  Returns plain data."""
    robot = cached_robot(task.spec)
    partition = Partition.for_robot(robot, task.passive, task.active)
    d = task.domain.dimension(robot.joint_numbers)
    unit = unit_samples(task.sampler, d, task.seed, task.start, task.count, task.replicate)
    qs = task.domain.configurations(unit, robot.joint_numbers)
    result = batch_indices(robot, partition, qs, task.forms)
    return {f: {name: _Moments.of(result.values[f][name], qs) for name in INDEX_NAMES} for f in task.forms}


# -- the report ---------------------------------------------------------------------------
@dataclass(frozen=True)
class IndexSummary:
    """One row of Table 3 for one index in one form.

    Attributes:
        single: the value at the given state (``None`` when no state was given or the
            index does not exist there).
        max, min: extreme values over the samples; ``max_state``/``min_state`` say where
            (``{"q": [...] Pinocchio q, "joint_angles_deg", "base_position_m",
            "base_rpy_deg"}``).
        mean: the global value (eq 79's average).
        stderr: its standard error (see the module docstring), ``None`` if not estimable.
        count: the number of sampled states where the index exists.
    """

    single: float | None
    max: float | None
    min: float | None
    mean: float | None
    stderr: float | None
    count: int
    max_state: dict | None = None
    min_state: dict | None = None

    def to_dict(self) -> dict:
        return {
            "single": self.single,
            "max": self.max,
            "min": self.min,
            "global": self.mean,
            "stderr": self.stderr,
            "count": self.count,
            "max_state": self.max_state,
            "min_state": self.min_state,
        }


@dataclass(frozen=True)
class GlobalReport:
    """Global indices of one robot and partition (see the module docstring).

    Attributes:
        samples: number of sampled states; ``replicates`` streams of them.
        sampler, seed: how they were drawn.
        passive, active, locked: the joint sets (1-based).
        forms: the forms evaluated.
        indices: ``{form: {name: IndexSummary}}``.
        stderr_method: ``"iid"`` (one replicate) or ``"replicates"``.
        domain: the sampled box.
        base_mass_kg: m_0 of the robot [kg].
        notes: remarks for the reader (e.g. at how many states the exact first order exists).
    """

    samples: int
    sampler: str
    seed: int
    replicates: int
    passive: tuple[int, ...]
    active: tuple[int, ...]
    locked: tuple[int, ...]
    forms: tuple[str, ...]
    indices: dict
    stderr_method: str
    domain: SamplingDomain
    base_mass_kg: float
    notes: tuple[str, ...] = field(default=())

    def value(self, form: str, name: str) -> float | None:
        """The global value (mean) of index ``name`` in ``form``."""
        return self.indices[form][name].mean

    def to_dict(self) -> dict:
        """JSON-ready: ``{"samples": N, "indices": {form: {name: {...}}}, ...}``."""
        return {
            "samples": self.samples,
            "sampler": self.sampler,
            "seed": self.seed,
            "replicates": self.replicates,
            "stderr_method": self.stderr_method,
            "passive": list(self.passive),
            "active": list(self.active),
            "locked": list(self.locked),
            "base_mass_kg": self.base_mass_kg,
            "domain": {
                "joint_ranges_deg": np.degrees(self.domain.joint_ranges_rad).tolist(),
                "base_position_bounds_m": [list(b) for b in self.domain.base_position_bounds_m],
                "base_attitude_bounds_deg": np.degrees(self.domain.base_attitude_bounds_rad).tolist(),
            },
            "indices": {f: {n: s.to_dict() for n, s in self.indices[f].items()} for f in self.forms},
            "notes": list(self.notes),
        }

    def format_table(self) -> str:
        """Table 3's layout, one block per form."""
        lines = [
            f"global coupling indices (eq 79): {self.samples} states, sampler {self.sampler}, "
            f"seed {self.seed}, replicates {self.replicates} (stderr: {self.stderr_method})",
            f"passive {list(self.passive)}, active {list(self.active)}, locked {list(self.locked)}, "
            f"m_0 = {self.base_mass_kg:g} kg",
        ]
        for f in self.forms:
            lines.append("")
            lines.append(f"[{f} form]")
            lines.append(
                f"{'index':<9} {'single':>11} {'maximum':>11} {'minimum':>11} {'global':>11} "
                f"{'stderr':>10} {'states':>8}"
            )
            for name in INDEX_NAMES:
                s = self.indices[f][name]
                cells = " ".join(_fmt(x, 11) for x in (s.single, s.max, s.min, s.mean))
                lines.append(f"{name:<9} {cells} {_fmt(s.stderr, 10)} {s.count:>8}")
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)


def _fmt(value: float | None, width: int) -> str:
    if value is None:
        return f"{'-':>{width}}"
    return f"{value:>{width}.4e}"


def _state(robot: Robot, q: np.ndarray | None) -> dict | None:
    if q is None:
        return None
    rpy = pin.rpy.matrixToRpy(base_rotation(q))
    return {
        "q": [float(x) for x in q],
        "joint_numbers": list(robot.joint_numbers),
        "joint_angles_deg": np.degrees(q[7:]).tolist(),
        "base_position_m": [float(x) for x in q[:3]],
        "base_rpy_deg": np.degrees(rpy).tolist(),
    }


# -- running ------------------------------------------------------------------------------
def resolve_jobs(jobs: int | None) -> int:
    """``jobs`` validated (>= 1); ``None`` means every local core."""
    if jobs is None:
        return os.cpu_count() or 1
    return _check_int("jobs", jobs, 1)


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
    """A tqdm bar on stderr (a no-op one when disabled)."""
    from tqdm import tqdm

    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="state", desc=desc, leave=False)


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
        spec: RobotSpec,
        passive: Sequence[int],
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
        samples = _check_int("samples", samples, 1)
        seed = _check_int("seed", seed, 0)
        replicates = _check_int("replicates", replicates, 1)
        if replicates > samples:
            raise InvalidArgumentError("replicates", replicates, f"at most the number of samples ({samples})")
        chunk_size = _check_int("chunk_size", chunk_size, 1)
        check_sampler(sampler)
        forms = tuple(check_form(f) for f in dict.fromkeys(forms))
        if not forms:
            raise InvalidArgumentError("forms", forms, "at least one of 'exact', 'paper'")
        robot = cached_robot(spec)
        partition = Partition.for_robot(robot, passive, active)
        if not partition.passive:
            raise InvalidArgumentError("passive", [], "at least one passive (free-swinging) joint")
        if domain is None:
            domain = SamplingDomain.create(robot.n_joints)
        if domain.n_joints != robot.n_joints:
            raise InvalidArgumentError("domain", domain.n_joints, f"ranges for {robot.n_joints} joints")
        if single_q is not None:
            from fsjf.dynamics import check_state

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
                count = min(self.chunk_size, size - start)
                out.append(
                    _Task(
                        self.spec,
                        self.passive,
                        self.active,
                        self.domain,
                        self.sampler,
                        self.seed,
                        r,
                        start,
                        count,
                        self.forms,
                    )
                )
        return out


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
    spec: RobotSpec,
    passive: Sequence[int],
    active: Sequence[int] | None = None,
    *,
    samples: int,
    domain: SamplingDomain | None = None,
    sampler: str = "sobol",
    seed: int = 0,
    replicates: int = 1,
    forms: Sequence[str] = FORMS,
    executor: Executor | None = None,
    jobs: int | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    single_q=None,
    progress: bool = False,
) -> GlobalReport:
    """Eq 79 by sampling: every local index, both forms, over ``samples`` states.

    Args:
        spec: the robot (locked joints included) as a :class:`RobotSpec`.
        passive, active: joint numbers (``active=None``: every healthy joint).
        samples: number of states (>= 1).
        domain: the sampled box (default Section 5.2.1's, :meth:`SamplingDomain.create`).
        sampler: ``"random"`` or ``"sobol"``; ``seed`` (>= 0) makes it reproducible.
        replicates: independent streams for the standard error (module docstring).
        forms: ``"exact"`` and/or ``"paper"``.
        executor: any :class:`concurrent.futures.Executor` (e.g. Dask's
            ``Client.get_executor()``); overrides ``jobs``.
        jobs: local worker processes (default every core; 1 runs in-process).
        chunk_size: states per task.
        single_q: (nq,) Pinocchio q for the ``single`` column, or ``None``.
        progress: show a tqdm bar on stderr.

    Returns:
        :class:`GlobalReport`.
    """
    request = GlobalRequest.create(
        spec,
        passive,
        active,
        samples=samples,
        domain=domain,
        sampler=sampler,
        seed=seed,
        replicates=replicates,
        forms=forms,
        chunk_size=chunk_size,
        single_q=single_q,
    )
    return evaluate_requests([request], executor=executor, jobs=jobs, progress=progress, desc="fsjf global")[
        0
    ]


def _report(req: GlobalRequest, tasks: list[_Task], partials: list[dict]) -> GlobalReport:
    robot = cached_robot(req.spec)
    partition = Partition.for_robot(robot, req.passive, req.active)
    single = None
    if req.single_q is not None:
        single = batch_indices(robot, partition, np.asarray(req.single_q)[None, :], req.forms)
    indices: dict = {}
    for f in req.forms:
        indices[f] = {}
        for name in INDEX_NAMES:
            total = _Moments()
            per_replicate = [_Moments() for _ in range(req.replicates)]
            for task, part in zip(tasks, partials, strict=True):
                total.merge(part[f][name])
                per_replicate[task.replicate].merge(part[f][name])
            indices[f][name] = _summary(robot, total, per_replicate, single, f, name)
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
    )


def _summary(robot, total: _Moments, per_replicate: list[_Moments], single, form: str, name: str):
    single_value = None
    if single is not None:
        single_value = single.at(0, form)[name]
    if total.count == 0:
        return IndexSummary(single_value, None, None, None, None, 0)
    if len(per_replicate) >= 2:
        means = [m.mean for m in per_replicate if m.count > 0]
        stderr = float(np.std(means, ddof=1) / math.sqrt(len(means))) if len(means) >= 2 else None
    else:
        stderr = math.sqrt(total.m2 / (total.count - 1) / total.count) if total.count >= 2 else None
    return IndexSummary(
        single_value,
        total.max,
        total.min,
        total.mean,
        stderr,
        total.count,
        _state(robot, total.max_q),
        _state(robot, total.min_q),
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
