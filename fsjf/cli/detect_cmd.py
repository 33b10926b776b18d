"""``fsjf detect RESULT.npz``: which joint failed, when, and how sure, from a run's telemetry.

The record's commanded and applied torques (``tau_cmd``, ``tau``), joint angles and rates and
base rates go through the momentum observer (:mod:`fsjf.diagnosis`) as an operator would see
them: sampled at ``--rate-hz``, with seeded noise, through a model off by
``--mass-uncertainty``; the levels come from the record's fault-free twin
(:mod:`fsjf.diagnosis.record`).  Prints each fault (joint, kind, detection time, lost
fraction, confidence), the joints whose loss is not detectable yet, and, where the record has
its true events, the delay.  ``--out DIR`` writes ``detect.json`` and ``residuals.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fsjf.cli.options import add_observer_options, number_arg, observer_options, output_dir
from fsjf.errors import InvalidArgumentError
from fsjf.fileio import OutputKind

#: What ``fsjf detect --out`` writes (here, not in fsjf.scenarios.outputs: importing that
#: module loads the scenario runner, which ``fsjf detect`` does not need).
DETECT_OUTPUT = OutputKind("detect", "detect.json", frozenset({"detect.json", "residuals.png"}))


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf detect`` parser: description, options and ``func``."""
    parser.description = (
        "Fault detection and isolation from a result's telemetry: the generalized-momentum residual "
        "of every joint against its level (set on the record's fault-free twin), with sensor noise "
        "and model error as given.  Exit 0 when the file could be judged (faults or none)."
    )
    parser.add_argument("result", metavar="RESULT.npz", help="a result file of fsjf run (with tau_cmd)")
    parser.add_argument(
        "--rate-hz", type=number_arg, default=None, metavar="F",
        help="telemetry rate [Hz] (default: the record's own; its sample times must be the record's)",
    )  # fmt: skip
    add_observer_options(parser)
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="noise and model seed (default 0)")
    parser.add_argument(
        "--robot", default=None, metavar="PATH", help="URDF (or robot name) to use instead of the result's"
    )
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--out", type=Path, default=None, help="write detect.json and residuals.png here")
    parser.set_defaults(func=run)


def _settings(args: argparse.Namespace):
    from fsjf.diagnosis.record import RecordSettings

    if args.rate_hz is not None and not (math.isfinite(args.rate_hz) and args.rate_hz > 0.0):
        raise InvalidArgumentError("--rate-hz", args.rate_hz, "a rate > 0 Hz")
    if args.seed < 0:
        raise InvalidArgumentError("--seed", args.seed, "a whole number >= 0")
    return RecordSettings(rate_hz=args.rate_hz, seed=args.seed, **observer_options(args))


def run(args: argparse.Namespace) -> int:
    from fsjf.diagnosis.record import diagnose_record
    from fsjf.sim.results import load_result
    from fsjf.viz.replay_data import robot_for_result

    settings = _settings(args)
    out = None if args.out is None else output_dir(args.out, args.out, DETECT_OUTPUT)
    result = load_result(args.result)
    if result.tau_cmd is None:
        raise InvalidArgumentError(
            args.result,
            "<no tau_cmd>",
            "a result with the commanded torques tau_cmd (run the scenario again)",
        )
    robot = robot_for_result(result, urdf=args.robot)
    try:
        report = diagnose_record(robot, result, settings)
    except InvalidArgumentError as exc:
        if exc.name in ("rate_hz",):
            raise InvalidArgumentError("--rate-hz", args.rate_hz, exc.allowed) from None
        raise
    events = list(result.metadata.get("mode_events") or [])
    text = report_dict(report, events, settings)
    if out is not None:
        _write(out, report, events, text)
    if args.json:
        print(json.dumps(text, indent=2, allow_nan=False))
    else:
        print(format_report(text))
    return 0


def report_dict(report, events: list, settings) -> dict:
    """The report (``DiagnosisReport.as_dict``) with the settings and, per fault, the true
    event of its joint and the delay [s] where the record has one."""
    out = report.as_dict()
    out["settings"] = {k: getattr(settings, k) for k in settings.__dataclass_fields__}
    out["true_events"] = [{k: e.get(k) for k in ("t_s", "joint", "old_mode", "new_mode")} for e in events]
    for fault in out["faults"]:
        # the joint's last failure (to free or locked) before the detection: release-regulate-lock's
        # joint 4 becomes free at 0 s and locks at 12.69 s, and a lock found at 12.77 s is the latter
        truth = [
            e
            for e in events
            if e.get("joint") == fault["joint"]
            and e.get("new_mode") != "active"
            and float(e["t_s"]) <= fault["detected_s"]
        ]
        fault["true_event"] = (
            None if not truth else {"t_s": truth[-1]["t_s"], "new_mode": truth[-1]["new_mode"]}
        )
        fault["delay_s"] = None if not truth else fault["detected_s"] - float(truth[-1]["t_s"])
    return out


def format_report(r: dict) -> str:
    lines = []
    for f in r["faults"]:
        frac = "" if f["fraction_lost"] is None else f", lost fraction {f['fraction_lost']:.3f}"
        late = (
            ""
            if f["delay_s"] is None
            else f" ({f['delay_s']:.3f} s after it became {f['true_event']['new_mode']})"
        )
        lines.append(
            f"joint {f['joint']}: {f['kind']}, detected at {f['detected_s']:.3f} s{late}, onset "
            f"{f['onset_s']:.3f} s{frac}, confidence {f['confidence']:.2f} ({f['channel']} channel)"
        )
    if not r["faults"]:
        lines.append("no fault detected")
    for u in r["not_detectable"]:
        lines.append(f"joint {u['joint']}: not detectable yet ({u['reason']})")
    for c in r.get("coupled", []):
        lines.append(
            f"joint {c['joint']}: crossed its level from {c['onset_s']:.3f} s (at most {c['peak_ratio']:.3g} "
            "times it), coupled to the isolated fault through the model error, not a fault of its own"
        )
    if r["base_alarms"]:
        lines.append(f"base rows above their level (a model error or an external wrench): {r['base_alarms']}")
    levels = ", ".join(f"{k}: {v:.3g}" for k, v in r["levels_nm"].items())
    lines.append(f"levels [N m] {levels}; persistence {r['persistence_s']:g} s")
    if r.get("smoothed_levels_nm"):
        smoothed = ", ".join(f"{k}: {v:.3g}" for k, v in r["smoothed_levels_nm"].items())
        lines.append(f"smoothed channel (K_S {r['smoothing_per_s']:g} /s) levels [N m] {smoothed}")
    return "\n".join(lines)


def _write(out: Path, report, events: list, text: dict) -> None:
    from fsjf.fileio import write_output_files
    from fsjf.viz.mass_sweep_figure import figure_png_bytes
    from fsjf.viz.residual_figure import residual_figure

    png = figure_png_bytes(residual_figure(report, events))
    files = {"detect.json": json.dumps(text, indent=2, allow_nan=False) + "\n", "residuals.png": png}
    for path in write_output_files(out, files, DETECT_OUTPUT):
        print(f"wrote {path}", file=sys.stderr)


__all__ = ["DETECT_OUTPUT", "build_parser", "format_report", "report_dict", "run"]
