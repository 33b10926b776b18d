"""The joint-limit monitor: a run driven past a tight limit is reported, one within is not."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import LIGHT_BASE, PAPER_Q_DEG, ssrms_urdf_with_limits

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.limits import JointLimits
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.limit_monitor import monitor_limits
from fsjf.sim.simulate import simulate_torque

#: Constant torque on joint 2 [N m] (the other active joints get none), for T_END [s].
TORQUE_NM = 20.0
T_END = 3.0


@pytest.fixture(scope="module")
def tight_robot(tmp_path_factory):
    """SSRMS (light base) whose URDF limits joint 2 to [-175, -165] deg (+-5 deg about the
    paper's q_2 = -170 deg), 1 deg/s and 15 N m."""
    extra = "position_limit_deg = [-175.0, -165.0]\neffort_limit_Nm = 15.0\nvelocity_limit_deg_s = 1.0"
    urdf = ssrms_urdf_with_limits(tmp_path_factory.mktemp("tight"), 2, extra)
    return load_robot(urdf, **LIGHT_BASE)


def _run(robot, torque_nm, t_end=T_END):
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    tau = np.zeros(len(part.active))
    tau[list(part.active).index(2)] = torque_nm
    result = simulate_torque(
        robot,
        part,
        q0,
        np.zeros(robot.nv),
        (0.0, t_end),
        lambda t, q, v: tau,
        t_eval=np.linspace(0, t_end, 301),
    )
    return part, result


def test_run_past_a_tight_limit_is_reported(tight_robot):
    part, result = _run(tight_robot, TORQUE_NM)
    report = monitor_limits(tight_robot, result, part)
    q2 = np.degrees(result.q[:, tight_robot.q_index(2)])
    assert q2[-1] - q2[0] > 5.0  # the torque really drove joint 2 past its +5 deg margin
    k = report.limits.index(2)
    # independent route: the excursion is the largest angle minus the upper limit
    assert report.above_upper_rad[k] == pytest.approx(math.radians(q2.max() + 165.0), rel=1e-12)
    assert report.below_lower_rad[k] == 0.0
    # torque mode records exactly the applied torque: 20 / 15 of the effort limit
    assert report.effort_fraction[k] == pytest.approx(TORQUE_NM / 15.0, rel=1e-15)
    kinds = {(v.joint, v.kind) for v in report.violations()}
    assert {(2, "position_upper"), (2, "effort"), (2, "velocity")} <= kinds
    upper = next(v for v in report.violations() if v.kind == "position_upper")
    assert upper.limit == pytest.approx(math.radians(-165.0)) and upper.value > upper.limit
    assert upper.time_s == result.t[np.argmax(q2)]
    # only joint 2 carries torque; any other joint reported has really left [-180, 180] deg
    assert [v.joint for v in report.violations() if v.kind == "effort"] == [2]
    for v in report.violations():
        if v.joint != 2:
            q = result.q[:, tight_robot.q_index(v.joint)]
            assert v.kind.startswith("position") and (q.max() > math.pi or q.min() < -math.pi)
    entry = report.to_dict()["joints"][k]
    assert entry["above_upper_deg"] == pytest.approx(q2.max() + 165.0, rel=1e-12)
    assert report.to_dict()["joints"][0]["effort_fraction"] is None  # joint 1 is passive


def test_run_within_the_limits_is_not_reported(tight_robot):
    """A small torque for a short time keeps joint 2 inside [-175, -165] deg and under
    15 N m and 1 deg/s: nothing is reported; the fractions say how close it came."""
    part, result = _run(tight_robot, 0.5, t_end=1.0)
    report = monitor_limits(tight_robot, result)  # active joints from the result's metadata
    k = report.limits.index(2)
    assert report.violations() == ()
    assert report.excursion_rad.max() == 0.0
    assert report.effort_fraction[k] == pytest.approx(0.5 / 15.0, rel=1e-15)
    assert 0.0 < report.velocity_fraction[k] < 1.0
    # the same run against tightened limits: the effort limit is now broken
    tighter = monitor_limits(tight_robot, result, part, limits=tight_robot.limits.tightened(effort_Nm=0.4))
    assert [(v.joint, v.kind) for v in tighter.violations()] == [(2, "effort")]
    assert tighter.violations()[0].value == pytest.approx(0.5) and tighter.violations()[0].limit == 0.4
    # tolerances: a 30 % effort margin lets it pass
    assert tighter.violations(fraction_tolerance=0.3) == ()


def test_bad_inputs(tight_robot, ssrms_light):
    part, result = _run(tight_robot, 0.5, t_end=0.1)
    with pytest.raises(InvalidArgumentError, match="limits"):
        other = JointLimits.create((1,), ("j",), ("revolute",), [-1.0], [1.0], [1.0], [1.0])
        monitor_limits(tight_robot, result, part, limits=other)
    locked = load_robot(**LIGHT_BASE, locked={3: 0.0})
    with pytest.raises(Exception, match="result"):
        monitor_limits(locked, result, part)
    with pytest.raises(InvalidArgumentError, match="tolerances"):
        monitor_limits(tight_robot, result, part).violations(position_tolerance_rad=-1.0)


def test_negative_rates_and_torques_break_their_limits(ssrms_light):
    """A synthetic record (5 samples, 1 s apart, different angles at each) in which joint 3
    turns only backwards, at up to -0.03 rad/s, and active joint 5 pushes only backwards, with
    up to -60 N m: both break limits of 0.01 rad/s and 40 N m at the sample of the peak, while
    their positive values stay within; a rate of -0.005 rad/s is within."""
    from fsjf.sim.results import SimulationResult

    robot, part = ssrms_light, Partition.for_robot(ssrms_light, [1])
    n = 5
    q = np.array([make_configuration(robot, np.radians(PAPER_Q_DEG) + 0.01 * k) for k in range(n)])
    v, tau = np.zeros((n, robot.nv)), np.zeros((n, robot.nv))
    v[:, robot.v_index(3)] = [0.0, -0.01, -0.03, -0.02, 0.002]
    v[:, robot.v_index(6)] = [0.0, -0.005, 0.0, 0.004, 0.0]
    tau[:, robot.v_index(5)] = [5.0, -20.0, 10.0, -60.0, 0.0]
    result = SimulationResult(t=np.arange(float(n)), q=q, v=v, tau=tau, status=0, message="synthetic")
    limits = robot.limits.tightened(velocity_rad_s=0.01, effort_Nm=40.0)
    report = monitor_limits(robot, result, part, limits=limits)
    found = {(x.joint, x.kind): x for x in report.violations() if not x.kind.startswith("position")}
    assert set(found) == {(3, "velocity"), (5, "effort")}
    assert found[3, "velocity"].value == pytest.approx(0.03) and found[3, "velocity"].time_s == 2.0
    assert found[5, "effort"].value == pytest.approx(60.0) and found[5, "effort"].time_s == 3.0
    assert report.velocity_fraction[limits.index(3)] == pytest.approx(3.0)
    assert report.effort_fraction[limits.index(5)] == pytest.approx(1.5)
    assert report.velocity_fraction[limits.index(6)] == pytest.approx(0.5)  # -0.005 of 0.01 rad/s
