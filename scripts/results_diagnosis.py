"""The fault-detection page of ``scripts/results.py``: the study ``fsjf fdi`` (faulty against
fault-free trials, with noise and model error) and ``scripts/fdi_noise.py`` (how much rate noise
the momentum observer stands, on fail-during-track's task)."""

from __future__ import annotations

import json
import shutil
import statistics
import sys
from pathlib import Path

from results_common import Context, fsjf, header, num, run, yes_no

#: The study's options: issue 25's (100 faulty and 100 fault-free trials, 10 % model error,
#: rate noise 1e-5 rad/s = 5.73e-4 deg/s, angle noise a tenth of it), and the first four
#: faulty trials run to the task's end with their recoveries (two re-plans each).
FDI_FLAGS = (
    "--trials", "100", "--mass-uncertainty", "0.1", "--noise-deg-s", "5.73e-4", "--noise-deg", "5.73e-5",
    "--seed", "0", "--recover", "4", "--jobs", "2",
)  # fmt: skip


def _median(values: list) -> str:
    return num(statistics.median(values), 3) if values else "-"


def _study_lines(report: dict) -> list[str]:
    """What fdi.md does not say: delays by kind, isolation margins, and the not-detectable
    faults by joint."""
    faulty = [t for t in report["trials"] if t["kind"] == "faulty"]
    found = [t for t in faulty if t["detected"]]
    by_mode = {
        mode: [t["delay_s"] for t in found if t["mode"] == mode]
        for mode in sorted({t["mode"] for t in found})
    }
    ratios = [t["isolation_ratio"] for t in found if t["isolated"] and t["isolation_ratio"] is not None]
    quiet: dict[int, int] = {}
    for t in faulty:
        if t["not_detectable"]:
            quiet[t["joint"]] = quiet.get(t["joint"], 0) + 1
    lines = [
        "- Delay median by kind: "
        + ", ".join(f"{mode} {_median(d)} s ({len(d)} detected)" for mode, d in by_mode.items())
        + ".",
        f"- Isolation ratio against the runner-up, over the isolated faults: min {num(min(ratios), 3) if ratios else '-'}, "
        f"median {_median(ratios)}.",
        "- Not detectable, by joint: "
        + (", ".join(f"joint {j}: {n}" for j, n in sorted(quiet.items())) or "none")
        + ".",
        "- Detected first on the smoothed channel: "
        f"{sum(1 for t in found if t.get('detected_channel') == 'smoothed')} of {len(found)}.",
        f"- Coupled rows (other joints that crossed their level, listed and not reported as faults): in "
        f"{sum(1 for t in found if t['coupled'])} of {len(found)} detected faults.",
    ]
    for r in report.get("recoveries", []):
        runs = r["runs"]
        errors = ", ".join(
            f"{name} {num(runs[name]['ee_final_error_m'], 3)} m" for name in sorted(runs) if name in runs
        )
        lines.append(
            f"- Recovery trial {r['trial']}: joint {r['joint']} {r['mode']} at {num(r['t_fail_s'], 4)} s, "
            f"detected {yes_no(r['detected'])} (delay {num(r['delay_s'], 3)} s, isolation right: "
            f"{yes_no(r['isolation_correct'])}); ee error at the end: {errors}."
            + ("" if r.get("completed", True) else f" The detected run did not complete: {r.get('message')}.")
        )
    return lines


def diagnosis(ctx: Context, tmp: Path, figures: Path) -> list[str]:
    commands, body = [], []
    body += [
        "The momentum observer on telemetry at 100 Hz (the [guide](../diagnosis.md)): each row of the "
        "generalized-momentum residual is a first-order filter (K_O = 5 /s) of the torque its joint did "
        "not get, and a second channel passes it through a second pole (K_S = 5 /s), whose level stands "
        "rate noise.  Levels are 3 x the fault-free maximum of each channel plus a floor.",
        "",
        "## The study: random failures during fail-during-track",
        "",
    ]
    out = tmp / "fdi"
    cmd = fsjf("fdi", *FDI_FLAGS, "--out", str(out), "--quiet", tmp=tmp)
    commands.append(cmd)
    try:
        report = json.loads((out / "fdi.json").read_text())
        table = (out / "fdi.md").read_text().splitlines()
    except (OSError, ValueError):
        body += [f"**The command failed** (`{cmd.shown}`), no fdi.json: {cmd.failure_note()}", ""]
    else:
        body += table + [""] + _study_lines(report) + [""]
        png = out / "fdi.png"
        if png.exists():
            figures.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(png, figures / "fdi-delays.png")
            body += ["![detection delays](figures/fdi-delays.png)", ""]
    body += [
        "## How much noise it stands",
        "",
        "On fail-during-track's task, to 17 s: the smallest torque loss from 12 s on that each joint's row "
        "shows within 1 s (bisected, levels from 3 fault-free noise draws, a fresh draw must raise no "
        "alarm), and the real failure of joint 3 at 12 s.  Rate noise on the joint and base angular rates, "
        "angle noise a tenth of it.",
        "",
    ]
    for flags, label in (
        ((), "both channels (the defaults)"),
        (("--smoothing", "0"), "the raw residual only"),
    ):
        noise = run([sys.executable, "scripts/fdi_noise.py", *flags], tmp)
        commands.append(noise)
        body += [f"### {label[0].upper()}{label[1:]}", ""]
        rows = [line for line in noise.stdout.splitlines() if line.startswith("|")]
        if noise.returncode != 0 or not rows:
            body += [f"**The command failed** (`{noise.shown}`): {noise.failure_note()}", ""]
            continue
        body += rows + [""]
    return header("Fault detection and isolation", "diagnosis", ctx, commands) + body


__all__ = ["FDI_FLAGS", "diagnosis"]
