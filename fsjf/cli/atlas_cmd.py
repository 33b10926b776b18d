"""``fsjf atlas``: what each scenario can still do after each failure.

Runs every chosen scenario with every chosen failure set (:mod:`fsjf.scenarios.studies.atlas`) on
local processes (``--jobs``) or a Dask cluster (``--scheduler``, ``local`` for one on this
machine), with a progress bar, and writes ``atlas.json``, ``atlas.md`` and ``atlas.png`` to ``--out``.

Each finished cell is kept in a content-addressed cache (``--cache``, default
``$XDG_CACHE_HOME/fsjf/atlas`` or ``~/.cache/fsjf/atlas``; :mod:`fsjf.scenarios.studies.atlas_cache`)
as it finishes: a re-run reuses every cell whose scenario, failure set, planner, robot, budget and
fsjf code are unchanged, so an interrupted atlas resumes where it stopped (``--no-cache``: run all).

Exit status: 0 when every cell ran (met, missed or infeasible: a missed or infeasible
cell is an answer of the atlas, not an error, and each missed cell gets one warning line
on stderr); 1 when a cell failed (it raised or its worker died: the atlas has a hole, one
warning line each); 2 on bad input (one line).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from pathlib import Path

from fsjf.cli.global_cmd import SCHEDULER_HELP, executor_from_args
from fsjf.cli.options import add_robot_options, base_override, output_dir, robot_from_args
from fsjf.cli.progress import show_progress
from fsjf.cli.run_verdict import parse_wall_s
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.scenarios.outputs import ATLAS_OUTPUT
from fsjf.scenarios.planners.planner_choice import PLANNERS
from fsjf.scenarios.spec import known_scenarios, load_scenario
from fsjf.scenarios.studies.atlas import (
    DEFAULT_CELL_WALL_S,
    DEFAULT_SCENARIOS,
    build_cells,
    run_atlas,
)
from fsjf.scenarios.studies.atlas_cache import CellCache, default_cache_dir
from fsjf.scenarios.studies.atlas_report import atlas_report, markdown_table, set_label, write_report


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf atlas`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Run each --scenario (default: " + ", ".join(DEFAULT_SCENARIOS) + "; shipped: "
        + ", ".join(known_scenarios()) + ") with each failure set (--failures) and judge every target "
        "under the zero-torque physics. Writes atlas.json, atlas.md and atlas.png to --out."
    )  # fmt: skip
    parser.add_argument(
        "--scenario", action="append", default=None, metavar="NAME", help="a scenario (repeat for more)"
    )
    parser.add_argument(
        "--failures",
        default="singles",
        metavar="SETS",
        help="singles (each joint alone, default), pairs (every two joints) or sets like 1,4;2;3,5",
    )
    parser.add_argument("--planner", default="auto", metavar="P", help="one of " + ", ".join(PLANNERS))
    parser.add_argument("--jobs", default=None, metavar="J", help="worker processes (default: every core)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS", help=SCHEDULER_HELP)
    store = parser.add_mutually_exclusive_group()
    store.add_argument(
        "--cache",
        default=None,
        metavar="DIR",
        help="the cell cache, created if missing (default $XDG_CACHE_HOME/fsjf/atlas, else "
        "~/.cache/fsjf/atlas): a cell stored there is reused, each finished cell is stored as it "
        "finishes (with a cluster, DIR must be on the workers' filesystem)",
    )
    store.add_argument("--no-cache", action="store_true", help="run every cell, store none")
    parser.add_argument(
        "--max-wall-s",
        default=str(DEFAULT_CELL_WALL_S),
        metavar="S",
        help=f"wall-time budget of each cell's simulations and OCP solve [s] (default {DEFAULT_CELL_WALL_S:g})",
    )
    parser.add_argument("--out", type=Path, default=None, help="output directory (default out/atlas-PLANNER)")
    parser.add_argument("--json", action="store_true", help="print atlas.json to stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_robot_options(parser)
    parser.set_defaults(func=run)


def parse_failures(text: str, n_joints: int) -> tuple[tuple[int, ...], ...]:
    """``singles``, ``pairs`` or ``1,4;2;3,5`` -> failure sets (sorted 1-based joints).

    Raises InvalidArgumentError (JointNumberError) naming ``--failures`` for a joint outside
    1..n, an empty set, a joint twice in a set, a set repeated, or a set of every joint.
    """
    word = str(text).strip()
    joints = range(1, n_joints + 1)
    if word == "singles":
        return tuple((j,) for j in joints)
    if word == "pairs":
        return tuple(itertools.combinations(joints, 2))
    sets: list[tuple[int, ...]] = []
    for part in word.split(";"):
        tokens = part.replace(" ", "").split(",")
        if "" in tokens:
            raise InvalidArgumentError(
                "--failures", text, "singles, pairs, or non-empty sets of joint numbers like 1,4;2;3,5"
            )
        try:
            numbers = [int(x) for x in tokens]
        except ValueError as exc:
            raise InvalidArgumentError("--failures", text, "joint numbers like 1,4;2;3,5") from exc
        for j in numbers:
            if not 1 <= j <= n_joints:
                raise JointNumberError("--failures", j, n_joints)
        if len(set(numbers)) != len(numbers):
            raise InvalidArgumentError("--failures", part, "each joint once within a failure set")
        if len(numbers) == n_joints:
            raise InvalidArgumentError(
                "--failures", part, f"at most {n_joints - 1} joints: one must stay active"
            )
        if tuple(sorted(numbers)) in sets:
            raise InvalidArgumentError("--failures", part, "each failure set once")
        sets.append(tuple(sorted(numbers)))
    return tuple(sets)


def run(args: argparse.Namespace) -> int:
    if args.planner not in PLANNERS:
        raise InvalidArgumentError("--planner", args.planner, ", ".join(PLANNERS))
    max_wall_s = parse_wall_s(args.max_wall_s)
    robot = robot_from_args(args)
    failure_sets = parse_failures(args.failures, robot.n_joints)
    scenarios = [load_scenario(name) for name in dict.fromkeys(args.scenario or DEFAULT_SCENARIOS)]
    cells = build_cells(
        scenarios, failure_sets, args.planner, robot,
        robot=args.robot, ee_frame=args.ee_frame, base=base_override(args) or None, max_wall_s=max_wall_s,
    )  # fmt: skip
    out = output_dir(args.out, Path("out") / f"atlas-{args.planner}", ATLAS_OUTPUT)
    directory = default_cache_dir() if args.cache is None else args.cache
    cache = None if args.no_cache else CellCache.open(directory, "--cache")
    start = time.perf_counter()
    with executor_from_args(args) as where:
        records = run_atlas(cells, progress=show_progress(args), cache=cache, **where)
    report = atlas_report(
        records, robot=args.robot or robot.name, planner=args.planner, max_wall_s=max_wall_s,
        total_wall_s=time.perf_counter() - start, cache_dir=None if cache is None else cache.directory,
    )  # fmt: skip
    written = write_report(report, out)
    if args.json:
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        print(markdown_table(report), end="")
        print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    if report["cache"] is not None:
        c = report["cache"]
        print(
            f"fsjf atlas: {c['reused']} cells reused from the cache {c['dir']}, {c['ran']} ran",
            file=sys.stderr,
        )
    for r in records:
        where = f"{r['scenario']}, joints {set_label(r['failure_set'])}"
        if r["status"] == "missed":
            print(f"fsjf atlas: warning: {where} missed ({r['planner']}): {r['reason']}", file=sys.stderr)
        elif r["status"] == "failed":
            print(f"fsjf atlas: warning: {where} failed: {r['error']}", file=sys.stderr)
    return 1 if report["counts"]["failed"] else 0
