"""What a larger budget buys on the cells an atlas misses (issue 23):
``python scripts/atlas_budget.py --atlas atlas.json``

The atlas's must-shows ask for at least 20 of its 27 feasible singles cells met and for the
whole atlas in under 10 min with ``--jobs 2``.  This study asks whether the atlas's budget is
what stops the cells it does not meet.  It reads an ``atlas.json`` of SSRMS (``fsjf atlas``,
60 s a cell by default) and runs each cell that was not met and not infeasible (missed or
failed) again (:func:`fsjf.scenarios.studies.atlas.run_cell`), with:

- the wall-time budget ``--max-wall-s`` (default 600 s: the atlas's whole 10 min, for one cell,
  on one core); like the atlas's, a cell's run may take up to
  :data:`~fsjf.scenarios.studies.atlas.RUN_BUDGET_FACTOR` times it (the solve, then the
  execution);
- the soft FDDP stage's iteration cap ``--soft-iterations`` (default 1000; the scenarios' own
  cap is 300), or the scenario's cap where that is larger;
- the merit rescue's SQP iteration cap ``--rescue-iterations`` (default 3000; fsjf's is
  :data:`fsjf.motion.ocp_two_stage.RESCUE_ITERATIONS`, 300).  The study sets that module
  constant in each worker; nothing else in fsjf changes;
- the planner ``ocp`` where the atlas's ``auto`` ran the exact first-order plan or had no
  plan (a budget buys the exact plan nothing), else the atlas's planner.

Prints a Markdown table, a row a cell, with its verdict at the atlas's budget and with the
larger one, the count it comes to, then each cell's reasons.  Exit status 0 when every cell
ran (met or not), 1 when a cell failed, 2 on bad input (one line on stderr).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import sys
from pathlib import Path

from results_common import OneLineParser, fixed, num, table

#: The robot this study runs on: an atlas.json does not record a robot's ee frame or base.
ROBOT = "ssrms"
#: What an atlas.json must hold, and what each of its cells must.
REPORT_KEYS = ("robot", "planner", "max_wall_s_per_cell", "counts", "cells")
CELL_KEYS = ("scenario", "failure_set", "status")


def parse_args(argv):
    parser = OneLineParser(prog="atlas_budget.py", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--atlas", type=Path, required=True, metavar="FILE", help="an atlas.json of fsjf atlas"
    )
    parser.add_argument(
        "--max-wall-s", type=float, default=600.0, metavar="S", help="budget of each cell [s]"
    )
    parser.add_argument("--soft-iterations", type=int, default=1000, metavar="N", help="the soft stage's cap")
    parser.add_argument(
        "--rescue-iterations", type=int, default=3000, metavar="N", help="the merit rescue's cap"
    )
    parser.add_argument("--jobs", type=int, default=2, metavar="J", help="worker processes (default 2)")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.max_wall_s) and args.max_wall_s > 0.0):
        parser.error(f"--max-wall-s: must be a finite number of seconds > 0, got {args.max_wall_s:g}")
    for name in ("soft_iterations", "rescue_iterations", "jobs"):
        if getattr(args, name) < 1:
            parser.error(
                f"--{name.replace('_', '-')}: must be a whole number >= 1, got {getattr(args, name)}"
            )
    try:
        args.report = json.loads(args.atlas.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        parser.error(f"--atlas: cannot read {args.atlas} as JSON ({type(exc).__name__}: {exc})")
    problem = report_problem(args.report)
    if problem is not None:
        parser.error(f"--atlas: {args.atlas} is not an atlas.json of fsjf atlas on {ROBOT}: {problem}")
    return args


def report_problem(report) -> str | None:
    """Why ``report`` cannot be studied (a missing key, a cell without its fields, another
    robot, a scenario fsjf does not ship), or ``None``."""
    from fsjf.errors import FsjfError
    from fsjf.scenarios.spec import load_scenario

    if not isinstance(report, dict):
        return f"a {type(report).__name__}, not an object"
    missing = [k for k in REPORT_KEYS if k not in report]
    if missing:
        return f"no {', '.join(missing)}"
    if report["robot"] != ROBOT:
        return f"its robot is {report['robot']!r} (this study runs {ROBOT}'s atlas only)"
    for k, c in enumerate(report["cells"]):
        missing = [key for key in CELL_KEYS if not isinstance(c, dict) or key not in c]
        if missing:
            return f"cell {k} has no {', '.join(missing)}"
    for name in dict.fromkeys(c["scenario"] for c in report["cells"]):
        try:
            load_scenario(name)
        except FsjfError as exc:
            return f"scenario {name!r}: {exc}"
    return None


def cells_to_rerun(report: dict) -> list[dict]:
    """The cells of an atlas report that were neither met nor infeasible (missed or failed)."""
    return [r for r in report["cells"] if r["status"] in ("missed", "failed")]


def rerun_planner(record: dict, setting: str) -> str:
    """``ocp`` where the atlas's ``auto`` ran the exact plan or had none (``record["planner"]``
    is the planner used), else the atlas's planner ``setting``."""
    return "ocp" if setting == "auto" and record.get("planner") in ("exact", None) else setting


