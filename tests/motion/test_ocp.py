"""The OCP planner: task validation, bad input, solver status honesty, plan physics (RK4 vs Euler)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion import ocp
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.robot.state import make_configuration
from fsjf.sim.monitors import relative_momentum_drift

TARGET = {1: math.radians(-30.0)}


@pytest.fixture(scope="module")
def case(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    return robot, Partition.for_robot(robot, [1]), q0, np.zeros(robot.nv)


def _task(**kw):
    base = {"duration_s": 20.0, "knots": 40, "passive_targets_rad": TARGET, "position_bound_rad": None}
    base.update(kw)
    return OcpTask(**base)


def test_bad_plans_raise(case):
    robot, partition, q0, v0 = case
    with pytest.raises(InvalidArgumentError, match="passive joint"):
        plan_ocp(robot, partition, q0, v0, _task(passive_targets_rad={4: 0.0}))
    with pytest.raises(InvalidArgumentError, match=r"m too far") as err:
        plan_ocp(robot, partition, q0, v0, _task(ee_target_m=[40.0, 2.0, 3.0]))
    # the message gives the distance from the (fixed) CoM
    assert "m from the system CoM" in str(err.value)
    with pytest.raises(InvalidArgumentError, match="tau_max_Nm"):
        plan_ocp(robot, partition, q0, v0, _task(tau_max_Nm=[1.0, 2.0]))
    with pytest.raises(InvalidArgumentError, match="warm_start"):
        plan_ocp(robot, partition, q0, v0, _task(), warm_start=(np.zeros((3, 27)), np.zeros((2, 6))))


def test_unconverged_solve_is_reported_as_such(case):
    robot, partition, q0, v0 = case
    plan = plan_ocp(robot, partition, q0, v0, _task(max_iterations=2))
    assert plan.status.converged is False
    assert plan.status.iterations == 2 and "did not converge" in plan.status.message


def test_rk4_knots_conserve_momentum_euler_knots_do_not(case):
    robot, partition, q0, v0 = case
    rk4 = plan_ocp(robot, partition, q0, v0, _task())
    euler = plan_ocp(robot, partition, q0, v0, _task(integrator="euler"))
    for plan in (rk4, euler):
        assert plan.status.converged, plan.status.message
        assert abs(plan.q[-1, robot.q_index(1)] - TARGET[1]) < math.radians(1e-3)
        assert plan.t.shape == (41,) and plan.us.shape == (40, 6) and plan.K.shape == (40, 6, 26)
    assert relative_momentum_drift(robot, rk4.q, rk4.v)[0] < 1e-6
    assert relative_momentum_drift(robot, euler.q, euler.v)[0] > 1e-3


def test_tau_bound_is_honoured_by_the_plan(case):
    robot, partition, q0, v0 = case
    plan = plan_ocp(robot, partition, q0, v0, _task(tau_max_Nm=0.5))
    assert plan.bounded and plan.status.solver == "BoxFDDP"
    assert np.abs(plan.us).max() <= 0.5 + 1e-9
    # the held feedback law saturates at the bound, whatever the state
    far = plan.v[10] + 1.0
    assert np.abs(plan.control(10, plan.q[10], far)).max() <= 0.5


def test_solving_in_chunks_gives_the_iterates_of_one_call(case, monkeypatch):
    # _solve stops every chunk of iterations (wall budget, Ctrl-C): the hand-over between
    # chunks (xs, us, feasibility, regularization) must not change what FDDP computes
    robot, partition, q0, v0 = case
    plans = []
    for most, wall_s in ((1, 0.0), (10_000, 1e9)):  # every iteration alone; 1 then the rest
        monkeypatch.setattr(ocp, "ITERATION_CHUNK", most)
        monkeypatch.setattr(ocp, "CHUNK_WALL_S", wall_s)
        plans.append(plan_ocp(robot, partition, q0, v0, _task(max_iterations=12)))
    one, rest = plans
    assert one.status.iterations == rest.status.iterations == 12
    assert np.array_equal(one.us, rest.us) and np.array_equal(one.xs, rest.xs)
    assert one.status.cost == rest.status.cost


#: A Ctrl-C raised inside the Python actuation that Crocoddyl calls from C++, at call N of
#: calc or calcDiff; each solve must end in KeyboardInterrupt (before the fix, the process
#: died: "terminate called after throwing an instance of 'boost::python::error_already_set'").
_INTERRUPT_IN_CALLBACK = """
import math, signal, sys
import numpy as np
import fsjf
from fsjf.motion import ocp_actuation
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.robot.state import make_configuration

robot = fsjf.load_robot("ssrms", base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])
q0 = make_configuration(robot, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
task = OcpTask(duration_s=20.0, knots=40, passive_targets_rad={1: math.radians(-30.0)},
               position_bound_rad=None)
originals = {m: getattr(ocp_actuation.SelectionActuation, m) for m in ("calc", "calcDiff")}
for method, at in [("calc", 1), ("calc", 30), ("calc", 500), ("calcDiff", 1), ("calcDiff", 500)]:
    calls = [0]
    def hooked(self, *args, _method=method, _at=at):
        calls[0] += 1
        if calls[0] == _at:
            signal.raise_signal(signal.SIGINT)
        return originals[_method](self, *args)
    setattr(ocp_actuation.SelectionActuation, method, hooked)
    try:
        plan_ocp(robot, fsjf.Partition.for_robot(robot, [1]), q0, np.zeros(robot.nv), task)
        print(method, at, "not interrupted", flush=True)
    except KeyboardInterrupt:
        print(method, at, "interrupted", flush=True)
    setattr(ocp_actuation.SelectionActuation, method, originals[method])
"""


def test_ctrl_c_inside_the_solvers_callbacks_is_a_keyboard_interrupt_after_the_chunk():
    proc = subprocess.run(
        [sys.executable, "-c", _INTERRUPT_IN_CALLBACK], capture_output=True, text=True, timeout=300
    )
    assert "terminate called" not in proc.stderr
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.splitlines() == [
        "calc 1 interrupted",
        "calc 30 interrupted",
        "calc 500 interrupted",
        "calcDiff 1 interrupted",
        "calcDiff 500 interrupted",
    ]


def test_time_left_s_is_none_without_a_deadline_zero_below_the_least_and_else_what_is_left():
    import time

    from fsjf.motion.ocp import time_left_s

    assert time_left_s(None, 1.0) is None
    assert time_left_s(time.perf_counter() + 0.5, 1.0) == 0.0  # too little to start a solve
    assert time_left_s(time.perf_counter() - 5.0, 1.0) == 0.0  # past the deadline
    left = time_left_s(time.perf_counter() + 100.0, 1.0)
    assert 99.0 < left <= 100.0


def test_a_solve_stopped_by_its_budget_says_so_in_its_flag(case):
    """The status's own flag, not only its words: set where the wall-time budget stopped
    FDDP, unset where it stopped at its iteration cap."""
    robot, partition, q0, v0 = case
    cut = plan_ocp(robot, partition, q0, v0, _task(max_wall_s=1e-6))
    assert cut.status.stopped_by_budget and not cut.status.converged
    assert "stopped by the wall-time budget" in cut.status.message
    assert cut.status.as_dict()["stopped_by_budget"] is True
    capped = plan_ocp(robot, partition, q0, v0, _task(max_iterations=1))
    assert not capped.status.stopped_by_budget and not capped.status.converged
