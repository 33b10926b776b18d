"""Second-order coupling (eqs 45-65): physics checks against Pinocchio's ABA and RNEA.

Every check reaches a quantity by two routes: the coupling matrices against ``pin.aba``
(forward dynamics with tau = [0 (base), 0 (passive), tau_A]), against ``pin.rnea``,
against the rows of ``M^-1``, and against finite differences along the motion.  No
expected number here comes from the code under test.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state, rel_error, rnea_mass_matrix

from fsjf.coupling.forms import check_form
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import base_passive_acceleration, second_order_coupling
from fsjf.coupling.terms import (
    base_acceleration_world,
    bias_forces,
    ee_acceleration_drift,
    ee_jacobian,
    mass_matrix,
)
from fsjf.errors import InvalidArgumentError, NonFiniteError, PartitionError, ShapeError
from fsjf.robot.model import load_robot
from fsjf.robot.state import base_twist_world_from_local, make_configuration

# (robot fixture, passive joints): the sets on the light base, one on the heavy
# Table 2 base, and two on the arm with joints 4 and 7 locked.
CASES = [
    ("ssrms_light", [1]),
    ("ssrms_light", [1, 4]),
    ("ssrms_light", [2, 5, 6]),
    ("ssrms_light", [3, 7]),
    ("ssrms", [1, 4]),
    ("light_locked", [1]),
    ("light_locked", [1, 2]),
]
CASE_IDS = [f"{name}-P{''.join(map(str, p))}" for name, p in CASES]


def _random_tau_a(robot, partition, q, rng):
    """Random active torques that give accelerations of comparable size on every joint."""
    m_aa = mass_matrix(robot, q)[np.ix_(partition.active_indices, partition.active_indices)]
    return np.sqrt(np.diag(m_aa)) * rng.normal(size=len(partition.active))


def _full_tau(robot, partition, tau_a):
    tau = np.zeros(robot.nv)
    tau[partition.active_indices] = tau_a
    return tau


def _ee_classical_acceleration(robot, q, v, a):
    """Pinocchio's classical acceleration of the ``ee`` origin, LOCAL_WORLD_ALIGNED."""
    pin.forwardKinematics(robot.model, robot.data, q, v, a)
    return pin.getFrameClassicalAcceleration(
        robot.model, robot.data, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    ).vector.copy()


def _rot6_block(rot):
    out = np.zeros((6, 6))
    out[:3, :3] = rot
    out[3:, 3:] = rot
    return out


# -- building blocks: M, c, and the frame conversions --------------------------------------


def test_mass_matrix_is_symmetric_spd_and_equals_rnea_columns(ssrms_light, rng):
    robot = ssrms_light
    for _ in range(3):
        q, v = random_state(robot, rng)
        m = mass_matrix(robot, q)
        assert np.linalg.eigvalsh(m).min() > 0.0
        # second route: with zero gravity, rnea(q, 0, e_k) is column k of M; nothing
        # symmetrizes it, so its symmetry is a check of Pinocchio's model
        cols = rnea_mass_matrix(robot, q)
        assert rel_error(cols, cols.T) < 1e-12
        assert rel_error(m, cols) < 1e-12
        # CRBA's own output (upper triangle; the code fills the lower one from it)
        raw = pin.crba(robot.model, robot.data, q)
        assert rel_error(np.triu(raw), np.triu(cols)) < 1e-12
        # c(q, v) = rnea(q, v, 0), and there is no gravity: rnea(q, 0, 0) = 0
        c_rnea = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))
        assert rel_error(bias_forces(robot, q, v), c_rnea) < 1e-12
        assert np.abs(pin.rnea(robot.model, robot.data, q, np.zeros(robot.nv), np.zeros(robot.nv))).max() == 0


