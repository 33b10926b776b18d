"""Scenario `pd-regulate`: a thin wrapper of `fsjf run pd-regulate` (same options, e.g. --planner paper)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "pd-regulate", *sys.argv[1:]]))
