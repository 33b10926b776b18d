"""Start-up time of the ``fsjf`` command (issue 24, item 4).  ``python scripts/bench_cli_start.py``

Runs each command ``--repeat`` times (default 7) as a fresh ``sys.executable`` process and prints
the median, min and max wall time [s].  The rows:

- ``python -c pass``: the interpreter alone (the floor of every row);
- ``import fsjf``: the front door (``python -c 'import fsjf'``);
- ``import fsjf + pinocchio``: the front door and Pinocchio (what ``import fsjf`` cost before
  it was lazy);
- ``fsjf.load_robot()``: the SSRMS model read from its URDF (the floor of ``fsjf info`` and of
  every command that builds a robot);
- ``fsjf --help``, ``fsjf info``, and any ``--cmd "ARGS"`` given (as ``python -m fsjf ARGS``);
- ``fsjf info, URDF cache cold``: ``fsjf info`` with an empty cache home each run, as on a
  fresh checkout's first command (the other rows run with a cache home of the benchmark's own,
  filled by one untimed run first: :mod:`fsjf.robot.urdf_cache`).

``--against REV`` also times the package as it was at git revision ``REV`` (exported with
``git archive`` into a temporary folder), in the same run: the two trees' runs alternate, so
load on a shared machine falls on both alike.  ``--why`` adds, per command and tree, the
parts that cost most under ``python -X importtime``: the self times of a top-level package's
modules (of an fsjf subpackage's, for fsjf), summed, with the module that first imported it.

Example: ``python scripts/bench_cli_start.py --against 7ca3588 --why``.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

#: (label, interpreter arguments) of the rows always timed.
REFERENCE_ROWS = (
    ("python -c pass", ["-c", "pass"]),
    ("import fsjf", ["-c", "import fsjf"]),
    ("import fsjf + pinocchio", ["-c", "import fsjf, pinocchio"]),
    ("fsjf.load_robot()", ["-c", "import fsjf; fsjf.load_robot()"]),
)
DEFAULT_COMMANDS = ("--help", "info")
#: The row of ``fsjf info`` with an empty cache home each run.
COLD_ROW = "fsjf info, URDF cache cold"


def _env(tree: Path, cache_home: Path | None = None) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree), os.environ.get("PYTHONPATH", "")])}
    if cache_home is not None:
        env["XDG_CACHE_HOME"] = str(cache_home)
    return env


def run_once(argv: list[str], tree: Path, cwd: Path, cache_home: Path | None = None) -> float:
    """Wall time [s] of ``sys.executable argv`` with ``tree`` first on ``PYTHONPATH``, run in
    ``cwd`` (an empty folder: ``python -c`` and ``-m`` put the working directory first on
    ``sys.path``, where a checkout's ``fsjf/`` would shadow ``tree``'s), with ``cache_home`` as
    its XDG cache home; a non-zero exit is an error (a command that fails fast is no
    measurement)."""
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *argv],
        env=_env(tree, cache_home),
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{shlex.join(argv)} (tree {tree}) exited {proc.returncode}:\n{proc.stderr}")
    return elapsed


def _group(module: str) -> str:
    """The part of the program ``module`` belongs to: its top-level package, or for fsjf's
    own modules the subpackage (``fsjf.scenarios``)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "fsjf" else parts[0]


