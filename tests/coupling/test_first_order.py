"""First-order coupling (eqs 6-16, 31, 42): momentum, conservation, finite differences.

Physics, reached by two routes: zero total momentum (eq 13) for the velocities the
relations produce, the paper's H of eq 9 rebuilt from ``momentum_world`` in inertial
coordinates, the generalized momentum of a free-swinging joint along a torque-driven
simulation (RK4 on ``pin.aba``, written here), and finite differences of the ``ee`` pose.
No expected number here comes from the code under test.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state, rel_error

from fsjf.coupling.conservation import momentum_conservation
from fsjf.coupling.first_order import (
    NoExactFirstOrderRelation,
    first_order_coupling,
    paper_base_passive_velocity,
    paper_ee_jacobian_and_rate,
)
from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import (
    ee_acceleration_drift,
    ee_jacobian,
    mass_matrix,
    momentum_matrix,
    momentum_world,
)
from fsjf.errors import InvalidArgumentError, NonFiniteError, PartitionError
from fsjf.robot.model import load_robot
from fsjf.robot.state import base_twist_world_from_local, make_configuration

# (robot fixture, passive joints, form): the exact form only where every passive joint is
# momentum-conserving (1 with an isotropic base, 7 always).
CASES = [
    ("ssrms_light", [1], "paper"),
    ("ssrms_light", [1, 4], "paper"),
    ("ssrms_light", [2, 5, 6], "paper"),
    ("ssrms", [3], "paper"),
    ("light_locked", [1, 2], "paper"),
    ("ssrms_light", [1], "exact"),
    ("ssrms_light", [7], "exact"),
    ("ssrms_light", [1, 7], "exact"),
    ("ssrms", [1], "exact"),
    ("light_locked", [1], "exact"),
]
CASE_IDS = [f"{name}-P{''.join(map(str, p))}-{form}" for name, p, form in CASES]


def _full_v(robot, partition, q, bp_rates, active_rates) -> np.ndarray:
    """Pinocchio v from [thetadot_b (inertial); thetadot_P] and thetadot_A."""
    v = np.zeros(robot.nv)
    v[:6] = base_twist_world_from_local(q).T @ bp_rates[:6]
    v[partition.passive_indices] = bp_rates[6:]
    v[partition.active_indices] = active_rates
    return v


def _paper_h(robot, q) -> np.ndarray:
    """The paper's H of eq 9, built column by column from the physics: total momentum
    [P; L about the inertial origin] per unit of the paper's rates (base rates inertial)."""
    rot6 = base_twist_world_from_local(q)
    cols = []
    for k in range(robot.nv):
        v = np.zeros(robot.nv)
        if k < 6:
            v[:6] = rot6.T[:, k]  # unit inertial base rate -> local v
        else:
            v[k] = 1.0
        cols.append(momentum_world(robot, q, v))
    return np.column_stack(cols)


def _ee_pose(robot, q):
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].copy()


def _table3_q(robot):
    return make_configuration(robot, np.radians(PAPER_Q_DEG))


# -- momentum -------------------------------------------------------------------------------


def test_momentum_world_by_summing_the_bodies(ssrms_light, rng):
    """Total momentum as the sum over bodies of their spatial momenta, and the base rows
    of M as the momentum about the base origin in base axes."""
    robot = ssrms_light
    model, data = robot.model, robot.data
    for _ in range(3):
        q, v = random_state(robot, rng)
        pin.forwardKinematics(model, data, q, v)
        total = pin.Force.Zero()
        for j in range(1, model.njoints):
            total += data.oMi[j].act(model.inertias[j] * data.v[j])
        h = momentum_world(robot, q, v)
        assert rel_error(h, total.vector) < 1e-12
        # P = M_total v_com
        pin.centerOfMass(model, data, q, v)
        assert rel_error(h[:3], robot.total_mass_kg() * data.vcom[0]) < 1e-12
        # about the (moving) base origin: R6 M[0:6, :] v
        h_base = momentum_world(robot, q, v, point=q[:3])
        assert rel_error(h_base, base_twist_world_from_local(q) @ momentum_matrix(robot, q) @ v) < 1e-12
        assert np.array_equal(momentum_matrix(robot, q), mass_matrix(robot, q)[:6])