def test_base_acceleration_world_is_the_classical_acceleration_of_c0(ssrms_light, rng):
    """Three independent routes to thetaddot_b: finite differences of the inertial base
    twist and of the base position along the motion, and Pinocchio's frame acceleration."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 4])
    root = robot.model.getFrameId("root_joint")
    for _ in range(4):
        q, v = random_state(robot, rng)
        a = pin.aba(robot.model, robot.data, q, v, _full_tau(robot, part, _random_tau_a(robot, part, q, rng)))
        got = base_acceleration_world(q, v, a[:6])

        def twist_world(qq, vv):
            return base_twist_world_from_local(qq) @ vv[:6]

        h = 1e-5
        qp, qm = pin.integrate(robot.model, q, h * v), pin.integrate(robot.model, q, -h * v)
        fd = (twist_world(qp, v + h * a) - twist_world(qm, v - h * a)) / (2 * h)
        assert rel_error(got, fd) < 1e-7

        # second difference of r_0: q(t +- h) to second order in h
        h = 1e-4
        qp = pin.integrate(robot.model, q, h * v + 0.5 * h**2 * a)
        qm = pin.integrate(robot.model, q, -h * v + 0.5 * h**2 * a)
        fd_pos = (qp[:3] - 2 * q[:3] + qm[:3]) / h**2
        assert rel_error(got[:3], fd_pos) < 1e-5

        pin.forwardKinematics(robot.model, robot.data, q, v, a)
        acc = pin.getFrameClassicalAcceleration(robot.model, robot.data, root, pin.LOCAL_WORLD_ALIGNED)
        assert rel_error(got, acc.vector) < 1e-12


def test_ee_jacobian_and_drift_against_finite_differences(ssrms_light, rng):
    """d/dt (J_ee(q) v) along the motion is J_ee a + drift: the ``ee`` classical acceleration."""
    robot = ssrms_light
    for _ in range(3):
        q, v = random_state(robot, rng)
        a = rng.normal(size=robot.nv)
        h = 1e-5
        qp, qm = pin.integrate(robot.model, q, h * v), pin.integrate(robot.model, q, -h * v)
        fd = (ee_jacobian(robot, qp) @ (v + h * a) - ee_jacobian(robot, qm) @ (v - h * a)) / (2 * h)
        got = ee_jacobian(robot, q) @ a + ee_acceleration_drift(robot, q, v)
        assert rel_error(got, fd) < 1e-7
        assert rel_error(got, _ee_classical_acceleration(robot, q, v, a)) < 1e-12
        # the Jacobian is that of the ee pose: origin velocity and angular velocity
        pin.framesForwardKinematics(robot.model, robot.data, qp)
        pose_p = robot.data.oMf[robot.ee_frame_id].copy()
        pin.framesForwardKinematics(robot.model, robot.data, qm)
        pose_m = robot.data.oMf[robot.ee_frame_id].copy()
        twist = ee_jacobian(robot, q) @ v
        assert rel_error((pose_p.translation - pose_m.translation) / (2 * h), twist[:3]) < 1e-7
        assert rel_error(pin.log3(pose_p.rotation @ pose_m.rotation.T) / (2 * h), twist[3:]) < 1e-7


# -- eq 56-63, exact form: agreement with ABA ----------------------------------------------


@pytest.mark.parametrize(("robot_name", "passive"), CASES, ids=CASE_IDS)
def test_exact_form_reproduces_aba(request, rng, robot_name, passive):
    robot = request.getfixturevalue(robot_name)
    part = Partition.for_robot(robot, passive=passive)
    ip, ia = part.passive_indices, part.active_indices
    for _ in range(4):
        q, v = random_state(robot, rng)
        s = second_order_coupling(robot, part, q, v)  # default form is exact
        assert s.form == "exact"
        tau_a = _random_tau_a(robot, part, q, rng)
        a = pin.aba(robot.model, robot.data, q, v, _full_tau(robot, part, tau_a)).copy()
        base_world = base_acceleration_world(q, v, a[:6])
        ee = _ee_classical_acceleration(robot, q, v, a)

        # eq 60: tau_A -> passive and (inertial, classical) base accelerations
        assert rel_error(s.M_ptau @ tau_a + s.C_ptau, a[ip]) < 1e-9
        assert rel_error(s.M_btau @ tau_a + s.C_btau, base_world) < 1e-9
        # eq 57: active accelerations
        assert rel_error(np.linalg.solve(s.M_tauA, tau_a - s.C_tauA), a[ia]) < 1e-9
        # eq 63 (exact): ee classical acceleration, inertial axes
        assert rel_error(s.M_etau @ tau_a + s.C_etau, ee) < 1e-9
        # eq 56: the active accelerations of ABA give back its base and passive ones
        assert rel_error(s.M_PA @ a[ia] + s.C_PA, a[ip]) < 1e-9
        assert rel_error(s.M_bA @ a[ia] + s.C_bA, base_world) < 1e-9
        # eqs 75-77: the stacks
        assert rel_error(s.M_bP @ a[ia] + s.C_bP, np.concatenate([base_world, a[ip]])) < 1e-9
        assert rel_error(s.M_ttau @ tau_a + s.C_ttau, np.concatenate([base_world, a[ip], ee])) < 1e-9
        # base_passive_acceleration: the whole Pinocchio a from the active part
        assert rel_error(base_passive_acceleration(robot, part, q, v, a[ia]), a) < 1e-9


def test_random_passive_sets_reproduce_aba(ssrms_light, rng):
    robot = ssrms_light
    for _ in range(6):
        p = int(rng.integers(1, 5))
        passive = sorted(rng.choice(np.arange(1, 8), size=p, replace=False).tolist())
        part = Partition.for_robot(robot, passive=passive)
        q, v = random_state(robot, rng)
        s = second_order_coupling(robot, part, q, v)
        tau_a = _random_tau_a(robot, part, q, rng)
        a = pin.aba(robot.model, robot.data, q, v, _full_tau(robot, part, tau_a))
        assert (
            rel_error(
                s.M_ttau @ tau_a + s.C_ttau,
                np.concatenate(
                    [
                        base_acceleration_world(q, v, a[:6]),
                        a[part.passive_indices],
                        _ee_classical_acceleration(robot, q, v, a),
                    ]
                ),
            )
            < 1e-9
        ), passive


@pytest.mark.parametrize(("robot_name", "passive"), CASES, ids=CASE_IDS)
def test_exact_matrices_are_blocks_of_the_inverse_mass_matrix(request, rng, robot_name, passive):
    """M_tauA is the inverse of the active block of M^-1 (Schur complement), and
    M_ptau, M_btau, M_etau are the passive / base / ee maps of M^-1's active columns."""
    robot = request.getfixturevalue(robot_name)
    part = Partition.for_robot(robot, passive=passive)
    ib, ip, ia = np.arange(6), part.passive_indices, part.active_indices
    q, v = random_state(robot, rng)
    s = second_order_coupling(robot, part, q, v)
    m_inv = np.linalg.inv(mass_matrix(robot, q))

    m_tau = s.M_tauA
    assert rel_error(m_tau, m_tau.T) < 1e-12
    assert np.linalg.eigvalsh(0.5 * (m_tau + m_tau.T)).min() > 0.0
    assert rel_error(np.linalg.inv(m_tau), m_inv[np.ix_(ia, ia)]) < 1e-9
    assert rel_error(s.M_ptau, m_inv[np.ix_(ip, ia)]) < 1e-9
    assert rel_error(s.M_btau, base_twist_world_from_local(q) @ m_inv[np.ix_(ib, ia)]) < 1e-9
    assert rel_error(s.M_etau, ee_jacobian(robot, q) @ m_inv[:, ia]) < 1e-9
    # M_tauA is bounded by the active block of M (eliminating free coordinates lowers inertia)
    m_aa = mass_matrix(robot, q)[np.ix_(ia, ia)]
    assert np.linalg.eigvalsh(m_aa - m_tau).min() > -1e-9 * np.linalg.norm(m_aa)

    # eqs 57-59 by inverse dynamics: the base and passive joints feel no force, and the
    # active torques are M_tauA thetaddot_A + C_tauA
    acc_a = rng.normal(size=len(ia))
    a = base_passive_acceleration(robot, part, q, v, acc_a)
    assert np.array_equal(a[ia], acc_a)
    tau = pin.rnea(robot.model, robot.data, q, v, a)
    scale = np.linalg.norm(tau)
    assert rel_error(tau[np.r_[ib, ip]], 0.0, scale) < 1e-10
    assert rel_error(s.M_tauA @ acc_a + s.C_tauA, tau[ia]) < 1e-9


