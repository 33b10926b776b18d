"""``fsjf global``: global coupling indices (eq 79) by sampling, Table 3's layout.

Also home of what the three sampling commands (``fsjf global``, ``fsjf sweep-mass`` and
``fsjf select-active``) share: their parser (:func:`add_sampling_command`, with
:func:`add_sampling_options`), the robot they evaluate (:func:`robot_setup`) and the
keyword arguments of the evaluation (:func:`evaluation_from_args`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math

import numpy as np

from fsjf.analysis.domain import (
    DEFAULT_BASE_ATTITUDE_BOUND_DEG,
    DEFAULT_BASE_POSITION_BOUND_M,
    DEFAULT_JOINT_RANGE_DEG,
    SAMPLERS,
    SamplingDomain,
)
from fsjf.analysis.executors import resolve_jobs
from fsjf.analysis.sampling import DEFAULT_CHUNK_SIZE, global_indices
from fsjf.cli.options import (
    add_configuration_options,
    add_partition_options,
    add_robot_options,
    arm_values_display,
    arm_values_from_args,
    base_override,
    base_pose,
    configuration_from_args,
    parse_floats,
    partition_from_args,
    robot_from_args,
)
from fsjf.cli.progress import show_progress
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.robot_spec import RobotSpec, cached_robot

DEFAULT_SAMPLES = 16384
#: ``--scheduler`` value that starts a Dask LocalCluster on this machine.
LOCAL_SCHEDULER = "local"
#: Help of every ``--scheduler`` option (:func:`executor_from_args`).
SCHEDULER_HELP = (
    "run on a Dask cluster (e.g. tcp://host:8786) through Client.get_executor(), or "
    f"{LOCAL_SCHEDULER}: start a Dask LocalCluster of --jobs worker processes (one thread each) and "
    "close it afterwards; needs the 'distributed' extra"
)


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf global`` parser: description, options and ``func`` (built on first use)."""
    add_sampling_command(
        parser,
        description=(
            "Every local coupling index, exact and paper forms, averaged over sampled states "
            "(eq 79), in Table 3's layout: the value at --q-deg, the maximum and minimum over "
            "the samples (with their states in --json), the global value and its standard "
            "error.  Exact form: where no exact first-order relation exists (a passive joint "
            "that does not conserve its generalized momentum) w_eA, w_pA, w_bA are left out of "
            "the statistics for that state; 'count' says at how many states they existed "
            "(null statistics where none)."
        ),
        default_samples=DEFAULT_SAMPLES,
        run=run,
    )


# -- shared by the sampling commands --------------------------------------------------------
def add_sampling_command(
    parser: argparse.ArgumentParser,
    *,
    description: str,
    default_samples: int,
    run,
    robot_options=add_robot_options,
    failure_options=add_partition_options,
) -> argparse.ArgumentParser:
    """Fill in ``parser``, of a subcommand that samples global indices: its description, its
    robot, state, joint-failure, sampling (eq 79) and output options, in that order, and
    ``func=run``.  ``robot_options(parser)`` and ``failure_options(parser)`` add the robot and
    joint-failure groups.  Returns the parser, for options of the command's own."""
    parser.description = description
    robot_options(parser)
    add_configuration_options(parser)
    failure_options(parser)
    add_sampling_options(parser, default_samples)
    add_output_options(parser)
    parser.set_defaults(func=run)
    return parser


