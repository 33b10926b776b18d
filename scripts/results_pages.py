"""The pages of ``scripts/results.py``: each function runs its commands and returns the page's lines.

A page function takes a :class:`results_common.Context` (its header's facts), a temporary
directory for the commands' ``--out`` directories and the figures directory, and returns
``(lines, figures)``.  A failing command or a missed target is written into the page (it is a
result); only an exception here means the page could not be made.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from results_common import (
    ROOT,
    Command,
    Context,
    fixed,
    fsjf,
    header,
    num,
    run,
    table,
    yes_no,
)

# ------------------------------------------------------------------------------ reproduction

TABLES = {
    "table3": "Table 3: joint 1 passive",
    "table4": "Table 4: joint 1 passive, joints 4 and 7 locked",
}


def _verdict(matches, value) -> str:
    if value is None:
        return "n/a"
    return "match" if matches else "differs"


def reproduction(ctx: Context, tmp: Path, figures: Path) -> list[str]:
    commands, body = [], []
    body += [
        "The paper's single-state indices (Tables 3 and 4) against ours, in the paper form (the "
        'equations as printed) and the exact form (what the physics gives; DESIGN.md, "Two forms"). '
        "State: q = [-50, -170, 150, -60, 130, 170, 0] deg, base at the origin, m_0 = 100 kg, "
        "I_0 = diag(100) kg m^2, joint 1 passive. 'match': within 10 % of the printed value "
        "(or both below 1e-15). Values to 4 significant digits.",
        "",
    ]
    for name, title in TABLES.items():
        cmd = fsjf("reproduce", name, "--json")
        commands.append(cmd)
        body += [f"## {title}", ""]
        try:
            rows = json.loads(cmd.stdout)["rows"] if cmd.ok else None
        except (ValueError, KeyError):
            rows = None
        if rows is None:
            body += [f"**The command failed** (`{cmd.shown}`): {cmd.failure_note()}", ""]
            continue
        pm = sum(bool(r["paper_form_matches"]) for r in rows)
        em = sum(bool(r["exact_form_matches"]) for r in rows)
        body += [
            f"Paper form matches {pm} of {len(rows)} printed values; exact form {em} of {len(rows)}.",
            "",
        ]
        body += table(
            ["index", "printed", "ours: paper form", "", "ours: exact form", ""],
            [
                [
                    f"`{r['name']}`",
                    num(r["printed"]),
                    num(r["paper_form"]),
                    _verdict(r["paper_form_matches"], r["paper_form"]),
                    num(r["exact_form"]),
                    _verdict(r["exact_form_matches"], r["exact_form"]),
                ]
                for r in rows
            ],
            "lrrlrl",
        )
        reasons = [r for r in rows if r.get("reason")]
        if reasons:
            body += ["", "Why they differ:", ""]
            body += [f"- `{r['name']}`: {r['reason']}" for r in reasons]
        body.append("")
    return header("Reproduction of the paper's Tables 3 and 4", "reproduction", ctx, commands) + body


# --------------------------------------------------------------------------------- scenarios

#: The paper's five task scenarios (Section 5), in the paper's order.
SCENARIOS = (
    ("track-ee", "5.1.1"),
    ("regulate-passive", "5.1.2"),
    ("track-ee-and-regulate", "5.1.3"),
    ("regulate-fixed-attitude", "5.1.4"),
    ("pd-regulate", "5.2.2"),
)
SCENARIO_NAMES = tuple(name for name, _ in SCENARIOS)


def load_json(path: Path):
    """The JSON in ``path``, or ``None`` where it is missing or not JSON."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _worst(task: list[dict]):
    judged = [t for t in task if t.get("ratio") is not None]
    return max(judged, key=lambda t: t["ratio"]) if judged else None


def _target_rows(task: list[dict]) -> list[list[str]]:
    rows = []
    for t in task:
        where = []
        if t.get("joint") is not None:
            where.append(f"joint {t['joint']}")
        if t.get("at_joint") is not None:
            where.append(f"at joint {t['at_joint']}")
        if t.get("time_s") is not None:
            where.append(f"t = {fixed(t['time_s'], 2)} s")
        rows.append(
            [
                f"`{t['name']}`" + (f" ({', '.join(where)})" if where else ""),
                num(t.get("wanted")),
                num(t.get("reached"), 6),
                num(t.get("error")),
                num(t.get("tolerance")),
                num(t.get("ratio")),
                yes_no(t.get("met")),
                str(t.get("unit", "")),
            ]
        )
    return rows


