"""The atlas-budget page of ``scripts/results.py``: the cells the singles atlas misses, run again
with ten times its budget and raised iteration caps (``scripts/atlas_budget.py``), to tell a
miss the budget causes from one it does not.  25 min measured on 2 cores (a cell may take up
to twice its 600 s budget)."""

from __future__ import annotations

import sys
from pathlib import Path

from results_common import Context, header, num, run
from results_pages import ATLAS_JOBS, load_json, singles_atlas


def atlas_budget(ctx: Context, tmp: Path, figures: Path, *, use_cache: bool = True) -> list[str]:
    atlas, out = singles_atlas(tmp, use_cache=use_cache)
    commands = [atlas]
    report = load_json(out / "atlas.json")
    if report is None:
        body = [f"**The atlas command failed** (`{atlas.shown}`): {atlas.failure_note()}", ""]
        return header("Failure atlas: what a larger budget buys", "atlas-budget", ctx, commands) + body
    body = [
        f"Is the budget of the {report['planner']} singles atlas ({num(report['max_wall_s_per_cell'])} s a "
        "cell, [its page](atlas.md)) what stops the cells it does not meet? Each of them (missed or failed; "
        "not the infeasible ones) runs again here with the whole 10 min that the atlas's must-show allows "
        "for all of its cells, given to that one cell on one core, with the solvers' iteration caps raised "
        "as well (the soft FDDP stage's, and the CSQP merit rescue's), and with planner `ocp` where the "
        "atlas ran the exact plan. The physics judges every target, as in the atlas.",
        "",
    ]
    study = run(
        [sys.executable, "scripts/atlas_budget.py", "--atlas", str(out / "atlas.json"), "--jobs", ATLAS_JOBS],
        tmp,
    )
    commands.append(study)
    if study.returncode not in (0, 1) or not study.stdout.strip():
        body += [f"**The study failed** (`{study.shown}`): {study.failure_note()}", ""]
    else:
        if study.returncode == 1:
            body += [f"**A cell failed** (`{study.shown}` exited 1); the table says which.", ""]
        body += study.stdout.rstrip("\n").splitlines() + [""]
    return header("Failure atlas: what a larger budget buys", "atlas-budget", ctx, commands) + body


__all__ = ["atlas_budget"]
