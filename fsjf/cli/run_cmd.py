"""``fsjf run NAME``: run one of the paper's Section 5 task scenarios."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fsjf.cli.options import (
    add_robot_options,
    base_override,
    number_arg,
    output_dir,
    parse_floats,
    parse_joints,
    split_values,
    whole_number_arg,
)
from fsjf.cli.run_verdict import (
    add_verdict_options,
    missed_message,
    parse_wall_s,
    progress_hook,
    report_verdict,
    task_line,
)
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp_spec import OcpTask
from fsjf.scenarios.events.event_spec import parse_cli_event
from fsjf.scenarios.headline import passive_line
from fsjf.scenarios.joint_inputs import check_joint_inputs, with_overrides
from fsjf.scenarios.outputs import RUN_OUTPUT, write_outputs
from fsjf.scenarios.planners.ocp_hard import rescue_in_words, soft_stage_in_words
from fsjf.scenarios.runner import PLANNERS, run_scenario, scenario_robot
from fsjf.scenarios.spec import known_scenarios, load_scenario
from fsjf.viz import write_replay_html


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf run`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Run a scenario: " + ", ".join(known_scenarios()) + ", or a scenario .toml file. "
        "Writes result.npz, summary.json and figures (unless --no-figures) to --out."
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
    knots.add_argument(
        "--knots", type=whole_number_arg, default=None, metavar="N", help="knot intervals (default 100)"
    )
    knots.add_argument(
        "--knot-interval-s",
        type=number_arg,
        default=None,
        metavar="S",
        help="the knot interval [s] instead of --knots: in (0, duration], dividing the duration",
    )
    ocp.add_argument(
        "--integrator", choices=("rk4", "euler"), default=None, help="knot integrator (default rk4)"
    )
    ocp.add_argument(
        "--tau-max",
        type=number_arg,
        default=None,
        metavar="NM",
        help="torque bound on every active joint [N m]",
    )
    ocp.add_argument(
        "--fine-knots",
        type=whole_number_arg,
        default=None,
        metavar="N",
        help="where the constrained plan's knots are coarse for its motion (its CoM leaves the line the "
        "physics keeps it on), solve it again at N knots from it and run that plan (opt-in: about 2 min "
        "at 200 knots; give --max-wall-s room for it)",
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
    parser.add_argument(
        "--no-figures",
        action="store_true",
        help="write result.npz and summary.json (and replay.html) but no PNG figures; for batch runs",
    )
    add_robot_options(parser)
    group = parser.add_argument_group("scenario overrides (e.g. to run pd-regulate on another arm)")
    group.add_argument(
        "--passive", default=None, metavar="J", help="passive joints instead of the scenario's"
    )
    targets = group.add_mutually_exclusive_group()
    targets.add_argument(
        "--target",
        default=None,
        metavar="VALUES",
        help="passive targets with their units, one per passive joint, comma-separated: deg or rad for a "
        "revolute joint, m or mm for a prismatic one, e.g. -30deg or 0.1m,-20deg",
    )
    targets.add_argument(
        "--target-deg",
        default=None,
        metavar="DEG",
        help="passive target angles [deg], one per passive joint (revolute joints only)",
    )
    initial = group.add_mutually_exclusive_group()
    initial.add_argument(
        "--q",
        default=None,
        metavar="VALUES",
        help="initial value of every arm joint with its unit, comma-separated (e.g. 0deg,0.2m,...)",
    )
    initial.add_argument(
        "--q-deg",
        default=None,
        metavar="Q",
        help="initial joint angles [deg] (revolute arms; default: the scenario's for SSRMS, zeros for "
        "other arms)",
    )
    group.add_argument(
        "--attempt-infeasible",
        action="store_true",
        help="plan and run a task whose ee target is out of reach anyway (default: stop before "
        "planning, with the reason, task_met: false and exit 1)",
    )
    group.add_argument(
        "--event",
        action="append",
        default=None,
        metavar="T:J:MODE",
        help="a joint-mode event, e.g. 12:3:free (at 12 s joint 3 becomes active, free or locked); "
        "repeatable; extends the scenario's [[events]] (one at the same joint and time replaces it)",
    )
    group.add_argument(
        "--detect",
        action="store_true",
        help="recover when the momentum observer detects the failure, not at the event itself: the "
        "controller keeps commanding the failed joint until then (the scenario's [detect] settings, "
        "else 100 Hz telemetry without noise); needs events; judged beside the oracle recovery",
    )
    add_verdict_options(parser)
    parser.set_defaults(func=run)


def scenario_overrides(args: argparse.Namespace) -> dict:
    """The keyword arguments of :func:`fsjf.scenarios.runner.run_scenario` (and
    :func:`fsjf.scenarios.joint_inputs.with_overrides`) given by ``--passive``, ``--target``,
    ``--target-deg``, ``--q`` and ``--q-deg`` (parsed here; checked against the robot there,
    under these option names)."""
    passive = parse_joints("--passive", args.passive)
    if passive is not None and not passive:
        raise InvalidArgumentError("--passive", args.passive, "at least one passive joint")
    return {
        "passive": passive,
        "targets": split_values("--target", args.target),
        "targets_deg": parse_floats("--target-deg", args.target_deg),
        "q0": split_values("--q", args.q),
        "q0_deg": parse_floats("--q-deg", args.q_deg),
    }


#: The CLI's names of :func:`scenario_overrides`' keys, for error messages.
OVERRIDE_NAMES = {
    "passive": "--passive", "targets": "--target", "targets_deg": "--target-deg", "q0": "--q", "q0_deg": "--q-deg"
}  # fmt: skip


def ocp_overrides(args: argparse.Namespace, duration_s: float) -> dict:
    """``{"fine_knots", "knots", "knot_interval_s", "integrator", "tau_max_Nm", "refine"}`` from the CLI (``None``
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
    if args.fine_knots is not None and args.fine_knots < 1:
        raise InvalidArgumentError("--fine-knots", args.fine_knots, "a whole number >= 1 (more than --knots)")
    return {
        "fine_knots": args.fine_knots,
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
    probe = scenario_robot(scenario, args.robot, args.ee_frame, base_override(args) or None)
    overrides_given = scenario_overrides(args)
    scenario = with_overrides(scenario, probe, **overrides_given, names=OVERRIDE_NAMES)
    check_joint_inputs(probe, scenario)  # before anything runs, under the options' names
    max_wall_s = None if args.max_wall_s is None else parse_wall_s(args.max_wall_s)
    with progress_hook(args, scenario.duration_s, f"fsjf run {scenario.name}") as progress:
        result = run_scenario(
            scenario,
            args.planner,
            robot=args.robot,
            ee_frame=args.ee_frame,
            base=base_override(args) or None,
            max_wall_s=max_wall_s,
            progress=progress,
            ocp_overrides=overrides,
            events=events,
            attempt_infeasible=args.attempt_infeasible,
            detect=True if args.detect and scenario.recovery.get("detect") is None else None,
        )
    written = write_outputs(
        result, out, html_writer=write_replay_html if args.html else None, figures=not args.no_figures
    )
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


def _effort_line(records: list[dict]) -> str:
    return ", ".join(f"joint {r['joint']} {r['max']:.3g} {r['unit']}" for r in records)


def format_summary(s: dict) -> str:
    """The run's summary as a few lines for a person: every number the physics, the plan's
    labelled as such, each joint in its unit."""
    passive = s.get("passive", [])
    if "infeasible" in s:  # not run: the ee target is out of reach
        lines = [f"{s['scenario']}: not run: {s['infeasible']}", task_line(s)]
        return "\n".join(lines + [f"  warning: {w}" for w in s["warnings"]])
    lines = [
        f"{s['scenario']} ({s['planner']} planner): {s['method']}",
        *([f"  planner auto -> {s['planner']}: {s['planner_reason']}"] if s.get("planner_reason") else []),
        f"  passive joints {s['passive_joints']}: target {passive_line(passive, 'target')}",
        f"  physics: final {passive_line(passive, 'final')}; |target - final| {passive_line(passive, 'final_error')}"
        + (
            ""
            if s.get("ee_final_error_m") is None
            else f"; ee |target - final| {s['ee_final_error_m']:.3g} m"
        )
        + f"; base rotated {s['base_attitude_change_deg']:.4g} deg; passive effort {_effort_line(s['passive_effort_max'])}",
    ]
    if any(r["plan_final"] is not None for r in passive):
        lines.append(f"  plan: final {passive_line(passive, 'plan_final')}")
    deviation = s.get("plan_deviation")
    if deviation is not None:
        ee = deviation.get("ee_max_m")
        lines.append(
            f"  plan deviation ({deviation['meaning']}): "
            + ", ".join(f"joint {r['joint']} {r['max']:.3g} {r['unit']}" for r in deviation["passive"])
            + ("" if ee is None else f", ee {ee:.3g} m")
            + (
                ""
                if s.get("plan_passive_effort_required_max") is None
                else f"; passive effort the plan needs {s['plan_passive_effort_required_max']:.3g}"
            )
        )
    lines.append(
        f"  momentum drift {s['momentum_drift']:.2e}, peak active torque {s['peak_active_torque_Nm']:.3g} N m, "
        f"simulation {s['wall_s']:.2f} s"
    )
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
        if o.get("constrained"):
            csqp = o["stages"]["csqp"]
            lines.append(
                f"  OCP stages: {soft_stage_in_words(o['stages'])}; "
                + (
                    f"CSQP aborted after {csqp['wall_s']:.2f} s ({csqp['aborted']}); "
                    if csqp.get("aborted")
                    else f"CSQP {csqp['iterations']} iterations, {csqp['wall_s']:.2f} s, KKT {csqp['kkt']:.2e}, "
                    f"constraint norm {csqp['constraint_norm']:.2e}, gap norm {csqp['gap_norm']:.2e}, "
                    f"{csqp['qp_iterations']} QP iterations; "
                )
                + rescue_in_words(o["stages"].get("rescue") or {}).lstrip()
                + ("; " if (o["stages"].get("rescue") or {}).get("ran") else "")
                + ("every hard constraint met" if o["constrained_feasible"] else "NO feasible plan")
                + f"; the {o['executed_plan']} plan ran"
            )
    if "pd" in s:
        pd = s["pd"]
        deviation = ", ".join(f"{r['max']:.2e} {r['unit']}" for r in pd["closed_form_max_deviation"])
        bands = ", ".join(f"{b['band']:g} {b['unit']}" for b in pd["settle_band"])
        settled = ", ".join(
            f"joint {j}: " + ("not within the run" if x is None else f"{x:.2f} s")
            for j, x in zip(s["passive_joints"], pd["settling_time_s"], strict=True)
        )
        lines.append(
            f"  PD: |theta_P - closed form| <= {deviation}; settles within {bands} at {settled}"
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
