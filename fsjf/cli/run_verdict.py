"""``fsjf run``'s wall-time budget, progress bar and verdict (warnings and exit status).

- ``--max-wall-s S``: wall-time budget of the run's simulations (default: the scenario's
  ``max_wall_s``, 120 s unless the file says otherwise; ``inf`` for none).  Past it the run
  stops, writes what it has, reports ``completed: false`` / ``task_met: false`` and exits 1.
- A progress bar in simulated seconds on stderr, shown when stderr is a terminal and the
  run lasts more than a couple of seconds; ``--quiet`` turns it off (as for ``fsjf global``).
- :func:`report_verdict`: one warning line on stderr per missed target (and for a truncated
  run), and the exit status: 0 when every target is met, 1 otherwise.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys

from fsjf.errors import InvalidArgumentError
from fsjf.scenarios.targets import entry_ratio, missed_message, worst_entry

#: Seconds a run must last before its progress bar appears.
PROGRESS_DELAY_S = 2.0


def parse_wall_s(text: str) -> float:
    """``--max-wall-s``: a wall time > 0 [s], or ``inf``."""
    try:
        value = float(text)
    except ValueError as exc:
        raise InvalidArgumentError("--max-wall-s", text, "a wall time > 0 [s] or inf") from exc
    if math.isnan(value) or not value > 0.0:
        raise InvalidArgumentError("--max-wall-s", text, "a wall time > 0 [s] or inf")
    return value


def add_verdict_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("budget and progress")
    group.add_argument(
        "--max-wall-s",
        default=None,
        metavar="S",
        help="wall-time budget of the simulations [s] (default: the scenario's max_wall_s, 120; inf: none); "
        "past it the run stops, reports completed: false and exits 1",
    )
    group.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


@contextlib.contextmanager
def progress_hook(args: argparse.Namespace, duration_s: float, desc: str):
    """Yield ``progress(t)`` feeding a tqdm bar in simulated seconds on stderr, or ``None``
    when ``--quiet`` is given or stderr is not a terminal (tests and pipes stay quiet)."""
    if args.quiet or not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(
        total=duration_s,
        unit="s sim",
        desc=desc,
        file=sys.stderr,
        leave=False,
        delay=PROGRESS_DELAY_S,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}]",
    )

    def progress(t: float) -> None:
        if t > bar.n:
            bar.update(min(t, duration_s) - bar.n)

    try:
        yield progress
    finally:
        bar.close()


def task_line(summary: dict) -> str:
    """``  task met: True (3 of 3 targets met under the physics; worst ee_path_deviation at 0.18 x
    its tolerance)``: the worst entry by :func:`fsjf.scenarios.targets.entry_ratio` (error /
    tolerance; a joint limit's use, 1 at the limit)."""
    entries = summary.get("task", [])
    worst = worst_entry(entries)
    shown = ""
    if worst is not None:
        ratio = entry_ratio(worst)
        what = "the limit" if "value_unit" in worst else "its tolerance"
        shown = (
            f"; worst {worst['name']}: not judged"
            if not math.isfinite(ratio)
            else f"; worst {worst['name']} at {ratio:.3g} x {what}"
        )
    met = sum(e["met"] for e in entries)
    return (
        f"  task met: {summary.get('task_met')} ({met} of {len(entries)} targets met under the physics{shown}"
        + ("" if summary["completed"] else "; the run did not complete")
        + ")"
    )


def report_verdict(summary: dict) -> int:
    """Print one warning line per missed target (and for a truncated run) on stderr; the exit status."""
    if not summary["completed"]:
        truncated = [w for w in summary["warnings"] if "truncated run" in w]
        print(f"fsjf run: warning: {truncated[0] if truncated else summary['message']}", file=sys.stderr)
    for entry in summary.get("task", []):
        if not entry["met"]:
            print(f"fsjf run: warning: {missed_message(entry)}", file=sys.stderr)
    return 0 if summary["completed"] and summary["task_met"] else 1


__all__ = [
    "add_verdict_options",
    "missed_message",
    "parse_wall_s",
    "progress_hook",
    "report_verdict",
    "task_line",
]
