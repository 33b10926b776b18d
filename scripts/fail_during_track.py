"""Scenario `fail-during-track`: a thin wrapper of `fsjf run fail-during-track` (same options, e.g. --event 20:5:free)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "fail-during-track", *sys.argv[1:]]))
