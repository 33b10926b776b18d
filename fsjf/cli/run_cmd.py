"""``fsjf run NAME``: run one of the paper's Section 5 task scenarios."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from fsjf.cli.options import (
    add_robot_options,
    base_override,
    output_dir,
    parse_floats,
    parse_joints,
    robot_from_args,
)
from fsjf.cli.run_verdict import (
    add_verdict_options,
    missed_message,
    parse_wall_s,
    progress_hook,
    report_verdict,
    task_line,
)
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.motion.ocp_spec import OcpTask
from fsjf.scenarios.events.event_spec import parse_cli_event
from fsjf.scenarios.outputs import RUN_OUTPUT, write_outputs
from fsjf.scenarios.runner import PLANNERS, run_scenario
from fsjf.scenarios.spec import Scenario, known_scenarios, load_scenario
from fsjf.viz import write_replay_html


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run",
        help="run a task scenario of Section 5 (plan or control, physics replay, figures)",
        description=(
            "Run a scenario: " + ", ".join(known_scenarios()) + ", or a scenario .toml file. "
            "Writes result.npz, summary.json and figures to --out."
        ),
    )
    parser.add_argument("scenario", metavar="NAME", help="scenario name or path to a .toml file")
    parser.add_argument(
        "--planner",
        choices=PLANNERS,
        default="auto",
        help="auto (default): exact where every passive joint conserves its momentum and the task is "
        "first-order and the exact plan stays inside every joint's range, else ocp; ocp: optimal control (Crocoddyl) executed with feedback; exact: the "
        "exact first-order relation; paper: the printed relations; task-pd: task-space PD on the "
        "scenario's rows (exact eq 60/63 maps, eq 78 null space), closed loop; ocp+task-pd: the OCP "
        "plan as task-pd's reference",
    )
    ocp = parser.add_argument_group("optimal-control planner (--planner ocp, or auto when it picks ocp)")
    knots = ocp.add_mutually_exclusive_group()
    knots.add_argument("--knots", type=int, default=None, metavar="N", help="knot intervals (default 100)")
    knots.add_argument(
        "--knot-interval-s",
        type=float,
        default=None,
        metavar="S",
        help="the knot interval [s] instead of --knots: in (0, duration], dividing the duration",
    )
    ocp.add_argument(
        "--integrator", choices=("rk4", "euler"), default=None, help="knot integrator (default rk4)"
    )
    ocp.add_argument(
        "--tau-max", type=float, default=None, metavar="NM", help="torque bound on every active joint [N m]"
    )
    ocp.add_argument(
        "--no-refine",
        action="store_true",
        help="never refine (default: where the execution leaves a plan whose knots are coarse for its "
        "motion, solve once more with half the knot interval, up to 100 knots, and joint rates within "
        "0.5 rad/s, and run whichever execution gets further)",
    )
    parser.add_argument("--out", type=Path, default=None, help="output directory (default out/NAME-PLANNER)")
    parser.add_argument("--json", action="store_true", help="print summary.json to stdout")
    parser.add_argument(
        "--html", action="store_true", help="also write replay.html (offline meshcat animation)"
    )
    add_robot_options(parser)
    group = parser.add_argument_group("scenario overrides (e.g. to run pd-regulate on another arm)")
    group.add_argument(
        "--passive", default=None, metavar="J", help="passive joints instead of the scenario's"
    )
    group.add_argument(
        "--target-deg", default=None, metavar="DEG", help="passive target angles [deg], one per passive joint"
    )
    group.add_argument(
        "--q-deg",
        default=None,
        metavar="Q",
        help="initial joint angles [deg] (default: the scenario's for SSRMS, zeros for other arms)",
    )
    group.add_argument(
        "--event",
        action="append",
        default=None,
        metavar="T:J:MODE",
        help="a joint-mode event, e.g. 12:3:free (at 12 s joint 3 becomes active, free or locked); "
        "repeatable; extends the scenario's [[events]] (one at the same joint and time replaces it)",
    )
    add_verdict_options(parser)
    parser.set_defaults(func=run)


def apply_overrides(scenario: Scenario, args: argparse.Namespace, n_joints: int, is_ssrms: bool) -> Scenario:
    """The scenario with ``--passive``, ``--target-deg`` and ``--q-deg`` applied."""
    changes: dict = {}
    passive = parse_joints("--passive", args.passive)
    if passive is not None:
        if not passive:
            raise InvalidArgumentError("--passive", args.passive, "at least one passive joint")
        if len(set(passive)) != len(passive):
            raise InvalidArgumentError("--passive", args.passive, "each joint once")
        for joint in passive:
            if not 1 <= joint <= n_joints:
                raise JointNumberError("--passive", joint, n_joints)
        changes["passive"] = tuple(passive)
    n_passive = len(changes.get("passive", scenario.passive))
    if args.target_deg is not None:
        target = tuple(parse_floats("--target-deg", args.target_deg, n_passive))
        if any(abs(x) > 360.0 for x in target):
            raise InvalidArgumentError("--target-deg", args.target_deg, "angles within [-360, 360] deg")
        if scenario.kind == "pd":
            changes["pd"] = {**scenario.pd, "passive_target_deg": target}
        elif "passive_target_deg" in scenario.plan:
            changes["plan"] = {**scenario.plan, "passive_target_deg": target}
        else:
            raise InvalidArgumentError(
                "--target-deg", args.target_deg, f"no passive target in scenario {scenario.name}"
            )
    elif passive is not None:
        current = scenario.pd.get("passive_target_deg") or scenario.plan.get("passive_target_deg")
        if current is not None and len(current) != n_passive:
            raise InvalidArgumentError(
                "--passive",
                args.passive,
                f"--target-deg with {n_passive} values for {n_passive} passive joints",
            )
    if args.q_deg is not None:
        changes["q0_deg"] = tuple(parse_floats("--q-deg", args.q_deg, n_joints))
    elif not is_ssrms:
        changes["q0_deg"] = (0.0,) * n_joints
    return dataclasses.replace(scenario, **changes) if changes else scenario


def ocp_overrides(args: argparse.Namespace, duration_s: float) -> dict:
    """``{"knots", "knot_interval_s", "integrator", "tau_max_Nm", "refine"}`` from the CLI (``None``
    where not given), checked against the scenario's ``duration_s`` [s]."""
    if args.knots is not None and args.knots < 1:
        raise InvalidArgumentError(
            "--knots", args.knots, "a whole number >= 1 (knot interval in (0, duration] s)"
        )
    dt = args.knot_interval_s
    if dt is not None:  # OcpTask's own checks, under the option's name
        try:
            OcpTask(duration_s, knot_interval_s=dt)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError("--knot-interval-s", dt, exc.allowed) from None
    if args.tau_max is not None and not (math.isfinite(args.tau_max) and args.tau_max > 0.0):
        raise InvalidArgumentError("--tau-max", args.tau_max, "a torque bound > 0 N m")
    return {
        "knots": args.knots,
        "knot_interval_s": dt,
        "integrator": args.integrator,
        "tau_max_Nm": args.tau_max,
        "refine": False if args.no_refine else None,
    }


