"""Task-space PD (eqs 60, 63, 76, 78): exact task accelerations, closed-form error dynamics
under the physics, the null-space term, damping near a dynamic singularity, bad input."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import TorqueMaps, second_order_coupling
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import pd_error_closed_form
from fsjf.motion.task_pd import TaskPD, TaskReference
from fsjf.robot.state import base_rotation, make_configuration
from fsjf.sim.simulate import simulate_torque


def _ee_reference(position, rotation):
    """A fixed ee set-point (zero rate and acceleration)."""
    zero = np.zeros(3)
    point = SimpleNamespace(
        position=position, velocity=zero, acceleration=zero,
        rotation=rotation, angular_velocity=zero, angular_acceleration=zero,
    )  # fmt: skip
    return lambda t: point


def _moving_ee(p0, rot0):
    """A moving ee reference: p0 + 0.05 (sin 0.6t, 1 - cos 0.5t, 0.3 t^2 / 10) [m], R0 exp(0.05 t z)."""

    def ref(t):
        pos = p0 + 0.05 * np.array([np.sin(0.6 * t), 1 - np.cos(0.5 * t), 0.03 * t * t])
        vel = 0.05 * np.array([0.6 * np.cos(0.6 * t), 0.5 * np.sin(0.5 * t), 0.06 * t])
        acc = 0.05 * np.array([-0.36 * np.sin(0.6 * t), 0.25 * np.cos(0.5 * t), 0.06])
        omega = np.array([0.0, 0.0, 0.05])
        rot = pin.exp3(omega * t) @ rot0  # inertial-axes angular velocity omega
        return SimpleNamespace(
            position=pos, velocity=vel, acceleration=acc, rotation=rot,
            angular_velocity=omega, angular_acceleration=np.zeros(3),
        )  # fmt: skip

    return ref


def _ee_pose(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    pose = robot.data.oMf[robot.ee_frame_id]
    return pose.translation.copy(), pose.rotation.copy()


def _physics_task_acceleration(robot, part, rows, q, v, tau_a):
    """Task accelerations from ``pin.aba`` and Pinocchio's frame acceleration (independent of fsjf)."""
    tau = np.zeros(robot.nv)
    tau[part.active_indices] = tau_a
    a = pin.aba(robot.model, robot.data, q, v, tau)
    pin.forwardKinematics(robot.model, robot.data, q, v, a)
    ee = pin.getFrameClassicalAcceleration(
        robot.model, robot.data, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    out = {
        "ee_linear": ee.linear,
        "ee_angular": ee.angular,
        "passive": a[part.passive_indices],
        "base_angular": base_rotation(q) @ a[3:6],
    }
    return np.concatenate([out[r] for r in rows])


def _passive_hold(robot, part, q):
    theta = q[[robot.q_index(j) for j in part.passive]].copy()
    zero = np.zeros_like(theta)
    return lambda t: (theta + 0.1 * np.sin(t), 0.1 * np.cos(t) + zero, -0.1 * np.sin(t) + zero)


CASES = [
    ([1], ("ee_linear", "ee_angular")),
    ([4], ("ee_linear", "passive")),
    ([4], ("passive", "base_attitude")),
    ([2, 5], ("passive", "ee_linear")),
]


@pytest.mark.parametrize(("passive", "rows"), CASES)
@pytest.mark.parametrize("metric", ["acceleration", "inertia"])
def test_torque_gives_the_desired_task_accelerations(ssrms_light, rng, passive, rows, metric):
    robot = ssrms_light
    part = Partition.for_robot(robot, passive)
    for _ in range(3):
        q, v = random_state(robot, rng, velocity_scale=0.2)
        p0, r0 = _ee_pose(robot, q)
        ref = TaskReference(_moving_ee(p0 + 0.1, r0), _passive_hold(robot, part, q), base_rotation(q))
        ctl = TaskPD(robot, part, rows, ref, kp=0.7, kd=1.3, singular_threshold=1e-12, metric=metric)
        out = ctl.command(0.3, q, v)
        resolved = tuple("base_angular" if r == "base_attitude" else r for r in rows)
        got = _physics_task_acceleration(robot, part, resolved, q, v, out["tau"])
        np.testing.assert_allclose(got, out["desired"], rtol=1e-7, atol=1e-9 * np.abs(out["desired"]).max())
        # and the null-space term changes the torque but not the task accelerations
        ctl_null = TaskPD(
            robot, part, rows, ref, kp=0.7, kd=1.3, singular_threshold=1e-12, metric=metric,
            null_space_damping=3.0, posture_gain=0.5, limit_gain=5.0,
        )  # fmt: skip
        ctl_null.command(0.0, q, v)  # holds the first angles
        out_null = ctl_null.command(0.3, q, v)
        got_null = _physics_task_acceleration(robot, part, resolved, q, v, out_null["tau"])
        np.testing.assert_allclose(
            got_null, out["desired"], rtol=1e-7, atol=1e-9 * np.abs(out["desired"]).max()
        )
        change = np.linalg.norm(out_null["tau"] - out["tau"])
        if ctl.n_rows < len(part.active):  # a null space to move in
            assert change > 1e-6 * np.linalg.norm(out["tau"])
        else:  # square stack: no null space, the term must vanish
            assert change <= 1e-9 * np.linalg.norm(out["tau"])


def test_torque_maps_agree_with_second_order_coupling(ssrms_light, rng):
    """The fast maps and the full second-order coupling (eq 56 and 60/63) are two routes to one result."""
    robot = ssrms_light
    for passive in ([1], [3, 6], [2, 4, 5]):
        part = Partition.for_robot(robot, passive)
        q, v = random_state(robot, rng, velocity_scale=0.5)
        full, fast = second_order_coupling(robot, part, q, v), TorqueMaps(robot, part)(q, v)
        for name in ("M_tauA", "C_tauA", "M_ptau", "C_ptau", "M_btau", "C_btau", "M_etau", "C_etau"):
            ref = getattr(full, name)
            np.testing.assert_allclose(getattr(fast, name), ref, atol=1e-10 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize(
    ("passive", "rows"),
    [
        # 8 s alone (the ee row's closed loop): make test-slow (and .ci/run) runs it
        pytest.param([1], ("ee_linear", "passive"), marks=pytest.mark.slow),
        ([4], ("passive", "base_angular")),
    ],
)
def test_closed_loop_errors_follow_the_pd_closed_form(ssrms_light, passive, rows):
    """Set-point offsets from rest; under simulate_torque each row's error obeys
    e'' + K_D e' + K_P e = 0 (linear and joint rows exactly; the attitude row to first order)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive)
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    p0, r0 = _ee_pose(robot, q0)
    theta0 = q0[[robot.q_index(j) for j in part.passive]]
    d_ee, d_theta, d_rot = np.array([0.05, -0.03, 0.02]), np.radians(2.0), np.radians([0.3, -0.2, 0.4])
    target = theta0 + d_theta
    ref = TaskReference(
        _ee_reference(p0 + d_ee, r0),
        lambda t: (target, np.zeros(1), np.zeros(1)),
        pin.exp3(d_rot) @ base_rotation(q0),
    )
    kp, kd = 0.8, 1.5
    ctl = TaskPD(robot, part, rows, ref, kp=kp, kd=kd, singular_threshold=1e-12, max_damping=0.0)
    t = np.linspace(0.0, 6.0, 13)
    run = simulate_torque(
        robot, part, q0, np.zeros(robot.nv), (0.0, 6.0), ctl, t_eval=t, rtol=1e-11, atol=1e-11
    )
    assert run.success
    shape = pd_error_closed_form(t, 1.0, 0.0, kp, kd)  # the error as a fraction of e(0)
    theta = run.q[:, robot.q_index(part.passive[0])]
    np.testing.assert_allclose(target - theta, d_theta * shape, atol=1e-7 * d_theta)
    if "ee_linear" in rows:
        ee = np.array([_ee_pose(robot, q)[0] for q in run.q])
        np.testing.assert_allclose(p0 + d_ee - ee, np.outer(shape, d_ee), atol=1e-7 * np.abs(d_ee).max())
    else:
        err = np.array([pin.log3(ref.base_rotation @ base_rotation(q).T) for q in run.q])
        # first order in the error: |d_rot|^2 ~ 5e-5 rad^2 bounds the mismatch
        np.testing.assert_allclose(err, np.outer(shape, d_rot), atol=np.dot(d_rot, d_rot))
        assert np.abs(err[-1]).max() < 0.1 * np.abs(d_rot).max()  # and it does converge
    assert not ctl.summary()["near_singularity"]


def test_damping_near_a_singular_stack(ssrms_light):
    """Joint 1 passive with the base attitude held: at the paper's configuration the passive
    row and the base yaw row are dependent (sigma ~ 1e-18): the damped command stays bounded
    (|thetaddot_A| <= |W (a* - b)| / (2 lambda)), damping rises as the rule says, and the monitor records it."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    v0 = np.zeros(robot.nv)
    ref = TaskReference(
        passive=lambda t: (np.array([0.1]), np.zeros(1), np.zeros(1)), base_rotation=base_rotation(q0)
    )
    ctl = TaskPD(
        robot, part, ("passive", "base_angular"), ref, damping=1e-4, singular_threshold=1e-3, max_damping=1e-2
    )
    out = ctl.command(1.5, q0, v0)
    assert out["sigma_min"] < 1e-12
    expected = 1e-4**2 + 1e-2**2 * (1.0 - (out["sigma_min"] / 1e-3) ** 2)
    assert out["lambda2"] == pytest.approx(expected, rel=1e-12)
    residual = out["desired"] - (out["C"] + out["M"] @ TorqueMaps(robot, part)(q0, v0).C_tauA)
    assert np.linalg.norm(out["acc_active"]) <= np.linalg.norm(residual) / (2 * np.sqrt(out["lambda2"])) * (
        1 + 1e-9
    )
    summary = ctl.summary()
    assert summary["near_singularity"] and summary["singular_times_s"] == [1.5]
    assert summary["sigma_min"] == out["sigma_min"]
    # away from the singular stack (joint 4 passive) no extra damping
    part4 = Partition.for_robot(robot, [4])
    theta4 = q0[robot.q_index(4)]
    ref4 = TaskReference(
        passive=lambda t: (np.array([theta4]), np.zeros(1), np.zeros(1)), base_rotation=base_rotation(q0)
    )
    ctl4 = TaskPD(robot, part4, ("passive", "base_angular"), ref4, damping=1e-4, singular_threshold=1e-3)
    out4 = ctl4.command(0.0, q0, v0)
    assert out4["sigma_min"] > 1e-3 and out4["lambda2"] == pytest.approx(1e-8)
    assert not ctl4.summary()["near_singularity"]


def test_bad_input(ssrms_light):
    robot = ssrms_light
    part = Partition.for_robot(robot, [4])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    p0, r0 = _ee_pose(robot, q0)
    ref = TaskReference(
        _ee_reference(p0, r0), lambda t: (np.zeros(1), np.zeros(1), np.zeros(1)), base_rotation(q0)
    )
    with pytest.raises(InvalidArgumentError, match="fewer active joints than task rows"):
        TaskPD(robot, part, ("ee_linear", "ee_angular", "passive"), ref)
    with pytest.raises(InvalidArgumentError, match="7 task rows.*6 active joints"):
        TaskPD(robot, part, ("ee_linear", "ee_angular", "passive"), ref)
    with pytest.raises(InvalidArgumentError, match="wrist"):
        TaskPD(robot, part, ("wrist",), ref)
    with pytest.raises(InvalidArgumentError, match="distinct"):
        TaskPD(robot, part, ("passive", "passive"), ref)
    for bad in (float("nan"), float("inf"), -1.0, "x"):
        with pytest.raises(InvalidArgumentError, match="kp"):
            TaskPD(robot, part, ("passive",), ref, kp=bad)
    with pytest.raises(InvalidArgumentError, match="weights"):
        TaskPD(robot, part, ("passive",), ref, weights=0.0)
    with pytest.raises(InvalidArgumentError, match="kd block"):
        TaskPD(robot, part, ("passive",), ref, kd={"ee_linear": 1.0})
    with pytest.raises(InvalidArgumentError, match="singular_threshold"):
        TaskPD(robot, part, ("passive",), ref, singular_threshold=0.0)
    with pytest.raises(InvalidArgumentError, match="metric"):
        TaskPD(robot, part, ("passive",), ref, metric="energy")
    with pytest.raises(InvalidArgumentError, match="reference"):
        TaskPD(robot, part, ("ee_linear",), TaskReference(passive=ref.passive))
    ctl = TaskPD(
        robot,
        part,
        ("passive",),
        TaskReference(passive=lambda t: (np.array([np.nan]), np.zeros(1), np.zeros(1))),
    )
    with pytest.raises(Exception, match="reference.passive"):
        ctl(0.0, q0, np.zeros(robot.nv))


def test_limit_term_pushes_back_from_the_range_ends(ssrms_light):
    """zeta's limit term: -k_l times the excess over +-(limit - margin), zero inside."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    angles = np.radians([-50.0, -175.0, 150.0, -60.0, 130.0, 171.0, 0.0])
    q = make_configuration(robot, angles)
    ref = TaskReference(passive=lambda t: (np.zeros(1), np.zeros(1), np.zeros(1)))
    ctl = TaskPD(
        robot,
        part,
        ("passive",),
        ref,
        limit_gain=4.0,
        limit_rad=np.radians(179.0),
        limit_margin_rad=np.radians(10.0),
    )
    zeta = ctl.zeta(0.0, q, np.zeros(robot.nv))
    expected = np.zeros(6)  # active joints 2..7
    expected[0] = -4.0 * np.radians(-175.0 + 169.0)  # joint 2: 6 deg past -169
    expected[4] = -4.0 * np.radians(171.0 - 169.0)  # joint 6: 2 deg past 169
    np.testing.assert_allclose(zeta, expected, atol=1e-12)
