"""Scenario `track-ee-and-regulate`: a thin wrapper of `fsjf run track-ee-and-regulate` (same options, e.g. --planner paper)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "track-ee-and-regulate", *sys.argv[1:]]))