def run(args: argparse.Namespace) -> int:
    events = [parse_cli_event(text) for text in args.event or ()]
    scenario = load_scenario(args.scenario)
    overrides = ocp_overrides(args, scenario.duration_s)  # before anything is written
    out = output_dir(args.out, Path("out") / f"{scenario.name}-{args.planner}", RUN_OUTPUT)
    probe = robot_from_args(args)
    scenario = apply_overrides(scenario, args, probe.n_joints, probe.name == "ssrms")
    max_wall_s = None if args.max_wall_s is None else parse_wall_s(args.max_wall_s)
    with progress_hook(args, scenario.duration_s, f"fsjf run {scenario.name}") as progress:
        result = run_scenario(
            scenario,
            args.planner,
            robot=args.robot,
            ee_frame=args.ee_frame,
            base=base_override(args),
            max_wall_s=max_wall_s,
            progress=progress,
            ocp_overrides=overrides,
            events=events,
        )
    written = write_outputs(result, out, html_writer=write_replay_html if args.html else None)
    if args.json:
        print(json.dumps(result.summary, indent=2, allow_nan=False))
    else:
        print(format_summary(result.summary))
        print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    return report_verdict(result.summary)


def event_lines(s: dict) -> list[str]:
    """The events of a run with joint-mode events, its momentum continuity and its recovery."""
    if "events" not in s:
        return []
    lines = [
        f"  event t = {e['t_s']:.4g} s: joint {e['joint']} {e['old_mode']} -> {e['new_mode']} ({e['cause']}), "
        f"|dv| {e['velocity_jump_norm']:.3g}, KE {e['kinetic_energy_before_J']:.4g} -> "
        f"{e['kinetic_energy_after_J']:.4g} J, momentum jump {e['momentum_jump_relative']:.1e} of scale"
        for e in s["events"]
    ]
    m = s["momentum_continuity"]
    lines.append(
        f"  momentum across the events: {m['max_change_across_event_samples_relative']:.1e} of scale "
        f"{m['scale']:.4g}; over the run {s['momentum_drift_relative']:.1e}"
    )
    w, r = s["without_recovery"], s.get("recovery")
    ee = s.get("ee_final_error_m")
    if r is not None:
        lines.append(
            f"  recovery at t = {r['t_s']:.4g} s ({r['planner']}, {r['ocp']['message']}): task_met {s['task_met']}"
            + ("" if ee is None else f", ee error {ee:.3g} m")
        )
    lines.append(
        f"  without recovery (open loop): task_met {w['task_met']}"
        + ("" if w["ee_final_error_m"] is None else f", ee error {w['ee_final_error_m']:.3g} m")
    )
    return lines


