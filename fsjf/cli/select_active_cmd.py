"""``fsjf select-active``: rank the choices of active joints by a global index (Table 4's use)."""

from __future__ import annotations

import argparse

from fsjf.analysis.sweeps import select_active
from fsjf.cli.global_cmd import (
    add_sampling_command,
    evaluation_from_args,
    parse_count,
    print_json,
    robot_setup,
)
from fsjf.cli.options import parse_joints
from fsjf.coupling.forms import FORMS
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.robot_spec import cached_robot

DEFAULT_SAMPLES = 1024


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf select-active`` parser: description, options and ``func`` (built on first use)."""
    add_sampling_command(
        parser,
        description=(
            "For the passive joints of --passive, lock every subset of the healthy joints (at "
            "their --q-deg angle) that leaves at least --task-dim active joints, compute the "
            "global indices of each choice from the same samples, and rank them by --rank-by "
            "(highest first; ties: fewer active joints first)."
        ),
        default_samples=DEFAULT_SAMPLES,
        run=run,
        failure_options=_add_failure_options,
    )
    parser.add_argument("--top", default="20", metavar="K", help="rows of the table (0: all; default 20)")


def _add_failure_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("joint failure")
    group.add_argument("--passive", default="1", metavar="J", help="free-swinging joints (default 1)")
    group.add_argument(
        "--lock", default=None, metavar="J", help="joints locked in every candidate (at their --q-deg angle)"
    )
    group.add_argument(
        "--task-dim",
        default=None,
        metavar="F",
        help="active joints the task needs at least (default: the number of passive joints)",
    )
    group.add_argument(
        "--rank-by",
        default="eta_ptau",
        metavar="INDEX",
        help=f"global index to rank by: {', '.join(INDEX_NAMES)} (default eta_ptau)",
    )
    group.add_argument("--rank-form", default="exact", metavar="FORM", help="exact or paper (default exact)")


def _failure_partition(args: argparse.Namespace, n_joints: int) -> Partition:
    """Passive: ``--passive``; locked in every candidate: ``--lock``; the rest healthy (active)."""
    passive = parse_joints("--passive", args.passive) or []
    fixed = parse_joints("--lock", args.lock) or []
    return Partition.create(n_joints, passive, None, fixed)  # validates the sets


def run(args: argparse.Namespace) -> int:
    if args.rank_by not in INDEX_NAMES:
        raise InvalidArgumentError("--rank-by", args.rank_by, f"one of {', '.join(INDEX_NAMES)}")
    if args.rank_form not in FORMS:
        raise InvalidArgumentError("--rank-form", args.rank_form, " or ".join(FORMS))
    top = parse_count("--top", args.top, 0)
    spec, partition, arm_values = robot_setup(args, _failure_partition)
    healthy = partition.active
    task_dim = None
    if args.task_dim is not None:
        task_dim = parse_count("--task-dim", args.task_dim, 1)
        if task_dim > len(healthy):
            raise InvalidArgumentError(
                "--task-dim", args.task_dim, f"at most the number of healthy joints {list(healthy)}"
            )
    angles = {j: float(arm_values[j - 1]) for j in range(1, partition.n_joints + 1)}
    with evaluation_from_args(args, cached_robot(spec)) as evaluation:
        selection = select_active(
            spec,
            partition.passive,
            task_dim=task_dim,
            lock_angles_rad=angles,
            rank_by=args.rank_by,
            rank_form=args.rank_form,
            **evaluation,
        )
    if args.json:
        print_json(selection.to_dict())
    else:
        print(selection.format_table(top=None if top == 0 else top))
    return 0
