"""`make demo`: the main job, run from a fresh clone (see README).

Prints the SSRMS model summary with the 100 kg base of Section 5.  Later stages
(Table 3 reproduction, scenarios, figures) are added as they land.
"""

from __future__ import annotations

import sys

from fsjf.cli import main as fsjf_main


def main() -> int:
    print("== fsjf demo: SSRMS model (paper Tables 1-2, base 100 kg / diag(100) kg m^2) ==")
    return fsjf_main(["info", "--base-mass", "100", "--base-inertia", "100,100,100"])


if __name__ == "__main__":
    sys.exit(main())
