"""Property-based physics invariants over random serial chains on a free-flyer (hypothesis).

Each example is a random modified-DH chain (2-6 joints; random twists, lengths, offsets,
masses, centroids, and SPD inertias obeying the triangle inequality, randomly rotated),
written as a URDF by fsjf's generator and loaded like any other robot, under a random
failure set, at a state (q, v) and with torques drawn by Hypothesis too, so that a failing
example shrinks.  EXAMPLES examples per property run in CI (see the settings below); the
conftest's ``fsjf`` profile derandomizes them (the same examples on every run).
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
from conftest import rnea_mass_matrix
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fsjf.coupling.conservation import momentum_conservation
from fsjf.coupling.indices import INDEX_NAMES, local_indices
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import second_order_coupling
from fsjf.coupling.terms import base_acceleration_world, bias_forces, mass_matrix, momentum_world
from fsjf.robot.dh import DHRobot, DHRow
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.robot.urdf_writer import dh_to_urdf
from fsjf.sim.simulate import simulate_motion, simulate_torque

#: Examples per property in CI.
EXAMPLES = 50
PROPERTY = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def test_examples_are_derandomized():
    """The conftest's ``fsjf`` profile is in force: the same examples on every run, no database."""
    explore = os.environ.get("HYPOTHESIS_PROFILE", "fsjf") == "explore"
    assert PROPERTY.derandomize is not explore
    assert PROPERTY.database is None


finite = {"allow_nan": False, "allow_infinity": False}


def vectors(size, low, high):
    """(size,) float arrays with entries in [low, high]."""
    return arrays(np.float64, size, elements=st.floats(low, high, **finite))


@st.composite
def configurations(draw, robot):
    """(nq,) q: joint angles in [-pi, pi], base within +-1 m, base roll-pitch-yaw in [-1, 1] rad."""
    n = robot.nv - 6
    return make_configuration(
        robot, draw(vectors(n, -math.pi, math.pi)), draw(vectors(3, -1, 1)), draw(vectors(3, -1, 1))
    )


@st.composite
def inertias(draw, scale=1.0):
    """SPD 3x3 inertia with principal moments obeying the triangle inequality, rotated."""
    a = draw(st.floats(0.05, 2.0, **finite)) * scale
    b = draw(st.floats(0.05, 2.0, **finite)) * scale
    c = draw(st.floats(abs(a - b) + 0.01 * scale, a + b, **finite))
    quat = np.array(draw(st.lists(st.floats(-1, 1, **finite), min_size=4, max_size=4)))
    if np.linalg.norm(quat) < 0.1:
        quat = np.array([0.0, 0.0, 0.0, 1.0])
    rot = pin.Quaternion(quat / np.linalg.norm(quat)).toRotationMatrix()
    return rot @ np.diag([a, b, c]) @ rot.T


@st.composite
def rows(draw, number):
    angle = st.one_of(
        st.sampled_from([0.0, math.pi / 2, -math.pi / 2]), st.floats(-math.pi, math.pi, **finite)
    )
    return DHRow(
        number=number,
        alpha_prev_rad=draw(angle),
        a_prev_m=draw(st.floats(0.0, 1.5, **finite)),
        theta_offset_rad=draw(angle),
        d_m=draw(st.floats(0.0, 1.0, **finite)),
        mass_kg=draw(st.floats(0.5, 50.0, **finite)),
        inertia_kg_m2=draw(inertias()),
        centroid_m=np.array(draw(st.lists(st.floats(-0.5, 0.5, **finite), min_size=3, max_size=3))),
    )


@st.composite
def chains(draw, min_joints=2, max_joints=6):
    n = draw(st.integers(min_joints, max_joints))
    return DHRobot(
        name="random",
        rows=tuple(draw(rows(k)) for k in range(1, n + 1)),
        base_mass_kg=draw(st.floats(5.0, 1000.0, **finite)),
        base_inertia_kg_m2=draw(inertias(scale=10.0)),
        base_centroid_m=np.zeros(3),
    )