@pytest.mark.parametrize(("robot_name", "passive", "form"), CASES, ids=CASE_IDS)
def test_relation_velocities_carry_zero_momentum(request, rng, robot_name, passive, form):
    """Eq 13: v built from [thetadot_b; thetadot_P] = J_bPA thetadot_A has zero total
    momentum; in the exact form the passive generalized momenta M[P, :] v vanish too, and
    eq 16 gives the ee twist."""
    robot = request.getfixturevalue(robot_name)
    part = Partition.for_robot(robot, passive=passive)
    ia, ip = part.active_indices, part.passive_indices
    for _ in range(3):
        q, _ = random_state(robot, rng)
        fo = first_order_coupling(robot, part, q, form)
        assert fo.exists and fo.form == form
        rates = rng.normal(size=len(ia))
        v = _full_v(robot, part, q, fo.J_bPA @ rates, rates)
        m = mass_matrix(robot, q)
        # the momentum the active joints alone would carry sets the scale
        v_act = np.zeros(robot.nv)
        v_act[ia] = rates
        scale = np.linalg.norm(momentum_world(robot, q, v_act))
        assert np.linalg.norm(momentum_world(robot, q, v)) < 1e-10 * scale
        assert np.linalg.norm(m[:6] @ v) < 1e-10 * np.linalg.norm(m[:6] @ v_act)
        p_scale = np.linalg.norm(m[np.ix_(ip, ia)] @ rates)
        if form == "exact":
            assert np.linalg.norm(m[ip] @ v) < 1e-10 * p_scale
        else:  # the minimum-norm choice is not what a free joint does
            assert np.linalg.norm(m[ip] @ v) > 1e-4 * p_scale
        assert rel_error(fo.J_eA @ rates, ee_jacobian(robot, q) @ v) < 1e-12
        assert fo.J_bA.shape == (6, len(ia)) and fo.J_PA.shape == (len(ip), len(ia))


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5, 6]])
def test_paper_form_is_eq_14_in_inertial_coordinates(ssrms_light, rng, passive):
    """The paper's J_bPA = -H_bP^+ H_A with H of eq 9 in inertial coordinates (rebuilt
    here from momentum_world about the inertial origin, base off the origin and rotated)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    bp, ia = part.base_passive_indices, part.active_indices
    for _ in range(3):
        q, _ = random_state(robot, rng, position_scale=2.0)
        h = _paper_h(robot, q)
        expected = -np.linalg.pinv(h[:, bp]) @ h[:, ia]
        fo = first_order_coupling(robot, part, q, "paper")
        assert rel_error(fo.J_bPA, expected) < 1e-9
        # eq 14 with xi: the null-space term is the projection of xi on ker(H_bP)
        rates, xi = rng.normal(size=len(ia)), rng.normal(size=len(bp))
        without = paper_base_passive_velocity(robot, part, q, rates)
        assert rel_error(without, expected @ rates) < 1e-9
        with_xi = paper_base_passive_velocity(robot, part, q, rates, xi)
        null_part = (np.eye(len(bp)) - np.linalg.pinv(h[:, bp]) @ h[:, bp]) @ xi
        assert np.linalg.norm(null_part) > 1e-3 * np.linalg.norm(xi)  # a p-dim null space
        assert rel_error(with_xi - without, null_part) < 1e-8
        # and any xi keeps the momentum zero
        v = _full_v(robot, part, q, with_xi, rates)
        v_act = np.zeros(robot.nv)
        v_act[ia] = rates
        assert np.linalg.norm(momentum_world(robot, q, v)) < 1e-10 * np.linalg.norm(
            momentum_world(robot, q, v_act)
        )


def test_paper_relation_is_the_minimum_norm_part_of_the_exact_one(ssrms_light, rng):
    """Both solve eq 13, so they differ by a null-space vector of H_bP, and the paper's is
    the projection of the exact one on the row space (the minimum-norm solution)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1])
    bp = part.base_passive_indices
    for _ in range(3):
        q, _ = random_state(robot, rng)
        h_bp = _paper_h(robot, q)[:, bp]
        exact = first_order_coupling(robot, part, q, "exact").J_bPA
        paper = first_order_coupling(robot, part, q, "paper").J_bPA
        assert rel_error(np.linalg.pinv(h_bp) @ h_bp @ exact, paper) < 1e-9
        assert rel_error(h_bp @ (exact - paper), 0.0, np.linalg.norm(h_bp @ exact)) < 1e-10
        assert np.all(np.linalg.norm(paper, axis=0) <= np.linalg.norm(exact, axis=0) * (1 + 1e-12))


