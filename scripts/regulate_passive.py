"""Scenario `regulate-passive`: a thin wrapper of `fsjf run regulate-passive` (same options, e.g. --planner paper)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "regulate-passive", *sys.argv[1:]]))