def _ocp_line(ocp: dict) -> str | None:
    if not ocp:
        return None
    parts = [f"solver {ocp.get('solver', '-')}", f"{ocp.get('knots', '-')} knots"]
    parts.append(f"{ocp.get('iterations', '-')} iterations")
    parts.append(f"converged {yes_no(ocp.get('converged'))}")
    if ocp.get("constrained"):
        parts.append(f"hard constraints feasible {yes_no(ocp.get('constrained_feasible'))}")
        parts.append(f"executed plan {ocp.get('executed_plan', '-')}")
    if ocp.get("kkt") is not None:
        parts.append(f"KKT {num(ocp['kkt'], 3)}")
    return "OCP: " + ", ".join(parts)


def scenarios(ctx: Context, tmp: Path, figures: Path, *, names=SCENARIO_NAMES) -> list[str]:
    commands, runs = [], []
    for name, section in SCENARIOS:
        if name not in names:
            continue
        out = tmp / name
        cmd = fsjf("run", name, "--out", str(out), "--quiet", tmp=tmp)
        commands.append(cmd)
        runs.append((name, section, cmd, load_json(out / "summary.json"), out))
    body = [
        "Each scenario as shipped, `fsjf run NAME` with the default planner (`auto`), judged under the "
        "zero-torque physics (pin.aba and DOP853; tau_P = 0 on every passive joint). A scenario that "
        "misses a target is a result, not an error: `task met` says so, and the exit code is 1. "
        "Ratios are error / tolerance (met when <= 1); values to 4 significant digits. The wall "
        "time is the command's, imports and figures included (it varies with the machine's load).",
        "",
        "## Summary",
        "",
    ]
    rows = []
    for name, section, cmd, s, _ in runs:
        if s is None:
            rows.append(
                [
                    f"[{name}](#{name})",
                    section,
                    "-",
                    "**command failed**",
                    f"{cmd.returncode}",
                    "-",
                    "-",
                    "-",
                    fixed(cmd.wall_s, 1),
                ]
            )
            continue
        w = _worst(s.get("task", []))
        planner = f"{s.get('planner_requested', '-')} -> {s.get('planner', '-')}"
        met = sum(bool(t.get("met")) for t in s.get("task", []))
        rows.append(
            [
                f"[{name}](#{name})",
                section,
                planner,
                f"{yes_no(s.get('task_met'))} ({met} of {len(s.get('task', []))} targets)",
                str(cmd.returncode),
                "-" if w is None else f"`{w['name']}` {num(w['ratio'])}",
                num(s.get("momentum_drift"), 2),
                num(s.get("peak_active_torque_Nm")),
                fixed(cmd.wall_s, 1),
            ]
        )
    body += table(
        [
            "scenario",
            "paper",
            "planner",
            "task met",
            "exit",
            "worst target (ratio)",
            "momentum drift",
            "peak active torque [N m]",
            "wall [s]",
        ],
        rows,
        "llllrlrrr",
    )
    for name, _section, cmd, s, out in runs:
        body += ["", f"## {name}", ""]
        if s is None:
            body += [f"**The command failed** (`{cmd.shown}`), no summary.json: {cmd.failure_note()}"]
            continue
        body += [f"{s.get('title', name)}.", ""]
        body += [
            f"- **Task met:** {yes_no(s.get('task_met'))} (exit {cmd.returncode}); completed {yes_no(s.get('completed'))}"
            + (f", stopped: {s['stop_reason']}" if s.get("stop_reason") else "")
        ]
        body += [
            f"- **Planner:** {s.get('planner_requested', '-')} -> {s.get('planner', '-')}: {s.get('planner_reason') or '-'}"
        ]
        body += [f"- **Method:** {s.get('method', '-')}"]
        body += [
            f"- **Passive joints:** {s.get('passive_joints')}; active {s.get('active_joints')}; base {num(s.get('base_mass_kg'))} kg"
        ]
        for p in s.get("passive") or []:
            unit = p.get("unit", "")
            if p.get("target") is None:
                body.append(f"- Passive joint {p['joint']}: no target; final {num(p.get('final'), 6)} {unit}")
            else:
                body.append(
                    f"- Passive joint {p['joint']}: target {num(p.get('target'), 6)} {unit}, final "
                    f"{num(p.get('final'), 6)} {unit}, |error| {num(p.get('final_error'))} {unit}"
                )
        if s.get("ee_final_error_m") is not None:
            body.append(f"- End effector: final error {num(s['ee_final_error_m'])} m")
        measured = [
            f"momentum drift {num(s.get('momentum_drift'), 2)}",
            f"peak active torque {num(s.get('peak_active_torque_Nm'))} N m",
        ]
        if s.get("base_attitude_change_deg") is not None:
            measured.append(f"base rotated {num(s['base_attitude_change_deg'])} deg")
        effort = [f"joint {e['joint']} {num(e['max'])}" for e in s.get("passive_effort_max") or []]
        if effort:
            measured.append("largest applied passive effort " + ", ".join(effort) + " N m")
        body.append("- **Physics:** " + "; ".join(measured))
        pd = s.get("pd") or {}
        if pd:
            dev = ", ".join(
                f"joint {d['joint']} {num(d['max'], 3)} {d.get('unit', '')}"
                for d in pd.get("closed_form_max_deviation") or []
            )
            body.append(
                f"- PD law: K_P {num(pd.get('kp'))}, K_D {num(pd.get('kd'))}; settling time {num(pd.get('settling_time_s'))} s "
                f"(closed form {num(pd.get('closed_form_settling_time_s'))} s) into the {num(pd.get('settle_band_deg'))} deg band; "
                f"largest deviation from the closed form {dev or '-'}"
            )
        ocp = _ocp_line(s.get("ocp") or {})
        if ocp:
            body.append(f"- {ocp}")
        for w in s.get("warnings") or []:
            body.append(f"- Warning: {w}")
        for n in s.get("notes") or []:
            body.append(f"- Note: {n}")
        body += ["", "Targets, judged under the physics:", ""]
        body += table(
            ["target", "wanted", "reached", "error", "tolerance", "ratio", "met", "unit"],
            _target_rows(s.get("task", [])),
            "lrrrrrll",
        )
        pngs = copy_run_figures(out, figures / "scenarios" / name)
        if pngs:
            body.append("")
            body += [f"![{name}: {png.rsplit('.', 1)[0]}](figures/scenarios/{name}/{png})" for png in pngs]
    body.append("")
    notes = []
    if tuple(names) != SCENARIO_NAMES:
        notes.append(
            f"**Subset:** only {', '.join(names)} (`--scenarios`); the paper's five are {', '.join(SCENARIO_NAMES)}."
        )
    notes.append(
        "**Figures** are those `fsjf run` drew; they are replaced only when the run's physics trajectory "
        "changed (their titles quote the solve times of the run that drew them)."
    )
    return header("The paper's five task scenarios", "scenarios", ctx, commands, notes) + body