def test_without_passive_joints_both_forms_are_the_unique_solution(ssrms_light, rng):
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[])
    q, _ = random_state(robot, rng)
    m = mass_matrix(robot, q)
    unique = base_twist_world_from_local(q) @ -np.linalg.solve(m[:6, :6], m[:6, 6:])
    for form in ("exact", "paper"):
        fo = first_order_coupling(robot, part, q, form)
        assert rel_error(fo.J_bPA, unique) < 1e-9
        assert fo.J_PA.shape == (0, 7)


# -- momentum conservation of a free-swinging joint -----------------------------------------


@pytest.mark.parametrize("joint", range(1, 8))
def test_table3_momentum_conserving_joints(ssrms_light, joint):
    """Table 3 state, light isotropic base: joints 1 (axis through C_0) and 7 (axisymmetric
    last link, so M does not depend on theta_7) conserve; joints 2-6 do not."""
    check = momentum_conservation(
        ssrms_light, Partition.for_robot(ssrms_light, passive=[joint]), _table3_q(ssrms_light)
    )
    assert check.joints == (joint,)
    if joint in (1, 7):
        assert check.all_conserving and check.residual[0] < 1e-8
    else:
        assert not check.all_conserving and check.residual[0] > 1e-3
    fo = first_order_coupling(
        ssrms_light, Partition.for_robot(ssrms_light, passive=[joint]), _table3_q(ssrms_light)
    )
    assert fo.exists == (joint in (1, 7))


@pytest.mark.parametrize("robot_name", ["ssrms_light", "ssrms", "light_locked"])
def test_joints_1_and_7_conserve_at_random_configurations(request, rng, robot_name):
    robot = request.getfixturevalue(robot_name)
    conserving = [k for k in (1, 7) if k in robot.joint_numbers]
    others = [k for k in robot.joint_numbers if k not in (1, 7)]
    part = Partition.for_robot(robot, passive=conserving + others[:-1])
    for _ in range(5):
        q, _ = random_state(robot, rng)
        check = momentum_conservation(robot, part, q)
        got = dict(zip(check.joints, check.conserving, strict=True))
        residual = dict(zip(check.joints, check.residual, strict=True))
        for k in conserving:
            assert got[k] and residual[k] < 1e-8, (k, residual[k])
        for k in others[:-1]:
            assert not got[k] and residual[k] > 1e-3, (k, residual[k])


@pytest.mark.parametrize(
    ("inertia", "conserving"),
    [([100.0, 100.0, 150.0], True), ([150.0, 100.0, 100.0], False), ([100.0, 120.0, 140.0], False)],
)
def test_joint_1_conserves_only_for_a_base_symmetric_about_z0(rng, inertia, conserving):
    """Noether: rotating the base about z_0 against joint 1 leaves the arm in place, and
    the Lagrangian unchanged iff I_0 is symmetric about z_0; on zero-momentum motions the
    conserved quantity is then joint 1's generalized momentum itself."""
    robot = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=inertia)
    part = Partition.for_robot(robot, passive=[1])
    for _ in range(3):
        q, _ = random_state(robot, rng)
        check = momentum_conservation(robot, part, q)
        assert check.all_conserving == conserving, check.residual
        if not conserving:
            assert check.residual[0] > 1e-3


