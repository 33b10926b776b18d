"""The exact-tracking page of ``scripts/results.py``: track-ee's only exact motion under each
single failure, and why no planner meets track-ee inside the joint range.

track-ee prescribes the ee pose (6 rows) and SSRMS with one failed joint has 6 active
joints.  With zero momentum and tau_b = tau_P = 0, the ee acceleration is a 6 x 6 map of
the active torques (the exact M_etau, eq 63) plus terms of the state.  Where that map is
invertible, the reference fixes the torques, and so the whole motion from rest: it is the
only motion that tracks the ee pose exactly.  ``fsjf run track-ee --planner task-pd`` with
the exact model realizes it (its error obeys ``e'' + K_D e' + K_P e = 0`` from e(0) = 0, so
it stays 0), and its task-matrix monitor reports where the map becomes singular (the
torques the exact motion needs then grow without bound).
"""

from __future__ import annotations

import json
from pathlib import Path

from results_common import Context, fsjf, header, num, table

from fsjf.motion.passive_spin import TurnBound
from fsjf.sim.budget import BUDGET_STATUS

#: The failure sets of the page: SSRMS's seven joints, each alone passive.
JOINTS = tuple(range(1, 8))


def _entry(summary: dict, name: str) -> dict:
    return next((e for e in summary["task"] if e["name"] == name), {})


def _stop(summary: dict) -> str:
    """What stopped a run before its end, in two words."""
    return {BUDGET_STATUS: "wall-time budget", -1: "integrator failed"}.get(summary.get("status"), "stopped")


def why(summary: dict) -> str:
    """Why the exact motion cannot meet the task inside the joint range, in words; where a
    passive joint keeps the ee's spin, what any motion in the orientation tube needs, too."""
    reason = _exact_reason(summary)
    spin = summary.get("spin_bound")
    if spin:
        reason += f"; and for any motion (proved, fsjf.motion.passive_spin): {TurnBound(**spin).in_words()}"
    return reason


def _exact_reason(summary: dict) -> str:
    monitor = summary.get("task_pd") or {}
    limits = _entry(summary, "joint_position_limits")
    path, turn = _entry(summary, "ee_path_deviation"), _entry(summary, "ee_orientation_path_deviation")
    if monitor.get("near_singularity"):
        calls, singular = monitor.get("calls") or 0, monitor.get("singular_calls") or 0
        threshold = (monitor.get("damping") or {}).get("singular_threshold")
        first = min(monitor.get("singular_times_s") or [float("nan")])
        if calls and singular == calls:
            return (
                f"the 6 x 6 task matrix is singular at every call, from t = 0 (smallest singular value "
                f"{num(monitor['sigma_min'], 3)}): the active torques cannot set one combination of the ee "
                "accelerations at any instant, so there is no unique exact motion to follow (whether the state "
                "can hold that combination on the reference is not decided: fsjf.sim.exact_tracking)"
            )
        return (
            f"the 6 x 6 task matrix comes within {num(threshold, 3)} of singular at t = {num(first, 3)} s "
            f"(smallest singular value {num(monitor['sigma_min'], 3)}): the exact motion needs torques that grow "
            "without bound there, and the damped run leaves it"
        )
    if path.get("met") and turn.get("met") and not limits.get("met", True):
        return (
            f"tracks the arc and its orientation exactly (to {num(path['reached'], 2)} m and {num(turn['reached'], 2)} deg) "
            f"and leaves the joint range: joint {limits['at_joint']} at {num(limits['reached'], 4)} deg "
            f"(limit use {num(limits['ratio'], 4)})"
        )
    return (
        "met: the exact motion stays inside the range" if summary.get("task_met") else "missed (see the row)"
    )


def exact_tracking(ctx: Context, tmp: Path, figures: Path) -> list[str]:
    commands, rows = [], []
    for joint in JOINTS:
        out = tmp / f"joint-{joint}"
        cmd = fsjf(
            "run", "track-ee", "--planner", "task-pd", "--passive", str(joint), "--no-figures",
            "--out", str(out), "--json", "--quiet", tmp=tmp,
        )  # fmt: skip
        commands.append(cmd)
        try:
            summary = json.loads(cmd.stdout)
        except (TypeError, ValueError):
            rows.append([str(joint), f"**the command failed**: {cmd.failure_note()}"] + ["-"] * 6)
            continue
        path, turn = _entry(summary, "ee_path_deviation"), _entry(summary, "ee_orientation_path_deviation")
        limits, monitor = _entry(summary, "joint_position_limits"), summary.get("task_pd") or {}
        rows.append([
            str(joint),
            "yes" if summary["completed"] else f"no, to {num(summary['t_end_s'], 3)} s ({_stop(summary)})",
            num(path.get("reached"), 2), num(turn.get("reached"), 2),
            f"{num(limits.get('ratio'), 4)} (joint {limits.get('at_joint')})",
            num(monitor.get("sigma_min"), 3), num(summary.get("peak_active_torque_Nm"), 3),
            why(summary),
        ])  # fmt: skip
    body = [
        "track-ee (Section 5.1.1) prescribes the ee position along its arc and its orientation along the "
        "geodesic: 6 task rows.  With one joint failed free, SSRMS has 6 active joints.  From rest the "
        "momentum stays zero, and with tau_b = tau_P = 0 the ee acceleration is a 6 x 6 map of the active "
        "torques (the exact M_etau, eq 63) plus terms of the state.  Where that map is invertible, the "
        "reference fixes the torques and so the whole motion from rest: **it is the only motion that tracks "
        "the ee pose exactly.**  `--planner task-pd` with the exact model realizes it (its error obeys "
        "e'' + K_D e' + K_P e = 0 from e(0) = 0), and it reports where the map becomes singular.",
        "",
        "So where that motion leaves the joint range, or meets a singular map, no planner tracks the pose "
        "exactly inside the range.  The targets are tolerances (1 cm and 0.1 deg), and motions within them "
        "that differ from the exact one exist; this page does not bound how far they can differ, so it is the "
        "reason the atlas's track-ee row misses, measured, not a proof for every motion inside the tolerances.  "
        "The exception is joint 7: free-swinging, it keeps the ee's spin about z7 at zero (link 7 is "
        "axisymmetric about z7), and `fsjf.motion.passive_spin` proves how much the ee must turn, chattering "
        "inside the 0.1 deg tube, to follow a geodesic that turns about z7 (the row's reason).",
        "",
    ]
    body += table(
        ["passive", "ran to the end", "ee path [m]", "ee orientation [deg]", "joint range use",
         "smallest singular value", "peak torque [N m]", "why"],
        rows, align="l" + "r" * 6 + "l",
    )  # fmt: skip
    body += [
        "",
        "The ee path and orientation columns are the largest deviations from the reference under the "
        "physics, at the scenario's samples; the joint range use is the worst joint's (1 is on the limit).  "
        "Past a near-singular instant the run is damped least squares, no longer the exact motion, and the "
        "stiff dynamics there make how far it gets depend on the machine (the run's 120 s wall-time budget); "
        "the first near-singular time and everything before it do not.  "
        "The [atlas](atlas.md)'s track-ee row gives what the planners reach instead.",
    ]
    return header("Exact tracking of track-ee", "exact-tracking", ctx, commands) + body


__all__ = ["JOINTS", "exact_tracking", "why"]
