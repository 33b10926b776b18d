"""``fsjf fdi``: the fault-detection study, random failures during a task against fault-free runs.

See :mod:`fsjf.scenarios.studies.fdi_study`.  Prints the table (detection, isolation and typing
rates, false alarms per hour, the delay's median and 95th percentile, the faults not
detectable, and with ``--recover N`` the recovered task of faulty trials 0..N-1,
:mod:`fsjf.scenarios.studies.fdi_recovery`); writes ``fdi.json`` (every trial), ``fdi.md``
and ``fdi.png`` (the delays) under ``--out`` (default ``out/fdi-NAME``), first without the
recoveries, then again with them.  Seeded: the same numbers for any ``--jobs``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fsjf.cli.global_cmd import parse_count
from fsjf.cli.options import add_observer_options, number_arg, observer_options, output_dir
from fsjf.errors import InvalidArgumentError


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf fdi`` parser: description, options and ``func``."""
    parser.description = (
        "Fault detection and isolation study: faulty trials (a random active joint fails free or locked "
        "at a random time; the controller keeps commanding it) and as many fault-free trials, through the "
        "momentum observer with the given noise and model error.  A trial does not re-plan."
    )
    parser.add_argument(
        "--scenario", default="fail-during-track", metavar="NAME", help="the task (default fail-during-track)"
    )
    parser.add_argument(
        "--trials", default="100", metavar="N", help="faulty trials, and as many fault-free (default 100)"
    )
    parser.add_argument("--seed", default="0", metavar="S", help="seed, >= 0 (default 0)")
    add_observer_options(parser)
    parser.add_argument(
        "--factor",
        type=number_arg,
        default=3.0,
        metavar="F",
        help="level = F x max |r| fault-free + floor (default 3)",
    )
    parser.add_argument(
        "--recover", default="0", metavar="N",
        help="also run faulty trials 0..N-1 to the task's end with the oracle, detected and no recovery, "
        "judged side by side (two re-plans each, 100-200 s a trial; default 0)",
    )  # fmt: skip
    parser.add_argument("--jobs", default=None, metavar="J", help="worker processes (default: every core)")
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler (tcp://host:8786)"
    )
    parser.add_argument("--out", type=Path, default=None, help="output directory (default out/fdi-NAME)")
    parser.add_argument("--json", action="store_true", help="print the summary (without the trials) as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=run)


def _factor(value: float) -> float:
    if not (math.isfinite(value) and value >= 1.0):
        raise InvalidArgumentError("--factor", value, "a factor >= 1")
    return float(value)


def study_from_args(args: argparse.Namespace):
    """The :class:`~fsjf.scenarios.studies.fdi_study.FdiStudy` of the options, each checked."""
    from fsjf.scenarios.spec import load_scenario
    from fsjf.scenarios.studies.fdi_study import FdiStudy

    load_scenario(args.scenario)  # an unknown name: one line, exit 2
    return FdiStudy(
        scenario=args.scenario,
        trials=parse_count("--trials", args.trials, 1, 100_000),
        seed=parse_count("--seed", args.seed, 0),
        **observer_options(args),
        factor=_factor(args.factor),
    )


def run(args: argparse.Namespace) -> int:
    from fsjf.analysis.executors import progress_bar, run_tasks
    from fsjf.cli.global_cmd import executor_from_args
    from fsjf.cli.progress import show_progress
    from fsjf.scenarios.outputs import FDI_OUTPUT
    from fsjf.scenarios.studies.fdi_recovery import failed_recovery, recovery_trial
    from fsjf.scenarios.studies.fdi_report import markdown_table, study_report, write_report
    from fsjf.scenarios.studies.fdi_study import run_trial

    study = study_from_args(args)
    recover = parse_count("--recover", args.recover, 0, study.trials)
    out = output_dir(args.out, Path("out") / f"fdi-{study.scenario}", FDI_OUTPUT)
    tasks = [(study, kind, i) for kind in ("faulty", "fault-free") for i in range(study.trials)]
    with executor_from_args(args) as where:
        with progress_bar(len(tasks), show_progress(args), "trials") as bar:
            trials = run_tasks(tasks, run_trial, progress=lambda _: bar.update(), **where)
        report = study_report(study, trials)
        written = write_report(report, out)  # the detection trials are on disk before any re-plan
        if recover:
            with progress_bar(recover, show_progress(args), "recoveries") as bar:
                recoveries = run_tasks(
                    [(study, i) for i in range(recover)], recovery_trial, progress=lambda _: bar.update(),
                    on_error=failed_recovery, **where,
                )  # fmt: skip
            report = study_report(study, trials, recoveries)
            written = write_report(report, out)
    if args.json:
        print(json.dumps({k: v for k, v in report.items() if k != "trials"}, indent=2, allow_nan=False))
    else:
        print(markdown_table(report), end="")
    print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    if report["false_alarms"]:
        print(
            f"fsjf fdi: warning: {report['false_alarms']} false alarms in the fault-free trials",
            file=sys.stderr,
        )
    return 0


__all__ = ["build_parser", "run", "study_from_args"]
