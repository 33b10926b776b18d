"""Scenario `track-ee`: a thin wrapper of `fsjf run track-ee` (same options, e.g. --planner paper)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "track-ee", *sys.argv[1:]]))
