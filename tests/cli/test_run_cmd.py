"""``fsjf run``: verdicts under the physics, exit statuses, files written, bad input."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from fsjf.cli import main
from fsjf.scenarios.spec import scenario_dir


def _lines(text: str) -> list[str]:
    return [line for line in text.strip().splitlines() if line]


def _short_pd(tmp_path, duration_s: float = 2.0):
    """pd-regulate cut to ``duration_s``: the PD cannot bring joint 1 from -50 to -30 deg in 2 s."""
    path = tmp_path / "short-pd.toml"
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    path.write_text(text.replace("duration_s = 40.0", f"duration_s = {duration_s}"))
    return path


def test_a_met_task_exits_0_with_no_warning(tmp_path, capsys):
    """tests/data/prismatic-pd.toml brings passive prismatic joint 3 to 0.1 m within 1 mm in
    12 s and stays in every joint's range: every target met, exit 0, nothing warned.  (The
    figures are left out, --no-figures, to keep the test fast; the verdict does not read them.)"""
    import numpy as np

    from fsjf.robot.model import load_robot

    data = Path(__file__).resolve().parents[1] / "data"
    out = tmp_path / "run"
    argv = [
        "run",
        str(data / "prismatic-pd.toml"),
        "--robot",
        str(data / "arm4_prismatic.urdf"),
        "--no-figures",
    ]
    status = main([*argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert status == 0
    assert summary["completed"] and summary["task_met"] is True and all(e["met"] for e in summary["task"])
    assert "warning" not in captured.err
    robot = load_robot(data / "arm4_prismatic.urdf")
    q3 = np.load(out / "result.npz")["q"][-1, robot.q_index(3)]  # the physics' final joint 3 [m]
    assert abs(q3 - 0.1) <= 0.001


def test_a_missed_target_warns_exits_1_and_still_writes_the_files(tmp_path, capsys):
    out = tmp_path / "run"
    status = main(["run", str(_short_pd(tmp_path)), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert status == 1
    assert json.loads((out / "summary.json").read_text()) == summary
    assert (out / "result.npz").is_file() and list(out.glob("*.png"))
    entry, limits = summary["task"]  # the passive target, then the joint-limit target
    assert limits["name"] == "joint_position_limits" and limits["met"]  # 2 s: within the range
    assert summary["completed"] and summary["task_met"] is False and not entry["met"]
    # judged on the physics: the final angle of joint 1 is what the simulation reached
    assert entry["reached"] == pytest.approx(summary["passive"][0]["final"], abs=1e-12)
    assert entry["error"] == pytest.approx(abs(entry["reached"] - (-30.0)), abs=1e-12)
    assert entry["error"] > entry["tolerance"] == 0.1
    warnings = [line for line in _lines(captured.err) if "warning" in line]
    assert len(warnings) == 1 and "passive_final_joint_1 missed" in warnings[0]


@pytest.fixture(scope="module")
def joint_4_exact(tmp_path_factory):
    """The exact planner's PD fallback with joint 4 passive (the full 40 s), attempted although
    the ee target is out of reach (``--attempt-infeasible``)."""
    out = tmp_path_factory.mktemp("p4") / "run"
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        status = main(
            [
                "run",
                "track-ee-and-regulate",
                "--passive",
                "4",
                "--planner",
                "exact",
                "--attempt-infeasible",
                "--out",
                str(out),
                "--json",
            ]
        )
    return status, json.loads(std.getvalue()), err.getvalue(), out


def test_an_unreachable_ee_target_stops_before_planning_and_says_so(tmp_path, capsys):
    out = tmp_path / "run"  # with its figures: the one run whose record is a single sample
    argv = ["run", "track-ee-and-regulate", "--passive", "4"]
    status = main([*argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert status == 1 and summary["task_met"] is False and summary["completed"] is False
    assert summary["planner"] is None and summary["t_end_s"] == 0.0  # nothing was solved or run
    assert "out of reach" in summary["stop_reason"] and "--attempt-infeasible" in summary["stop_reason"]
    assert any("not run" in line and "infeasible for any planner" in line for line in _lines(captured.err))
    assert json.loads((out / "summary.json").read_text())["task_met"] is False
    # the figures of a run that never started are drawn too (a single sample at t = 0)
    figures = sorted(p.name for p in out.glob("*.png"))
    assert figures and figures == sorted(Path(f).name for f in summary["files"] if f.endswith(".png"))


@pytest.mark.slow  # the full 40 s PD fallback through the CLI: ~10 s; make test-slow (and .ci/run) runs it
def test_the_pd_fallback_misses_the_ee_target_and_says_so(joint_4_exact):
    status, summary, err, out = joint_4_exact
    assert status == 1 and summary["task_met"] is False and summary["completed"]
    assert "fallback" in summary["method"]
    task = {e["name"]: e for e in summary["task"]}
    assert set(task) == {
        "ee_final_position",
        "ee_path_deviation",
        "passive_final_joint_4",
        "joint_position_limits",
    }
    ee = task["ee_final_position"]
    assert not ee["met"] and ee["wanted"] == [4.0, 2.0, 3.0]
    assert ee["reached"] == pytest.approx(summary["ee_final_m"], abs=1e-12)  # the physics' end pose
    assert ee["error"] > 1.0  # metres away: the fallback regulates joint 4 only
    assert task["passive_final_joint_4"]["met"]  # what it does address, it meets
    assert any("target ee_final_position missed" in line for line in _lines(err))
    assert "joint 4 passive" in summary["title"] and "joint 1" not in summary["title"]
    assert json.loads((out / "summary.json").read_text())["task_met"] is False


def test_a_tiny_wall_budget_stops_the_run_reports_and_exits_1(tmp_path, capsys):
    out = tmp_path / "cut"  # --no-figures: what is checked is the stop and its report
    argv = ["run", "pd-regulate", "--max-wall-s", "0.001", "--no-figures"]
    status = main([*argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert status == 1
    assert summary["completed"] is False and summary["task_met"] is False and summary["t_end_s"] < 40.0
    assert summary["status"] == -2 and "wall-time budget" in summary["message"]
    assert any("wall-time budget of 0.001 s ran out" in w for w in summary["warnings"])
    assert "ran out" in captured.err and (out / "summary.json").is_file()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--passive", "1,2,3,4,5,6,7", "--target-deg=0,0,0,0,0,0,0"], "no active joint"),
        (["--max-wall-s", "0"], "--max-wall-s"),
        (["--max-wall-s", "nan"], "--max-wall-s"),
        (
            ["--knot-interval-s", "0"],
            "--knot-interval-s=0.0 is not allowed: expected an interval in (0, 40] s",
        ),
        (["--knot-interval-s", "-1"], "--knot-interval-s=-1.0"),
        (
            ["--knot-interval-s", "41"],
            "--knot-interval-s=41.0 is not allowed: expected an interval in (0, 40] s",
        ),
        (
            ["--knot-interval-s", "0.7"],
            "--knot-interval-s=0.7 is not allowed: expected an interval that divides",
        ),
        # joint-mode events: the run [0, 40] s, joints 1..7, modes, one per joint and instant;
        # each error names the option and the text as typed
        (["--event=-1:3:free"], "--event='-1:3:free' is not allowed: expected T:J:MODE"),
        (["--event=41:3:free"], "--event='41:3:free' is not allowed: expected T:J:MODE, e.g. 12:3:free"),
        (["--event=41:3:free"], "41 s is outside the run [0, 40] s"),
        (["--event=12:9:free"], "--event='12:9:free' is not allowed: expected T:J:MODE"),
        (["--event=12:9:free"], "joint 9 is not in 1..7"),
        (["--event=12:0:free"], "--event='12:0:free' is not allowed"),
        (["--event=12:3:broken"], "one of active, free, locked"),
        (["--event=12:3"], "T:J:MODE"),
        (
            ["--event=5:3:free", "--event=5:3:locked"],
            "--event='5:3:locked' is not allowed: expected one event",
        ),
        ([f"--event={k}:{k}:free" for k in range(2, 8)], "no active joint"),
        (["--event=12:1:locked", "--event=13:1:locked"], "--event='13:1:locked' is not allowed"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, argv, needle):
    status = main(["run", "pd-regulate", "--out", str(tmp_path / "x"), *argv])
    err = capsys.readouterr().err
    assert status == 2 and needle in err and len(_lines(err)) == 1, err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--planner", "magic"], "argument --planner: invalid choice: 'magic'"),
        (["--knots", "abc"], "argument --knots: expected a whole number, got 'abc'"),
        (["--knots", "2.5"], "argument --knots: expected a whole number, got '2.5'"),
        (["--tau-max", "lots"], "argument --tau-max: expected a number, got 'lots'"),
        (["--knot-interval-s", "1s"], "argument --knot-interval-s: expected a number, got '1s'"),
        (["--no-such-option"], "unrecognized arguments: --no-such-option"),
        (["--knots", "5", "--knot-interval-s", "1"], "not allowed with argument --knots"),
        (["--no-figures=yes"], "argument --no-figures: ignored explicit argument 'yes'"),
    ],
)
def test_argparse_errors_are_one_line_and_exit_2(capsys, argv, needle):
    with pytest.raises(SystemExit) as info:  # argparse's own checks: choices, types, options
        main(["run", "pd-regulate", *argv])
    err = capsys.readouterr().err
    assert info.value.code == 2 and needle in err and "--help" in err, err
    assert len(_lines(err)) == 1 and "usage:" not in err, err


def test_a_nan_ee_target_in_a_scenario_file_is_refused(tmp_path, capsys):
    path = tmp_path / "nan.toml"
    text = scenario_dir().joinpath("track-ee-and-regulate.toml").read_text()
    path.write_text(text.replace("ee_target_m = [4.0, 2.0, 3.0]", "ee_target_m = [nan, 2.0, 3.0]"))
    status = main(["run", str(path), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert status == 2 and len(_lines(err)) == 1
    assert "'plan.ee_target_m': expected finite numbers" in err


@pytest.mark.slow  # a CLI event run with its re-plan: ~6 s; make test-slow (and .ci/run) runs it
def test_an_event_on_the_command_line_runs_with_events(tmp_path, capsys):
    """--event on a short pd-regulate: joint 2 goes free at 1 s; the record says so."""
    out = tmp_path / "run"
    status = main(["run", str(_short_pd(tmp_path)), "--event", "1:2:free", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert status == 1 and summary["task_met"] is False  # 2 s: joint 1 short of its target, as above
    (event,) = summary["events"]
    assert (event["t_s"], event["joint"], event["old_mode"], event["new_mode"]) == (1.0, 2, "active", "free")
    assert event["velocity_jump_norm"] == 0.0 and "without_recovery" in summary
    assert (out / "events_joints.png").is_file() and (out / "events_momentum_energy.png").is_file()


def test_no_refine_reaches_the_ocp_settings():
    from fsjf.cli.main import get_argument_parser
    from fsjf.cli.run_cmd import ocp_overrides

    parser = get_argument_parser()
    assert (
        ocp_overrides(parser.parse_args(["run", "regulate-passive", "--no-refine"]), 40.0)["refine"] is False
    )
    assert ocp_overrides(parser.parse_args(["run", "regulate-passive"]), 40.0)["refine"] is None  # the file's


def test_an_exceeded_urdf_velocity_limit_is_a_missed_target_naming_the_joint(tmp_path, capsys):
    """Issue 22's case: a URDF joint limited to 0.01 rad/s that the run drives faster."""
    import numpy as np
    from conftest import ssrms_urdf_with_limits

    urdf = ssrms_urdf_with_limits(tmp_path, 1, f"velocity_limit_deg_s = {float(np.degrees(0.01))!r}")
    capsys.readouterr()  # what fsjf urdf printed
    out = tmp_path / "run"  # --no-figures: the verdict reads the physics, not the figures
    argv = ["run", str(_short_pd(tmp_path)), "--robot", str(urdf), "--no-figures"]
    status = main([*argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert status == 1 and summary["task_met"] is False
    entries = {e["name"]: e for e in summary["task"]}
    assert entries["joint_position_limits"]["met"]  # 2 s: inside the range; the rate alone misses
    velocity = entries["joint_velocity_limits"]
    rate = np.load(out / "result.npz")["v"][:, 6]  # joint 1's rate [rad/s] (6 base rows first)
    worst = int(np.argmax(np.abs(rate)))
    assert not velocity["met"] and velocity["at_joint"] == 1
    assert velocity["reached"] == pytest.approx(np.degrees(abs(rate[worst])), rel=1e-9)  # [deg/s]
    assert velocity["ratio"] == pytest.approx(abs(rate[worst]) / 0.01, rel=1e-9) and velocity["ratio"] > 1
    assert velocity["time_s"] == pytest.approx(np.load(out / "result.npz")["t"][worst])
    warned = [line for line in captured.err.splitlines() if "joint_velocity_limits" in line]
    assert len(warned) == 1 and "joint 1" in warned[0]


def test_no_figures_writes_no_png_and_drops_an_earlier_runs(tmp_path, capsys, monkeypatch):
    """--no-figures: result.npz and summary.json, no PNG, and summary["files"] names none; into
    an earlier run's directory it removes that run's figures (fsjf's files it no longer writes)
    and keeps the user's.  (The earlier run's figures are stand-ins under the real names: what
    is tested is which files the re-run leaves, not what a figure shows.)"""
    import fsjf.scenarios.outputs as outputs
    from fsjf.fileio import MANIFEST
    from fsjf.scenarios.figures import figure_names

    def stand_ins(run, out_dir):
        paths = [Path(out_dir) / name for name in figure_names(run)]
        for path in paths:
            path.write_bytes(b"\x89PNG stand-in")
        return paths

    out, scenario = tmp_path / "run", str(_short_pd(tmp_path))
    with monkeypatch.context() as patch:
        patch.setattr(outputs, "scenario_figures", stand_ins)
        main(["run", scenario, "--out", str(out)])
    assert list(out.glob("*.png"))  # the run to be replaced has figures
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    status = main(["run", scenario, "--no-figures", "--out", str(out), "--json"])  # the real writer
    summary = json.loads(capsys.readouterr().out)
    assert status == 1  # 2 s: joint 1 short of its target, as above
    assert summary["files"] == [str(out / "result.npz"), str(out / "summary.json")]
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [MANIFEST, "notes.txt", "result.npz", "summary.json"]
    )
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "summary.json").read_text()) == summary
