"""The atlas-budget page of ``scripts/results.py``: the cells the singles atlas misses, run again
with ten times its budget and raised iteration caps (``scripts/atlas_budget.py``), to tell a
miss the budget causes from one it does not.  About an hour on 2 cores."""

from __future__ import annotations

import sys
from pathlib import Path

from results_common import Context, fsjf, header, run
from results_pages import ATLAS_JOBS


def atlas_budget(ctx: Context, tmp: Path, figures: Path, *, use_cache: bool = True) -> list[str]:
    out = tmp / "atlas"
    args = ["atlas", "--failures", "singles", "--jobs", ATLAS_JOBS, "--out", str(out), "--quiet"]
    if not use_cache:
        args.append("--no-cache")
    atlas = fsjf(*args, tmp=tmp)
    commands = [atlas]
    body = [
        "Is the budget of the singles atlas (60 s a cell, [its page](atlas.md)) what stops the cells it "
        "misses? Each cell it missed runs again here with the whole 10 min that the atlas's must-show "
        "allows for all of its cells, given to that one cell on one core, with the solvers' iteration caps "
        "raised as well (the soft FDDP stage's, and the CSQP merit rescue's), with planner `ocp` where the "
        "atlas's `auto` ran the exact plan. A cell proved out of reach for any motion (track-ee joint 7, "
        "`fsjf.motion.passive_spin`) is not run again. The physics judges every target, as in the atlas.",
        "",
    ]
    if not (out / "atlas.json").exists():
        body += [f"**The atlas command failed** (`{atlas.shown}`): {atlas.failure_note()}", ""]
        return header("Failure atlas: what a larger budget buys", "atlas-budget", ctx, commands) + body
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
