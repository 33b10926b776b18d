"""Regenerate the results pages in docs/results/ from real runs (``make results``).

``python scripts/results.py [--only PAGE[,PAGE]] [--out DIR] [--atlas-no-cache] [--robust-trials N]``

Pages (each a Markdown file in ``--out``, default docs/results, with its figures under
``figures/``):

- ``reproduction``: the paper's Tables 3 and 4 (``fsjf reproduce table3|table4 --json``);
- ``scenarios``: the paper's five task scenarios, each ``fsjf run NAME`` with its physics
  verdict (task met, every target's error and ratio) and figures;
- ``atlas``: the singles failure atlas (``fsjf atlas --failures singles``), over fsjf's cell
  cache by default (the page says how many cells came from it; ``--atlas-no-cache`` runs all);
- ``atlas-budget``: the cells that atlas misses, run again with 10 x its budget and raised
  iteration caps (scripts/atlas_budget.py, scripts/results_budget.py; 25 min measured on
  2 cores, and up to twice the budget a cell, 20 min, where every cell uses all of it);
- ``exact-tracking``: track-ee's only exact motion under each single failure
  (``fsjf run track-ee --planner task-pd --passive J``, scripts/results_exact.py);
- ``robust``: ``fsjf robust pd-regulate`` with pd and smc, nominal and perturbed plants, on
  the Table 2 base and on the light base (the sliding-mode margin, and ``--identify``);
- ``diagnosis``: the fault-detection study (``fsjf fdi``) and the observer's noise table
  (``scripts/fdi_noise.py``);
- ``benchmarks``: the benchmark scripts' reports (scripts/bench*.py);
- ``index``: the list of pages with when each was made and how long it took (always rewritten).

Each page is headed by the date, the commit (and whether the tree was dirty outside the output
directory), the machine (cores, load average at the start) and the exact commands.  Tables use
fixed ordering and number formats, so a re-run of unchanged code changes only the numbers that
really vary (timings) and the headers.  A failing command or a missed target is written into
the page: it is a result.  Exit status: 0 when every page asked for was written, 1 when a page
could not be made, 2 on bad input (one line on stderr).  Progress goes to stderr, only when it
is a terminal.
"""

from __future__ import annotations

import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import results_budget  # noqa: E402
import results_diagnosis  # noqa: E402
import results_exact  # noqa: E402
import results_pages  # noqa: E402
from results_common import (  # noqa: E402
    ROOT,
    Context,
    OneLineParser,
    header,
    progress,
    read_marker,
    table,
    write_page,
)

#: page name -> (title, what it holds), in the order they are made and listed.
PAGES = {
    "reproduction": ("Reproduction", "the paper's Tables 3 and 4, printed values against ours in both forms"),
    "scenarios": ("Scenarios", "the paper's five task scenarios with their physics verdicts, targets and figures"),
    "atlas": ("Failure atlas", "every single free-swinging failure over the four planning scenarios, with the heat map"),
    "atlas-budget": ("Atlas budget", "the cells the atlas misses, again with 10 x its budget and raised iteration caps: what the budget buys"),
    "exact-tracking": ("Exact tracking", "track-ee's only exact motion under each single failure: why the atlas's track-ee row misses"),
    "robust": ("Robustness", "PD against sliding-mode control on nominal and perturbed plants, both bases, with identification (pd-regulate)"),
    "diagnosis": ("Fault detection", "random failures during a task against fault-free runs, and how much sensor noise the observer stands"),
    "benchmarks": ("Benchmarks", "the benchmark scripts' reports: index machinery, OCP, CSQP, CLI start-up"),
}  # fmt: skip
INDEX = "index"


