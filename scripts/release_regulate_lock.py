"""Scenario `release-regulate-lock`: a thin wrapper of `fsjf run release-regulate-lock` (same options, e.g. --event 20:5:free)."""

import sys

from fsjf.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "release-regulate-lock", *sys.argv[1:]]))
