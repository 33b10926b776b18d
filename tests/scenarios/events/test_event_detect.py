"""Detection in the loop on fail-during-track (joint 3 free at 12 s): the observer is exact on
the record, the failure is found within 0.1 s on its joint and typed, and the recovery that
starts at the detection meets the ee target; judged beside the oracle and no recovery."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.cli import main
from fsjf.diagnosis import filtered, momentum_residual
from fsjf.scenarios import run_scenario
from fsjf.sim.replay import ee_positions

T_FAIL_S, EE_TARGET_M = 12.0, np.array([5.0, 2.0, 6.0])


@pytest.fixture(scope="module")
def detected():
    return run_scenario("fail-during-track", detect=True)


@pytest.mark.slow  # the scenario three ways (two 28 s re-plans): ~2.5 min
def test_the_failure_is_found_within_a_tenth_of_a_second_and_the_detected_recovery_meets_the_target(detected):
    s, d = detected.summary, detected.summary["detection"]
    assert d["detected"] and d["isolation_correct"] and d["isolated"] == {"3": "free-swinging"}
    assert d["t_fault_s"] == T_FAIL_S and 0.0 < d["delay_s"] <= 0.1 and not d["fault_free_alarms"]
    (fault,) = d["diagnosis"]["faults"]
    assert abs(fault["fault_s"] - T_FAIL_S) <= 0.0101 and abs(fault["fraction_lost"] - 1.0) < 0.02
    ee = ee_positions(detected.robot, detected.physics.q[-1:])[0]
    assert detected.physics.t[-1] == pytest.approx(40.0) and np.linalg.norm(ee - EE_TARGET_M) < 0.01
    rows = {r["run"]: r for r in s["comparison"]}
    assert set(rows) == {"oracle recovery", "detected recovery", "no recovery"}
    assert (
        rows["detected recovery"]["replan_at_s"] == d["t_detect_s"]
        and rows["oracle recovery"]["replan_at_s"] == T_FAIL_S
    )
    assert (
        rows["detected recovery"]["ee_final_error_m"] < 0.01 and rows["no recovery"]["ee_final_error_m"] > 1.0
    )


@pytest.mark.slow  # the same run (module fixture)
def test_the_observer_is_the_filtered_torque_loss_on_the_record(detected):
    """Up to the detection the controller commands joint 3, which gets nothing: on the
    record's noise-free 100 Hz telemetry, r_3 is K/(s + K) applied to tau_applied - tau_cmd
    within 1 % of its peak, and every other row stays below 1 % of that peak."""
    run, t_d = detected.physics, detected.summary["detection"]["t_detect_s"]
    keep = (run.t <= t_d + 1e-9) & np.concatenate([np.diff(run.t) > 0.0, [True]])
    t, q, v, tau, cmd = run.t[keep], run.q[keep], run.v[keep], run.tau[keep], run.tau_cmd[keep]
    gain = detected.summary["detection"]["settings"]["gain_per_s"]
    res = momentum_residual(detected.robot, t, q, v, cmd, gain)
    row = detected.robot.v_index(3)
    loss = filtered(t, tau - cmd, res.gain)
    peak = np.abs(loss[:, row]).max()
    assert peak > 0.3  # ~2.4 N m lost for 0.06 s through a 0.2 s filter
    assert np.abs(res.r[:, row] - loss[:, row]).max() <= 0.01 * peak
    others = [i for i in range(detected.robot.nv) if i != row]
    assert np.abs(res.r[:, others]).max() <= 0.01 * peak


def test_detect_needs_events(capsys, tmp_path):
    out = tmp_path / "never"
    assert main(["run", "pd-regulate", "--detect", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "detect" in err[0] and "a run with events" in err[0] and not out.exists()