def test_free_joint_momentum_rate_is_dT_dtheta(ssrms_light, rng):
    """The law behind momentum_conservation: for tau_P = 0, d/dt M[P, :] v = 1/2 v^T
    (dM/dtheta_P) v (finite difference along the ABA motion against that of M).  On
    zero-momentum velocities it vanishes for joint 1, not for joint 4."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 4])
    ip, ia = part.passive_indices, part.active_indices
    for zero_momentum in (False, True):
        q, v = random_state(robot, rng)
        if zero_momentum:
            fo = first_order_coupling(robot, part, q, "paper")
            v = _full_v(robot, part, q, fo.J_bPA @ v[ia], v[ia])
        tau = np.zeros(robot.nv)
        tau[ia] = rng.normal(size=len(ia)) * 50.0
        a = pin.aba(robot.model, robot.data, q, v, tau)
        h = 1e-5
        qp, qm = pin.integrate(robot.model, q, h * v), pin.integrate(robot.model, q, -h * v)
        rate = (mass_matrix(robot, qp)[ip] @ (v + h * a) - mass_matrix(robot, qm)[ip] @ (v - h * a)) / (2 * h)
        dtdq, bound = [], []
        for number in part.passive:
            iq = robot.q_index(number)
            dq = np.zeros(robot.nq)
            dq[iq] = h
            dm = (mass_matrix(robot, q + dq) - mass_matrix(robot, q - dq)) / (2 * h)
            dtdq.append(0.5 * v @ dm @ v)
            bound.append(0.5 * np.linalg.norm(dm, 2) * (v @ v))  # |1/2 v^T dM v| <= this
        assert rel_error(rate, dtdq, max(bound)) < 1e-7
        if zero_momentum:
            assert abs(dtdq[0]) < 1e-8 * bound[0]  # joint 1, although dM/dtheta_1 != 0
            assert abs(dtdq[1]) > 1e-5 * bound[1]  # joint 4: many orders above joint 1


# -- a torque-driven simulation from rest (RK4 on pin.aba, written here) ----------------------


def _simulate(robot, partition, q0, rng, duration=3.0, dt=0.01):
    """RK4 from rest under smooth random active torques, tau_b = tau_P = 0.

    The dynamics of (theta, v) do not depend on the base pose (no gravity), so the joint
    part is plain RK4; the base pose is carried along with pin.integrate.  Returns the
    sampled (t, q, v) lists.
    """
    act = partition.active_indices
    # effective inertia of the active joints with base and passive joints free (the
    # inverse of the active block of M^-1): about 0.02-0.06 rad/s^2 on each, three sines
    m_eff = np.linalg.inv(np.linalg.inv(mass_matrix(robot, q0))[np.ix_(act, act)])
    amp = rng.uniform(0.02, 0.06, (3, len(act))) * np.diag(m_eff)
    omega = rng.uniform(0.5, 3.0, (3, len(act)))
    phase = rng.uniform(0.0, 2 * np.pi, (3, len(act)))

    def accel(q, v, t):
        tau = np.zeros(robot.nv)
        tau[act] = (amp * np.sin(omega * t + phase)).sum(axis=0)
        return pin.aba(robot.model, robot.data, q, v, tau).copy()

    q, v, t = q0.copy(), np.zeros(robot.nv), 0.0
    samples = [(t, q.copy(), v.copy())]
    for _ in range(round(duration / dt)):
        a1 = accel(q, v, t)
        v2 = v + 0.5 * dt * a1
        a2 = accel(pin.integrate(robot.model, q, 0.5 * dt * v), v2, t + 0.5 * dt)
        v3 = v + 0.5 * dt * a2
        a3 = accel(pin.integrate(robot.model, q, 0.5 * dt * v2), v3, t + 0.5 * dt)
        v4 = v + dt * a3
        a4 = accel(pin.integrate(robot.model, q, dt * v3), v4, t + dt)
        q = pin.integrate(robot.model, q, dt / 6 * (v + 2 * v2 + 2 * v3 + v4))
        v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        t += dt
        samples.append((t, q.copy(), v.copy()))
    return samples


def _passive_momentum(robot, partition, samples):
    """(N,) M[P, :] v of the single passive joint, and (N,) its scale ||M[P, :]|| ||v||."""
    ip = partition.passive_indices
    p, scale = [], []
    for _, q, v in samples:
        row = mass_matrix(robot, q)[ip[0]]
        p.append(row @ v)
        scale.append(np.linalg.norm(row) * np.linalg.norm(v))
    return np.array(p), np.array(scale)


def test_simulated_free_joint_1_keeps_zero_momentum_joint_4_does_not(ssrms_light, rng):
    robot = ssrms_light
    q0 = _table3_q(robot)

    part1 = Partition.for_robot(robot, passive=[1])
    run1 = _simulate(robot, part1, q0, rng)
    p1, scale1 = _passive_momentum(robot, part1, run1)
    assert scale1.max() > 10.0  # the arm really moves [kg m^2/s]
    assert np.abs(p1).max() < 1e-8 * scale1.max()
    # the total momentum stays zero as well (sanity of the integrator)
    assert max(np.linalg.norm(momentum_world(robot, q, v)) for _, q, v in run1) < 1e-8 * scale1.max()

    part4 = Partition.for_robot(robot, passive=[4])
    run4 = _simulate(robot, part4, q0, rng)
    p4, scale4 = _passive_momentum(robot, part4, run4)
    assert np.abs(p4).max() > 1e-5 * scale4.max()  # 1000x the bound that joint 1 meets
    # and it grows as the integral of dT/dtheta_4 = 1/2 v^T (dM/dtheta_4) v
    iq, step = robot.q_index(4), 1e-6
    rate = []
    for _, q, v in run4:
        dq = np.zeros(robot.nq)
        dq[iq] = step
        rate.append(0.5 * v @ ((mass_matrix(robot, q + dq) - mass_matrix(robot, q - dq)) / (2 * step)) @ v)
    t = np.array([s[0] for s in run4])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (np.array(rate[1:]) + rate[:-1]) * np.diff(t))])
    assert rel_error(p4, integral) < 1e-3


@pytest.mark.parametrize("robot_name", ["ssrms_light", "ssrms"])
def test_exact_relation_predicts_the_simulated_velocities_and_the_paper_does_not(request, rng, robot_name):
    """Joint 1 passive, from rest: the simulated base (inertial) and passive velocities are
    J_bPA thetadot_A of the exact form along the whole trajectory.  The paper's minimum-norm
    J_bPA misses them by the null-space part (O(10%) for the light base; for the heavy
    base it predicts no joint-1 motion, while joint 1 really counter-rotates)."""
    robot = request.getfixturevalue(robot_name)
    part = Partition.for_robot(robot, passive=[1])
    ip, ia = part.passive_indices, part.active_indices
    run = _simulate(robot, part, _table3_q(robot), rng, duration=2.0)
    err_exact, err_paper, err_paper_p = [], [], []
    for _, q, v in run[1::5]:
        simulated = np.concatenate([base_twist_world_from_local(q) @ v[:6], v[ip]])
        exact = first_order_coupling(robot, part, q, "exact")
        paper = first_order_coupling(robot, part, q, "paper")
        err_exact.append(rel_error(exact.J_bPA @ v[ia], simulated))
        err_paper.append(rel_error(paper.J_bPA @ v[ia], simulated))
        err_paper_p.append(rel_error(paper.J_PA @ v[ia], v[ip]))
        assert rel_error(exact.J_eA @ v[ia], ee_jacobian(robot, q) @ v) < 1e-6
    assert max(err_exact) < 1e-6
    assert max(err_paper) > 1e-2
    assert max(err_paper_p) > 0.1


def test_table3_paper_and_exact_j_pa_differ(ssrms_light):
    """At the Table 3 state with the 100 kg base the minimum-norm J_PA is far from the
    one a free joint 1 obeys.  The null-space component that separates them is of the
    order of the arm-to-base inertia ratio (the arm outweighs the base), so 10% is a loose
    lower bound for their relative distance."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1])
    q = _table3_q(robot)
    exact = first_order_coupling(robot, part, q, "exact").J_PA
    paper = first_order_coupling(robot, part, q, "paper").J_PA
    assert np.linalg.norm(paper - exact) / np.linalg.norm(exact) > 0.1


