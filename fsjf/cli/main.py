"""The ``fsjf`` command: one parser with subcommands (``fsjf --help`` lists them).

``main(argv)`` returns the exit status: 0 on success, 1 for a failed check (e.g.
``fsjf urdf --check`` on a stale file, or ``fsjf run`` missing a task target), 2 for bad
input with a one-line message.

Start-up: a subcommand's module is imported, and its parser filled in, only when that command
is parsed or its own help is shown (:class:`CommandParser`).  ``fsjf --help`` needs only the
lines of :data:`COMMANDS`, so it imports no numerics; ``fsjf info`` imports what ``info`` needs,
not the scenarios, figures and optimal control of ``fsjf run``.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import sys
from pathlib import Path

from fsjf.errors import FsjfError
from fsjf.interrupts import DeferredInterrupts

#: Modules of :mod:`fsjf.cli` whose names end in this build and run one subcommand each.
COMMAND_SUFFIX = "_cmd"

#: Every subcommand, in the order of ``fsjf --help``: name -> (its module, its line in ``fsjf
#: --help``).  The module's ``build_parser(parser)`` adds the description and options and sets
#: ``func``, the function that runs the command (``func(args) -> exit status``).
COMMANDS = {
    "atlas": (
        "fsjf.cli.atlas_cmd",
        "the failure atlas: every scenario for every failure set, met / missed / infeasible",
    ),
    "detect": (
        "fsjf.cli.detect_cmd",
        "which joint failed, when, and how sure: fault detection from a result's telemetry",
    ),
    "excite": (
        "fsjf.cli.excite_cmd",
        "record an excitation on a plant with an unknown payload, for fsjf identify",
    ),
    "fdi": (
        "fsjf.cli.fdi_cmd",
        "the fault-detection study: random failures during a task against fault-free runs",
    ),
    "global": ("fsjf.cli.global_cmd", "global coupling indices (eq 79) by sampling the state space"),
    "identify": (
        "fsjf.cli.identify_cmd",
        "inertial parameters (a payload) from a recorded run's momentum, with their uncertainty",
    ),
    "indices": ("fsjf.cli.indices_cmd", "local coupling indices at one state (Table 3 layout)"),
    "info": ("fsjf.cli.info_cmd", "print the model summary"),
    "reproduce": ("fsjf.cli.reproduce_cmd", "reproduce the paper's Table 3 or Table 4 (single-state column)"),
    "robust": (
        "fsjf.cli.robust_cmd",
        "Monte Carlo of pd, smc, task-pd, task-smc on perturbed plants (model uncertainty, payload, "
        "disturbance)",
    ),
    "run": (
        "fsjf.cli.run_cmd",
        "run a task scenario of Section 5 (plan or control, physics replay, figures)",
    ),
    "select-active": (
        "fsjf.cli.select_active_cmd",
        "rank every choice of active joints for a failure set by a global index",
    ),
    "sweep-mass": (
        "fsjf.cli.sweep_mass_cmd",
        "global w_PA^g and eta_PA^g against the base equivalent mass m_c (Fig 11)",
    ),
    "urdf": ("fsjf.cli.urdf_cmd", "generate robots/ssrms.urdf from robots/ssrms.toml"),
    "view": ("fsjf.cli.view_cmd", "play a result file in meshcat (live, or --html FILE)"),
}


def command_modules() -> list[str]:
    """Every subcommand module of :mod:`fsjf.cli` (``*_cmd``, found without importing them;
    each is in :data:`COMMANDS`)."""
    package = Path(__file__).parent
    return sorted(
        f"fsjf.cli.{info.name}"
        for info in pkgutil.iter_modules([str(package)])
        if info.name.endswith(COMMAND_SUFFIX)
    )


class OneLineErrorParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose usage errors (an unknown option, a value
    outside ``choices``, a value of the wrong type) are one line on stderr and exit 2, like
    every other bad input of ``fsjf``; the line points to ``--help`` for the usage.
    Subparsers inherit the class."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class CommandParser(OneLineErrorParser):
    """The parser of one subcommand, filled in by its module's ``build_parser`` on first use:
    when it parses arguments or formats its help or usage (:meth:`build`).  Until then it has
    only ``-h``, and its module is not imported.

    Attributes:
        module: the dotted name of the module that builds it, ``None`` once built.
    """

    def __init__(self, *args, module: str | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.module = module

    def build(self) -> None:
        """Import the command's module and let it fill in this parser (the first time only)."""
        if self.module is not None:
            importlib.import_module(self.module).build_parser(self)
            self.module = None

    def parse_known_args(self, args=None, namespace=None):
        self.build()
        return super().parse_known_args(args, namespace)

    def parse_known_intermixed_args(self, args=None, namespace=None):
        self.build()
        return super().parse_known_intermixed_args(args, namespace)

    def format_usage(self) -> str:
        self.build()
        return super().format_usage()

    def format_help(self) -> str:
        self.build()
        return super().format_help()


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``fsjf`` parser with every subcommand of :data:`COMMANDS`, each a
    :class:`CommandParser` built when it is first used (``fsjf --help`` builds none)."""
    parser = OneLineErrorParser(
        prog="fsjf",
        description="Free-floating space manipulators with free-swinging joint failures.",
    )
    subparsers = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=CommandParser
    )
    for name, (module, line) in COMMANDS.items():
        subparsers.add_parser(name, help=line, module=module)
    return parser


_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--q-deg -50,-170,...`` -> ``--q-deg=-50,-170,...``.

    argparse takes a token that starts with ``-`` for an option unless it is a single
    number, so comma-separated lists that start negative need this.
    """
    out: list[str] = []
    for token in argv:
        if out and _NEGATIVE_VALUE.match(token) and out[-1].startswith("--") and "=" not in out[-1]:
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def main(argv: list[str] | None = None) -> int:
    """Run ``fsjf`` with ``argv`` (default ``sys.argv[1:]``); return the exit status.

    0 success, 1 a failed check, a truncated run or a missed task target, 2 bad input
    (one line on stderr, from any :class:`~fsjf.errors.FsjfError`), 130 interrupted.
    """
    args = None

    def name() -> str:  # "fsjf run", or "fsjf" before the command is parsed
        return "fsjf" if args is None else f"fsjf {args.command}"

    try:  # one try from the first statement: no gap in which a Ctrl-C escapes as a traceback
        # importing the subcommand (while parsing: CommandParser) loads C extensions, whose
        # initialisation a KeyboardInterrupt can break (seen: "ImportError: initialization failed",
        # or the interrupt lost): defer it to the end of parsing, so it is reported with the
        # command's name
        with DeferredInterrupts():
            parser = get_argument_parser()
            args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else list(argv)))
        return int(args.func(args))
    except FsjfError as exc:
        print(f"{name()}: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            f"{name()}: error: out of memory: ask for less work (e.g. fewer --samples)",
            file=sys.stderr,
        )
        return 2
    except BrokenPipeError:  # e.g. `fsjf ... | head`
        return 0
    except KeyboardInterrupt:  # before the command is known only in DeferredInterrupts' set-up
        print(f"{name()}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
