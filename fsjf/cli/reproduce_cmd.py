"""``fsjf reproduce table3|table4``: the paper's printed indices against ours, both forms."""

from __future__ import annotations

import argparse
import json

from fsjf.analysis.reproduction import MATCH_RTOL, TABLES, reproduce_table
from fsjf.cli.indices_cmd import fmt_value


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf reproduce`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Printed value, ours in the paper form, ours in the exact form, and a reason for "
        "each row where they differ.  State: q = [-50,-170,150,-60,130,170,0] deg, base at "
        "the origin, m_0 = 100 kg, I_0 = diag(100) kg m^2, joint 1 passive."
    )
    parser.add_argument("table", choices=sorted(TABLES), help="which table")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def _verdict(matches: bool, value) -> str:
    if value is None:
        return "n/a"
    return "match" if matches else "differs"


def run(args: argparse.Namespace) -> int:
    rows = reproduce_table(args.table)
    if args.json:
        print(json.dumps({"table": args.table, "rows": [r.__dict__ for r in rows]}, indent=2))
        return 0
    title = "Table 3" if args.table == "table3" else "Table 4 (joints 4 and 7 locked)"
    print(f"{title}: joint 1 passive, m_0 = 100 kg; 'match' = within {MATCH_RTOL:.0%} (or both below 1e-15)")
    print(f"{'index':<10}{'printed':>12}{'ours:paper':>13}{'':>9}{'ours:exact':>13}{'':>9}")
    for r in rows:
        print(
            f"{r.name:<10}{fmt_value(r.printed):>12}{fmt_value(r.paper_form):>13}"
            f"{_verdict(r.paper_form_matches, r.paper_form):>9}{fmt_value(r.exact_form):>13}"
            f"{_verdict(r.exact_form_matches, r.exact_form):>9}"
        )
    print()
    for r in rows:
        if r.reason:
            print(f"  {r.name}: {r.reason}")
    return 0
