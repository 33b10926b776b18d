"""Sliding-mode task control: inside the boundary layer the closed loop is the linear law
(closed form); outside it, on a perturbed plant within the design bound, the reaching
condition s s' <= -eta |s| holds; the shared law is PassiveSlidingMode's; bad input."""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import constant_reference, pd_error_closed_form
from fsjf.motion.sliding_mode import PassiveSlidingMode
from fsjf.motion.task_pd import TaskPD, TaskReference
from fsjf.motion.task_sliding_mode import TaskSlidingMode
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.simulate import simulate_torque


def _ee_position(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].translation.copy()


def _ee_line(p0, velocity):
    """ee reference p0 + velocity t [m], zero acceleration."""
    velocity = np.asarray(velocity, dtype=float)
    return lambda t: SimpleNamespace(position=p0 + velocity * t, velocity=velocity, acceleration=np.zeros(3))


def _plant_ee_acceleration(plant, part, q, v, tau_a):
    """(classical ee acceleration (3,), ee velocity (3,)) on ``plant`` under tau_A, by
    ``pin.aba`` and Pinocchio's frame acceleration (independent of fsjf's maps)."""
    tau = np.zeros(plant.nv)
    tau[part.active_indices] = tau_a
    a = pin.aba(plant.model, plant.data, q, v, tau)
    pin.forwardKinematics(plant.model, plant.data, q, v, a)
    frame = plant.ee_frame_id
    pin.updateFramePlacements(plant.model, plant.data)
    acc = pin.getFrameClassicalAcceleration(plant.model, plant.data, frame, pin.LOCAL_WORLD_ALIGNED)
    vel = pin.getFrameVelocity(plant.model, plant.data, frame, pin.LOCAL_WORLD_ALIGNED)
    return acc.linear.copy(), vel.linear.copy()


@dataclass(frozen=True)
class _Commanded(TaskPD):
    """TaskPD's solve with a fixed desired task acceleration (``commanded[0]``): the affine
    map a* -> the plant's task acceleration, to measure the plant's Delta_G and d."""

    commanded: Any = None

    def row_law(self, block, acc_ref, e, edot):
        return self.commanded[0]