def _run_with_caps(rescue_iterations: int, cell):
    import fsjf.motion.ocp_two_stage as two_stage
    from fsjf.scenarios.studies.atlas import run_cell

    two_stage.RESCUE_ITERATIONS = rescue_iterations  # the study's one change (module docstring)
    return run_cell(cell)


def study(args) -> list[dict]:
    """Each cell of :func:`cells_to_rerun` run again: ``{"atlas": its record, "large": the new one}``."""
    from fsjf.scenarios.runner import scenario_robot
    from fsjf.scenarios.spec import load_scenario
    from fsjf.scenarios.studies.atlas import build_cells, run_atlas

    todo, setting = cells_to_rerun(args.report), args.report["planner"]
    cells = []
    for r in todo:
        sc = load_scenario(r["scenario"])
        ocp = {**sc.ocp, "max_iterations": max(int(sc.ocp.get("max_iterations", 0)), args.soft_iterations)}
        sc = dataclasses.replace(sc, ocp=ocp)
        arm = scenario_robot(sc, ROBOT)
        cells += build_cells(
            [sc], [tuple(r["failure_set"])], rerun_planner(r, setting), arm, max_wall_s=args.max_wall_s
        )
    fn = functools.partial(_run_with_caps, args.rescue_iterations)
    records = run_atlas(cells, jobs=args.jobs, progress=sys.stderr.isatty(), cell_fn=fn)
    return [{"atlas": old, "large": new} for old, new in zip(todo, records, strict=True)]


def _coarse(record: dict) -> str:
    if record["status"] == "failed":
        return "-"
    return "yes" if "coarse_knots" in (record.get("reason_kinds") or ()) else "no"


def markdown(args, rows: list[dict]) -> list[str]:
    """The table of the study, the count it comes to, and each cell's reasons with the larger budget."""
    from fsjf.scenarios.studies.atlas_report import set_label

    report, counts = args.report, args.report["counts"]
    feasible = sum(counts.values()) - counts.get("infeasible", 0)
    gained = [row for row in rows if row["large"]["status"] == "met"]
    swapped = [row for row in gained if row["large"].get("planner") != row["atlas"].get("planner")]
    failed = [row for row in rows if row["large"]["status"] == "failed"]
    lines = [
        f"Budget {num(args.max_wall_s)} s a cell (the atlas: {num(report['max_wall_s_per_cell'])} s), soft "
        f"stage cap {args.soft_iterations}, merit rescue cap {args.rescue_iterations}, {args.jobs} jobs.",
        "",
    ]
    columns = [
        "scenario", "passive", "at the atlas's budget", "ratio", "planner", "with the larger budget", "planner",
        "worst target", "ratio", "plan that ran", "knots coarse", "wall [s]",
    ]  # fmt: skip
    body = []
    for row in rows:
        old, new = row["atlas"], row["large"]
        body.append([
            old["scenario"], set_label(old["failure_set"]), old["status"], num(old.get("worst_ratio"), 3),
            old.get("planner") or "-", new["status"], new.get("planner") or "-",
            f"`{new.get('worst_target')}`" if new.get("worst_target") else "-", num(new.get("worst_ratio"), 3),
            new.get("executed_plan") or "-", _coarse(new), fixed(new.get("wall_s"), 1),
        ])  # fmt: skip
    lines += table(columns, body, "lrlrllllrllr")
    count = (
        f"**Met with the larger budget: {len(gained)} of the {len(rows)} cells run again"
        + (f" ({len(swapped)} of them by a planner other than the atlas's)" if swapped else "")
        + (f"; {len(failed)} failed" if failed else "")
        + f".** The atlas ({report['planner']}) met {counts.get('met', 0)} of its {feasible} feasible cells; "
        f"with the larger budget, {counts.get('met', 0) + len(gained)} of {feasible}."
    )
    lines += [
        "",
        count,
        "",
        "Plan that ran: the constrained solve's `executed_plan` ([planners](../planners.md); -: no "
        "constrained solve ran). Knots coarse: the plan moves the system CoM off the line the physics keeps "
        "it on, or the physics ends a knot interval away from the plan's next knot (fsjf.sim.knot_defects): "
        "the solver met its knots' dynamics, and the physics does not follow them.",
        "",
        "Why each cell was not met with the larger budget:",
        "",
    ]
    for row in rows:
        old, new = row["atlas"], row["large"]
        if new["status"] == "met":
            continue
        why = new.get("error") if new["status"] == "failed" else new.get("reason")
        lines.append(
            f"- **{old['scenario']}, joint {set_label(old['failure_set'])}** ({new['status']}): {why}"
        )
    return lines


def main(argv=None) -> int:
    args = parse_args(argv)
    rows = study(args)
    print("\n".join(markdown(args, rows)))
    return 1 if any(row["large"]["status"] == "failed" for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
