"""The README's Python examples run, in order, in one session, and do what they say.

Each ```python block of README.md is executed in one shared namespace (cwd: a temporary
directory).  After the blocks ran, the physics behind each printed claim is checked by a
second route, so a README that drifts from the code fails here.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import fsjf
from fsjf.coupling.terms import mass_matrix
from fsjf.sim.monitors import monitor

README = Path(__file__).resolve().parent.parent / "README.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    blocks = python_blocks(README.read_text())
    namespace: dict = {}
    cwd = Path.cwd()
    work = tmp_path_factory.mktemp("readme")
    import os

    os.chdir(work)
    try:
        for k, block in enumerate(blocks):
            exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)
    finally:
        os.chdir(cwd)
    namespace["_work"] = work
    namespace["_blocks"] = blocks
    return namespace


def test_the_six_tasks_are_there():
    blocks = python_blocks(README.read_text())
    text = "\n".join(blocks)
    assert len(blocks) >= 6
    for call in (
        "local_indices",
        "second_order_coupling",
        "momentum_conservation",
        "simulate_torque",
        "save_result",
        "load_result",
        "write_replay_html",
        'global_indices("ur5"',
        'run_scenario("pd-regulate")',
    ):
        assert call in text, call


def test_m_pa_is_the_true_elimination(session):
    """M_PA of the README against eq 56 done by hand: with v = 0 and no base wrench or
    passive torque, [M_bb M_bP; M_Pb M_PP] [a_b; a_P] = -[M_bA; M_PA] a_A."""
    robot, part, q = session["robot"], session["joint4"], session["q"]
    m = mass_matrix(robot, q)
    bp, act = part.base_passive_indices, part.active_indices
    elimination = -np.linalg.solve(m[np.ix_(bp, bp)], m[np.ix_(bp, act)])
    assert session["M_PA"].shape == (1, 6) and part.active == (1, 2, 3, 5, 6, 7)
    assert np.allclose(session["M_PA"], elimination[6:], rtol=1e-9, atol=1e-12)


def test_momentum_claims(session):
    check = session["check"]
    assert dict(zip(check.joints, check.conserving, strict=True)) == {1: True, 4: False}


def test_torque_run_puts_1_nm_on_joint_2_only(session):
    robot, run = session["robot"], session["run"]
    assert run.success and run.t[-1] == pytest.approx(10.0)
    col = robot.v_index(2)
    assert np.all(run.tau[:, col] == 1.0)
    others = np.delete(run.tau, col, axis=1)
    assert np.all(others == 0.0)  # base, passive joint 4 and the other active joints
    # the torque moved joint 2 while the system momentum stayed ~0
    assert abs(run.q[-1, robot.q_index(2)] - run.q[0, robot.q_index(2)]) > 1e-3
    assert monitor(robot, run)["momentum_drift"] < 1e-5


def test_saved_result_round_trips_and_the_page_is_written(session):
    run, back = session["run"], session["back"]
    assert np.array_equal(back.q, run.q) and np.array_equal(back.tau, run.tau)
    assert back.metadata["passive"] == [4]
    page = session["_work"] / "run.html"
    assert page.stat().st_size > 100_000 and "<script>" in page.read_text()


def test_global_report_is_for_ur5_joint_2(session):
    report = session["report"]
    data = report.to_dict()
    assert report.passive == (2,) and report.samples == 256
    assert data["robot"]["name"] == "ur5" and len(data["robot"]["urdf_sha256"]) == 64
    assert data["fsjf_version"] == fsjf.__version__
    # the same request in-process gives the same sampled extremes (executor-independent)
    again = fsjf.global_indices("ur5", passive=2, samples=256, jobs=1)
    for name in ("eta_ptau", "eta_pA"):
        a, b = report.indices["exact"][name], again.indices["exact"][name]
        assert a.count == b.count and a.max == b.max and a.min == b.min


def test_pd_regulate_reaches_its_target(session):
    summary = session["pd"].summary
    target = [r["target"] for r in summary["passive"]]
    assert summary["completed"] and summary["passive_joints"] == [1]
    band = summary["pd"]["settle_band_deg"]
    assert np.allclose([r["final"] for r in summary["passive"]], target, atol=band)
    # the closed loop follows e'' + K_D e' + K_P e = 0
    assert summary["pd"]["closed_form_max_deviation"][0]["max"] < 1e-3


def test_another_failure_set_runs_through_the_api(session):
    run = session["five"]
    summary = run.summary
    assert summary["passive_joints"] == [5] and summary["title"].endswith("joint 5 passive")
    final = np.degrees(run.physics.q[-1, run.robot.q_index(5)])  # the physics, by the record
    assert summary["passive"][0]["final"] == final and abs(final - 100.0) < summary["pd"]["settle_band_deg"]
    assert summary["task_met"] is True and all(e["met"] for e in summary["task"])
