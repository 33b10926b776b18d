"""Zero-torque forward dynamics: conservation laws, closed forms, two routes that must agree, bad inputs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, T_LONG, sinusoid_torque
from scipy.integrate import quad

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import base_passive_acceleration
from fsjf.coupling.terms import mass_matrix, momentum_world
from fsjf.errors import (
    InvalidArgumentError,
    NonFiniteError,
    PartitionError,
    ShapeError,
    TimeSpanError,
)
from fsjf.robot.model import load_robot
from fsjf.robot.state import base_rotation, make_configuration
from fsjf.sim.simulate import monitor, simulate_motion, simulate_torque


@pytest.fixture(scope="module")
def robot(ssrms_light):
    return ssrms_light


@pytest.fixture(scope="module")
def partition(robot):
    return Partition.for_robot(robot, [1])


@pytest.fixture(scope="module")
def q0(robot):
    return make_configuration(robot, np.radians(PAPER_Q_DEG))


@pytest.fixture(scope="module")
def long_run(robot, partition, q0):
    """40 s from rest, joint 1 free-swinging, sinusoidal torques on joints 2..7."""
    res = simulate_torque(
        robot, partition, q0, np.zeros(robot.nv), (0.0, T_LONG), sinusoid_torque, rtol=1e-13, atol=1e-13
    )
    assert res.success, res.message
    return res


def prescribed_motion(q0, partition, amplitude_deg, period_s):
    """theta_A(t) = theta_A0 + A (1 - cos(w t)): starts at rest at q0."""
    theta0 = q0[partition.active_indices + 1].copy()
    amp = np.radians(amplitude_deg)
    w = 2.0 * np.pi / period_s

    def theta(t):
        return theta0 + amp * (1.0 - np.cos(w * t)), amp * w * np.sin(w * t), amp * w * w * np.cos(w * t)

    return theta


# -- conservation over the 40 s run -------------------------------------------------------
def test_momentum_is_conserved_over_40_s(robot, long_run):
    mon = monitor(robot, long_run)
    assert np.allclose(mon["momentum"][0], 0.0, atol=1e-12)  # from rest
    assert mon["linear_momentum_drift"] < 1e-8
    assert mon["angular_momentum_drift"] < 1e-8
    # ... about any fixed point (the linear momentum is zero too)
    assert monitor(robot, long_run, point=[3.0, -1.0, 2.0])["momentum_drift"] < 1e-8
    # the run is not trivial: the arm, the base and the passive joint all move
    assert mon["kinetic_energy_J"].max() > 10.0
    assert np.abs(long_run.v[:, :6]).max() > 0.1
    assert np.abs(long_run.v[:, long_run.passive_indices]).max() > 0.1
    assert long_run.t[-1] == T_LONG


def test_nonzero_momentum_is_conserved_in_the_inertial_frame(robot, partition):
    """Start with momentum: random v (P ~ 1e2 kg m/s, L ~ 1e3 kg m^2/s), a tilted base
    away from the origin, torques on the active joints for 10 s.  Total linear momentum and
    angular momentum about a fixed point, in the inertial frame, must stay constant while
    the base turns by tens of degrees.  The 40 s runs above start from rest, where zero
    momentum stays zero whatever the base attitude; here a wrong base attitude rotates P
    and L (e.g. a quaternion rate with omega_0 taken in the inertial frame fails this)."""
    rng = np.random.default_rng(20261213)
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG), [0.4, -0.3, 0.8], [0.3, -0.6, 1.1])
    v0 = rng.normal(scale=0.1, size=robot.nv)
    run = simulate_torque(
        robot,
        partition,
        q0,
        v0,
        (0.0, 10.0),
        sinusoid_torque,
        rtol=1e-12,
        atol=1e-12,
        t_eval=np.linspace(0, 10, 41),
    )
    assert run.success and run.t[-1] == 10.0, run.message
    point = np.array([3.0, -1.0, 2.0])  # fixed in the inertial frame [m]
    momentum = np.array([momentum_world(robot, q, v, point) for q, v in zip(run.q, run.v, strict=True)])
    linear, angular = momentum[:, :3], momentum[:, 3:]
    assert np.linalg.norm(linear[0]) > 10.0 and np.linalg.norm(angular[0]) > 100.0
    assert np.abs(linear - linear[0]).max() < 1e-9 * np.linalg.norm(linear[0])
    assert np.abs(angular - angular[0]).max() < 1e-9 * np.linalg.norm(angular[0])
    # the run is not trivial: the base turns, and the momentum in LOCAL base axes at the
    # moving base origin (M[:6] v) is far from constant
    turn = pin.log3(base_rotation(run.q[-1]) @ base_rotation(q0).T)
    assert np.degrees(np.linalg.norm(turn)) > 20.0
    local = np.array([mass_matrix(robot, q)[:6] @ v for q, v in zip(run.q, run.v, strict=True)])
    assert np.abs(local - local[0]).max() > 0.1 * np.linalg.norm(momentum[0])


def test_kinetic_energy_equals_active_work(robot, partition, long_run):
    """Work-energy theorem: T(t) - T(0) = int_0^t tau_A . thetadot_A dt (no other forces work)."""
    act = partition.active_indices

    def power(t):
        q, v = long_run.state_at(t)
        return float(sinusoid_torque(t, q, v) @ v[act])

    energy = monitor(robot, long_run)["kinetic_energy_J"]
    for i in (len(long_run.t) // 3, len(long_run.t) - 1):
        work, _ = quad(power, 0.0, long_run.t[i], limit=400, epsabs=1e-11, epsrel=1e-12)
        assert energy[i] == pytest.approx(work, rel=1e-11)


def test_torque_mode_records_zero_passive_torque(robot, partition, long_run):
    mon = monitor(robot, long_run)
    assert np.all(mon["passive_torque_Nm"] == 0.0) and np.all(mon["base_wrench"] == 0.0)
    assert np.array_equal(
        long_run.tau[:, partition.active_indices], np.array([sinusoid_torque(t, 0, 0) for t in long_run.t])
    )


def test_quaternion_stays_unit(long_run):
    assert np.allclose(np.linalg.norm(long_run.q[:, 3:7], axis=1), 1.0, atol=1e-15)
    q, _ = long_run.state_at(17.3)
    assert np.linalg.norm(q[3:7]) == pytest.approx(1.0, abs=1e-15)


def test_momentum_conserving_passive_joint_keeps_zero_generalized_momentum(robot, partition, long_run):
    """DESIGN.md: joint 1 (axis through C_0, isotropic base) conserves M[P, :] v on
    zero-momentum motions, so from rest it stays 0 while the joint itself swings."""
    pas, act = partition.passive_indices, partition.active_indices
    p_p, p_a = [], []
    for q, v in zip(long_run.q, long_run.v, strict=True):
        m = mass_matrix(robot, q)
        p_p.append(m[pas] @ v)
        p_a.append(m[act] @ v)
    assert np.abs(p_p).max() < 1e-9 * np.abs(p_a).max()


def test_free_swinging_joint_obeys_lagrange(robot, q0):
    """A non-conserving passive joint: d/dt (M[P, :] v) = 1/2 v^T dM/dtheta_P v (tau_P = 0)."""
    part = Partition.for_robot(robot, [3])
    res = simulate_torque(
        robot, part, q0, np.zeros(robot.nv), (0.0, 6.0), sinusoid_torque, rtol=1e-12, atol=1e-12
    )
    (pas,) = part.passive_indices
    h_t, h_q = 1e-3, 1e-6

    def p_passive(t):
        q, v = res.state_at(t)
        return mass_matrix(robot, q)[pas] @ v

    rates, forces = [], []
    for t in (1.5, 3.0, 4.5):
        q, v = res.state_at(t)
        dq = np.zeros(robot.nq)
        dq[pas + 1] = h_q
        dm = (mass_matrix(robot, q + dq) - mass_matrix(robot, q - dq)) / (2 * h_q)
        forces.append(0.5 * v @ dm @ v)
        rates.append((p_passive(t + h_t) - p_passive(t - h_t)) / (2 * h_t))
    assert np.max(np.abs(forces)) > 1e-3  # the joint is not momentum-conserving
    assert np.allclose(rates, forces, rtol=1e-5, atol=1e-6 * np.max(np.abs(forces)))


# -- closed forms -------------------------------------------------------------------------
def test_uniform_drift_without_torque(robot, partition):
    """Zero torque, only a base translation: the whole arm drifts rigidly, r_0 = r_0(0) + R_0 v_0 t."""
    q = make_configuration(robot, np.radians(PAPER_Q_DEG), [1.0, 2.0, -0.5], [0.5, -0.3, 1.2])
    v = np.zeros(robot.nv)
    v[:3] = [0.2, -0.1, 0.05]  # local base frame
    res = simulate_torque(
        robot, partition, q, v, (0.0, 5.0), lambda t, q, v: np.zeros(6), t_eval=np.linspace(0, 5, 6)
    )
    expected = q[:3] + np.outer(res.t, base_rotation(q) @ v[:3])
    assert np.allclose(res.q[:, :3], expected, rtol=0.0, atol=1e-12)
    assert np.allclose(res.q[:, 3:], q[3:], atol=1e-12)
    assert np.allclose(res.v, v, atol=1e-12)


def test_axisymmetric_last_link_spin_up_closed_form():
    """Joints 1-6 locked, constant torque on joint 7 from rest.

    Link 7 is axisymmetric about its joint axis z with its centroid on it, so its spin
    moves no centroid and adds ``I_zz thetadot z`` to the angular momentum.  Zero total
    momentum then makes the rest (base + links 1-6 + link 7's centroid) rotate rigidly
    about the fixed system CoM with ``omega = -thetadot I_zz I_sys^-1 z`` (I_sys: the
    locked system's inertia about its CoM), a fixed axis in the base frame.  So
    ``thetaddot = tau / I_eff`` with ``I_eff = I_zz (1 - I_zz z^T I_sys^-1 z)``, and the
    base turns by ``-(theta - theta_0) I_zz I_sys^-1 z``.
    """
    angles = np.radians(PAPER_Q_DEG)
    robot = load_robot(
        base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={k: angles[k - 1] for k in range(1, 7)}
    )
    part = Partition.for_robot(robot, [])
    theta0, torque = 0.3, 0.01
    q0 = make_configuration(robot, [theta0], [1.0, -2.0, 0.5], [0.3, -0.2, 0.8])
    t_eval = np.linspace(0.0, 10.0, 11)
    res = simulate_torque(
        robot, part, q0, np.zeros(robot.nv), (0.0, 10.0), lambda t, q, v: [torque], t_eval=t_eval
    )
    model, data = robot.model, robot.data
    jid = model.njoints - 1
    inertia7 = model.inertias[jid]
    assert np.allclose(inertia7.lever[:2], 0.0) and inertia7.inertia[0, 0] == inertia7.inertia[1, 1]
    izz = inertia7.inertia[2, 2]
    pin.ccrba(model, data, q0, np.zeros(robot.nv))
    i_sys, com = data.Ig.inertia.copy(), data.com[0].copy()
    pin.forwardKinematics(model, data, q0)
    z = data.oMi[jid].rotation[:, 2]
    w = izz * np.linalg.solve(i_sys, z)
    i_eff = izz * (1.0 - z @ w)
    theta = theta0 + 0.5 * torque / i_eff * res.t**2
    assert np.allclose(res.q[:, 7], theta, rtol=1e-10)
    assert theta[-1] - theta0 > 5.0  # several radians: a real test of the coupling
    for t, q, th in zip(res.t[1:], res.q[1:], theta[1:], strict=True):
        turn = pin.exp3(-(th - theta0) * w)
        base_turn = pin.log3(base_rotation(q) @ base_rotation(q0).T)
        assert np.allclose(base_turn, -(th - theta0) * w, rtol=1e-8, atol=1e-14), t
        assert np.allclose(q[:3], com + turn @ (q0[:3] - com), atol=1e-12), t


# -- motion-driven ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def motion_run(robot, partition, q0):
    theta = prescribed_motion(q0, partition, [10.0, -20.0, 15.0, 10.0, -10.0, 30.0], 10.0)
    res = simulate_motion(
        robot, partition, q0, np.zeros(robot.nv), (0.0, 10.0), theta, rtol=1e-11, atol=1e-11
    )
    assert res.success, res.message
    return res, theta


def test_motion_mode_follows_prescription_with_zero_passive_torque(robot, partition, motion_run):
    res, theta = motion_run
    act = partition.active_indices
    for t, q, v in zip(res.t, res.q, res.v, strict=True):
        pos, vel, _ = theta(t)
        assert np.array_equal(q[act + 1], pos) and np.array_equal(v[act], vel)
    # integrating the prescribed rates reproduces the prescribed positions
    assert res.metadata["active_consistency"]["position_rad"] < 1e-8
    assert res.metadata["active_consistency"]["velocity_rad_s"] < 1e-8
    # the rnea route (eq 57) sees no base wrench and no passive torque for eq 56's a
    mon = monitor(robot, res)
    scale = np.abs(res.tau[:, act]).max()
    assert scale > 1.0
    assert np.abs(mon["passive_torque_Nm"]).max() < 1e-9 * scale
    assert np.abs(mon["base_wrench"]).max() < 1e-9 * scale
    assert mon["momentum_drift"] < 1e-7
    assert np.abs(res.v[:, partition.passive_indices]).max() > 0.01


def test_motion_and_torque_modes_agree(robot, partition, q0, motion_run):
    """Replay the torques the motion needs (eq 57) through pin.aba: same trajectory."""
    res, theta = motion_run
    act = partition.active_indices

    def replay(t, q, v):
        qm, vm = res.state_at(t)
        a = base_passive_acceleration(robot, partition, qm, vm, theta(t)[2])
        return pin.rnea(robot.model, robot.data, qm, vm, a)[act]

    t_eval = np.linspace(0.0, 10.0, 21)
    rep = simulate_torque(
        robot, partition, q0, np.zeros(robot.nv), (0.0, 10.0), replay, t_eval=t_eval, rtol=1e-11, atol=1e-11
    )
    for t, q, v in zip(rep.t, rep.q, rep.v, strict=True):
        qm, vm = res.state_at(t)
        assert np.allclose(q, qm, rtol=0.0, atol=1e-8), t
        assert np.allclose(v, vm, rtol=0.0, atol=1e-8), t


def test_motion_mode_checks_initial_state(robot, partition, q0):
    theta = prescribed_motion(q0, partition, [10.0] * 6, 10.0)
    q_bad = q0.copy()
    q_bad[8] += 0.1
    with pytest.raises(InvalidArgumentError, match="theta_active"):
        simulate_motion(robot, partition, q_bad, np.zeros(robot.nv), (0.0, 1.0), theta)
    with pytest.raises(ShapeError, match="velocity"):
        simulate_motion(
            robot, partition, q0, np.zeros(robot.nv), (0.0, 1.0), lambda t: (theta(t)[0], [0.0], theta(t)[2])
        )


# -- validation ---------------------------------------------------------------------------
def test_reversed_time_span(robot, partition, q0):
    with pytest.raises(TimeSpanError):
        simulate_torque(robot, partition, q0, np.zeros(robot.nv), (1.0, 0.0), sinusoid_torque)
    with pytest.raises(TimeSpanError):
        simulate_motion(robot, partition, q0, np.zeros(robot.nv), (1.0, 1.0), lambda t: None)


def test_non_finite_initial_state(robot, partition, q0):
    q_nan = q0.copy()
    q_nan[9] = np.nan
    with pytest.raises(NonFiniteError, match="q0"):
        simulate_torque(robot, partition, q_nan, np.zeros(robot.nv), (0.0, 1.0), sinusoid_torque)
    v_inf = np.zeros(robot.nv)
    v_inf[2] = np.inf
    with pytest.raises(NonFiniteError, match="v0"):
        simulate_torque(robot, partition, q0, v_inf, (0.0, 1.0), sinusoid_torque)
    with pytest.raises(ShapeError):
        simulate_torque(robot, partition, q0[:-1], np.zeros(robot.nv), (0.0, 1.0), sinusoid_torque)


@pytest.mark.parametrize(
    ("bad", "error"),
    [
        (lambda t, q, v: np.zeros(5), ShapeError),
        (lambda t, q, v: np.full(6, np.nan) if t > 0.1 else np.zeros(6), NonFiniteError),
        (lambda t, q, v: "torque", InvalidArgumentError),
    ],
)
def test_bad_torque_callback_gives_clear_error(robot, partition, q0, bad, error):
    with pytest.raises(error, match="tau_active"):
        simulate_torque(robot, partition, q0, np.zeros(robot.nv), (0.0, 1.0), bad)


def test_partition_must_fit_robot(q0):
    locked = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={7: 0.0})
    with pytest.raises(PartitionError):
        simulate_torque(locked, Partition.create(7, [1]), q0[:-1], np.zeros(12), (0.0, 1.0), sinusoid_torque)


@pytest.mark.parametrize(
    "kwargs", [{"method": "Euler"}, {"rtol": 0.0}, {"atol": -1.0}, {"max_step": 0.0}, {"t_eval": [0.5, 0.2]}]
)
def test_bad_solver_options(robot, partition, q0, kwargs):
    with pytest.raises(InvalidArgumentError):
        simulate_torque(robot, partition, q0, np.zeros(robot.nv), (0.0, 1.0), sinusoid_torque, **kwargs)


def test_torque_callback_keyed_by_joint_number_matches_the_array_form(ssrms_light):
    """Two routes to one run: ``{2: 1.0, 5: -0.5}`` and the array in active order (joint 1
    passive: index 0 is joint 2, index 3 is joint 5) give identical samples."""
    from fsjf.errors import JointNumberError

    robot = ssrms_light
    q0 = make_configuration(robot, joint_angles_deg=PAPER_Q_DEG)
    span, t_eval = (0.0, 2.0), np.linspace(0.0, 2.0, 5)
    keyed = simulate_torque(
        robot, 1, q0, np.zeros(robot.nv), span, lambda t, q, v: {2: 1.0, 5: -0.5}, t_eval=t_eval
    )
    array = np.array([1.0, 0.0, 0.0, -0.5, 0.0, 0.0])
    ordered = simulate_torque(
        robot,
        Partition.for_robot(robot, [1]),
        q0,
        np.zeros(robot.nv),
        span,
        lambda t, q, v: array,
        t_eval=t_eval,
    )
    assert np.array_equal(keyed.q, ordered.q) and np.array_equal(keyed.tau, ordered.tau)
    assert keyed.tau[0, robot.v_index(2)] == 1.0 and keyed.tau[0, robot.v_index(1)] == 0.0
    for bad in ({1: 1.0}, {8: 1.0}, {"2": 1.0}):
        with pytest.raises(JointNumberError, match="active joint"):
            simulate_torque(robot, [1], q0, np.zeros(robot.nv), span, lambda t, q, v, b=bad: b)


def test_simulate_accepts_a_robot_name_and_refuses_a_bad_partition():
    from fsjf.errors import InvalidArgumentError

    q0 = make_configuration("ssrms", joint_angles_deg=PAPER_Q_DEG)
    run = simulate_torque("ssrms", [1], q0, np.zeros(13), (0.0, 0.5), lambda t, q, v: {3: 1.0})
    assert run.success and run.metadata["passive"] == [1]
    with pytest.raises(InvalidArgumentError, match="partition='1'"):
        simulate_torque("ssrms", "1", q0, np.zeros(13), (0.0, 0.5), lambda t, q, v: {3: 1.0})


def test_a_run_whose_first_step_fails_is_a_failed_result_not_a_crash(robot, partition, q0):
    """Torques so large that the first step overflows: solve_ivp keeps no sample at all; the
    result is the initial state alone, with a failed status (it was an AttributeError).  It
    runs under the suite's RuntimeWarning-as-error filter: no overflow warning escapes (one did,
    from solve_ivp's initial-step norm, in CI)."""
    res = simulate_torque(
        robot, partition, q0, np.zeros(robot.nv), (0.0, 1.0), lambda t, q, v: np.full(6, 1e305)
    )
    assert res.status == -1 and not res.success
    assert res.t.tolist() == [0.0] and np.array_equal(res.q[0], q0) and not res.v.any()