def import_offenders(argv: list[str], tree: Path, cwd: Path, top: int) -> list[tuple[float, str, str]]:
    """``(seconds, group, first importer)`` of the ``top`` costliest parts of one run under
    ``-X importtime``: the self time of every module of a group (a top-level package, or a
    subpackage of fsjf), summed, so that no cost is counted twice; ``first importer`` is the
    module whose import first entered the group (``-``: none recorded, for the script itself
    and for :func:`importlib.import_module`, which ``-X importtime`` does not nest)."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", *argv],
        env=_env(tree),
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    rows = []  # (depth, self [us], module), children before their parent, as importtime prints
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or line.count("|") != 2 or "self [us]" in line:
            continue
        self_us, _, name = line.split(":", 1)[1].split("|")
        rows.append(((len(name) - len(name.lstrip()) - 1) // 2, int(self_us), name.strip()))
    seconds: dict[str, float] = {}
    first_by: dict[str, tuple[int, str]] = {}  # group -> (row of its first entry, importer)
    for i, (depth, self_us, name) in enumerate(rows):
        group = _group(name)
        seconds[group] = seconds.get(group, 0.0) + self_us / 1e6
        parent = next((rows[k][2] for k in range(i + 1, len(rows)) if rows[k][0] < depth), "-")
        if parent == "-" or _group(parent) != group:
            # the first entry is the one importtime began first: the earliest row of the
            # outermost entries, i.e. the smallest index whose subtree starts earliest
            start = i
            while start > 0 and rows[start - 1][0] > depth:
                start -= 1
            if group not in first_by or start < first_by[group][0]:
                first_by[group] = (start, parent)
    ranked = sorted(seconds, key=lambda g: -seconds[g])[:top]
    return [(seconds[g], g, first_by.get(g, (0, "-"))[1]) for g in ranked]


def export_revision(rev: str, into: Path) -> Path:
    """The package (``fsjf/``) as it was at git revision ``rev``, extracted below ``into``."""
    into.mkdir()
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", rev, "fsjf"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, metavar="N", help="runs per command (default 7)")
    parser.add_argument(
        "--cmd",
        action="append",
        default=None,
        metavar="ARGS",
        help='an fsjf command line to time, e.g. "run --help" (repeatable; default: --help and info)',
    )
    parser.add_argument(
        "--against", default=None, metavar="REV", help="also time the package at git revision REV"
    )
    parser.add_argument("--why", action="store_true", help="list the costliest imports of each command")
    parser.add_argument("--top", type=int, default=8, metavar="K", help="imports listed by --why (default 8)")
    args = parser.parse_args(argv)
    commands = args.cmd if args.cmd else list(DEFAULT_COMMANDS)
    rows = [*REFERENCE_ROWS, *((f"fsjf {c}", ["-m", "fsjf", *shlex.split(c)]) for c in commands)]
    rows.append((COLD_ROW, ["-m", "fsjf", "info"]))

    with tempfile.TemporaryDirectory(prefix="fsjf-bench-") as tmp:
        cwd = Path(tmp) / "cwd"
        cwd.mkdir()
        trees = {"this tree": REPO}
        if args.against:
            trees[args.against] = export_revision(args.against, Path(tmp) / "against")
        warm = {name: Path(tmp) / f"cache-{k}" for k, name in enumerate(trees)}
        for name, tree in trees.items():  # fill each tree's URDF cache once, untimed
            run_once(["-c", "import fsjf; fsjf.load_robot()"], tree, cwd, warm[name])
        times: dict[tuple[str, str], list[float]] = {}
        for i in range(args.repeat):  # round-robin: noise falls on every row and tree alike
            for label, row_argv in rows:
                for name, tree in trees.items():
                    home = Path(tmp) / f"cold-{i}-{name}" if label == COLD_ROW else warm[name]
                    times.setdefault((label, name), []).append(run_once(row_argv, tree, cwd, home))

        print(
            f"wall time [s] of a fresh process, median [min - max] of {args.repeat} runs ({sys.executable})"
        )
        width = max(len(label) for label, _ in rows)
        header = "".join(f"  {name:>24}" for name in trees)
        print(f"{'':<{width}}{header}")
        for label, _ in rows:
            cells = []
            for name in trees:
                t = times[(label, name)]
                cells.append(f"  {f'{statistics.median(t):.3f} [{min(t):.3f} - {max(t):.3f}]':>24}")
            print(f"{label:<{width}}{''.join(cells)}")

        if args.why:
            for label, row_argv in rows[1:]:
                for name, tree in trees.items():
                    print(f"\n{label} ({name}): costliest imports [s] (summed self time; first imported by)")
                    for seconds, group, importer in import_offenders(row_argv, tree, cwd, args.top):
                        print(f"  {seconds:7.3f}  {group:<28} {importer}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
