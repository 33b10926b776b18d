"""``fsjf robust NAME``: Monte Carlo of the passive-joint controllers on perturbed plants.

Prints ``robust.md`` (the study's conditions, then the table; ``--json``: the report without
its trials).  Exit status: 0 when the study completed (it reports rates; a controller below
100 % success gets one warning line on stderr, and so does smc when completed trials end
outside its nominal boundary-layer error), 2 on bad input (one line).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fsjf.cli.global_cmd import executor_from_args, parse_count
from fsjf.cli.options import add_robot_options, base_override, output_dir
from fsjf.cli.progress import show_progress
from fsjf.errors import InvalidArgumentError
from fsjf.robot.perturbation import PlantUncertainty
from fsjf.scenarios.outputs import ROBUST_OUTPUT
from fsjf.scenarios.spec import known_scenarios, load_scenario
from fsjf.scenarios.studies.robust import CONTROLLERS, RobustStudy, run_study
from fsjf.scenarios.studies.robust_report import bound_warnings, markdown_table, study_report, write_report
from fsjf.sim.disturbance import DisturbanceBounds


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf robust`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Run each controller, designed on the nominal robot, closed loop on --trials plants drawn "
        "around it (masses, centroids, inertias within --mass-uncertainty, a --payload-kg payload at "
        "the ee, band-limited disturbances), and report success rates (task met under the plant), "
        "final errors, settling times, peak torques and chattering. pd and smc need a scenario of "
        "kind pd (pd-regulate), task-pd and task-smc one of kind plan (an ee task). Shipped scenarios: "
        + ", ".join(known_scenarios())
        + ". Writes robust.json, robust.md and robust.png to --out."
    )
    parser.add_argument(
        "scenario",
        metavar="NAME",
        help="scenario name or path to a .toml file (kind = pd; kind = plan for task-pd, task-smc)",
    )
    parser.add_argument(
        "--controller",
        default="pd,smc",
        metavar="C",
        help="pd, smc or both (kind pd); task-pd, task-smc or both (kind plan: an ee task) (default pd,smc)",
    )
    parser.add_argument(
        "--mass-uncertainty",
        default="0.2",
        metavar="U",
        help="relative bound in [0, 1) of every body's mass and second moments, centroid shift in "
        "radii of gyration, principal axes turned by at most U/2 rad (default 0.2)",
    )
    parser.add_argument(
        "--payload-kg", default="0", metavar="KG", help="unknown payload at the ee [kg] (default 0)"
    )
    parser.add_argument(
        "--disturbance-Nm",
        default="0",
        metavar="B",
        help="bound of the band-limited joint torques and base moment [N m] and base force [N] (default 0)",
    )
    parser.add_argument(
        "--identify", action="store_true",
        help="also run each controller on the model identified from an excitation of the trial's plant "
        "(pd+id, smc+id: same plants and seeds)",
    )  # fmt: skip
    parser.add_argument(
        "--identify-noise", default="0", metavar="S",
        help="with --identify: telemetry noise std on joint angles [rad] and on joint and base rates "
        "[rad/s, m/s] (default 0)",
    )  # fmt: skip
    parser.add_argument("--trials", default="100", metavar="N", help="plants per controller (default 100)")
    parser.add_argument("--seed", default="0", metavar="S", help="seed, >= 0 (default 0)")
    parser.add_argument("--jobs", default=None, metavar="J", help="worker processes (default: every core)")
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler (tcp://host:8786)"
    )
    parser.add_argument("--out", type=Path, default=None, help="output directory (default out/robust-NAME)")
    parser.add_argument("--json", action="store_true", help="print robust.json's summaries to stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_robot_options(parser)
    parser.set_defaults(func=run)


def _number(option: str, text: str, *, below_one: bool = False) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or value < 0 or (below_one and value >= 1):
        raise InvalidArgumentError(option, text, "a number in [0, 1)" if below_one else "a number >= 0")
    return value


def study_from_args(args: argparse.Namespace) -> RobustStudy:
    """The :class:`RobustStudy` of the options, every value checked (exit 2 on a bad one)."""
    controllers = tuple(c.strip() for c in str(args.controller).split(","))
    for name in controllers:
        if name not in CONTROLLERS:
            raise InvalidArgumentError("--controller", name, ", ".join(CONTROLLERS))
    uncertainty = _number("--mass-uncertainty", args.mass_uncertainty, below_one=True)
    payload = _number("--payload-kg", args.payload_kg)
    bound = _number("--disturbance-Nm", args.disturbance_Nm)
    trials = parse_count("--trials", args.trials, 1, 1_000_000)
    seed = parse_count("--seed", args.seed, 0)
    scenario = load_scenario(args.scenario)
    return RobustStudy(
        scenario,
        PlantUncertainty.relative(uncertainty, payload_kg=payload),
        DisturbanceBounds(base_force_N=bound, base_torque_Nm=bound, joint_torque_Nm=bound),
        trials,
        seed,
        controllers,
        robot_path=args.robot,
        ee_frame=args.ee_frame,
        base=base_override(args) or None,
        identify=bool(args.identify),
        identify_noise_rad=_number("--identify-noise", args.identify_noise),
    )


def run(args: argparse.Namespace) -> int:
    study = study_from_args(args)
    out = output_dir(args.out, Path("out") / f"robust-{study.scenario.name}", ROBUST_OUTPUT)
    with executor_from_args(args) as where:
        result = run_study(study, progress=show_progress(args), **where)
    report = study_report(study, result)
    written = write_report(report, out)
    if args.json:
        print(
            json.dumps({k: v for k, v in report.items() if k != "trial_results"}, indent=2, allow_nan=False)
        )
    else:
        print(markdown_table(report), end="")
        print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    for kind, summary in report["controllers"].items():
        if summary["task_met"] < summary["trials"]:
            print(
                f"fsjf robust: warning: {kind} met the target in {summary['task_met']} of "
                f"{summary['trials']} trials ({100 * summary['success_rate']:.1f} %)",
                file=sys.stderr,
            )
    for line in bound_warnings(report):
        print(f"fsjf robust: warning: {line}", file=sys.stderr)
    return 0
