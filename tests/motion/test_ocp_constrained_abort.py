"""A CSQP solve that aborts its process (mim-solvers' NaN trial step calls std::terminate) is a
failed solve with its cause, not the end of fsjf: the solve runs in a forked child.

The abort here is real (``os.abort`` in the child, SIGABRT as std::terminate gives); only the
solver that aborts is a stand-in, since the NaN trial step takes a 25 s solve to reach
(``fsjf run regulate-fixed-attitude --passive 5,6``, the slow test at the end runs it)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import fsjf.motion.ocp_constrained as ocp_constrained
from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpTask
from fsjf.motion.ocp_constrained import CsqpStatus, plan_ocp_constrained
from fsjf.motion.ocp_constraints import HardConstraints

KNOTS = 4


class _AbortingSolver:
    """SolverCSQP's surface, whose ``solve`` dies as mim-solvers' tryStep does."""

    def __init__(self, problem):
        self.problem = problem

    def setCallbacks(self, callbacks):  # noqa: N802 -- mim-solvers' name
        pass

    def solve(self, xs, us, maxiter, is_feasible):
        os.write(2, b"terminate called after throwing an instance of 'crocoddyl::Exception'\n")
        os.write(2, b"virtual double mim_solvers::SolverCSQP::tryStep(double) 1401\nstep_error\n")
        os.abort()


class _FakeMimSolvers:
    SolverCSQP = _AbortingSolver


def test_an_aborting_solve_leaves_the_warm_start_and_says_why(ssrms_light, light_q0, monkeypatch):
    robot = ssrms_light
    monkeypatch.setattr(ocp_constrained, "import_mim_solvers", lambda: _FakeMimSolvers)
    partition = Partition.for_robot(robot, [1])
    task = OcpTask(duration_s=4.0, knots=KNOTS, passive_targets_rad={1: 0.0})
    hard = HardConstraints(passive_tolerance_rad=math.radians(0.1))
    x0 = np.concatenate([light_q0, np.zeros(robot.nv)])
    xs = np.tile(x0, (KNOTS + 1, 1))
    us = np.zeros((KNOTS, len(partition.active)))

    plan = plan_ocp_constrained(
        robot, partition, light_q0, np.zeros(robot.nv), task, hard, warm_start=(xs, us)
    )

    status = plan.status
    assert isinstance(status, CsqpStatus)
    assert not status.converged and not status.feasible
    assert "SIGABRT" in status.aborted and "step_error" in status.aborted
    assert status.message.startswith("CSQP aborted the process it ran in")
    np.testing.assert_array_equal(plan.xs, xs)  # the warm start, judged as it is
    np.testing.assert_array_equal(plan.us, us)
    assert np.all(plan.K == 0.0)
    # joint 1 starts at the paper's angle; the terminal bound is half the 0.1 deg tolerance
    inside = abs(light_q0[robot.q_index(1)]) - 0.5 * math.radians(0.1)
    assert status.violations["passive_final"] == pytest.approx(inside, rel=1e-9)
    facts = status.as_dict()  # JSON-ready: what the solver never measured is null, not NaN
    assert facts["kkt"] is None and facts["gap_norm"] is None
    json.dumps(facts, allow_nan=False)


@pytest.mark.slow
def test_the_cell_that_aborted_fsjf_now_gives_a_verdict(tmp_path):
    """Measured before the fix: exit 134, 'terminate called ... tryStep ... step_error'."""
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-m", "fsjf", "run", "regulate-fixed-attitude", "--passive", "5,6", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode in (0, 1), done.stderr[-2000:]  # a verdict, whatever it is
    summary = json.loads((out / "summary.json").read_text())
    assert summary["task_met"] is (done.returncode == 0)
    assert "terminate called" not in done.stderr
    stages = summary["ocp"]["stages"]
    solves = [
        stages["csqp"],
        (stages.get("rescue") or {}).get("filter") or {},
    ]  # the rescue's and the filter's
    for csqp in solves:
        if csqp.get("aborted"):  # as measured with mim-solvers 0.3.0 (the filter's): the cause is on record
            assert "SIGABRT" in csqp["aborted"] and not summary["ocp"]["constrained_feasible"]