def add_sampling_options(parser: argparse.ArgumentParser, default_samples: int) -> None:
    """``--samples --seed --sampler --replicates --jobs --scheduler --chunk-size`` and the domain."""
    group = parser.add_argument_group("sampling (eq 79)")
    group.add_argument(
        "--samples",
        default=str(default_samples),
        metavar="N",
        help=f"states sampled (default {default_samples})",
    )
    group.add_argument("--seed", default="0", metavar="S", help="seed of the sampler, >= 0 (default 0)")
    group.add_argument(
        "--sampler",
        default="sobol",
        metavar="KIND",
        help="random (uniform) or sobol (scrambled Sobol'; best with a power of 2 samples) (default sobol)",
    )
    group.add_argument(
        "--replicates",
        default="1",
        metavar="R",
        help="independent streams; with R >= 2 the standard error is the spread of their means "
        "(honest for Sobol'), else the i.i.d. std/sqrt(N) (default 1)",
    )
    group.add_argument(
        "--jobs",
        default=None,
        metavar="J",
        help="worker processes (default: every local core; 1: in-process)",
    )
    group.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help=SCHEDULER_HELP,
    )
    group.add_argument(
        "--chunk-size",
        default=str(DEFAULT_CHUNK_SIZE),
        metavar="N",
        help="states per task (default %(default)s)",
    )
    lo, hi = DEFAULT_JOINT_RANGE_DEG
    group.add_argument(
        "--joint-range-deg",
        default=None,
        metavar="MIN,MAX",
        help="joint range [deg] for every joint, or 2n values MIN1,MAX1,..., clipped to each joint's "
        f"position limits (default: the limits; {lo:g},{hi:g} where a joint has none)",
    )
    group.add_argument(
        "--ignore-limits",
        action="store_true",
        help=f"sample --joint-range-deg (default {lo:g},{hi:g}) as given, not clipped to the joint limits",
    )
    group.add_argument(
        "--base-position-bound-m",
        default=None,
        metavar="B",
        help="base position bound [m] per axis: B (= -B,B), MIN,MAX, or 6 values "
        f"(default {DEFAULT_BASE_POSITION_BOUND_M[1]:g})",
    )
    group.add_argument(
        "--base-attitude-bound-deg",
        default=None,
        metavar="B",
        help="base roll/pitch/yaw bound [deg]: B (= -B,B), MIN,MAX, or 6 values "
        f"(default {DEFAULT_BASE_ATTITUDE_BOUND_DEG[1]:g})",
    )


def add_output_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("output")
    group.add_argument("--json", action="store_true", help="print JSON (stdout only) instead of a table")
    group.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


#: Largest --samples accepted: 1e8 states are ~1000 s of CPU; more is a typo, not a study.
MAX_SAMPLES = 100_000_000
#: Largest --chunk-size accepted (a chunk's stacked arrays must fit in memory).
MAX_CHUNK_SIZE = 1_000_000