@st.composite
def systems(draw, min_joints=2, max_joints=6):
    """(robot, partition, q, v) for a random chain and failure set; v in [-0.6, 0.6] SI."""
    table = draw(chains(min_joints, max_joints))
    robot = _load(table)
    n = table.n_joints
    passive = draw(st.lists(st.integers(1, n), min_size=1, max_size=n - 1, unique=True))
    q = draw(configurations(robot))
    v = draw(vectors(robot.nv, -0.6, 0.6))
    return robot, Partition.for_robot(robot, passive), q, v


def _load(table: DHRobot, **kwargs):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "chain.urdf"
        path.write_text(dh_to_urdf(table))
        return load_robot(path, **kwargs)


@PROPERTY
@given(systems())
def test_mass_matrix_symmetric_positive_definite(system):
    robot, _, q, _ = system
    m = mass_matrix(robot, q)
    cols = rnea_mass_matrix(robot, q)  # not symmetrized, unlike mass_matrix
    np.testing.assert_allclose(cols, cols.T, rtol=0, atol=1e-12 * np.abs(m).max())
    np.testing.assert_allclose(m, cols, rtol=0, atol=1e-12 * np.abs(m).max())
    assert np.linalg.eigvalsh(m).min() > 0


@PROPERTY
@given(systems())
def test_blocks_reassemble(system):
    robot, part, q, v = system
    m, c = mass_matrix(robot, q), bias_forces(robot, q, v)
    np.testing.assert_array_equal(part.assemble_mass(part.split_mass(m)), m)
    np.testing.assert_array_equal(part.assemble_bias(part.split_bias(c)), c)
    np.testing.assert_array_equal(part.assemble_columns(part.split_columns(m[:6])), m[:6])


@PROPERTY
@given(systems(), st.data())
def test_exact_second_order_matches_aba(system, data):
    robot, part, q, v = system
    tau_a = data.draw(vectors(len(part.active), -10.0, 10.0), label="tau_a")
    tau = np.zeros(robot.nv)
    tau[part.active_indices] = tau_a
    a = pin.aba(robot.model, robot.data, q, v, tau)
    s = second_order_coupling(robot, part, q, v, "exact")
    scale = np.abs(a).max() + 1.0
    np.testing.assert_allclose(s.M_ptau @ tau_a + s.C_ptau, a[part.passive_indices], atol=1e-8 * scale)
    np.testing.assert_allclose(
        s.M_btau @ tau_a + s.C_btau, base_acceleration_world(q, v, a[:6]), atol=1e-8 * scale
    )
    np.testing.assert_allclose(
        np.linalg.solve(s.M_tauA, tau_a - s.C_tauA), a[part.active_indices], atol=1e-8 * scale
    )


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(systems(max_joints=4), st.data())
def test_simulation_conserves_momentum_and_passive_torque_is_zero(system, data):
    robot, part, q, _ = system
    amplitude = data.draw(vectors(len(part.active), 0.5, 3.0), label="amplitude")

    def torque(t, q_, v_):
        return amplitude * np.sin(2.0 * t + np.arange(len(amplitude)))

    result = simulate_torque(
        robot,
        part,
        q,
        np.zeros(robot.nv),
        (0.0, 1.0),
        torque,
        rtol=1e-11,
        atol=1e-11,
        t_eval=np.linspace(0, 1, 11),
    )
    assert result.success
    momentum = np.array([momentum_world(robot, qq, vv) for qq, vv in zip(result.q, result.v, strict=True)])
    scale = max(
        1.0, max(np.abs(mass_matrix(robot, qq) @ vv).max() for qq, vv in zip(result.q, result.v, strict=True))
    )
    assert np.abs(momentum).max() < 1e-7 * scale
    # motion-driven with the same active motion: the passive joints need no torque
    rates = result.v[:, part.active_indices]
    angles = result.q[:, [robot.q_index(j) for j in part.active]]
    from scipy.interpolate import CubicSpline

    pos, vel = CubicSpline(result.t, angles, axis=0), CubicSpline(result.t, rates, axis=0)
    motion = simulate_motion(
        robot,
        part,
        result.q[0],
        result.v[0],
        (0.0, 1.0),
        lambda t: (pos(t) - pos(0) + angles[0], vel(t), vel.derivative()(t)),
        consistency_tol=1e-6,
    )
    tau_scale = np.abs(motion.tau[:, part.active_indices]).max() + 1e-3
    assert np.abs(motion.tau[:, part.passive_indices]).max() < 1e-8 * tau_scale


