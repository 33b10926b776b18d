"""What a larger budget buys on the cells the singles atlas misses (issue 23):
``python scripts/atlas_budget.py --atlas atlas.json``

The atlas's must-shows ask for at least 20 of its 27 feasible singles cells met and for the
whole atlas in under 10 min with ``--jobs 2``.  This study asks whether its budget is what
stops the cells it misses.  It reads an ``atlas.json`` (``fsjf atlas --failures singles``, 60 s
a cell) and runs each cell that missed again (:func:`fsjf.scenarios.studies.atlas.run_cell`),
with:

- the wall-time budget ``--max-wall-s`` (default 600 s: the atlas's whole 10 min, for one cell,
  on one core);
- the soft FDDP stage's iteration cap ``--soft-iterations`` (default 1000; the scenarios' own
  cap is 300), or the scenario's cap where that is larger;
- the merit rescue's SQP iteration cap ``--rescue-iterations`` (default 3000; fsjf's is
  :data:`fsjf.motion.ocp_two_stage.RESCUE_ITERATIONS`, 300).  The study sets that module
  constant in each worker; nothing else in fsjf changes;
- the planner ``ocp`` where ``auto`` ran the exact first-order plan (a budget buys the
  exact plan nothing), else ``auto`` as in the atlas.

A cell whose miss is proved for any motion (reason kind ``spin``,
:mod:`fsjf.motion.passive_spin`) is not run again.  Prints a Markdown table, a row a cell,
with its verdict at the atlas's budget and with the larger one, then each cell's reasons.
Exit status 0 when every cell ran (met or not), 1 when a cell failed, 2 on bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import sys
from pathlib import Path

#: Reason kinds that prove a cell out of reach for any motion: such a cell is not run again.
PROVED_KINDS = ("spin",)


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        print(f"atlas_budget.py: error: {message}", file=sys.stderr)
        sys.exit(2)


def parse_args(argv):
    parser = Parser(prog="atlas_budget.py", description=__doc__.split("\n\n")[0])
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
        args.report["cells"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        parser.error(
            f"--atlas: {args.atlas} is not an atlas.json of fsjf atlas ({type(exc).__name__}: {exc})"
        )
    return args


def cells_to_rerun(report: dict) -> tuple[list[dict], list[dict]]:
    """(the missed cells to run again, the missed cells proved out of reach) of an atlas report."""
    missed = [r for r in report["cells"] if r["status"] == "missed"]
    proved = [r for r in missed if set(r.get("reason_kinds") or ()) & set(PROVED_KINDS)]
    return [r for r in missed if r not in proved], proved


def rerun_planner(record: dict, setting: str) -> str:
    """``ocp`` where the atlas ran the exact plan (``record["planner"]``, the planner used),
    else the atlas's planner ``setting`` (``auto``)."""
    return "ocp" if record.get("planner") == "exact" else setting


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

    todo, _ = cells_to_rerun(args.report)
    cells = []
    for r in todo:
        sc = load_scenario(r["scenario"])
        ocp = {**sc.ocp, "max_iterations": max(int(sc.ocp.get("max_iterations", 0)), args.soft_iterations)}
        sc = dataclasses.replace(sc, ocp=ocp)
        cells += build_cells(
            [sc],
            [tuple(r["failure_set"])],
            rerun_planner(r, args.report["planner"]),
            scenario_robot(sc),
            max_wall_s=args.max_wall_s,
        )
    fn = functools.partial(_run_with_caps, args.rescue_iterations)
    records = run_atlas(cells, jobs=args.jobs, progress=sys.stderr.isatty(), cell_fn=fn)
    return [{"atlas": old, "large": new} for old, new in zip(todo, records, strict=True)]


def _ratio(record: dict) -> str:
    ratio = record.get("worst_ratio")
    return "-" if ratio is None else f"{ratio:.3g}"


def markdown(args, rows: list[dict]) -> list[str]:
    """The table of the study, the count it comes to, and each cell's reasons with the larger budget."""
    _, proved = cells_to_rerun(args.report)
    counts = args.report["counts"]
    feasible = sum(counts.values()) - counts.get("infeasible", 0)
    gained = [row for row in rows if row["large"]["status"] == "met"]
    lines = [
        f"Budget {args.max_wall_s:g} s a cell (the atlas: {args.report['max_wall_s_per_cell']:g} s), soft "
        f"stage cap {args.soft_iterations}, merit rescue cap {args.rescue_iterations}, {args.jobs} jobs.",
        "",
        "| scenario | passive | at the atlas's budget | ratio | planner | with the larger budget | worst target | ratio | plan that ran | knots coarse | wall [s] |",
        "|---|---:|---|---:|---|---|---|---:|---|---|---:|",
    ]
    for row in rows:
        old, new = row["atlas"], row["large"]
        coarse = "yes" if "coarse_knots" in (new.get("reason_kinds") or ()) else "no"
        lines.append(
            f"| {old['scenario']} | {','.join(map(str, old['failure_set']))} | {old['status']} | {_ratio(old)} | "
            f"{new.get('planner') or '-'} | {new['status']} | `{new.get('worst_target') or '-'}` | {_ratio(new)} | "
            f"{new.get('executed_plan') or '-'} | {coarse} | {new['wall_s']:.1f} |"
        )
    lines += [
        "",
        f"**Met with the larger budget: {len(gained)} of the {len(rows)} cells run again.** The atlas met "
        f"{counts['met']} of its {feasible} feasible cells; {len(proved)} missed cell(s) are proved out of "
        f"reach and were not run again: the larger budget takes the atlas to {counts['met'] + len(gained)} "
        f"of {feasible}.",
        "",
        "Plan that ran: the constrained solve's plan (`csqp`, `csqp-nearly-feasible`, `csqp-widened-tube`, "
        "`soft-only`, `csqp-fine-knots`; -: no constrained solve ran). Knots coarse: the plan moves the system CoM off the line the physics keeps it on, or the physics "
        "ends a knot interval away from the plan's next knot (fsjf.sim.knot_defects): the solver met its "
        "knots' dynamics, and the physics does not follow them.",
        "",
        "Why each cell missed with the larger budget:",
        "",
    ]
    for row in rows:
        old, new = row["atlas"], row["large"]
        why = new.get("error") if new["status"] == "failed" else new.get("reason")
        lines.append(
            f"- **{old['scenario']}, joint {','.join(map(str, old['failure_set']))}** ({new['status']}): {why}"
        )
    return lines


def main(argv=None) -> int:
    args = parse_args(argv)
    rows = study(args)
    print("\n".join(markdown(args, rows)))
    return 1 if any(row["large"]["status"] == "failed" for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
