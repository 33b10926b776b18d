"""StateTerms: the terms at a state, computed once, checked against independent routes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state, rel_error

from fsjf.cli.main import main
from fsjf.coupling.indices import index_terms, local_indices
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import second_order_coupling
from fsjf.coupling.terms import StateTerms
from fsjf.errors import InvalidArgumentError, JointNumberError


def _rnea_columns(robot, q):
    """M by RNEA, column by column: tau = M e_i at v = 0 (gravity is zero)."""
    zero = np.zeros(robot.nv)
    return np.column_stack([pin.rnea(robot.model, robot.data, q, zero, e) for e in np.eye(robot.nv)])


def test_terms_agree_with_independent_routes(ssrms_light, rng):
    robot = ssrms_light
    q, v = random_state(robot, rng)
    terms = StateTerms.compute(robot, q, v, mass_derivative_joints=[2, 5])
    assert rel_error(terms.M, _rnea_columns(robot, q)) < 1e-12
    assert rel_error(terms.c, pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))) < 1e-12
    np.testing.assert_array_equal(terms.H, terms.M[:6])
    # dM/dq_k analytic against a central difference of M along joint k's coordinate
    for joint in (2, 5):
        step, iq = 1e-6, robot.q_index(joint)
        qp, qm = q.copy(), q.copy()
        qp[iq] += step
        qm[iq] -= step
        fd = (_rnea_columns(robot, qp) - _rnea_columns(robot, qm)) / (2 * step)
        assert rel_error(terms.mass_derivative(joint), fd) < 1e-7
    # J_ee against a finite difference of the ee position along v (linear rows)
    eps = 1e-7
    pos = []
    for s in (eps, -eps):
        qq = pin.integrate(robot.model, q, s * v)
        pin.framesForwardKinematics(robot.model, robot.data, qq)
        pos.append(robot.data.oMf[robot.ee_frame_id].translation.copy())
    assert rel_error(terms.J_ee[:3] @ v, (pos[0] - pos[1]) / (2 * eps)) < 1e-6


def test_terms_are_read_only_and_never_freeze_the_callers_arrays(ssrms_light, rng):
    q, v = random_state(ssrms_light, rng)
    terms = StateTerms.compute(ssrms_light, q, v)
    with pytest.raises(ValueError):
        terms.M[0, 0] = 1.0
    q[0] += 1.0  # the caller's arrays stay writable and are not shared
    assert terms.q[0] != q[0]
    assert terms.c is not None and terms.ee_drift is not None and dict(terms.dM_dq) == {}


def test_bad_requests_are_refused(ssrms_light, light_locked, rng):
    q, _ = random_state(ssrms_light, rng)
    terms = StateTerms.compute(ssrms_light, q)
    with pytest.raises(InvalidArgumentError, match="joint_number"):
        terms.mass_derivative(3)  # not asked for
    with pytest.raises(JointNumberError):
        StateTerms.compute(ssrms_light, q, mass_derivative_joints=[8])
    with pytest.raises(InvalidArgumentError, match="another robot"):
        terms.check_for(light_locked)
    with pytest.raises(InvalidArgumentError, match="another configuration"):
        terms.check_for(ssrms_light, q + 0.1)
    with pytest.raises(InvalidArgumentError, match="without v"):
        second_order_coupling(ssrms_light, Partition.for_robot(ssrms_light, [1]), q, terms=terms)


def test_shared_terms_give_the_same_indices(ssrms_light, rng):
    part = Partition.for_robot(ssrms_light, [1, 4])
    q, _ = random_state(ssrms_light, rng)
    terms = index_terms(ssrms_light, part, q)
    for form in ("exact", "paper"):
        assert (
            local_indices(ssrms_light, part, q, form, terms=terms).values()
            == local_indices(ssrms_light, part, q, form).values()
        )


def test_one_indices_call_computes_m_once(monkeypatch, capsys):
    """``fsjf indices --form both`` at the Table 3 state: one crba for both forms (ten before
    StateTerms), after the one of loading the robot (its massless-joint check, fsjf.robot.model)."""
    calls = []
    crba = pin.crba
    monkeypatch.setattr(pin, "crba", lambda *args: calls.append(1) or crba(*args))
    argv = [
        "indices",
        "--form",
        "both",
        "--passive",
        "1",
        "--base-mass",
        "100",
        "--base-inertia",
        "100,100,100",
    ]
    assert main([*argv, "--q-deg=" + ",".join(f"{x:g}" for x in PAPER_Q_DEG)]) == 0
    assert "w_pA" in capsys.readouterr().out
    assert len(calls) == 2  # load + both forms