def test_no_exact_relation_for_a_non_conserving_joint(ssrms_light):
    robot = ssrms_light
    q = _table3_q(robot)
    for passive in ([4], [1, 4]):
        fo = first_order_coupling(robot, Partition.for_robot(robot, passive=passive), q, form="exact")
        assert fo.form == "exact" and not fo.exists
        assert "[4]" in fo.reason and "no exact first-order relation" in fo.reason
        assert fo.bpa is None and fo.ea is None  # no silent fallback to the paper's
        assert fo.conservation.conserving.tolist() == [k != 4 for k in passive]
        for name in ("J_PA", "J_bA", "J_t", "J_bPA", "J_eA"):
            with pytest.raises(NoExactFirstOrderRelation):
                getattr(fo, name)
        with pytest.raises(NoExactFirstOrderRelation):
            fo.task_jacobian(["passive"])
    # the paper form exists there
    assert first_order_coupling(robot, Partition.for_robot(robot, passive=[4]), q, "paper").exists


# -- eq 16 against finite differences of the ee pose ----------------------------------------


@pytest.mark.parametrize(("robot_name", "passive", "form"), CASES, ids=CASE_IDS)
def test_j_ea_matches_finite_differences_of_the_ee_pose(request, rng, robot_name, passive, form):
    robot = request.getfixturevalue(robot_name)
    part = Partition.for_robot(robot, passive=passive)
    ia = part.active_indices
    states = [_table3_q(robot) if robot.nq == 14 else random_state(robot, rng)[0]]
    states.append(random_state(robot, rng, position_scale=2.0)[0])
    for q in states:
        fo = first_order_coupling(robot, part, q, form)
        rates = rng.normal(size=len(ia))
        v = _full_v(robot, part, q, fo.J_bPA @ rates, rates)
        dt = 1e-6
        plus = _ee_pose(robot, pin.integrate(robot.model, q, dt * v))
        minus = _ee_pose(robot, pin.integrate(robot.model, q, -dt * v))
        twist = fo.J_eA @ rates
        assert rel_error((plus.translation - minus.translation) / (2 * dt), twist[:3]) < 1e-7
        assert rel_error(pin.log3(plus.rotation @ minus.rotation.T) / (2 * dt), twist[3:]) < 1e-7