def parse_count(option: str, text: str, minimum: int, maximum: int | None = None) -> int:
    """An integer in [``minimum``, ``maximum``] (``1e5`` is accepted when integral)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if (
        not math.isfinite(value)
        or value != int(value)
        or value < minimum
        or (maximum is not None and value > maximum)
    ):
        allowed = f"an integer >= {minimum}" if maximum is None else f"an integer in [{minimum}, {maximum:g}]"
        raise InvalidArgumentError(option, text, allowed)
    return int(value)


def _pairs(option: str, text: str | None, rows: int, symmetric_ok: bool) -> np.ndarray | None:
    """(rows, 2) (min, max) from 1 value B (-B, B), 2 values, or 2 * rows values."""
    if text is None:
        return None
    counts = (1, 2, 2 * rows) if symmetric_ok else (2, 2 * rows)
    values = parse_floats(option, text, tuple(sorted(set(counts))))
    if len(values) == 1:
        if values[0] < 0:
            raise InvalidArgumentError(option, text, "a bound B >= 0 (meaning -B,B), or MIN,MAX")
        values = [-values[0], values[0]]
    pairs = np.array(values, dtype=float).reshape(-1, 2)
    bad = np.flatnonzero(pairs[:, 0] > pairs[:, 1])
    if bad.size:
        raise InvalidArgumentError(
            option, text, f"MIN,MAX pairs with MIN <= MAX (pair {int(bad[0]) + 1} has MIN > MAX)"
        )
    return pairs if pairs.shape[0] == rows else np.tile(pairs, (rows, 1))


def domain_from_args(args: argparse.Namespace, robot: Robot) -> SamplingDomain:
    """The sampled box for ``robot`` (:meth:`SamplingDomain.for_robot`): ``--joint-range-deg``
    clipped to the joint limits unless ``--ignore-limits``, and the base bounds."""
    joints = _pairs("--joint-range-deg", args.joint_range_deg, robot.n_joints, symmetric_ok=True)
    position = _pairs("--base-position-bound-m", args.base_position_bound_m, 3, symmetric_ok=True)
    attitude = _pairs("--base-attitude-bound-deg", args.base_attitude_bound_deg, 3, symmetric_ok=True)
    return SamplingDomain.for_robot(
        robot,
        None if joints is None else np.radians(joints),
        ignore_limits=args.ignore_limits,
        base_position_bounds_m=position,
        base_attitude_bounds_rad=None if attitude is None else np.radians(attitude),
    )


def sampling_from_args(args: argparse.Namespace, robot: Robot) -> dict:
    """Keyword arguments of :func:`fsjf.analysis.sampling.global_indices` (and the sweeps) from the
    sampling options, all validated (bad values: exit status 2).  ``robot``: the robot
    sampled (its limits bound the joint ranges)."""
    sampler = args.sampler
    if sampler not in SAMPLERS:
        raise InvalidArgumentError("--sampler", sampler, " or ".join(SAMPLERS))
    samples = parse_count("--samples", args.samples, 1, MAX_SAMPLES)
    replicates = parse_count("--replicates", args.replicates, 1)
    if replicates > samples:
        raise InvalidArgumentError("--replicates", args.replicates, f"at most --samples ({samples})")
    return {
        "samples": samples,
        "seed": parse_count("--seed", args.seed, 0),
        "sampler": sampler,
        "replicates": replicates,
        "chunk_size": parse_count("--chunk-size", args.chunk_size, 1, MAX_CHUNK_SIZE),
        "domain": domain_from_args(args, robot),
    }


@contextlib.contextmanager
def executor_from_args(args: argparse.Namespace):
    """Yields ``{"executor": ..., "jobs": ...}`` for the evaluation: a Dask executor for
    ``--scheduler`` (closed afterwards), else local processes (``--jobs``).

    ``--scheduler local`` starts a :class:`distributed.LocalCluster` of ``--jobs`` worker
    processes (default: every core), one thread each, and closes it afterwards; any other
    value is the address of a running scheduler."""
    jobs = None if args.jobs is None else parse_count("--jobs", args.jobs, 1)
    if args.scheduler is None:
        yield {"executor": None, "jobs": jobs}
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise InvalidArgumentError(
            "--scheduler", args.scheduler, "dask.distributed installed: pip install 'fsjf[distributed]'"
        ) from exc
    with contextlib.ExitStack() as stack:
        if args.scheduler == LOCAL_SCHEDULER:
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=resolve_jobs(jobs), threads_per_worker=1, processes=True, dashboard_address=None
                )
            )
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(args.scheduler, timeout=10))
            except (OSError, TimeoutError, ValueError) as exc:
                raise InvalidArgumentError(
                    "--scheduler", args.scheduler, f"the address of a reachable Dask scheduler ({exc})"
                ) from exc
        yield {"executor": client.get_executor(), "jobs": None}


@contextlib.contextmanager
def evaluation_from_args(args: argparse.Namespace, robot: Robot):
    """Yields the keyword arguments of :func:`fsjf.analysis.sampling.global_indices` (and the sweeps)
    but the robot and its joints: the sampling options (:func:`sampling_from_args`), where
    to run (:func:`executor_from_args`) and ``progress`` (:func:`~fsjf.cli.progress.show_progress`)."""
    options = sampling_from_args(args, robot)
    with executor_from_args(args) as where:
        yield {**options, **where, "progress": show_progress(args)}


def robot_setup(
    args: argparse.Namespace, partition_of=partition_from_args
) -> tuple[RobotSpec, Partition, np.ndarray]:
    """``(spec, partition, arm_values)`` from the robot, state and joint-failure options.

    ``arm_values`` (n_joints,) [rad | m] are the full arm's joint values (``--q`` or
    ``--q-deg``, :func:`~fsjf.cli.options.arm_values_from_args`), ``partition`` is
    ``partition_of(args, n_joints)`` and ``spec`` the robot of ``--robot`` (with the base
    override) whose locked joints are locked at their ``arm_values``.
    """
    full = robot_from_args(args)
    arm_values = arm_values_from_args(args, full)
    partition = partition_of(args, full.n_joints)
    locked = {j: float(arm_values[j - 1]) for j in partition.locked}
    spec = RobotSpec.create(args.robot, locked=locked, ee_frame=args.ee_frame, **base_override(args))
    return spec, partition, arm_values


def print_json(payload: dict) -> None:
    print(json.dumps(payload, indent=2))


# -- fsjf global ------------------------------------------------------------------------------
def run(args: argparse.Namespace) -> int:
    spec, partition, arm_values = robot_setup(args)
    robot = cached_robot(spec)
    q = configuration_from_args(args, robot, arm_values)
    with evaluation_from_args(args, robot) as evaluation:
        report = global_indices(spec, partition.passive, partition.active, single_q=q, **evaluation)
    if args.json:
        payload = report.to_dict()
        position, rpy = base_pose(args)
        payload["single_state"] = {
            "q": arm_values_display(robot, arm_values),
            "base_position_m": position.tolist(),
            "base_rpy_deg": np.degrees(rpy).tolist(),
        }
        print_json(payload)
    else:
        print(report.format_table())
    return 0