#: The sidecar file that holds the fingerprint of the run a figure directory was drawn from.
FINGERPRINT = "source.sha256"


def trajectory_fingerprint(out: Path) -> str | None:
    """SHA-256 over result.npz's trajectory arrays (t, q, v, tau) and the figure names, or None."""
    import hashlib

    import numpy as np

    try:
        with np.load(out / "result.npz", allow_pickle=False) as z:
            digest = hashlib.sha256()
            for key in ("t", "q", "v", "tau"):
                a = np.ascontiguousarray(z[key], dtype=np.float64)
                digest.update(key.encode() + str(a.shape).encode() + a.tobytes())
    except (OSError, KeyError, ValueError):
        return None
    for png in sorted(p.name for p in out.glob("*.png")):
        digest.update(png.encode())
    return digest.hexdigest()


def copy_run_figures(out: Path, dest: Path) -> list[str]:
    """Copy a run's PNGs into ``dest`` unless ``dest`` holds the figures of the same trajectory
    already (so a re-run does not rewrite figures whose only change is a solve time in the title).
    Only files this script wrote there (listed in the stamp) are replaced or removed.
    Returns the figure names, sorted."""
    pngs = sorted(p.name for p in out.glob("*.png"))
    if not pngs:
        return []
    fp = trajectory_fingerprint(out)
    stamp = dest / FINGERPRINT
    # the stamp: the fingerprint, then the figures this script wrote there (only those are replaced)
    stamped = stamp.read_text().split() if stamp.exists() else []
    if fp is not None and stamped[:1] == [fp] and all((dest / p).exists() for p in pngs):
        return pngs
    dest.mkdir(parents=True, exist_ok=True)
    for old in stamped[1:]:
        if old not in pngs:
            (dest / old).unlink(missing_ok=True)
    for png in pngs:
        shutil.copyfile(out / png, dest / png)
    if fp is not None:
        stamp.write_text("\n".join([fp, *pngs]) + "\n")
    return pngs


