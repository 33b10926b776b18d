"""``fsjf identify RESULT.npz``: the payload of an ``fsjf excite`` record (a 6 s excitation on a
plant with a 20 kg payload) is found, exactly without noise and within 5 % with 1e-4 noise;
``--unknown all`` names what cannot be identified; every bad input is one line with exit 2
and nothing written."""

from __future__ import annotations

import contextlib
import io
import json
import re

import numpy as np
import pinocchio as pin
import pytest
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.coupling.partition import Partition
from fsjf.identify.regressor import body_columns, parameter_names, parameter_vector
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.results import load_result, save_result
from fsjf.sim.simulate import simulate_torque
from fsjf.viz.replay_data import robot_for_result


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """The ``result.npz`` of ``fsjf excite pd-regulate --base paper-light --duration-s 6`` (~5 s)."""
    out = tmp_path_factory.mktemp("identify") / "ex"
    argv = ["excite", "pd-regulate", "--base", "paper-light", "--duration-s", "6", "--out", str(out)]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        status = main(argv)
    assert status == 0, err.getvalue()
    return out / "result.npz"


@pytest.fixture(scope="module")
def truth(record):
    """The plant's payload in the ee frame, from the record's plant parameters (Pinocchio's route)."""
    result = load_result(record)
    robot = robot_for_result(result)
    cols = body_columns(robot, 7)
    added = np.asarray(result.metadata["plant_parameters"])[cols] - parameter_vector(robot)[cols]
    frame = robot.model.frames[robot.ee_frame_id]
    return frame.placement.actInv(pin.Inertia.FromDynamicParameters(added))


def _identify(*argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["identify", *map(str, argv)])
    return status, out.getvalue(), err.getvalue()


def test_the_report_gives_the_payload_and_its_error_against_the_plant(record, truth):
    status, stdout, stderr = _identify(record)
    assert status == 0 and stderr == "", stderr
    lines = stdout.strip().splitlines()
    assert lines[0].startswith("601 samples; least-squares fit, physically consistent; rank 10 of 10")
    assert "payload: 20 kg (std " in stdout
    centroid = re.search(r"centroid in the ee frame \[m\]: (\S+), (\S+), (\S+)\n", stdout)
    assert np.allclose([float(x) for x in centroid.groups()], truth.lever, rtol=0, atol=1e-4)  # 4 digits
    (line,) = [x for x in lines if x.startswith("error against the plant's payload")]
    found = re.fullmatch(
        r"error against the plant's payload \(20 kg\): mass (\S+) %, centroid (\S+) mm, inertia (\S+) % \(Frobenius\)",
        line,
    )
    assert found, line
    mass_pct, centroid_mm, inertia_pct = map(float, found.groups())
    assert mass_pct < 1e-4 and centroid_mm < 1e-3 and inertia_pct < 1e-4  # 1e-6 relative, 1e-6 m
    assert "not identifiable" not in stdout


def test_json_is_the_report_with_the_payload_and_its_errors(record, truth):
    status, stdout, _ = _identify(record, "--json")
    assert status == 0
    report = json.loads(stdout)
    assert {"payload", "errors", "not_identifiable", "estimate", "settings"} <= report.keys()
    assert report["samples"] == 601 and report["rank"] == report["analysed"] == 10
    assert report["not_identifiable"] == [] and report["consistent"] and report["method"] == "least-squares"
    p = report["payload"]
    assert p["mass_kg"] == pytest.approx(truth.mass, rel=1e-6) and truth.mass == pytest.approx(20.0)
    assert np.linalg.norm(np.array(p["centroid_ee_m"]) - truth.lever) < 1e-6
    assert np.allclose(p["inertia_kg_m2"], truth.inertia, rtol=0, atol=1e-6 * np.abs(truth.inertia).max())
    e = report["errors"]["payload"]
    assert e["true_mass_kg"] == pytest.approx(20.0, rel=1e-12) and e["mass_rel_pct"] < 1e-4
    assert e["centroid_error_m"] < 1e-6 and e["inertia_rel_pct"] < 1e-4
    (body,) = report["errors"]["bodies"]  # the estimated body: link 7 with the payload
    assert body["label"] == "link 7 (joint7)" and body["mass_rel_pct"] < 1e-4
    assert sorted(report["estimate"]) == sorted(n for n in parameter_names(load_robot()) if "link 7" in n)


