"""Shared pieces of ``scripts/results.py``: page headers, running commands, fixed number formats.

Every page starts with the same header (:func:`header`): the date, the commit and whether the
tree was dirty outside the output directory, the machine (cores, load average at the start of
the page) and the exact commands that made it.  Tables use :func:`num` and friends only, so a
re-run with unchanged code changes nothing but the numbers that really vary (timings) and the
header.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from fsjf.fileio import atomic_write_text

#: The repository root (the parent of scripts/).
ROOT = Path(__file__).resolve().parents[1]
#: How a command's temporary output directory is shown in the pages.
TMP_LABEL = "$TMP"
#: The first line of a page's machine-readable marker (read back by the index page).
MARKER = "<!-- fsjf-results"


def progress(message: str) -> None:
    """One progress line on stderr, only when stderr is a terminal."""
    if sys.stderr.isatty():
        print(f"results: {message}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------- formats


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``PROG: error: MESSAGE``, and exit 2."""

    def error(self, message):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def num(x, digits: int = 4) -> str:
    """A number with ``digits`` significant digits (``-`` for none, ``nan``/``inf`` spelled)."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(num(v, digits) for v in x) + "]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k}: {num(v, digits)}" for k, v in x.items()) + "}"
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0.0:
        return "0"
    return f"{x:.{digits}g}"


def fixed(x, decimals: int = 2) -> str:
    """A number with a fixed count of decimals (``-`` for none)."""
    if x is None:
        return "-"
    return f"{float(x):.{decimals}f}"


def yes_no(x) -> str:
    return "-" if x is None else ("yes" if x else "**no**")


def cell(text) -> str:
    """Text safe inside a Markdown table cell (no pipes, no newlines)."""
    return str(text).replace("|", "\\|").replace("\n", " ").strip()


def table(columns: list[str], rows: list[list[str]], align: str | None = None) -> list[str]:
    """Markdown table lines; ``align`` one letter per column (l or r, default l)."""
    align = align or "l" * len(columns)
    rule = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join(rule) + "|"]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return lines


# --------------------------------------------------------------------------------- commands


@dataclass
class Command:
    """One command run for a page: its argv (as shown), exit code, outputs and wall time."""

    shown: str
    returncode: int | None = None
    stdout: str = ""
    stderr: str = ""
    wall_s: float = 0.0
    error: str | None = None  # the command could not be started at all

    @property
    def ok(self) -> bool:
        return self.error is None and self.returncode == 0

    def failure_note(self, lines: int = 8) -> str:
        """What went wrong, for the page (exit code and the last stderr lines)."""
        if self.error is not None:
            return f"could not start: {self.error}"
        tail = "\n".join(self.stderr.strip().splitlines()[-lines:])
        return f"exit {self.returncode}" + (f"; stderr ends:\n\n```text\n{tail}\n```" if tail else "")


def child_env() -> dict:
    """The environment of every command: this checkout first on PYTHONPATH (the pages describe
    the code at the commit in their header; ``make`` installs this checkout in ``.venv``, so
    there ``fsjf.robots`` is this checkout's too)."""
    env = dict(os.environ)
    first = [str(ROOT)]
    rest = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(first + rest)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def shown(argv: list[str], tmp: Path | None) -> str:
    """The command as a person would type it: ``python`` for this interpreter, ``$TMP`` for the
    temporary directory (so the page does not change with its random name)."""
    parts = ["python" if a == sys.executable else a for a in argv]
    text = shlex.join(parts)
    if tmp is not None:
        text = text.replace(str(tmp), TMP_LABEL)
    return text


def run(argv: list[str], tmp: Path | None = None, timeout_s: float | None = None) -> Command:
    """Run ``argv`` in the repository root; never raises for a failing command."""
    cmd = Command(shown(argv, tmp))
    progress(f"running {cmd.shown}")
    start = time.perf_counter()
    try:
        done = subprocess.run(
            argv, cwd=ROOT, env=child_env(), capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        cmd.error = f"{type(exc).__name__}: {exc}"
        cmd.wall_s = time.perf_counter() - start
        return cmd
    cmd.wall_s = time.perf_counter() - start
    cmd.returncode, cmd.stdout, cmd.stderr = done.returncode, done.stdout, done.stderr
    return cmd


def fsjf(*args: str, tmp: Path | None = None) -> Command:
    """``python -m fsjf ARGS``."""
    return run([sys.executable, "-m", "fsjf", *args], tmp)


# ----------------------------------------------------------------------------------- header


def git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=False)
    except OSError:
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def commit_text(out_dir: Path) -> str:
    """``7ca3588 (clean)`` or ``7ca3588 (dirty: N files changed outside docs/results)``: files in
    the output directory do not count (they are what this script writes)."""
    head = git("rev-parse", "--short", "HEAD")
    if head is None:
        return "unknown (not a git checkout)"
    spec = ["--", "."]
    try:
        rel = out_dir.resolve().relative_to(ROOT)
        spec.append(f":(exclude){rel.as_posix()}")
        where = rel.as_posix()
    except ValueError:
        where = None
    status = git("status", "--porcelain", *spec) or ""
    changed = [line for line in status.splitlines() if line.strip()]
    if not changed:
        return f"{head} (clean)"
    outside = f" outside {where}" if where else ""
    return f"{head} (dirty: {len(changed)} file{'s' if len(changed) != 1 else ''} changed{outside})"


@dataclass
class Context:
    """What every page's header states, fixed when the page starts."""

    out_dir: Path
    started: datetime.datetime = field(default_factory=lambda: datetime.datetime.now(datetime.timezone.utc))
    load: tuple[float, float, float] = field(default_factory=os.getloadavg)
    t0: float = field(default_factory=time.perf_counter)

    def machine(self) -> str:
        cores = os.cpu_count()
        la = " / ".join(f"{x:.2f}" for x in self.load)
        return (
            f"{cores} cores, load average {la} (1 / 5 / 15 min) at the start of this page; "
            f"{platform.system()} {platform.machine()}, Python {platform.python_version()}"
        )


def header(title: str, page: str, ctx: Context, commands: list[Command], notes: list[str] = ()) -> list[str]:
    """The page's first lines: title, marker, date, commit, machine, wall time and commands."""
    wall = time.perf_counter() - ctx.t0
    date = ctx.started.strftime("%Y-%m-%d %H:%M UTC")
    commit = commit_text(ctx.out_dir)
    lines = [
        f"# {title}",
        "",
        f"{MARKER} page={page} date={ctx.started.strftime('%Y-%m-%dT%H:%M:%SZ')} wall_s={wall:.1f} -->",
        "",
        f"- **Generated:** {date}, in {wall:.1f} s (regenerate: `python scripts/results.py --only {page}`)",
        f"- **Commit:** {commit}",
        f"- **Machine:** {ctx.machine()}",
    ]
    lines += [f"- {n}" for n in notes]
    lines += ["- **Commands** (run in the repository root; `$TMP` is a temporary directory):", "", "```sh"]
    lines += [c.shown for c in commands] or ["# none: this page reads the other pages' headers"]
    lines += ["```", ""]
    return lines


def write_page(out_dir: Path, name: str, lines: list[str]) -> Path:
    """Write ``out_dir/name.md`` (one trailing newline, no trailing spaces)."""
    text = "\n".join(line.rstrip() for line in lines).rstrip("\n") + "\n"
    return atomic_write_text(out_dir / f"{name}.md", text)


def read_marker(path: Path) -> dict | None:
    """The ``page=... date=... wall_s=...`` fields of a page's marker, or None."""
    try:
        with path.open(encoding="utf-8") as f:
            for _ in range(6):
                line = f.readline()
                if line.startswith(MARKER):
                    fields = line[len(MARKER) :].replace("-->", "").split()
                    return dict(x.split("=", 1) for x in fields if "=" in x)
    except OSError:
        return None
    return None