# ------------------------------------------------------------------------------------- atlas

#: The atlas run on the page: SSRMS's single failures over the default four planning scenarios.
ATLAS_JOBS = "2"


def _home(path: str) -> str:
    home = str(Path.home())
    return "~" + path[len(home) :] if path.startswith(home + "/") else path


def singles_atlas(tmp: Path, *, use_cache: bool = True) -> tuple[Command, Path]:
    """``fsjf atlas --failures singles`` with :data:`ATLAS_JOBS` jobs into ``tmp/atlas``, over the
    cell cache unless ``use_cache`` is false: (the command, its output directory)."""
    out = tmp / "atlas"
    args = ["atlas", "--failures", "singles", "--jobs", ATLAS_JOBS, "--out", str(out), "--quiet"]
    if not use_cache:
        args.append("--no-cache")
    return fsjf(*args, tmp=tmp), out


def atlas(ctx: Context, tmp: Path, figures: Path, *, use_cache: bool = True) -> list[str]:
    # here, not at the top: importing the atlas loads the scenario runner, which a bad
    # command line (exit 2) should not wait for
    from fsjf.scenarios.studies.atlas import STATUSES
    from fsjf.scenarios.studies.atlas_report import map_rows, set_label

    cmd, out = singles_atlas(tmp, use_cache=use_cache)
    report = load_json(out / "atlas.json")
    notes = []
    if report is not None and report.get("cache"):
        c = report["cache"]
        n = len(report["cells"])
        notes.append(
            f"**Source of the cells:** {c['reused']} of {n} cells were taken from the atlas cell cache "
            f"(`{_home(c['dir'])}`), {c['ran']} ran now. A cached cell is the record stored by the run that "
            "computed it, numbers and wall time included; its key covers every fsjf source file, the "
            "scenario, the robot, the budget and the numerical libraries' versions, so it is reused only "
            "for unchanged code. `--atlas-no-cache` runs every cell (when none came from the cache, "
            '"this run took" below is the time all of them took).'
        )
    elif report is not None:
        notes.append("**Source of the cells:** every cell ran now (`--no-cache`).")
    if report is not None:
        budget = sum("budget" in (r.get("reason") or "") for r in report["cells"])
        notes.append(
            f"**Load matters:** {budget} of {len(report['cells'])} cells had a solve or run cut by its wall-time "
            "budget (their reasons say so); such a cell's verdict depends on the machine's load when it ran."
        )
    body = [
        "What can still be done after each single free-swinging failure: SSRMS's seven joints, each "
        "alone passive (the failure set replaces the scenario's passive joints), over the four planning "
        "scenarios, planner `auto`, 60 s wall budget per cell, judged under the zero-torque physics. "
        "✓ met, ✗ missed, ∅ infeasible (decided before running), ! failed (the cell raised or its worker "
        "died). In the map, as `fsjf atlas` prints it and the heat map shows it, the number is the worst "
        "error / tolerance over the task's targets (met when <= 1), then the planner used, `+limits` where "
        "a joint limit was crossed too, and what the tube search found (feasible at X cm, no tube feasible, "
        "tube search cut by budget; nearly feasible: CSQP's last iterate ran, and no tube was searched); the Cells "
        "table's ratio counts each limit's use as well (1 is at the limit).",
        "",
    ]
    if report is None:
        body += [f"**The command failed** (`{cmd.shown}`), no atlas.json: {cmd.failure_note()}", ""]
        return header("Failure atlas: single failures", "atlas", ctx, [cmd], notes) + body
    if not cmd.ok:
        body += [
            f"**The command exited {cmd.returncode}** (a cell failed); the cells it wrote are below.",
            "",
        ]
    counts = report["counts"]
    cells = {(r["scenario"], tuple(r["failure_set"])): r for r in report["cells"]}
    sets = [tuple(s) for s in report["failure_sets"]]
    body += [
        f"**{len(report['cells'])} cells:** "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in STATUSES)
        + f"; robot {report['robot']}, planner {report['planner']}, budget {num(report['max_wall_s_per_cell'])} s a cell; "
        f"this run took {fixed(report['total_wall_s'], 1)} s; the cells' own wall times sum to "
        f"{fixed(sum(r.get('wall_s') or 0.0 for r in report['cells']), 1)} s, their CPU times (the solves' forked processes included) to "
        f"{fixed(sum(r.get('cpu_s') or 0.0 for r in report['cells']), 1)} s.",
        "",
        "## Map",
        "",
    ]
    rows = map_rows(report)  # the CLI's own words for each cell
    body += table(["scenario \\ passive joint"] + [set_label(s) for s in sets], rows, "l" + "r" * len(sets))
    png = out / "atlas.png"
    if png.exists():
        figures.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, figures / "atlas.png")
        body += ["", "![failure atlas heat map](figures/atlas.png)"]
    body += ["", "## Cells", ""]
    detail = []
    for name in report["scenarios"]:
        for s in sets:
            r = cells.get((name, s))
            if r is None:
                continue
            detail.append(
                [
                    name,
                    set_label(s),
                    r["status"],
                    r.get("planner") or "-",
                    f"`{r['worst_target']}`" if r.get("worst_target") else "-",
                    num(r.get("worst_ratio"), 3),
                    yes_no(r.get("limits_met")),
                    num(r.get("peak_active_torque_Nm"), 3),
                    num(r.get("solver_iterations")),
                    fixed(r.get("wall_s"), 1),
                    "cache" if r.get("cached") else "now",
                ]
            )
    body += table(
        [
            "scenario",
            "passive",
            "status",
            "planner",
            "worst target",
            "ratio",
            "in joint range",
            "peak torque [N m]",
            "iterations",
            "wall [s]",
            "ran",
        ],
        detail,
        "lllllrlrrrl",
    )
    not_met = [
        cells[(n, s)]
        for n in report["scenarios"]
        for s in sets
        if (n, s) in cells and cells[(n, s)]["status"] != "met"
    ]
    if not_met:
        body += ["", "## Why cells were not met", ""]
        for r in not_met:
            why = r.get("error") if r["status"] == "failed" else r.get("reason")
            body.append(f"- **{r['scenario']}, joint {set_label(r['failure_set'])}** ({r['status']}): {why}")
    body.append("")
    return header("Failure atlas: single failures", "atlas", ctx, [cmd], notes) + body