def test_noise_on_every_rate_and_angle_still_gives_the_mass_within_five_percent(record, truth):
    argv = [record, "--json", "--noise-rad", "1e-4", "--cutoff-hz", "2", "--seed", "0"]
    status, stdout, _ = _identify(*argv)
    assert status == 0
    report = json.loads(stdout)
    s = report["settings"]
    assert s["angle_noise_rad"] == s["rate_noise_rad_s"] == 1e-4 and s["cutoff_hz"] == 2.0
    # a 2 Hz cutoff trims 1 s from each end; measured over 20 seeds on this run: 1.3 % spread,
    # worst 2.6 % (tests/scenarios/studies/test_identification.py)
    assert report["samples"] == 401
    assert report["payload"]["mass_kg"] == pytest.approx(20.0, rel=0.05)
    assert report["errors"]["payload"]["mass_rel_pct"] < 5.0
    assert report["errors"]["payload"]["centroid_error_m"] < 0.05


def test_unknown_all_names_what_is_not_identifiable(record):
    status, stdout, _ = _identify(record, "--unknown", "all", "--json")
    assert status == 0
    report = json.loads(stdout)
    assert report["payload"] is None and report["errors"] is None  # per-body errors: payload only
    assert report["analysed"] == 79 and report["rank"] <= 58  # 58 on generic zero-momentum samples
    names = set(parameter_names(load_robot()))
    assert len(report["not_identifiable"]) == 79 - report["rank"] and set(report["not_identifiable"]) <= names
    assert "base m" not in report["estimate"] and len(report["estimate"]) == 79  # a step on each
    assert report["method"] == "truncated-svd" and report["residual_norm"] < 1e-6  # whitened rows


@pytest.fixture
def bad_records(tmp_path, record):
    """Files that are not results of a run from rest, in ``tmp_path/files``."""
    d = tmp_path / "files"
    d.mkdir()
    (d / "text.npz").write_text("not a result\n")
    np.savez(d / "keys.npz", x=np.zeros(3))
    robot = load_robot("ssrms", base="paper-light")
    q0 = make_configuration(robot, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
    v0 = np.zeros(robot.nv)
    v0[8] = 0.01  # joint 3 turning at the start: the momentum is not zero
    moving = simulate_torque(
        robot, Partition.for_robot(robot, [1]), q0, v0, (0.0, 0.5), lambda t, q, v: np.zeros(6),
        t_eval=np.arange(51) / 100.0,
    )  # fmt: skip
    save_result(d / "moving.npz", moving)
    return d


def test_bad_inputs_are_one_line_exit_2_and_nothing_written(tmp_path, record, bad_records):
    d = bad_records
    cases = {
        "--noise-rad=-1.0 is not allowed": [record, "--noise-rad", "-1"],
        "--rate-hz=0.0 is not allowed": [record, "--rate-hz", "0"],
        "--rate-hz=30.0 is not allowed": [record, "--rate-hz", "30"],  # not on the run's grid
        "--cutoff-hz=60.0 is not allowed: expected a cutoff in (0, 50) Hz": [record, "--cutoff-hz", "60"],
        "--cutoff-hz=50.0 is not allowed": [record, "--cutoff-hz", "50", "--noise-rad", "1e-4"],
        "--seed=-1 is not allowed": [record, "--seed", "-1"],
        "missing.npz': no such file": [d / "missing.npz"],
        "not an .npz (zip) archive": [d / "text.npz"],
        "missing keys": [d / "keys.npz"],
        "expected a run that starts at rest": [d / "moving.npz"],
    }
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    results = run_fresh([["identify", *map(str, argv)] for argv in cases.values()], cwd=tmp_path)
    for (needle, argv), proc in zip(cases.items(), results, strict=True):
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, (
            argv,
            proc.stderr,
        )
        assert needle in lines[0] and lines[0].startswith("fsjf identify: error: "), (needle, lines[0])
        assert proc.stdout == ""
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before  # nothing written
