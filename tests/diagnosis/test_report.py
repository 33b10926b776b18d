"""The whole chain in one call, and its JSON-safe report."""

from __future__ import annotations

import json

import pytest
from fdi_runs import robot, sampled_run

from fsjf.diagnosis.report import diagnose
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.errors import InvalidArgumentError

NOISE = {"angle_noise_deg": 0.001, "rate_noise_deg_s": 0.001}


def _telemetry(run, seed):
    return sample_telemetry(run.t, run.q, run.v, run.tau_cmd, rate_hz=100.0, seed=seed, **NOISE)


@pytest.fixture(scope="module")
def calibration():
    return [_telemetry(sampled_run(), s) for s in (1, 2)]


def test_the_chain_finds_the_fault_and_reports_json_safe_values(calibration):
    report = diagnose(robot(), _telemetry(sampled_run(3), 9), calibration)
    data = json.loads(json.dumps(report.as_dict(), allow_nan=False))
    assert [(f["joint"], f["kind"]) for f in data["faults"]] == [(3, "free-swinging")]
    assert data["faults"][0]["brake_torque_nm"] is None
    assert {u["joint"] for u in data["not_detectable"]} >= {7}
    assert data["threshold_rule"] == {"factor": 3.0, "floor": 0.5, "calibration_runs": 2}
    assert set(data["levels_nm"]) == {str(k) for k in range(1, 8)} and data["base_alarms"] == []
    again = diagnose(robot(), _telemetry(sampled_run(3), 9), report.thresholds)
    assert again.as_dict() == report.as_dict()


def test_a_wrong_base_model_raises_base_alarms():
    """An observer that thinks the base is 200 kg (the plant's is 100 kg) sees a base-row
    residual: reported as base alarms (model error), with noise-free records."""
    ok = sampled_run()
    clean = sample_telemetry(ok.t, ok.q, ok.v, ok.tau_cmd, rate_hz=100.0)
    calib = sample_telemetry(ok.t, ok.q, ok.v, ok.tau_cmd, rate_hz=100.0)
    assert diagnose(robot(), clean, [calib]).base_alarms == ()
    wrong = diagnose(robot(200.0), clean, diagnose(robot(), clean, [calib]).thresholds)
    assert len(wrong.base_alarms) > 0


def test_bad_telemetry_is_refused(calibration):
    with pytest.raises(InvalidArgumentError, match="telemetry"):
        diagnose(robot(), "telemetry.npz", calibration)