# ------------------------------------------------------------------------------------ robust

#: (label, slug, flags): the two studies on the page, both on pd-regulate with pd and smc.
ROBUST_STUDIES = (
    # (heading, slug, flags, trials (None: --robust-trials), controllers, seed)
    ("Table 2 base, nominal plant (no uncertainty, no payload, no disturbance)", "nominal",
     ["--mass-uncertainty", "0", "--payload-kg", "0", "--disturbance-Nm", "0"], 1, "pd,smc", 0),
    ("Table 2 base, perturbed plants: 20 % mass uncertainty, 20 kg unknown payload, 0.5 N m disturbances",
     "perturbed", ["--mass-uncertainty", "0.2", "--payload-kg", "20", "--disturbance-Nm", "0.5"], None,
     "pd,smc", 0),
    ("light base (100 kg), nominal model, 0.5 N m disturbances: the sliding-mode design's margin",
     "light-nominal", ["--base", "paper-light", "--mass-uncertainty", "0", "--payload-kg", "0",
                       "--disturbance-Nm", "0.5"], 20, "smc", 1),
    ("light base (100 kg), 20 % mass uncertainty, 20 kg unknown payload, 0.5 N m disturbances, "
     "with and without identification (`--identify`)", "light-identify",
     ["--base", "paper-light", "--mass-uncertainty", "0.2", "--payload-kg", "20", "--disturbance-Nm", "0.5",
      "--identify"], None, "pd,smc", 0),
)  # fmt: skip