@PROPERTY
@given(systems(), vectors(3, -2.0, 2.0), vectors(3, -1.0, 1.0))
def test_indices_invariant_to_base_pose(system, position, rpy):
    robot, part, q, _ = system
    moved = q.copy()
    moved[:3] = position
    moved[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
    for form in ("paper", "exact"):
        a = local_indices(robot, part, q, form).values()
        b = local_indices(robot, part, moved, form).values()
        for name in INDEX_NAMES:
            assert (a[name] is None) == (b[name] is None), name
            if a[name] is not None and a[name] > 1e-10:
                assert abs(a[name] - b[name]) <= 1e-6 * a[name], (name, a[name], b[name])


def _with_row(table: DHRobot, k: int, **changes) -> DHRobot:
    rows_ = list(table.rows)
    rows_[k] = DHRow(**{**rows_[k].__dict__, **changes})
    return DHRobot(**{**table.__dict__, "rows": tuple(rows_)})


@PROPERTY
@given(chains(3, 5), st.floats(0.5, 20.0), st.floats(0.1, 2.0), st.data())
def test_momentum_conservation_where_theory_says(table, base_xy, base_z_ratio, data):
    """Joint 1 with its axis through C_0 of a base symmetric about that axis, and the last
    joint of a link symmetric about its own axis, conserve their momentum; breaking the
    symmetry breaks it.  Every inertia is physical (triangle inequality: I_z <= 2 I_xy)."""
    base_z = base_z_ratio * base_xy
    sym_base = DHRobot(**{**table.__dict__, "base_inertia_kg_m2": np.diag([base_xy, base_xy, base_z])})
    sym_base = _with_row(sym_base, 0, alpha_prev_rad=0.0, a_prev_m=0.0)
    n = table.n_joints
    last = table.rows[-1]
    sym = _with_row(
        sym_base,
        n - 1,
        centroid_m=np.array([0.0, 0.0, last.centroid_m[2]]),
        inertia_kg_m2=np.diag(
            [last.inertia_kg_m2[0, 0]] * 2 + [min(last.inertia_kg_m2[2, 2], 2.0 * last.inertia_kg_m2[0, 0])]
        ),
    )
    robot = _load(sym)
    q = data.draw(configurations(robot), label="q")
    check = momentum_conservation(robot, Partition.for_robot(robot, [1, n]), q)
    assert check.conserving.all(), check.residual

    # "and not otherwise": an asymmetric base, and a last link with an off-axis centroid.
    # A symmetry elsewhere could still conserve (e.g. every link coaxial and isotropic), so
    # the broken chain is made generic: offset, anisotropic links and a bent second joint.
    anisotropic = np.diag([0.2, 0.6, 0.5])
    broken = DHRobot(
        **{**sym.__dict__, "base_inertia_kg_m2": np.diag([base_xy, 1.5 * base_xy, 1.2 * base_xy])}
    )
    broken = _with_row(broken, 0, centroid_m=np.array([0.4, 0.2, 0.1]), inertia_kg_m2=anisotropic)
    broken = _with_row(broken, 1, alpha_prev_rad=math.pi / 2, a_prev_m=0.5, d_m=0.3)
    broken = _with_row(
        broken, n - 1, centroid_m=np.array([0.3, 0.1, last.centroid_m[2]]), inertia_kg_m2=anisotropic
    )
    robot = _load(broken)
    check = momentum_conservation(robot, Partition.for_robot(robot, [1, n]), q)
    assert not check.conserving.any(), check.residual
