"""Scenario runs judged by the zero-torque physics (issue 5's acceptance checks)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.motion.passive_pd import PassivePD
from fsjf.scenarios import known_scenarios, load_scenario, runner
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import scenario_dir


@pytest.fixture(scope="module")
def runs():
    return {}


def _run(runs, name, planner):
    if (name, planner) not in runs:
        runs[name, planner] = run_scenario(load_scenario(name), planner)
    return runs[name, planner]


def test_pd_regulate_follows_the_closed_form(runs):
    run = _run(runs, "pd-regulate", "exact")
    s = run.summary
    assert s["pd"]["closed_form_max_deviation"][0]["max"] < 1e-4
    assert s["pd"]["closed_form_max_deviation"][0]["unit"] == "deg"
    assert abs(s["passive"][0]["final"] - (-30.0)) < 0.1 and s["passive"][0]["unit"] == "deg"
    # the headline is the physics: its last sample
    assert s["passive"][0]["final"] == pytest.approx(np.degrees(run.physics.q[-1, 7]), abs=1e-12)
    # the settling time of the simulation is the one of e'' + K_D e' + K_P e = 0
    assert s["pd"]["settling_time_s"] == s["pd"]["closed_form_settling_time_s"]
    assert s["completed"] and s["t_end_s"] == 40.0
    assert s["momentum_drift"] < 1e-6  # momentum scale ~1e4 SI: 1e-10 relative


@pytest.mark.parametrize("name", sorted(n for n in known_scenarios() if not load_scenario(n).events))
def test_exact_planner_meets_the_physics(runs, name):
    s = _run(runs, name, "exact").summary
    deviation = s["plan_deviation"]
    if deviation is None:  # a PD run has no plan: its reference is the closed form of eq 82
        assert load_scenario(name).kind == "pd"
        assert max(r["max"] for r in s["pd"]["closed_form_max_deviation"]) <= 0.05, s["pd"]
    else:
        assert max(r["max"] for r in deviation["passive"]) <= 0.05, deviation
        if deviation["ee_max_m"] is not None:
            assert deviation["ee_max_m"] <= 1e-3
    assert s["status"] == 0
    # the verdict judges the physics: its passive angles are the replay's final angles
    for entry in s["task"]:
        if "joint" in entry:
            k = s["passive_joints"].index(entry["joint"])
            assert entry["reached"] == pytest.approx(s["passive"][k]["final"], abs=1e-9)
    task = {entry["name"]: entry for entry in s["task"]}
    missed = {n for n, e in task.items() if not e["met"]}
    # the exact plan leaves the arc near the singularity (DLS): missed, not hidden
    expected = {"ee_path_deviation", "ee_orientation_path_deviation"} if name == "track-ee" else set()
    assert missed - {"joint_position_limits"} == expected, s["task"]
    assert s["title"].endswith(" passive") and s["task_met"] is (not missed)
    # the joint-limit target is the physics' limit use, |q - mid-range| / half-range, recomputed here
    run = _run(runs, name, "exact")
    q = run.physics.q[:, [run.robot.q_index(j) for j in run.robot.joint_numbers]]
    lower, upper = run.robot.limits.lower_rad, run.robot.limits.upper_rad
    use = (np.abs(q - 0.5 * (lower + upper)) / (0.5 * (upper - lower))).max()
    assert task["joint_position_limits"]["error"] == pytest.approx(use, rel=1e-12)
    assert task["joint_position_limits"]["met"] == bool(use <= 1.0)


def test_exact_planner_switches_to_second_order_for_joint_4(runs):
    s = _run(runs, "regulate-passive", "exact").summary
    assert "second-order" in s["method"]
    assert any("[4]" in note for note in s["notes"])
    assert [r["final"] for r in s["passive"]] == pytest.approx([-30.0, -30.0], abs=0.05)


@pytest.mark.parametrize("name", ["regulate-passive", "track-ee-and-regulate"])
def test_paper_planner_reports_its_replay_errors(runs, name):
    s = _run(runs, name, "paper").summary
    assert "paper" in s["method"]
    # the plan meets its own target, the physics does not: both are reported
    targets = [r["target"] for r in s["passive"]]
    assert [r["plan_final"] for r in s["passive"]] == pytest.approx(targets, abs=1e-3)
    assert max(r["max"] for r in s["plan_deviation"]["passive"]) > 1.0
    assert s["plan_passive_effort_required_max"] > 0.0
    # the plan's passive angles meet the target, the physics' do not: the verdict is the physics'
    missed = [e for e in s["task"] if "joint" in e and not e["met"]]
    assert missed and s["task_met"] is False
    for entry in missed:
        k = s["passive_joints"].index(entry["joint"])
        assert entry["error"] == pytest.approx(abs(s["passive"][k]["final"] - targets[k]), abs=1e-9)
        assert entry["error"] == pytest.approx(s["passive"][k]["final_error"], abs=1e-12)


CLI_BAD_INPUTS = [
    (["run", "nope"], "known scenarios: " + ", ".join(sorted(known_scenarios()))),
    (["run", "pd-regulate", "--planner", "magic"], "invalid choice"),
]


@pytest.fixture(scope="module")
def cli_runs(tmp_path_factory):
    """``{"run": (proc, out), "bad": [proc, ...], "span": proc}``: ``fsjf run pd-regulate
    --json`` into ``out``, each ``CLI_BAD_INPUTS`` case, and pd-regulate with a zero
    duration, all in one fresh interpreter, as ``python -m fsjf`` would run them."""
    folder = tmp_path_factory.mktemp("cli")
    out = folder / "run"
    short = folder / "short.toml"
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    short.write_text(text.replace("duration_s = 40.0", "duration_s = 0.0"))
    run, *bad, span = run_fresh(
        [
            ["run", "pd-regulate", "--out", str(out), "--json"],
            *(argv for argv, _ in CLI_BAD_INPUTS),
            ["run", str(short)],
        ],
        cwd=folder,
    )
    return {"run": (run, out), "bad": bad, "span": span}


def test_cli_run_writes_outputs(cli_runs):
    proc, out = cli_runs["run"]
    summary = json.loads(proc.stdout)
    missed = [e["name"] for e in summary["task"] if not e["met"]]
    # auto adds eq 78's joint-range term to eq 82: every joint stays in its range (the paper's
    # law, --planner exact, turns joint 2 to -361 deg: tests/scenarios/planners/test_pd_task.py)
    assert missed == [] and summary["task_met"] is True and summary["planner_requested"] == "auto"
    assert proc.returncode == 0 and "warning" not in proc.stderr, proc.stderr
    for key in (
        "scenario",
        "planner",
        "passive_joints",
        "passive",
        "ee_final_m",
        "base_attitude_change_deg",
        "passive_effort_max",
        "momentum_drift",
        "peak_active_torque_Nm",
        "wall_s",
    ):
        assert key in summary
    assert set(summary["passive"][0]) == {
        "joint",
        "type",
        "unit",
        "target",
        "final",
        "final_error",
        "plan_final",
    }
    assert json.loads((out / "summary.json").read_text()) == summary | {"files": summary["files"]}
    assert (out / "result.npz").is_file() and list(out.glob("*.png"))


@pytest.mark.parametrize(("argv", "needle"), CLI_BAD_INPUTS)
def test_cli_bad_input(cli_runs, argv, needle):
    proc = cli_runs["bad"][CLI_BAD_INPUTS.index((argv, needle))]
    assert proc.returncode == 2 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_cli_bad_time_span(cli_runs):
    proc = cli_runs["span"]
    assert proc.returncode == 2 and "duration_s" in proc.stderr


#: The time [s] at which the injected torque of the next test is singular.
T_SINGULAR = 0.4


class _SingularPD(PassivePD):
    """The scenario's controller plus ``1 / |T_SINGULAR - t|`` N m on every active joint:
    the active rates grow like ``-log|T_SINGULAR - t|``, infinite at T_SINGULAR, so no
    integrator can pass that time (solve_ivp stops with status -1, its step size below
    the spacing of floats).  Finite everywhere else."""

    def __call__(self, t, q, v):
        gap = abs(T_SINGULAR - t)
        return super().__call__(t, q, v) + (1.0 / gap if gap > 0.0 else np.inf)


@pytest.mark.slow  # the integrator runs into a torque singularity: ~10 s; make test-slow (and .ci/run) runs it
def test_a_failed_integration_is_reported_not_hidden(tmp_path, monkeypatch, capsys):
    """A run whose integration stops early (here deterministically, at a torque
    singularity) says so: ``completed`` false, ``t_end_s`` before the singularity, the
    solver's status and message, a 'truncated run' warning in summary.json and on
    stderr, the files still written, and the CLI exits 1."""
    scenario = tmp_path / "short.toml"
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    scenario.write_text(text.replace("duration_s = 40.0", "duration_s = 1.0"))
    monkeypatch.setattr(runner, "PassivePD", _SingularPD)
    monkeypatch.setattr(runner, "SIM_TOL", 1e-8)  # the singularity stops it either way; faster
    out = tmp_path / "fail"
    status = main(["run", str(scenario), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert status == 1
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads(captured.out)["completed"] is False
    assert summary["completed"] is False
    assert summary["t_end_s"] < T_SINGULAR
    assert summary["status"] == -1 and "step size" in summary["message"]
    # in words, with the time: never the integrator's message alone
    assert summary["stop_reason"].startswith(f"the integrator failed at t = {summary['t_end_s']:.4g} s")
    assert "too stiff" in summary["stop_reason"] and summary["task_met"] is False
    assert any("truncated run" in w for w in summary["warnings"])
    assert "stopped at t =" in captured.err and "truncated run" in captured.err
    assert (out / "result.npz").is_file()


def test_python_errors_name_the_parameter_not_the_flag():
    from fsjf.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError) as info:
        run_scenario("pd-regulate", planner="Paper")
    assert str(info.value).startswith("planner='Paper'") and "--" not in str(info.value)
    with pytest.raises(InvalidArgumentError, match="base key 'base_mas_kg'"):
        run_scenario("pd-regulate", base={"base_mas_kg": 100.0})
    with pytest.raises(InvalidArgumentError, match="base_mass_kg=100.0 needs base_inertia_kg_m2"):
        run_scenario("pd-regulate", base={"base_mass_kg": 100.0})


def test_robot_path_is_a_deprecated_name_of_robot():
    from fsjf.scenarios.runner import scenario_robot

    scenario = load_scenario("regulate-passive")
    robot = scenario_robot(scenario, "ssrms")
    assert robot.base_mass_kg == 100.0  # the scenario's [base]
    assert scenario_robot(scenario, robot, base="paper-heavy").base_mass_kg == 1e6
    with pytest.warns(DeprecationWarning, match="robot_path"), pytest.raises(Exception, match="planner"):
        run_scenario("pd-regulate", "magic", robot_path="ssrms")  # warned, then refused early