# -- base-pose invariance -------------------------------------------------------------------


@pytest.mark.parametrize("form", ["exact", "paper"])
def test_coupling_matrices_do_not_depend_on_base_pose(ssrms_light, rng, form):
    """Same joint angles and local v, two base poses: joint rows equal, base and ee rows
    rotated by R_2 R_1^T, so every singular value (every index) is the same."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=[1, 4])
    angles = rng.uniform(-np.pi, np.pi, 7)
    q1 = make_configuration(robot, angles, [0.3, -0.7, 0.2], [0.4, -0.3, 1.2])
    q2 = make_configuration(robot, angles, [-0.9, 0.5, 0.8], [-1.1, 0.6, -2.5])
    v = rng.normal(size=robot.nv)
    s1 = second_order_coupling(robot, part, q1, v, form)
    s2 = second_order_coupling(robot, part, q2, v, form)
    rel6 = base_twist_world_from_local(q2) @ base_twist_world_from_local(q1).T
    assert rel_error(rel6[:3, :3], np.eye(3)) > 0.1  # the two attitudes really differ

    for name in ("M_PA", "C_PA", "M_tauA", "C_tauA", "M_ptau", "C_ptau"):
        assert rel_error(getattr(s2, name), getattr(s1, name)) < 1e-9, name
    for name in ("M_bA", "C_bA", "M_btau", "C_btau", "M_etau", "C_etau"):
        assert rel_error(getattr(s2, name), rel6 @ getattr(s1, name)) < 1e-9, name
    for name in ("M_PA", "M_bA", "M_ptau", "M_btau", "M_etau"):
        sv1 = np.linalg.svd(getattr(s1, name), compute_uv=False)
        sv2 = np.linalg.svd(getattr(s2, name), compute_uv=False)
        assert np.allclose(sv1, sv2, rtol=1e-9, atol=1e-12 * sv1.max()), name


# -- paper form vs exact --------------------------------------------------------------------


def _paper_coordinate_terms(robot, q, v, rng):
    """(S, M_paper, c_paper) without the code under test: the paper's coordinates have
    inertial base rates, v_local = S v_paper with S = blockdiag(R6^T, E); M_paper = S^T M S
    (M from RNEA columns), and c_paper from the inverse dynamics: for any inertial
    acceleration a_w, M_paper a_w + c_paper = S^T rnea(q, v, a_l) with
    a_l = S a_w - [omega_l x v_l; 0] (Pinocchio's spatial base acceleration)."""
    s_map = np.eye(robot.nv)
    s_map[:6, :6] = base_twist_world_from_local(q).T
    m = s_map.T @ rnea_mass_matrix(robot, q) @ s_map
    a_w = rng.normal(size=robot.nv)
    a_l = s_map @ a_w
    a_l[:3] -= np.cross(v[3:6], v[:3])
    c = s_map.T @ pin.rnea(robot.model, robot.data, q, v, a_l) - m @ a_w
    return s_map, m, c


def _paper_eqs_58_59(robot, part, q, v, rng):
    """(M_tauA (a, a), C_tauA (a,)) of eqs 58-59 in the paper's coordinates, over
    :func:`_paper_coordinate_terms`."""
    _, m, c = _paper_coordinate_terms(robot, q, v, rng)
    bp, ia = part.base_passive_indices, part.active_indices
    solve = np.linalg.solve(m[np.ix_(bp, bp)], np.column_stack([m[np.ix_(bp, ia)], c[bp]]))
    m_tau = m[np.ix_(ia, ia)] - m[np.ix_(ia, bp)] @ solve[:, :-1]
    c_tau = c[ia] - m[np.ix_(ia, bp)] @ solve[:, -1]
    return m_tau, c_tau


def _paper_j_ea(robot, part, q):
    """The paper's J_eA (eqs 9, 14 with xi = 0, 16) in its own coordinates, built from
    Pinocchio's centroidal map (momentum at the CoM, inertial axes; its rows differ from
    the paper's H of eq 9 by an invertible map, which J_bPA = -H_bP^+ H_A does not see)
    and the ee frame Jacobian, columns turned to inertial base rates."""
    s_map = np.eye(robot.nv)
    s_map[:6, :6] = base_twist_world_from_local(q).T
    h = pin.computeCentroidalMap(robot.model, robot.data, q) @ s_map
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    jac = pin.getFrameJacobian(robot.model, robot.data, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED) @ s_map
    bp, ia = part.base_passive_indices, part.active_indices
    j_bpa = -np.linalg.pinv(h[:, bp]) @ h[:, ia]  # eq 14, xi = 0
    return jac[:, bp] @ j_bpa + jac[:, ia]  # eq 16


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5, 6]])
def test_paper_m_tau_a_is_eqs_58_59_in_the_paper_coordinates(ssrms_light, rng, passive):
    """Eqs 58-59 transcribed in the paper's coordinates (inertial base rates) over inputs
    built here: the paper form's M_tauA and C_tauA are that exact elimination, whichever
    coordinates it is done in (the active rows of the coordinate change are the identity)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    for _ in range(3):
        q, v = random_state(robot, rng)
        m_tau, c_tau = _paper_eqs_58_59(robot, part, q, v, rng)
        paper = second_order_coupling(robot, part, q, v, "paper")
        assert paper.form == "paper"
        assert rel_error(paper.M_tauA, m_tau) < 1e-10
        assert rel_error(paper.C_tauA, c_tau) < 1e-8


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5, 6]])
def test_paper_form_is_eq_63_as_printed(ssrms_light, rng, passive):
    """Eq 63 transcribed over inputs built here: the paper's J_eA (eq 16 on eq 14,
    :func:`_paper_j_ea`), its rate along the motion by a 4th-order central difference
    through ``pin.integrate`` (the code uses a 2nd-order one with another step), and
    M_tauA, C_tauA of eqs 58-59 in the paper's coordinates:
    M_etau = J_eA M_tauA^-1, C_etau = Jdot_eA thetadot_A - J_eA M_tauA^-1 C_tauA."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    ia = part.active_indices
    for _ in range(3):
        q, v = random_state(robot, rng)
        m_tau, c_tau = _paper_eqs_58_59(robot, part, q, v, rng)
        j_ea = _paper_j_ea(robot, part, q)
        h = 1e-3
        j_at = {k: _paper_j_ea(robot, part, pin.integrate(robot.model, q, k * h * v)) for k in (-2, -1, 1, 2)}
        j_ea_dot = (j_at[-2] - 8 * j_at[-1] + 8 * j_at[1] - j_at[2]) / (12 * h)
        m_etau = j_ea @ np.linalg.inv(m_tau)
        c_etau = j_ea_dot @ v[ia] - m_etau @ c_tau

        paper = second_order_coupling(robot, part, q, v, "paper")
        assert rel_error(paper.M_etau, m_etau) < 1e-9
        assert rel_error(paper.C_etau, c_etau) < 1e-7
        # both terms of C_etau are far above the tolerance, so a sign error in either one shows
        assert np.linalg.norm(m_etau @ c_tau) > 1e-2 * np.linalg.norm(c_etau)
        assert np.linalg.norm(j_ea_dot @ v[ia]) > 1e-2 * np.linalg.norm(c_etau)
        # and the paper's C_etau is not the physics (the exact form's) on this light base
        exact = second_order_coupling(robot, part, q, v, "exact")
        assert rel_error(paper.C_etau, exact.C_etau) > 1e-3


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5, 6]])
def test_paper_form_is_eqs_49_and_52_as_printed(ssrms_light, rng, passive):
    """Eqs 49 and 52 transcribed here in the paper's coordinates (inertial base rates:
    M_paper = S^T M S with S = blockdiag(R6^T, E)).  M_PA is the same in either frame; the
    paper's M_bA is the inertial one."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    ib, ip, ia = np.arange(6), part.passive_indices, part.active_indices
    pinv, inv = np.linalg.pinv, np.linalg.inv
    for _ in range(3):
        q, v = random_state(robot, rng)
        s_map = np.eye(robot.nv)
        s_map[:6, :6] = base_twist_world_from_local(q).T
        m = s_map.T @ mass_matrix(robot, q) @ s_map

        def blk(r, c, m=m):
            return m[np.ix_(r, c)]

        m_b, m_bp, m_ba = blk(ib, ib), blk(ib, ip), blk(ib, ia)
        m_pb, m_pp, m_pa = blk(ip, ib), blk(ip, ip), blk(ip, ia)
        eq49 = pinv(pinv(m_pb) @ m_pp - inv(m_b) @ m_bp) @ (inv(m_b) @ m_ba - pinv(m_pb) @ m_pa)
        eq52 = pinv(inv(m_pp) @ m_pb - pinv(m_bp) @ m_b) @ (pinv(m_bp) @ m_ba - inv(m_pp) @ m_pa)
        paper = second_order_coupling(robot, part, q, v, "paper")
        assert rel_error(paper.M_PA, eq49) < 1e-9
        assert rel_error(paper.M_bA, eq52) < 1e-9
        assert rel_error(paper.M_ptau, eq49 @ inv(paper.M_tauA)) < 1e-9  # eq 60
        # The C terms, from c in the paper's coordinates, found by a second route: the
        # inverse dynamics.  For any inertial acceleration a_w (base part = classical
        # acceleration of the base origin), M_paper a_w + c_paper = S^T rnea(q, v, a_l)
        # with a_l = S a_w - [omega_l x v_l; 0] (Pinocchio's spatial base acceleration).
        a_w = rng.normal(size=robot.nv)
        a_l = s_map @ a_w
        a_l[:3] -= np.cross(v[3:6], v[:3])
        c = s_map.T @ pin.rnea(robot.model, robot.data, q, v, a_l) - m @ a_w
        c_b, c_p = c[ib], c[ip]
        c49 = pinv(pinv(m_pb) @ m_pp - inv(m_b) @ m_bp) @ (inv(m_b) @ c_b - pinv(m_pb) @ c_p)
        c52 = pinv(inv(m_pp) @ m_pb - pinv(m_bp) @ m_b) @ (pinv(m_bp) @ c_b - inv(m_pp) @ c_p)
        assert rel_error(paper.C_PA, c49) < 1e-8
        assert rel_error(paper.C_bA, c52) < 1e-8


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5, 6]])
def test_paper_form_approaches_exact_only_for_a_heavy_base(ssrms_light, ssrms, passive):
    """Eq 48 equates the true base acceleration with a minimum-norm solution; that is only
    right in the limit of a very heavy base.  The distance of the paper's M_PA (and M_ptau)
    from the exact one must shrink as the base gets heavier and vanish at 1e9 kg."""
    robots = [
        ssrms_light,
        load_robot(base_mass_kg=1e4, base_inertia_kg_m2=[1e4] * 3),
        ssrms,
        load_robot(base_mass_kg=1e9, base_inertia_kg_m2=[1e9] * 3),
    ]
    d_pa, d_ptau = [], []
    for robot in robots:
        part = Partition.for_robot(robot, passive=passive)
        q = make_configuration(robot, np.radians(PAPER_Q_DEG))
        v = np.zeros(robot.nv)
        exact = second_order_coupling(robot, part, q, v, "exact")
        paper = second_order_coupling(robot, part, q, v, "paper")
        d_pa.append(rel_error(paper.M_PA, exact.M_PA))
        d_ptau.append(rel_error(paper.M_ptau, exact.M_ptau))
    assert all(np.diff(d_pa) < 0), d_pa
    assert all(np.diff(d_ptau) < 0), d_ptau
    # a 100 kg base is lighter than the 355 kg arm: the minimum norm is far from physics
    assert d_pa[0] > 0.1
    assert d_pa[-1] < 1e-8
    assert d_ptau[-1] < 1e-8


@pytest.mark.parametrize("passive", [[1], [4], [1, 4], [2, 5, 6]])
def test_paper_m_ba_has_rank_p(ssrms_light, rng, passive):
    """Eq 52 multiplies by the pseudo-inverse of a (p, 6) matrix, so the paper's M_bA has
    rank p (rank 1 with one passive joint).  The exact M_bA has rank min(6, a), less one
    when joint 1 is passive (see the next test)."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    p, a = len(part.passive), len(part.active)
    rank_exact = min(6 - (1 in passive), a)
    for _ in range(3):
        q, v = random_state(robot, rng)
        sv_paper = np.linalg.svd(second_order_coupling(robot, part, q, v, "paper").M_bA, compute_uv=False)
        sv_exact = np.linalg.svd(second_order_coupling(robot, part, q, v, "exact").M_bA, compute_uv=False)
        assert sv_paper[p] < 1e-10 * sv_paper[0]
        assert sv_paper[p - 1] > 1e-6 * sv_paper[0]
        assert sv_exact[rank_exact - 1] > 1e-6 * sv_exact[0]
        assert np.all(sv_exact[rank_exact:] < 1e-10 * sv_exact[0])


