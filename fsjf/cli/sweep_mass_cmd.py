"""``fsjf sweep-mass``: global w_PA^g and eta_PA^g against the base equivalent mass (Fig 11)."""

from __future__ import annotations

import argparse

from fsjf.analysis.sweeps import PAPER_MASSES_KG, mass_sweep
from fsjf.cli.global_cmd import add_sampling_command, evaluation_from_args, print_json, robot_setup
from fsjf.cli.options import add_robot_options, parse_floats
from fsjf.errors import InvalidArgumentError
from fsjf.fileio import check_output_dir
from fsjf.robot.robot_spec import cached_robot

DEFAULT_SAMPLES = 8192


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf sweep-mass`` parser: description, options and ``func`` (built on first use)."""
    add_sampling_command(
        parser,
        description=(
            "Eq 81: m_0 = m_c, I_0 = m_c E for each m_c of --masses; the global indices of "
            "every m_c, exact and paper forms, from the same samples.  --png writes Fig 11."
        ),
        default_samples=DEFAULT_SAMPLES,
        run=run,
        robot_options=_add_robot_and_masses,
    )
    parser.add_argument("--png", default=None, metavar="PATH", help="write the Fig 11 plot (PNG) here")


def _add_robot_and_masses(parser: argparse.ArgumentParser) -> None:
    """The robot without a base override: ``--masses`` sets the base."""
    add_robot_options(parser, title="robot (the base is set by --masses)", with_base=False)
    parser.add_argument(
        "--masses",
        default=",".join(f"{m:g}" for m in PAPER_MASSES_KG),
        metavar="KG",
        help="equivalent base masses m_c [kg], comma-separated (default %(default)s)",
    )


def run(args: argparse.Namespace) -> int:
    masses = parse_floats("--masses", args.masses)
    if not masses or not all(m > 0.0 for m in masses):
        raise InvalidArgumentError("--masses", args.masses, "comma-separated masses > 0 kg")
    if args.png is not None:
        check_output_dir(args.png)  # fail before the sweep, not after
    spec, partition, _ = robot_setup(args)
    with evaluation_from_args(args, cached_robot(spec)) as evaluation:
        sweep = mass_sweep(spec, masses, partition.passive, partition.active, **evaluation)
    if args.png is not None:
        from fsjf.viz.mass_sweep_figure import write_mass_sweep_png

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