def test_paper_ee_rate_is_the_ee_acceleration_along_the_paper_flow(ssrms_light, rng):
    """Along q' = v(q) with v from the paper's relation at constant thetadot_A, the ee
    classical acceleration is Jdot_eA thetadot_A (eq 62 with thetaddot_A = 0)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 4])
    rates = rng.normal(size=len(part.active)) * 0.1

    def flow(q):
        return _full_v(robot, part, q, first_order_coupling(robot, part, q, "paper").J_bPA @ rates, rates)

    for _ in range(2):
        q, _ = random_state(robot, rng)
        v = flow(q)
        h = 1e-5
        a = (flow(pin.integrate(robot.model, q, h * v)) - flow(pin.integrate(robot.model, q, -h * v))) / (
            2 * h
        )
        ee_acc = ee_jacobian(robot, q) @ a + ee_acceleration_drift(robot, q, v)
        j_ea, rate = paper_ee_jacobian_and_rate(robot, part, q, v)
        assert rel_error(j_ea, first_order_coupling(robot, part, q, "paper").J_eA) < 1e-12
        assert rel_error(rate, ee_acc) < 1e-5


# -- eqs 31 and 42 ----------------------------------------------------------------------------


def test_total_and_task_jacobians_stack_the_right_rows(ssrms_light, rng):
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 7])
    q, _ = random_state(robot, rng)
    fo = first_order_coupling(robot, part, q)
    assert np.array_equal(fo.J_t, np.vstack([fo.J_bA, fo.J_PA, fo.J_eA]))
    assert fo.J_t.shape == (6 + 2 + 6, 5)
    assert np.array_equal(fo.task_jacobian(["ee_linear", "passive"]), np.vstack([fo.J_eA[:3], fo.J_PA]))
    assert np.array_equal(fo.task_jacobian(["passive", "base_angular"]), np.vstack([fo.J_PA, fo.J_bA[3:]]))
    assert np.array_equal(
        fo.task_jacobian(["base_linear", "ee_angular"]), np.vstack([fo.J_bA[:3], fo.J_eA[3:]])
    )


# -- base-pose invariance -------------------------------------------------------------------


@pytest.mark.parametrize("form", ["exact", "paper"])
def test_first_order_matrices_do_not_depend_on_base_pose(ssrms_light, rng, form):
    """Same joint angles, two base poses: passive rows equal, base and ee rows rotated by
    R_2 R_1^T, so the singular values (the indices) agree."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 7])
    angles = rng.uniform(-np.pi, np.pi, 7)
    q1 = make_configuration(robot, angles, [0.3, -0.7, 0.2], [0.4, -0.3, 1.2])
    q2 = make_configuration(robot, angles, [-0.9, 0.5, 0.8], [-1.1, 0.6, -2.5])
    f1, f2 = first_order_coupling(robot, part, q1, form), first_order_coupling(robot, part, q2, form)
    rel6 = base_twist_world_from_local(q2) @ base_twist_world_from_local(q1).T
    assert rel_error(rel6[:3, :3], np.eye(3)) > 0.1
    assert rel_error(f2.J_PA, f1.J_PA) < 1e-9
    assert rel_error(f2.J_bA, rel6 @ f1.J_bA) < 1e-9
    assert rel_error(f2.J_eA, rel6 @ f1.J_eA) < 1e-9
    for name in ("J_PA", "J_bA", "J_eA"):
        sv1 = np.linalg.svd(getattr(f1, name), compute_uv=False)
        sv2 = np.linalg.svd(getattr(f2, name), compute_uv=False)
        assert np.allclose(sv1, sv2, rtol=1e-9, atol=1e-12 * sv1.max()), name
    c1, c2 = momentum_conservation(robot, part, q1), momentum_conservation(robot, part, q2)
    assert np.allclose(c1.residual, c2.residual, rtol=1e-3, atol=1e-9)


