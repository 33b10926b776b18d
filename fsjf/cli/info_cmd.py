"""``fsjf info``: the model summary (masses, sizes, joint table, base, ee pose)."""

from __future__ import annotations

import argparse
import json

import numpy as np

from fsjf.cli.options import (
    add_configuration_options,
    add_robot_options,
    arm_values_from_args,
    configuration_from_args,
    robot_from_args,
)
from fsjf.robot.model import Robot
from fsjf.robot.summary import model_summary


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf info`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Masses, nq/nv, the joint table with its DH rows and limits (deg, deg/s, N m), the base, "
        "and the ee pose."
    )
    add_robot_options(parser)
    add_configuration_options(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    robot = robot_from_args(args)
    arm_values = arm_values_from_args(args, robot)
    q = configuration_from_args(args, robot, arm_values)
    summary = model_summary(robot, q, arm_values)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(robot, summary))
    return 0


def _fmt(values, digits: int = 4) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def _bound(value) -> str:
    return "unbounded" if value is None else f"{value:g}"


def format_summary(robot: Robot, s: dict) -> str:
    lines = [
        f"robot      {s['robot']}  ({s['source']})",
        f"nq, nv     {s['nq']}, {s['nv']}  (free-flyer root: 7 + n, 6 + n; gravity zero)",
        f"base       m_0 = {s['base']['mass_kg']:g} kg, "
        f"I_0 = {np.array(s['base']['inertia_kg_m2']).round(6).tolist()} kg m^2 about C_0",
        f"masses     links {_fmt(s['link_masses_kg'], 2)} kg; total M = {s['total_mass_kg']:.4f} kg",
    ]
    if s["locked"]:
        lines.append(f"locked     {s['locked']}")
    for note in s["notes"]:
        lines.append(f"note       {note}")
    lines.append("")
    lines.append(" joint  name     alpha_{i-1}[deg]  a_{i-1}[m]  theta_i[deg]  d_i[m]   m_i[kg]  q_i")
    for row in s["joints"]:
        dh = row.get("dh")
        cells = (
            f"{dh['alpha_prev_deg']:>16g}  {dh['a_prev_m']:>10g}  {dh['theta_offset_deg']:>12g}"
            f"  {dh['d_m']:>6g}"
            if dh
            else f"{'(no DH table)':>50}"
        )
        lines.append(
            f" {row['number']:>5}  {row['name']:<7}  {cells}  {row['mass_kg']:>8g}  {row['q']:>8g} {row['q_unit']}"
        )
    lines.append("")
    lines.append(" joint  limits: position [deg]       velocity [deg/s]  effort [N m]")
    for row in s["joints"]:
        lim = row["limits"]
        if lim is None:
            lines.append(f" {row['number']:>5}  (locked)")
        elif "lower_deg" in lim:
            position = f"[{_bound(lim['lower_deg'])}, {_bound(lim['upper_deg'])}]"
            lines.append(
                f" {row['number']:>5}  {position:<26}  {_bound(lim['velocity_deg_s']):>16}"
                f"  {_bound(lim['effort_Nm']):>12}"
            )
        else:  # prismatic: m, m/s, N
            lines.append(
                f" {row['number']:>5}  [{_bound(lim['lower_m'])}, {_bound(lim['upper_m'])}] m"
                f"  {_bound(lim['velocity_m_s'])} m/s  {_bound(lim['effort_N'])} N"
            )
    ee = s["ee"]
    lines.append("")
    lines.append(
        f"ee '{ee['frame']}' at q: position {_fmt(ee['position_m'])} m, "
        f"rpy {_fmt(ee['rpy_deg'], 3)} deg (inertial frame)"
    )
    return "\n".join(lines)