def _deg(values) -> str:
    return "None" if values is None else "[" + ", ".join(f"{x:.4f}" for x in values) + "]"


def format_summary(s: dict) -> str:
    r = s["replay"]
    lines = [
        f"{s['scenario']} ({s['planner']} planner): {s['method']}",
        *([f"  planner auto -> {s['planner']}: {s['planner_reason']}"] if s.get("planner_reason") else []),
        f"  passive joints {s['passive_joints']}: target {_deg(s['passive_target_deg'])} deg, "
        f"planned/controlled final {_deg(s['passive_final_deg'])} deg",
        f"  physics: passive final {_deg(r['passive_final_deg'])} deg, error {_deg(r['passive_error_deg'])} deg, "
        f"ee error {'n/a' if r['ee_error_m'] is None else format(r['ee_error_m'], '.3g') + ' m'}, "
        f"base rotated {r['base_attitude_change_deg']:.4g} deg, "
        + (
            f"passive torque the plan needs {r['passive_torque_required_max_Nm']:.3g} N m"
            if s["method"].startswith("first-order")
            else "passive torque 0 N m (free-swinging, closed loop)"
        ),
        f"  momentum drift {s['momentum_drift']:.2e}, peak active torque {s['peak_active_torque_Nm']:.3g} N m, "
        f"simulation {s['wall_s']:.2f} s",
    ]
    if "ocp" in s:
        o = s["ocp"]
        lines.append(
            f"  OCP: {o['message']}; solve {o['wall_s']:.2f} s; peak applied torque {o['peak_applied_torque_Nm']:.3g} N m"
            + (
                f" (bound {o['tau_max_Nm']} N m respected: {o['tau_bound_respected']})"
                if o["tau_max_Nm"]
                else ""
            )
        )
    if "pd" in s:
        pd = s["pd"]
        lines.append(
            f"  PD: |theta_P - closed form| <= {pd['closed_form_max_deviation_deg']:.2e} deg; settles within "
            f"{pd['settle_band_deg']} deg at {[None if x is None else round(x, 2) for x in pd['settling_time_s']]} s"
            + (
                " (paper, joint 1 on SSRMS: 28.1 s)"
                if s["scenario"] == "pd-regulate" and s["passive_joints"] == [1]
                else ""
            )
        )
    lines += event_lines(s)
    lines.append(task_line(s))
    lines += [f"  note: {n}" for n in s["notes"]]
    missed = {missed_message(e) for e in s.get("task", []) if not e["met"]}  # on stderr, once
    lines += [f"  warning: {w}" for w in s["warnings"] if w not in missed]
    return "\n".join(lines)