# -- bad input ------------------------------------------------------------------------------


def test_bad_form_and_row_names(ssrms_light):
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1])
    q = _table3_q(robot)
    with pytest.raises(InvalidArgumentError, match="form"):
        first_order_coupling(robot, part, q, form="foo")
    fo = first_order_coupling(robot, part, q)
    with pytest.raises(InvalidArgumentError, match="ee_twist"):
        fo.task_jacobian(["ee_linear", "ee_twist"])
    with pytest.raises(InvalidArgumentError, match="rows"):
        fo.task_jacobian([])


def test_partition_that_does_not_fit_the_robot(light_locked, ssrms_light):
    unlocked = Partition.create(7, [1])  # the robot locks joints 4 and 7
    q = make_configuration(light_locked, np.zeros(5))
    with pytest.raises(PartitionError, match="lock"):
        first_order_coupling(light_locked, unlocked, q)
    with pytest.raises(PartitionError, match="lock"):
        first_order_coupling(light_locked, unlocked, q, form="paper")
    with pytest.raises(PartitionError, match="lock"):
        momentum_conservation(light_locked, unlocked, q)
    with pytest.raises(PartitionError, match="lock"):
        paper_base_passive_velocity(light_locked, unlocked, q, np.zeros(6))
    with pytest.raises(PartitionError, match="lock"):
        paper_ee_jacobian_and_rate(light_locked, unlocked, q, np.zeros(light_locked.nv))
    with pytest.raises(PartitionError):
        first_order_coupling(ssrms_light, Partition.create(6, [1]), _table3_q(ssrms_light))


def test_non_finite_input(ssrms_light):
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1])
    q = _table3_q(robot)
    bad = q.copy()
    bad[8] = np.nan
    for form in ("exact", "paper"):
        with pytest.raises(NonFiniteError, match="^q "):
            first_order_coupling(robot, part, bad, form)
    with pytest.raises(NonFiniteError, match="^q "):
        momentum_conservation(robot, part, bad)
    with pytest.raises(NonFiniteError, match="^v "):
        momentum_world(robot, q, np.full(robot.nv, np.inf))
    with pytest.raises(NonFiniteError, match="active_rates"):
        paper_base_passive_velocity(robot, part, q, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(NonFiniteError, match="xi"):
        paper_base_passive_velocity(robot, part, q, np.zeros(6), xi=[np.nan] * 7)