def parse_args(argv):
    parser = OneLineParser(prog="results.py", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only",
        metavar="PAGE[,PAGE]",
        help=f"regenerate only these pages ({', '.join(PAGES)}); the index is always rewritten",
    )
    parser.add_argument(
        "--out", type=Path, default=ROOT / "docs" / "results", help="output directory (default docs/results)"
    )
    parser.add_argument(
        "--atlas-no-cache", action="store_true", help="run every atlas cell instead of reusing the cell cache"
    )
    parser.add_argument(
        "--scenarios",
        metavar="NAME[,NAME]",
        help=f"the scenarios page's scenarios (default the paper's five: {', '.join(results_pages.SCENARIO_NAMES)})",
    )
    parser.add_argument(
        "--robust-trials",
        type=int,
        default=10,
        metavar="N",
        help="trials per controller of the perturbed robust studies (default 10)",
    )
    args = parser.parse_args(argv)
    if args.only is None:
        args.pages = list(PAGES)
    else:
        names = [p.strip() for p in args.only.split(",") if p.strip()]
        unknown = [p for p in names if p not in PAGES and p != INDEX]
        if not names or unknown:
            parser.error(
                f"--only: unknown page {', '.join(repr(p) for p in unknown) or repr(args.only)} "
                f"(pages: {', '.join(PAGES)}, {INDEX})"
            )
        args.pages = [p for p in PAGES if p in names]
    if args.scenarios is None:
        args.scenarios = list(results_pages.SCENARIO_NAMES)
    else:
        args.scenarios = [n.strip() for n in args.scenarios.split(",") if n.strip()]
        unknown = [n for n in args.scenarios if n not in results_pages.SCENARIO_NAMES]
        if not args.scenarios or unknown:
            parser.error(
                f"--scenarios: unknown scenario {', '.join(repr(n) for n in unknown) or repr(args.scenarios)} "
                f"(the paper's five: {', '.join(results_pages.SCENARIO_NAMES)})"
            )
    if args.robust_trials < 1:
        parser.error(f"--robust-trials: must be >= 1, got {args.robust_trials}")
    return args


def make_page(name: str, args, tmp: Path) -> None:
    ctx = Context(args.out)
    figures = args.out / "figures"
    page_tmp = tmp / name
    page_tmp.mkdir()
    if name == "atlas":
        lines = results_pages.atlas(ctx, page_tmp, figures, use_cache=not args.atlas_no_cache)
    elif name == "atlas-budget":
        lines = results_budget.atlas_budget(ctx, page_tmp, figures, use_cache=not args.atlas_no_cache)
    elif name == "robust":
        lines = results_pages.robust(ctx, page_tmp, figures, trials=args.robust_trials)
    elif name == "scenarios":
        lines = results_pages.scenarios(ctx, page_tmp, figures, names=args.scenarios)
    elif name == "diagnosis":
        lines = results_diagnosis.diagnosis(ctx, page_tmp, figures)
    elif name == "exact-tracking":
        lines = results_exact.exact_tracking(ctx, page_tmp, figures)
    else:
        lines = getattr(results_pages, name)(ctx, page_tmp, figures)
    write_page(args.out, name, lines)


def make_index(out: Path) -> None:
    ctx = Context(out)
    rows, total = [], 0.0
    for name, (title, what) in PAGES.items():
        marker = read_marker(out / f"{name}.md")
        if marker is None:
            rows.append([title, what, "not generated", "-"])
            continue
        wall = float(marker.get("wall_s", "nan"))
        total += wall
        rows.append([f"[{title}]({name}.md)", what, marker.get("date", "-"), f"{wall:.1f}"])
    body = [
        "Pages generated from real runs by `scripts/results.py` (`make results`); each page's header "
        "gives its commit, machine and the exact commands. `python scripts/results.py --only PAGE` "
        "regenerates one page (and this index).",
        "",
    ]
    body += table(["page", "contents", "generated (UTC)", "wall [s]"], rows, "lllr")
    body += ["", f"All pages together: {total:.1f} s of generation (the sum of the pages' wall times).", ""]
    write_page(out, INDEX, header("Results", INDEX, ctx, []) + body)


def main(argv=None) -> int:
    args = parse_args(argv)
    args.out = args.out.resolve()
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"results.py: error: --out: cannot create {args.out}: {exc}", file=sys.stderr)
        return 2
    failed = []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fsjf-results-") as tmp:
        for name in args.pages:
            progress(f"page {name}")
            t0 = time.perf_counter()
            try:
                make_page(name, args, Path(tmp))
            except Exception as exc:  # a page that cannot be made: say so, make the others
                failed.append(name)
                print(
                    f"results.py: page {name} could not be made: {type(exc).__name__}: {exc}", file=sys.stderr
                )
                if sys.stderr.isatty():
                    traceback.print_exc()
                continue
            progress(f"page {name}: {time.perf_counter() - t0:.1f} s")
    try:
        make_index(args.out)
    except Exception as exc:
        failed.append(INDEX)
        print(f"results.py: page {INDEX} could not be made: {type(exc).__name__}: {exc}", file=sys.stderr)
    progress(f"done in {time.perf_counter() - start:.1f} s, pages in {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
