"""``fsjf urdf``: write (or ``--check``) a URDF generated from a DH parameter table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fsjf.errors import RobotFileError
from fsjf.fileio import atomic_write_text
from fsjf.robot.dh import load_dh_table
from fsjf.robot.urdf_writer import dh_to_urdf


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf urdf`` parser: description, options and ``func`` (built on first use)."""
    from fsjf.robots import ssrms_table_path, ssrms_urdf_path

    parser.description = "Generate a URDF from a DH table (deterministic: same table, same bytes)."
    parser.add_argument("--table", type=Path, default=ssrms_table_path(), help="DH table (TOML)")
    parser.add_argument("--out", type=Path, default=ssrms_urdf_path(), help="URDF to write")
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if --out differs from what the table generates",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    text = dh_to_urdf(load_dh_table(args.table))
    if args.check:
        try:
            current = args.out.read_text(encoding="utf-8")
        except FileNotFoundError:
            current = None
        except OSError as exc:
            raise RobotFileError(args.out, str(exc)) from exc
        if current != text:
            state = "missing" if current is None else "stale"
            print(
                f"fsjf urdf: {args.out} is {state}: regenerate it with `fsjf urdf` (from {args.table})",
                file=sys.stderr,
            )
            return 1
        print(f"{args.out} is up to date with {args.table}")
        return 0
    atomic_write_text(args.out, text)
    print(f"wrote {args.out} ({len(text)} bytes) from {args.table}")
    return 0
