"""``fsjf indices``: the local coupling indices at one state, paper and exact forms."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from fsjf.cli.options import (
    add_configuration_options,
    add_partition_options,
    add_robot_options,
    arm_values_from_args,
    configuration_from_args,
    partition_from_args,
    robot_from_args,
)
from fsjf.coupling.indices import INDEX_NAMES, LocalIndices, index_terms, local_indices
from fsjf.coupling.partition import Partition
from fsjf.robot.model import Robot


def add_form_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--form",
        choices=("paper", "exact", "both"),
        default="both",
        help="paper: the equations as printed; exact: the physics (default: both)",
    )


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf indices`` parser: description, options and ``func`` (built on first use)."""
    parser.description = "Local kinematic (w_*) and dynamic (eta_*) coupling indices at one state."
    add_partition_options(parser)
    add_robot_options(parser)
    add_configuration_options(parser)
    add_form_option(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(func=run)


def forms_of(args: argparse.Namespace) -> tuple[str, ...]:
    return ("paper", "exact") if args.form == "both" else (args.form,)


def robot_partition_state(args: argparse.Namespace) -> tuple[Robot, Partition, np.ndarray, np.ndarray]:
    """Robot (with ``--lock`` joints locked at their ``--q`` / ``--q-deg`` value), partition,
    q, and the full arm's joint values (n_joints,) [rad | m]."""
    unlocked = robot_from_args(args)
    partition = partition_from_args(args, unlocked.n_joints)
    arm_values = arm_values_from_args(args, unlocked)
    robot = unlocked
    if partition.locked:
        robot = robot_from_args(args, locked={j: float(arm_values[j - 1]) for j in partition.locked})
    return robot, partition, configuration_from_args(args, robot, arm_values), arm_values


def run(args: argparse.Namespace) -> int:
    robot, partition, q, _ = robot_partition_state(args)
    terms = index_terms(robot, partition, q)  # one crba for both forms
    results = {form: local_indices(robot, partition, q, form, terms=terms) for form in forms_of(args)}
    if args.json:
        print(json.dumps(indices_json(partition, results), indent=2))
    else:
        print(format_indices_table(partition, results))
    return 0


def _json_float(x: float | None) -> float | None:
    if x is None:
        return None
    return float(x) if math.isfinite(x) else None


def indices_json(partition: Partition, results: dict[str, LocalIndices]) -> dict:
    """The ``--json`` document: exactly the index names under each form."""
    details = {}
    for form, res in results.items():
        details[form] = {
            name: None
            if m is None
            else {
                "log10": _json_float(m.log10),
                "min_singular": m.min_singular,
                "condition": _json_float(m.condition),
                "shape": list(m.shape),
            }
            for name, m in res.indices.items()
        }
        if res.reason:
            details[form]["first_order_note"] = res.reason
    return {
        "passive": list(partition.passive),
        "active": list(partition.active),
        "locked": list(partition.locked),
        "indices": {form: res.values() for form, res in results.items()},
        "details": details,
    }


def fmt_value(x: float | None) -> str:
    """An index value for tables: 4 significant digits, 'n/a' when undefined."""
    if x is None:
        return "n/a"
    if x == 0.0:
        return "0"
    return f"{x:.4g}" if 1e-3 <= abs(x) < 1e4 else f"{x:.4e}"


def format_indices_table(partition: Partition, results: dict[str, LocalIndices]) -> str:
    forms = list(results)
    header = f"{'index':<10}" + "".join(
        f"{form + ' value':>14}{'sigma_min':>12}{'cond':>11}" for form in forms
    )
    lines = [
        f"passive {list(partition.passive)}  active {list(partition.active)}  "
        f"locked {list(partition.locked)}",
        header,
        "-" * len(header),
    ]
    for name in INDEX_NAMES:
        cells = ""
        for form in forms:
            m = results[form].indices[name]
            if m is None:
                cells += f"{'n/a':>14}{'':>12}{'':>11}"
            else:
                cells += f"{fmt_value(m.value):>14}{fmt_value(m.min_singular):>12}"
                cells += f"{fmt_value(m.condition):>11}"
        lines.append(f"{name:<10}{cells}")
    for form in forms:
        if results[form].reason:
            lines.append(f"n/a ({form}): {results[form].reason}")
    return "\n".join(lines)
