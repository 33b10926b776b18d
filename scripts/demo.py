"""`make demo`: the main job, from a fresh clone (see the README's quick start).

1. the SSRMS model summary (paper Tables 1-2, the 100 kg base of Section 5);
2. the Table 3 reproduction: printed values against ours, paper and exact forms;
3. `pd-regulate` (Section 5.2.2) on the true zero-torque physics;
4. `regulate-passive` (Section 5.1.2) with both planners side by side: how the paper's
   plan fares under true physics, and what the exact planner does instead;
5. everything written under out/ (figures, result.npz, summary.json, replay.html),
   listed at the end.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fsjf.cli import main as fsjf_main
from fsjf.scenarios import load_scenario
from fsjf.scenarios.outputs import write_outputs
from fsjf.scenarios.runner import run_scenario
from fsjf.viz import write_replay_html

OUT = Path("out")  # created by main()


def _banner(text: str) -> None:
    print(f"\n== {text} " + "=" * max(0, 74 - len(text)))


def _side_by_side(paper: dict, exact: dict) -> None:
    def values(summary: dict, key: str) -> list:
        return [record[key] for record in summary["passive"]]

    def deviation(summary: dict) -> list:
        return [record["max"] for record in summary["plan_deviation"]["passive"]]

    def effort(summary: dict):
        return summary["plan_passive_effort_required_max"]

    rows = [
        ("method", paper["method"], exact["method"]),
        ("passive target [deg]", values(paper, "target"), values(exact, "target")),
        ("plan final [deg]", values(paper, "plan_final"), values(exact, "plan_final")),
        ("physics final [deg]", values(paper, "final"), values(exact, "final")),
        ("physics - target [deg]", values(paper, "final_error"), values(exact, "final_error")),
        ("max |physics - plan| [deg]", deviation(paper), deviation(exact)),
        ("plan's passive torque [N m]", effort(paper), effort(exact)),
        ("base rotation [deg]", paper["base_attitude_change_deg"], exact["base_attitude_change_deg"]),
        ("task met under the physics", str(paper["task_met"]), str(exact["task_met"])),
    ]

    def fmt(x):
        if isinstance(x, list):
            return "[" + ", ".join(f"{v:.3f}" for v in x) + "]"
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)

    print(f"{'':30}{'paper planner':>44}  {'exact planner':>44}")
    for label, a, b in rows:
        print(f"{label:30}{fmt(a):>44}  {fmt(b):>44}")


def _missed(label: str, summary: dict) -> None:
    """One line per target the physics missed (the verdict of summary.json)."""
    for line in (w for w in summary["warnings"] if "missed under the physics" in w):
        print(f"  {label}: {line}")


def main() -> int:
    start = time.perf_counter()
    OUT.mkdir(exist_ok=True)
    written: list[Path] = []
    _banner("SSRMS model (Tables 1-2; base m_0 = 100 kg, I_0 = diag(100) kg m^2)")
    status = fsjf_main(["info", "--base-mass", "100", "--base-inertia", "100,100,100"])
    _banner("Table 3 reproduction: printed vs ours (paper form, exact form)")
    status |= fsjf_main(["reproduce", "table3"])

    _banner("pd-regulate (Section 5.2.2): PD control of free-swinging joint 1, true physics")
    pd = run_scenario(load_scenario("pd-regulate"), "exact")
    written += write_outputs(pd, OUT / "pd-regulate", html_writer=write_replay_html)
    s = pd.summary
    print(
        f"joint 1: -50 -> {s['passive'][0]['final']:.4f} deg (target -30); matches the closed form of "
        f"e'' + K_D e' + K_P e = 0 to {s['pd']['closed_form_max_deviation'][0]['max']:.1e} deg; settles within 0.1 deg "
        f"at {s['pd']['settling_time_s'][0]} s (paper: 28.1 s); simulation {s['wall_s']:.2f} s"
    )
    print(f"task met under the physics: {s['task_met']}")
    _missed("pd-regulate", s)

    _banner("regulate-passive (Section 5.1.2): joints 1 and 4 passive, both planners")
    runs = {}
    for planner in ("paper", "exact"):
        runs[planner] = run_scenario(load_scenario("regulate-passive"), planner)
        written += write_outputs(runs[planner], OUT / f"regulate-passive-{planner}")
    _side_by_side(runs["paper"].summary, runs["exact"].summary)
    for note in runs["exact"].summary["notes"]:
        print(f"  exact planner: {note}")
    for planner in ("paper", "exact"):
        _missed(f"{planner} planner", runs[planner].summary)

    _banner("written")
    for path in written:
        print(f"  {path}")
    print(f"demo finished in {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