def _stat(d: dict | None, keys=("median", "p95", "max"), digits: int = 3) -> str:
    if not d:
        return "-"
    return " / ".join(num(d.get(k), digits) for k in keys)


def robust(ctx: Context, tmp: Path, figures: Path, *, trials: int = 10) -> list[str]:
    commands, body = [], []
    body += [
        "The paper's PD law (eq 82) against sliding-mode control (`smc`), both designed on the nominal "
        "robot and run closed loop on plants drawn around it (`fsjf robust pd-regulate`: joint 1 passive, "
        "to -30 deg in 40 s, on the Table 2 base or the paper's light base). A trial meets its target when "
        "the passive joint ends within the scenario's 0.1 deg band under the plant's physics. Trials are "
        "seeded, so a re-run draws the same plants. The perturbed studies run "
        f"{trials} trials per controller to keep `make results` short (the issue's studies: 100; "
        "`--robust-trials N`). With `--identify`, `pd+id` and `smc+id` are the same controllers built on "
        "the model identified from an excitation of each trial's plant (the [guide](../robust.md)).",
        "",
    ]
    for label, slug, flags, fixed_trials, controllers, seed in ROBUST_STUDIES:
        n = fixed_trials or trials
        out = tmp / f"robust-{slug}"
        cmd = fsjf(
            "robust", "pd-regulate", "--controller", controllers, *flags, "--trials", str(n), "--seed",
            str(seed), "--jobs", "2", "--out", str(out), "--quiet", tmp=tmp,
        )  # fmt: skip
        commands.append(cmd)
        body += [f"## {label[0].upper()}{label[1:]}", ""]
        report = load_json(out / "robust.json")
        if report is None:
            body += [f"**The command failed** (`{cmd.shown}`), no robust.json: {cmd.failure_note()}", ""]
            continue
        u, d = report.get("uncertainty", {}), report.get("disturbance", {})
        base = report.get("nominal_base", {})
        body += [
            f"{report['trials']} trial(s) per controller, seed {report['seed']}; mass uncertainty {num(u.get('mass'))}, "
            f"payload {num(u.get('payload_kg'))} kg, disturbance bounds: base force {num(d.get('base_force_N'))} N, "
            f"base moment {num(d.get('base_torque_Nm'))} N m, joint torques {num(d.get('joint_torque_Nm'))} N m; "
            f"nominal base m_0 {num(base.get('base_mass_kg'))} kg. Exit {cmd.returncode}.",
            "",
        ]
        rows = []
        for name in sorted(report.get("controllers", {})):
            c = report["controllers"][name]
            st = c.get("settling_time_s") or {}
            rows.append(
                [
                    name,
                    f"{c['task_met']}/{c['trials']} ({fixed(100 * c['success_rate'], 0)} %)",
                    str(c.get("completed", "-")),
                    _stat(c.get("final_error_deg")),
                    f"{_stat(st, ('median', 'max'))} ({st.get('never', '-')})",
                    _stat(c.get("peak_torque_Nm"), ("median", "max")),
                    _stat(c.get("chattering_Nm_per_s"), ("median", "max")),
                ]
            )
        body += table(
            ["controller", "success", "completed", "final error median / p95 / max [deg]",
             "settling median / max [s] (never)", "peak torque median / max [N m]",
             "chattering median / max [N m/s]"],
            rows,
            "lrrrrrr",
        )  # fmt: skip
        smc = report.get("smc_design")
        if smc:
            body += [
                "",
                f"smc design: lambda {num(smc.get('lam'))} 1/s, switching gain {num(smc.get('switching_gain'))}, "
                f"estimated gain error {num(smc.get('gain_error'))}, boundary-layer error phi/lambda "
                f"{num(smc.get('nominal_boundary_layer_error_deg'))} deg, null-space damping "
                f"{num(smc.get('null_space_damping'))} 1/s; the band is covered by the design's claim: "
                f"{yes_no(smc.get('band_covered'))}.",
            ]
        excitation = {
            k: c["excitation"] for k, c in report.get("controllers", {}).items() if "excitation" in c
        }
        if excitation:
            kind, e = sorted(excitation.items())[0]
            body += [
                "",
                f"The excitation ({kind}; each `+id` trial runs its own): {num(e['duration_s'].get('median'))} s; "
                f"the base turns by up to {_stat(e['base_peak_turn_deg'], ('median', 'max'))} deg (median / max) "
                f"and ends {_stat(e['base_turn_deg'], ('median', 'max'))} deg off, displaced by "
                f"{_stat(e['base_displacement_m'], ('median', 'max'))} m; the passive joint moves by "
                f"{_stat(e['passive_excursion_deg'], ('median', 'max'))} deg; peak torque "
                f"{_stat(e['peak_torque_Nm'], ('median', 'max'))} N m.",
            ]
            unusable = {k: c.get("not_positive_definite", 0) for k, c in report["controllers"].items()}
            if any(unusable.values()):
                body += [
                    "",
                    "Identified models not positive definite at the task's start (no controller built, not "
                    "met): " + ", ".join(f"{k} {v}" for k, v in sorted(unusable.items()) if v) + ".",
                ]
        png = out / "robust.png"
        if png.exists():
            figures.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(png, figures / f"robust-{slug}.png")
            body += ["", f"![final errors per controller, {slug}](figures/robust-{slug}.png)"]
        body.append("")
    return header("Robustness: PD against sliding-mode control", "robust", ctx, commands) + body


