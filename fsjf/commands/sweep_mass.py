"""``fsjf sweep-mass``: global w_PA^g and eta_PA^g against the base equivalent mass (Fig 11)."""

from __future__ import annotations

import argparse
import math

from fsjf.cli_options import (
    add_configuration_options,
    add_partition_options,
    joint_angles_deg,
    parse_floats,
    partition_from_args,
)
from fsjf.commands.global_cmd import (
    add_output_options,
    add_sampling_options,
    executor_from_args,
    print_json,
    sampling_from_args,
)
from fsjf.errors import InvalidArgumentError
from fsjf.fileio import check_output_dir
from fsjf.model import load_robot
from fsjf.sampling import RobotSpec
from fsjf.sweeps import PAPER_MASSES_KG, mass_sweep

DEFAULT_SAMPLES = 8192


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep-mass",
        help="global w_PA^g and eta_PA^g against the base equivalent mass m_c (Fig 11)",
        description=(
            "Eq 81: m_0 = m_c, I_0 = m_c E for each m_c of --masses; the global indices of "
            "every m_c, exact and paper forms, from the same samples.  --png writes Fig 11."
        ),
    )
    group = parser.add_argument_group("robot (the base is set by --masses)")
    group.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH",
        help="ssrms (default), an example-robot-data arm (ur5, panda, kinova, z1) or a URDF path",
    )
    group.add_argument(
        "--ee-frame", default=None, metavar="FRAME", help="end-effector frame (default: the robot's)"
    )
    parser.add_argument(
        "--masses",
        default=",".join(f"{m:g}" for m in PAPER_MASSES_KG),
        metavar="KG",
        help="equivalent base masses m_c [kg], comma-separated (default %(default)s)",
    )
    add_configuration_options(parser)
    add_partition_options(parser)
    add_sampling_options(parser, DEFAULT_SAMPLES)
    add_output_options(parser)
    parser.add_argument("--png", default=None, metavar="PATH", help="write the Fig 11 plot (PNG) here")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    masses = parse_floats("--masses", args.masses)
    if not masses or not all(m > 0.0 for m in masses):
        raise InvalidArgumentError("--masses", args.masses, "comma-separated masses > 0 kg")
    if args.png is not None:
        check_output_dir(args.png)  # fail before the sweep, not after
    full = load_robot(args.robot, ee_frame=args.ee_frame)
    q_deg = joint_angles_deg(args, full.n_joints, full.dh is not None)
    partition = partition_from_args(args, full.n_joints)
    locked = {j: math.radians(q_deg[j - 1]) for j in partition.locked}
    spec = RobotSpec.create(args.robot, locked=locked, ee_frame=args.ee_frame)
    options = sampling_from_args(args, full.n_joints)
    with executor_from_args(args) as where:
        sweep = mass_sweep(
            spec, masses, partition.passive, partition.active, progress=not args.quiet, **options, **where
        )
    if args.png is not None:
        from fsjf.plots import write_mass_sweep_png

        write_mass_sweep_png(sweep, args.png)
    if args.json:
        payload = sweep.to_dict()
        payload["png"] = args.png
        print_json(payload)
    else:
        print(sweep.format_table())
        if args.png is not None:
            print(f"wrote {args.png}")
    return 0
