"""The ``fsjf`` command: one parser with subcommands (``fsjf --help`` lists them).

``main(argv)`` returns the exit status: 0 on success, 1 for a failed check (e.g.
``fsjf urdf --check`` on a stale file, or ``fsjf run`` missing a task target), 2 for bad
input with a one-line message.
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

#: Modules of :mod:`fsjf.cli` whose names end in this register one subcommand each.
COMMAND_SUFFIX = "_cmd"


def command_modules() -> list[str]:
    """Every subcommand module of :mod:`fsjf.cli` (``*_cmd``; each registers one subcommand)."""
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


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``fsjf`` parser with every subcommand of :mod:`fsjf.cli` registered."""
    parser = OneLineErrorParser(
        prog="fsjf",
        description="Free-floating space manipulators with free-swinging joint failures.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in command_modules():
        importlib.import_module(name).register(subparsers)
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
        # importing the subcommands loads C extensions, whose initialisation a KeyboardInterrupt
        # can break (seen: "ImportError: initialization failed", or the interrupt lost): defer it
        # to the end of parsing, so it is reported with the command's name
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
