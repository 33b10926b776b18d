"""Manipulability and the local index set, including the paper's Table 3 and 4 states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.indices import INDEX_NAMES, local_indices, manipulability, task_index
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration


def test_manipulability_is_sqrt_det(rng):
    for rows, cols in ((1, 6), (3, 5), (6, 6)):
        a = rng.normal(size=(rows, cols))
        m = manipulability(a)
        assert m.value == pytest.approx(math.sqrt(np.linalg.det(a @ a.T)), rel=1e-12)
        assert m.log10 == pytest.approx(math.log10(m.value), abs=1e-12)
        s = np.linalg.svd(a, compute_uv=False)
        assert m.min_singular == pytest.approx(s[-1]) and m.condition == pytest.approx(s[0] / s[-1])


def test_manipulability_tiny_and_tall():
    tiny = np.diag([1e-20, 1e-20, 1e-20])
    assert manipulability(tiny).log10 == pytest.approx(-60.0)
    tall = np.ones((6, 4))
    m = manipulability(tall)
    assert m.value == 0.0 and m.log10 == -math.inf and m.condition == math.inf


@pytest.fixture(scope="module")
def table3():
    robot = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3)
    q = make_configuration(robot, np.radians(PAPER_Q_DEG))
    return robot, Partition.for_robot(robot, [1]), q


def test_table3_paper_form(table3):
    robot, part, q = table3
    paper = local_indices(robot, part, q, "paper")
    assert paper["w_pA"] == pytest.approx(0.1475, rel=0.03)
    assert paper["eta_ptau"] == pytest.approx(0.0079, rel=0.10)
    assert set(paper.indices) == set(INDEX_NAMES)


def test_table4_paper_form():
    q_deg = PAPER_Q_DEG
    robot = load_robot(
        base_mass_kg=100.0,
        base_inertia_kg_m2=[100.0] * 3,
        locked={4: math.radians(q_deg[3]), 7: math.radians(q_deg[6])},
    )
    q = make_configuration(robot, np.radians(q_deg[[0, 1, 2, 4, 5]]))
    paper = local_indices(robot, Partition.for_robot(robot, [1]), q, "paper")
    assert paper["w_pA"] == pytest.approx(0.1338, rel=0.04)
    assert paper["eta_ptau"] == pytest.approx(0.0078, rel=0.10)
    # 4 active joints: the 6-row matrices have no full-rank manipulability
    for name in ("w_eA", "w_bA", "eta_bA", "eta_btau", "eta_etau"):
        assert paper[name] == 0.0


def test_exact_first_order_indices_are_none_without_exact_relation(ssrms_light, rng):
    q, _ = random_state(ssrms_light, rng)
    part = Partition.for_robot(ssrms_light, [1, 4])
    exact = local_indices(ssrms_light, part, q, "exact")
    assert exact["w_pA"] is None and exact["w_eA"] is None and exact["w_bA"] is None
    assert "do not conserve" in exact.reason and "[4]" in exact.reason
    assert exact["eta_ptau"] is not None
    paper = local_indices(ssrms_light, part, q, "paper")
    assert paper["w_pA"] is not None


def test_exact_w_pA_is_manipulability_of_exact_J_PA(table3):
    robot, part, q = table3
    exact = local_indices(robot, part, q, "exact")
    j_pa = first_order_coupling(robot, part, q, "exact").J_PA
    assert exact["w_pA"] == pytest.approx(float(np.linalg.norm(j_pa)), rel=1e-12)  # 1 row


def test_task_index(table3):
    robot, part, q = table3
    w = task_index(robot, part, q, ["passive"], "paper")
    assert w.value == pytest.approx(local_indices(robot, part, q, "paper")["w_pA"], rel=1e-12)
    eq40 = task_index(robot, part, q, ["ee_linear", "passive"], "paper")
    assert eq40.shape == (4, 6)
    with pytest.raises(InvalidArgumentError, match="ee_linear"):
        task_index(robot, part, q, ["ee_lin"], "paper")
    with pytest.raises(InvalidArgumentError, match="form"):
        local_indices(robot, part, q, "approximate")


def test_indices_invariant_to_base_pose(ssrms_light, rng):
    part = Partition.for_robot(ssrms_light, [1])
    theta = rng.uniform(-np.pi, np.pi, 7)
    ref = make_configuration(ssrms_light, theta)
    moved = make_configuration(ssrms_light, theta, [0.7, -0.4, 0.9], [0.3, -0.2, 0.35])
    for form in ("paper", "exact"):
        a = local_indices(ssrms_light, part, ref, form).values()
        b = local_indices(ssrms_light, part, moved, form).values()
        for name in INDEX_NAMES:
            if a[name] is None or a[name] < 1e-15:
                assert (b[name] is None) == (a[name] is None)
                continue
            assert b[name] == pytest.approx(a[name], rel=1e-8), name
