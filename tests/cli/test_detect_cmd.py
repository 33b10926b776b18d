"""``fsjf detect RESULT.npz``: the fault of a recorded run found, and every bad input refused
in one line with exit 2 and nothing written."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import LIGHT_BASE
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.cli.detect_cmd import report_dict
from fsjf.diagnosis.record import RecordSettings
from fsjf.fileio import MANIFEST
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeEvent, ModeSchedule
from fsjf.sim.results import RESULT_KEYS, save_result

T_END, RATE = 3.0, 100.0


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """A 3 s run at 100 Hz whose joint 3 fails free at 1 s; the controller never notices."""
    robot = load_robot("ssrms", **LIGHT_BASE)
    q0 = make_configuration(robot, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
    schedule = ModeSchedule.for_robot(
        robot, {1: "free"}, [ModeEvent(3, "free", t_s=1.0)], t_span=(0.0, T_END)
    )
    run = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule,
        lambda t, q, v, m: {k: 20.0 * np.cos(1.5 * t + k) for k in range(2, 8)}, believed_active=range(2, 8),
        control_period_s=1.0 / RATE, t_eval=np.arange(int(T_END * RATE) + 1) / RATE, rtol=1e-10, atol=1e-10,
    )  # fmt: skip
    return save_result(tmp_path_factory.mktemp("detect") / "result.npz", run)


@pytest.mark.slow  # a 3 s held-control run and the CLI: ~8 s; make test-slow (and .ci/run) runs it
def test_the_failed_joint_is_found_with_its_delay_and_the_files_written(record, tmp_path, capsys):
    out = tmp_path / "d"
    assert main(["detect", str(record), "--json", "--out", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    (fault,) = report["faults"]
    assert fault["joint"] == 3 and fault["kind"] == "free-swinging"
    assert fault["true_event"] == {"t_s": 1.0, "new_mode": "free"} and 0.0 < fault["delay_s"] <= 0.1
    assert sorted(p.name for p in out.iterdir()) == sorted(["detect.json", "residuals.png", MANIFEST])
    assert json.loads((out / "detect.json").read_text()) == report
    assert (out / "residuals.png").read_bytes().startswith(b"\x89PNG")
    assert main(["detect", str(record)]) == 0
    text = capsys.readouterr().out
    assert "joint 3: free-swinging, detected at" in text and "after it became free" in text


@pytest.mark.slow  # seven CLI refusals in a fresh interpreter, on the same run: ~10 s; make test-slow (and .ci/run) runs it
def test_bad_inputs_are_one_line_exit_2_and_nothing_written(record, tmp_path):
    with np.load(record, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    files = {}
    files["old"] = {k: arrays[k] for k in RESULT_KEYS}  # written before tau_cmd
    files["short"] = {**arrays, "q": arrays["q"][:-5]}
    nan_v = arrays["v"].copy()
    nan_v[40, 8] = np.nan
    files["nan"] = {**arrays, "v": nan_v}
    for name, data in files.items():
        np.savez(tmp_path / f"{name}.npz", **data)
    out = tmp_path / "never"
    cases = {
        "tau_cmd": ["detect", str(tmp_path / "old.npz")],
        "t has shape (301,) and q (296, 14)": ["detect", str(tmp_path / "short.npz")],
        "NaN": ["detect", str(tmp_path / "nan.npz")],
        "--noise-deg-s": ["detect", str(record), "--noise-deg-s", "-1"],
        "--rate-hz": ["detect", str(record), "--rate-hz", "30"],
        "--mass-uncertainty": ["detect", str(record), "--mass-uncertainty", "1.5"],
        "ur5": ["detect", str(record), "--robot", "ur5"],
    }
    results = run_fresh([[*argv, "--out", str(out)] for argv in cases.values()])
    for (needle, argv), proc in zip(cases.items(), results, strict=True):
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, (
            argv,
            proc.stderr,
        )
        assert needle in lines[0], (needle, lines[0])
    assert not out.exists()


def test_the_delay_is_from_the_joints_last_failure_before_the_detection():
    """release-regulate-lock's joint 4 becomes free at 0 s and locks at 12.69 s: a lock found
    at 12.77 s is 0.08 s after the lock, not 12.77 s after the release."""
    found = SimpleNamespace(as_dict=lambda: {"faults": [{"joint": 4, "detected_s": 12.77}]})
    events = [
        {"t_s": 0.0, "joint": 4, "old_mode": "locked", "new_mode": "free"},
        {"t_s": 12.69, "joint": 4, "old_mode": "free", "new_mode": "locked"},
        {"t_s": 20.0, "joint": 4, "old_mode": "locked", "new_mode": "free"},  # after the detection
    ]
    (fault,) = report_dict(found, events, RecordSettings())["faults"]
    assert fault["true_event"] == {"t_s": 12.69, "new_mode": "locked"}
    assert fault["delay_s"] == pytest.approx(0.08)