def test_inside_the_layer_the_closed_loop_is_the_linear_law(ssrms_light):
    """Exact model, set-point offsets from rest with |s| <= phi all along: every row's
    error obeys e'' + (lam + c) e' + lam c e = 0, c = k + K/phi (closed form)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    p0 = _ee_position(robot, q0)
    theta0 = q0[robot.q_index(1)]
    d_ee, d_theta = np.array([0.05, -0.03, 0.02]), np.radians(2.0)
    ref = TaskReference(_ee_line(p0 + d_ee, np.zeros(3)), constant_reference([theta0 + d_theta]))
    lam, k = 0.6, 0.4
    gains = {
        "switching_gain": {"ee_linear": 0.05, "passive": 0.02},
        "boundary_layer": {"ee_linear": 0.1, "passive": 0.04},
    }
    ctl = TaskSlidingMode(
        robot,
        part,
        ("ee_linear", "passive"),
        ref,
        lam=lam,
        k=k,
        singular_threshold=1e-12,
        max_damping=0.0,
        **gains,
    )
    t = np.linspace(0.0, 3.0, 7)  # 3 s: the slower mode (rate lam = 0.6 /s) has decayed by 1/6
    run = simulate_torque(
        robot, part, q0, np.zeros(robot.nv), (0.0, 3.0), ctl, t_eval=t, rtol=1e-11, atol=1e-11
    )
    assert run.success
    for block, e0 in (("ee_linear", d_ee), ("passive", np.array([d_theta]))):
        c = k + gains["switching_gain"][block] / gains["boundary_layer"][block]
        assert lam * np.abs(e0).max() < gains["boundary_layer"][block]  # starts (and stays) in the layer
        shape = pd_error_closed_form(t, 1.0, 0.0, lam * c, lam + c)
        if block == "ee_linear":
            err = p0 + d_ee - np.array([_ee_position(robot, q) for q in run.q])
        else:
            err = (theta0 + d_theta - run.q[:, robot.q_index(1)])[:, None]
        np.testing.assert_allclose(err, np.outer(shape, e0), atol=1e-7 * np.abs(e0).max())
    # and not the PD law of the default gains: the layer's slope matters
    other = pd_error_closed_form(t, 1.0, 0.0, 1.0, 2.0)
    assert np.abs(other - shape).max() > 1e-2


def test_reaching_condition_outside_the_layer_on_a_perturbed_plant(ssrms_light, rng):
    """At random states of a perturbed plant (mass, inertia, a payload), with eps and D
    measured on that plant at that state: every ee row outside the layer has
    s s' <= -eta |s| (the design rule), and without the switching term some row does not."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    plant = perturb_robot(robot, PlantUncertainty.relative(0.2, payload_kg=20.0), rng)
    lam, k, phi, eta = 0.5, 0.0, 1e-4, 0.02
    violated_without = 0
    for _ in range(4):
        q, v = random_state(robot, rng, velocity_scale=0.2)
        ref = TaskReference(
            _ee_line(_ee_position(robot, q) + rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.1, 0.1, 3))
        )
        holder = [np.zeros(3)]
        probe = _Commanded(robot, part, ("ee_linear",), ref, singular_threshold=1e-12, commanded=holder)
        d0 = _plant_ee_acceleration(plant, part, q, v, probe(0.0, q, v))[0]
        gain = np.empty((3, 3))
        for j in range(3):
            holder[0] = np.eye(3)[j]
            gain[:, j] = _plant_ee_acceleration(plant, part, q, v, probe(0.0, q, v))[0] - d0
        eps = np.abs(gain - np.eye(3)).sum(axis=1).max()
        big_d = np.abs(d0).max()
        assert 0.0 < eps < 1.0 and big_d > 0.0
        for switching, check in ((big_d + eta, True), (0.0, False)):
            ctl = TaskSlidingMode(
                robot, part, ("ee_linear",), ref, lam=lam, k=k, switching_gain=switching,
                boundary_layer=phi, gain_error=eps if check else 0.0, singular_threshold=1e-12,
            )  # fmt: skip
            s = ctl.sliding_variables(0.0, q, v)["ee_linear"]
            acc, vel = _plant_ee_acceleration(plant, part, q, v, ctl(0.0, q, v))
            point = ref.ee(0.0)
            s_dot = (point.acceleration - acc) + lam * (point.velocity - vel)
            outside = np.abs(s) > phi
            assert outside.any()
            margin = s * s_dot + eta * np.abs(s)
            if check:
                assert np.all(margin[outside] <= 1e-9 * np.abs(s[outside]))
            else:
                violated_without += int(np.any(margin[outside] > 0))
    assert violated_without > 0


def test_passive_rows_reuse_the_passive_sliding_mode_law(ssrms_light, rng):
    """On passive rows alone, the task controller and PassiveSlidingMode command the same
    passive acceleration (one law, two row stacks)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [2, 5])
    q, v = random_state(robot, rng, velocity_scale=0.3)
    target = q[[robot.q_index(j) for j in part.passive]] + np.radians([3.0, -2.0])
    gains = {"lam": 0.7, "k": 0.3, "switching_gain": 0.05, "boundary_layer": 0.01, "gain_error": 0.2}
    task = TaskSlidingMode(
        robot, part, ("passive",), TaskReference(passive=constant_reference(target)), **gains
    )
    passive = PassiveSlidingMode(robot, part, constant_reference(target), **gains)
    desired = task.command(0.0, q, v)["desired"]
    np.testing.assert_allclose(desired, passive.desired_passive_acceleration(0.0, q, v), rtol=1e-14)
    assert set(task.summary()["gains"]["passive"]) == {
        "lam_per_s",
        "k_per_s",
        "switching_gain",
        "boundary_layer",
    }


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"lam": 0.0}, "lam"),
        ({"boundary_layer": 0.0}, "boundary_layer"),
        ({"switching_gain": -1.0}, "switching_gain"),
        ({"gain_error": 1.0}, "gain_error"),
        ({"lam": {"ee_angular": 1.0}}, "lam block"),
        ({"k": float("nan")}, "k"),
    ],
)
def test_bad_input(ssrms_light, kwargs, name):
    robot = ssrms_light
    part = Partition.for_robot(robot, [4])
    ref = TaskReference(passive=constant_reference([0.0]))
    with pytest.raises(InvalidArgumentError, match=name):
        TaskSlidingMode(robot, part, ("passive",), ref, **kwargs)
