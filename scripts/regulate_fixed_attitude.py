"""Scenario `regulate-fixed-attitude`: a thin wrapper of `fsjf run regulate-fixed-attitude` (same options, e.g. --planner paper)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "regulate-fixed-attitude", *sys.argv[1:]]))