@pytest.mark.parametrize("passive", [[1], [1, 4], [1, 5, 7]])
def test_free_joint_1_leaves_the_base_spin_about_z0_unforced(ssrms_light, rng, passive):
    """Joint 1's axis z_0 passes through C_0: with joint 1 passive the arm exerts no moment
    about z_0 on the base.  With an isotropic I_0 (Euler: I_0 alpha = moment) the base's
    angular acceleration about its own z axis is then zero for any active acceleration:
    z_0 (inertial) . (M_bA thetaddot_A + C_bA)[3:] = 0, the same for the tau_A maps."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive=passive)
    for _ in range(3):
        q, v = random_state(robot, rng)
        s = second_order_coupling(robot, part, q, v)
        z0 = base_twist_world_from_local(q)[3:, 5]
        scale = np.linalg.norm(s.M_bA[3:])
        assert np.linalg.norm(z0 @ s.M_bA[3:]) < 1e-10 * scale
        assert abs(z0 @ s.C_bA[3:]) < 1e-10 * max(scale, np.linalg.norm(s.C_bA[3:]))
        assert np.linalg.norm(z0 @ s.M_btau[3:]) < 1e-10 * np.linalg.norm(s.M_btau[3:])
        # while any other passive joint leaves it forced
        other = Partition.for_robot(robot, passive=[4])
        m_ba = second_order_coupling(robot, other, q, v).M_bA
        assert np.linalg.norm(z0 @ m_ba[3:]) > 1e-3 * np.linalg.norm(m_ba[3:])


# -- bad input ------------------------------------------------------------------------------


def test_bad_form(ssrms_light):
    part = Partition.for_robot(ssrms_light, passive=[1])
    q = make_configuration(ssrms_light, np.zeros(7))
    with pytest.raises(InvalidArgumentError, match="form"):
        second_order_coupling(ssrms_light, part, q, np.zeros(13), form="foo")
    with pytest.raises(InvalidArgumentError):
        check_form("Exact")
    assert check_form("paper") == "paper"


def test_partition_that_does_not_fit_the_robot(light_locked, ssrms_light):
    unlocked = Partition.create(7, [1])  # no locked joints, but the robot locks 4 and 7
    q = make_configuration(light_locked, np.zeros(5))
    v = np.zeros(light_locked.nv)
    with pytest.raises(PartitionError, match="lock"):
        second_order_coupling(light_locked, unlocked, q, v)
    with pytest.raises(PartitionError, match="lock"):
        base_passive_acceleration(light_locked, unlocked, q, v, np.zeros(6))
    locked = Partition.for_robot(light_locked, passive=[1])
    with pytest.raises(PartitionError):
        second_order_coupling(ssrms_light, locked, make_configuration(ssrms_light, np.zeros(7)), np.zeros(13))


def test_non_finite_and_misshaped_states(ssrms_light):
    part = Partition.for_robot(ssrms_light, passive=[1])
    q = make_configuration(ssrms_light, np.zeros(7))
    v = np.zeros(13)
    bad_q = q.copy()
    bad_q[9] = np.nan
    bad_v = v.copy()
    bad_v[0] = np.inf
    with pytest.raises(NonFiniteError, match="^q "):
        second_order_coupling(ssrms_light, part, bad_q, v)
    with pytest.raises(NonFiniteError, match="^q "):
        mass_matrix(ssrms_light, bad_q)
    with pytest.raises(NonFiniteError, match="^v "):
        second_order_coupling(ssrms_light, part, q, bad_v)
    with pytest.raises(NonFiniteError, match="^v "):
        bias_forces(ssrms_light, q, bad_v)
    with pytest.raises(NonFiniteError, match="active_acceleration"):
        base_passive_acceleration(ssrms_light, part, q, v, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ShapeError, match="q"):
        second_order_coupling(ssrms_light, part, q[:-1], v)
    with pytest.raises(ShapeError, match="active_acceleration"):
        base_passive_acceleration(ssrms_light, part, q, v, np.zeros(5))
