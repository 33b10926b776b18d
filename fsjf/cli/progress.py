"""When a command shows a progress bar: stderr is a terminal and ``--quiet`` is not given.

One rule for every command (``fsjf run``, ``global``, ``sweep-mass``, ``select-active``,
``atlas``, ``robust``), so that ``fsjf global 2> log`` and pipes get no bar characters.
"""

from __future__ import annotations

import argparse
import sys


def stderr_is_terminal() -> bool:
    """Whether ``sys.stderr`` (as it is now: tests and callers may replace it) is a terminal."""
    isatty = getattr(sys.stderr, "isatty", None)
    try:
        return bool(isatty is not None and isatty())
    except ValueError:  # a closed stream
        return False


def show_progress(args: argparse.Namespace) -> bool:
    """Whether the command of ``args`` shows a progress bar on stderr: no ``--quiet``, and
    stderr is a terminal."""
    return not getattr(args, "quiet", False) and stderr_is_terminal()


__all__ = ["show_progress", "stderr_is_terminal"]