# -------------------------------------------------------------------------------- benchmarks

#: (script, arguments, what it measures): the benchmarks on the page, in this order.
BENCHMARKS = (
    ("scripts/bench.py", ["--quick"],
     "global-index machinery: batched vs single-state accuracy, us per state, 1 vs 2 workers, "
     "`fsjf global` wall time, Sobol' vs random (`--quick`: 3 repeats, fewer states)"),
    ("scripts/bench_ocp.py", ["--cases", "j1,j1+j4", "--repeats", "3"],
     "OCP solve time per 40 s scenario, RK4 vs Euler knots, open loop vs feedback errors (the two "
     "regulate-passive cases; the script's default adds the 100-knot and joint-4 ee cases)"),
    ("scripts/bench_csqp.py", ["--knots", "50", "--repeats", "3"],
     "the two-stage constrained solve (soft FDDP, then CSQP) on track-ee-and-regulate, 50 knots, "
     "and its plan under the physics (the script's default adds 100 knots)"),
    ("scripts/bench_cli_start.py", [],
     "start-up time of the `fsjf` command"),
)  # fmt: skip


def benchmarks(ctx: Context, tmp: Path, figures: Path) -> list[str]:
    commands, body = [], []
    body += [
        "Each benchmark script's own report, verbatim (they print text, not JSON). Timings are medians "
        "over repeats on a shared machine: read them with the load average in the header. The settings "
        "are chosen to keep `make results` short; each section says how to run the full benchmark.",
        "",
    ]
    for script, args, what in BENCHMARKS:
        body += [f"## `{script}`", "", f"{what[0].upper()}{what[1:]}.", ""]
        if args:
            body += [f"The full benchmark: `python {script}` (this page runs `{' '.join(args)}`).", ""]
        if not (ROOT / script).exists():
            body += [f"**Not run:** `{script}` does not exist at this commit.", ""]
            continue
        cmd = run([sys.executable, script, *args], tmp)
        commands.append(cmd)
        body += [
            f"`{cmd.shown}`: exit {cmd.returncode if cmd.error is None else '-'}, {fixed(cmd.wall_s, 1)} s wall.",
            "",
        ]
        if not cmd.ok:
            body += [f"**The benchmark failed:** {cmd.failure_note()}", ""]
        out = cmd.stdout.rstrip()
        if out:
            body += ["```text", out.replace(str(tmp), "$TMP"), "```", ""]
    return header("Benchmarks", "benchmarks", ctx, commands) + body
