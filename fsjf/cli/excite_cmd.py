"""``fsjf excite NAME``: record an excitation run for identification (``fsjf identify``).

The scenario gives the arm, its failure set and its initial configuration.  The excitation
(:mod:`fsjf.identify.excitation`) is designed on the NOMINAL model for the payload's body,
then run under the physics on a PLANT: the nominal arm with a ``--payload-kg`` payload
drawn from ``--seed`` as the robust study draws it (and ``--mass-uncertainty`` on every body),
the failed joints free, the base floating, tracked through the nominal model.  ``--out DIR``
(default ``out/excite-NAME``) gets ``result.npz`` (the run, with the commanded torques and,
in its metadata, the excitation and the plant's true parameters, which ``fsjf identify``
uses only to report its errors) and ``excite.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from fsjf.cli.options import add_robot_options, base_override, number_arg, output_dir
from fsjf.errors import InvalidArgumentError
from fsjf.fileio import OutputKind, write_output_files

#: What ``fsjf excite --out`` writes.
EXCITE_OUTPUT = OutputKind("excite", "excite.json", frozenset({"result.npz", "excite.json"}))


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf excite`` parser: description, options and ``func``."""
    parser.description = (
        "Record an excitation of the active joints on a plant with an unknown payload, for "
        "identification from momentum (fsjf identify).  Exit 1 when the run does not complete or "
        "leaves the joint range."
    )
    parser.add_argument("scenario", metavar="NAME", help="a scenario (its arm, failure set and q0)")
    parser.add_argument(
        "--payload-kg",
        type=number_arg,
        default=20.0,
        metavar="KG",
        help="the plant's payload [kg] (default 20)",
    )
    parser.add_argument(
        "--mass-uncertainty", type=number_arg, default=0.0, metavar="U",
        help="relative bound in [0, 1) of every body's perturbation on the plant (default 0)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="the plant's seed (default 0)")
    parser.add_argument(
        "--duration-s", type=number_arg, default=15.0, metavar="T", help="excitation length [s] (default 15)"
    )
    parser.add_argument(
        "--max-rate", type=number_arg, default=0.05, metavar="R",
        help="largest joint rate of the reference [rad/s] (default 0.05)",
    )  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="output directory (default out/excite-NAME)")
    add_robot_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fsjf.coupling.partition import Partition
    from fsjf.identify.regressor import body_columns, parameter_vector, payload_body
    from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
    from fsjf.scenarios import load_scenario
    from fsjf.scenarios.runner import initial_configuration, scenario_robot
    from fsjf.scenarios.studies.identification import ExcitationSettings, design_excitation, run_excitation
    from fsjf.sim.results import save_result

    if args.seed < 0:
        raise InvalidArgumentError("--seed", args.seed, "a whole number >= 0")
    if not (math.isfinite(args.payload_kg) and args.payload_kg >= 0.0):
        raise InvalidArgumentError("--payload-kg", args.payload_kg, "a mass >= 0 kg")
    if not (math.isfinite(args.mass_uncertainty) and 0.0 <= args.mass_uncertainty < 1.0):
        raise InvalidArgumentError("--mass-uncertainty", args.mass_uncertainty, "a number in [0, 1)")
    try:
        settings = ExcitationSettings(duration_s=args.duration_s, max_rate_rad_s=args.max_rate)
    except InvalidArgumentError as exc:
        flag = {"duration_s": "--duration-s", "max_rate_rad_s": "--max-rate"}.get(exc.name, exc.name)
        raise InvalidArgumentError(flag, exc.value, exc.allowed) from None
    scenario = load_scenario(args.scenario)
    out = output_dir(args.out, Path("out") / f"excite-{scenario.name}", EXCITE_OUTPUT)
    robot = scenario_robot(scenario, args.robot, args.ee_frame, base_override(args) or None)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    columns = body_columns(robot, payload_body(robot))
    excitation, condition = design_excitation(robot, partition, q0, columns, settings)
    uncertainty = PlantUncertainty.relative(args.mass_uncertainty, payload_kg=args.payload_kg)
    plant = perturb_robot(robot, uncertainty, np.random.default_rng(args.seed))
    result = run_excitation(plant, partition, q0, excitation, robot, settings=settings)
    angles = result.q[:, [robot.q_index(j) for j in robot.joint_numbers]]
    inside = bool(np.all(angles >= robot.limits.lower_rad) and np.all(angles <= robot.limits.upper_rad))
    summary = {
        "scenario": scenario.name,
        "passive": list(partition.passive),
        "payload_kg": args.payload_kg,
        "mass_uncertainty": args.mass_uncertainty,
        "seed": args.seed,
        "duration_s": excitation.duration_s,
        "harmonics": excitation.harmonics,
        "joints": list(excitation.joints),
        "start_rad": excitation.start_rad.tolist(),
        "amplitudes_rad": excitation.amplitudes_rad.tolist(),
        "condition_number": condition,
        "completed": bool(result.success),
        "inside_joint_range": inside,
        "peak_joint_rate_rad_s": dict(
            zip(map(str, robot.joint_numbers), np.abs(result.v[:, 6:]).max(axis=0).tolist(), strict=True)
        ),
        "peak_torque_Nm": float(np.abs(result.tau[:, 6:]).max()),
    }
    result.metadata["excitation"] = summary
    result.metadata["plant_parameters"] = parameter_vector(plant).tolist()
    with tempfile.TemporaryDirectory() as tmp:
        npz = save_result(Path(tmp) / "result.npz", result).read_bytes()
    text = json.dumps(summary, indent=2, allow_nan=False)
    written = write_output_files(out, {"result.npz": npz, "excite.json": text}, EXCITE_OUTPUT)
    print(
        f"excitation of joints {summary['joints']} for {summary['duration_s']:g} s: condition number "
        f"{condition:.3g} (the payload body's columns); peak torque {summary['peak_torque_Nm']:.3g} N m; "
        f"{'inside' if inside else 'OUTSIDE'} the joint range"
    )
    print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    ok = summary["completed"] and inside
    if not ok:
        print("fsjf excite: warning: the run did not complete or left the joint range", file=sys.stderr)
    return 0 if ok else 1


__all__ = ["EXCITE_OUTPUT", "build_parser", "run"]
