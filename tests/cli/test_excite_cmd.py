"""``fsjf excite NAME``: a 6 s excitation recorded on a plant with a 20 kg payload, from rest,
its momentum zero under the plant's parameters stored in the record; the summary is the
record's; a directory holding a user's file is refused before any work, a re-run keeps the
user's files; every bad input is one line with exit 2 and nothing written."""

from __future__ import annotations

import contextlib
import io
import json
import shutil

import numpy as np
import pinocchio as pin
import pytest
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.fileio import MANIFEST
from fsjf.identify.excitation import Excitation
from fsjf.identify.regressor import body_columns, parameter_vector, with_parameters
from fsjf.scenarios import load_scenario
from fsjf.scenarios.runner import initial_configuration
from fsjf.sim.results import load_result
from fsjf.viz.replay_data import robot_for_result

COMMAND = ["excite", "pd-regulate", "--base", "paper-light", "--duration-s", "6"]


def _main_captured(argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def excited(tmp_path_factory):
    """(status, stdout, stderr, the output directory) of the command line above (~5 s)."""
    out = tmp_path_factory.mktemp("excite") / "ex"
    return (*_main_captured([*COMMAND, "--out", str(out)]), out)


@pytest.fixture(scope="module")
def record(excited):
    """(the loaded result, its robot (the nominal model), the plant its metadata describes)."""
    result = load_result(excited[-1] / "result.npz")
    robot = robot_for_result(result)
    return result, robot, with_parameters(robot, result.metadata["plant_parameters"])


def _largest_momentum(robot, result, arm_only: bool = False) -> float:
    largest = 0.0
    for q, v in zip(result.q, result.v, strict=True):
        v = np.concatenate([np.zeros(6), v[6:]]) if arm_only else v
        h = pin.computeCentroidalMomentum(robot.model, robot.data, q, v)
        largest = max(largest, float(np.linalg.norm(np.concatenate([h.linear, h.angular]))))
    return largest


def test_excite_writes_the_record_and_its_summary(excited):
    status, stdout, stderr, out = excited
    assert status == 0, stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(["result.npz", "excite.json", MANIFEST])
    (line,) = stdout.strip().splitlines()
    assert line.startswith("excitation of joints [2, 3, 4, 5, 6, 7] for 6 s: condition number ")
    assert line.endswith("inside the joint range") and "OUTSIDE" not in line
    assert f"wrote {out / 'result.npz'}, {out / 'excite.json'}" in stderr and "warning" not in stderr


def test_the_record_is_a_run_from_rest_of_a_plant_with_the_payload(record):
    result, robot, plant = record
    assert robot.base_mass_kg == 100.0 and np.allclose(robot.base_inertia_kg_m2, 100.0 * np.eye(3))
    q0 = initial_configuration(robot, load_scenario("pd-regulate"))
    assert np.array_equal(result.q[0], q0) and np.all(result.v[0] == 0.0) and result.status == 0
    assert result.t[-1] == pytest.approx(6.0) and np.allclose(np.diff(result.t), 0.01)
    assert result.tau_cmd is not None and np.all(result.tau_cmd[:, :7] == 0.0)  # base, free joint 1
    nominal, truth = parameter_vector(robot), parameter_vector(plant)
    body = body_columns(robot, 7)
    assert truth[body[0]] == pytest.approx(nominal[body[0]] + 20.0, rel=1e-12)  # the payload
    assert np.array_equal(np.delete(truth, body), np.delete(nominal, body))  # nothing else changed
    # the momentum stays zero under the stored plant, not under the nominal model
    arm = _largest_momentum(plant, result, arm_only=True)
    assert arm > 100.0 and _largest_momentum(plant, result) < 1e-9 * arm
    assert _largest_momentum(robot, result) > 1.0


def test_the_summary_describes_the_motion_recorded(excited, record):
    out = excited[-1]
    result, robot, _ = record
    summary = json.loads((out / "excite.json").read_text())
    assert summary == result.metadata["excitation"]
    assert summary["completed"] and summary["inside_joint_range"]
    assert summary["scenario"] == "pd-regulate" and summary["passive"] == [1]
    assert summary["joints"] == [2, 3, 4, 5, 6, 7] and summary["duration_s"] == 6.0
    assert summary["payload_kg"] == 20.0 and summary["mass_uncertainty"] == 0.0 and summary["seed"] == 0
    assert 1.0 <= summary["condition_number"] < 1e3  # 24 measured
    rates = np.abs(result.v[:, 6:]).max(axis=0)  # joints 1..7
    assert summary["peak_joint_rate_rad_s"] == dict(zip(map(str, range(1, 8)), rates.tolist(), strict=True))
    assert summary["peak_torque_Nm"] == np.abs(result.tau[:, 6:]).max() and summary["peak_torque_Nm"] > 0
    angles = result.q[:, [robot.q_index(j) for j in summary["joints"]]]
    assert np.array_equal(np.array(summary["start_rad"]), angles[0])
    excitation = Excitation(
        tuple(summary["joints"]),
        np.array(summary["start_rad"]),
        np.array(summary["amplitudes_rad"]),
        summary["duration_s"],
    )
    assert excitation.amplitudes_rad.shape == (6, 3)  # the default 3 harmonics
    # the recorded joints followed that motion: joint 7 (a payload 40 times its inertia) within
    # 0.38 deg measured, the others within 0.045 deg, against excursions of 2-3 deg
    lag = np.degrees(np.abs(angles - excitation.series(result.t)[0]).max(axis=0))
    assert np.all(lag < 1.0) and np.all(lag[:-1] < 0.2)
    # the default --max-rate 0.05 rad/s: joints 2-6 reached 0.0502-0.0514, joint 7 (the lagging
    # wrist) 0.061 measured
    assert np.all(rates[1:-1] <= 1.05 * 0.05) and rates[-1] <= 1.5 * 0.05


def test_a_directory_holding_a_users_file_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    d = tmp_path / "d"
    d.mkdir()
    (d / "excite.json").write_text("{}\n")
    (d / "thesis.tex").write_text("x\n")

    def no_work(*args, **kwargs):
        raise AssertionError("the excitation was designed although --out is refused")

    monkeypatch.setattr("fsjf.scenarios.studies.identification.design_excitation", no_work)
    status = main([*COMMAND, "--out", str(d)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert f"--out='{d}' is not allowed" in err[0] and "thesis.tex" in err[0], err
    assert {p.name: p.read_text() for p in d.iterdir()} == {"excite.json": "{}\n", "thesis.tex": "x\n"}


def test_a_rerun_replaces_fsjfs_files_and_keeps_the_users(excited, tmp_path):
    out = tmp_path / "ex"
    shutil.copytree(excited[-1], out)
    (out / "notes.txt").write_text("my notes\n")
    argv = ["excite", "pd-regulate", "--base", "paper-light", "--duration-s", "1", "--payload-kg", "10"]
    status, _, stderr = _main_captured([*argv, "--out", str(out)])
    assert status == 0, stderr
    assert (out / "notes.txt").read_text() == "my notes\n"
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["result.npz", "excite.json", MANIFEST, "notes.txt"]
    )
    summary = json.loads((out / "excite.json").read_text())
    assert summary["duration_s"] == 1.0 and summary["payload_kg"] == 10.0
    result = load_result(out / "result.npz")
    assert result.t[-1] == pytest.approx(1.0) and result.metadata["excitation"] == summary
    robot = robot_for_result(result)
    mass = body_columns(robot, 7)[0]
    added = result.metadata["plant_parameters"][mass] - parameter_vector(robot)[mass]
    assert added == pytest.approx(10.0, rel=1e-12)


def test_bad_inputs_are_one_line_exit_2_and_nothing_written(tmp_path):
    out = tmp_path / "never"
    cases = {
        "--payload-kg=-1.0 is not allowed": ["pd-regulate", "--payload-kg", "-1"],
        "--payload-kg=nan is not allowed": ["pd-regulate", "--payload-kg", "nan"],
        "--mass-uncertainty=1.5 is not allowed": ["pd-regulate", "--mass-uncertainty", "1.5"],
        "--duration-s=0.0 is not allowed": ["pd-regulate", "--duration-s", "0"],
        "--max-rate=0.0 is not allowed": ["pd-regulate", "--max-rate", "0"],
        "--seed=-1 is not allowed": ["pd-regulate", "--seed", "-1"],
        "unknown scenario 'no-such-task'": ["no-such-task"],
    }
    results = run_fresh([["excite", *argv, "--out", str(out)] for argv in cases.values()], cwd=tmp_path)
    for (needle, argv), proc in zip(cases.items(), results, strict=True):
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, (
            argv,
            proc.stderr,
        )
        assert needle in lines[0] and lines[0].startswith("fsjf excite: error: "), (needle, lines[0])
        assert proc.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written, not even --out
