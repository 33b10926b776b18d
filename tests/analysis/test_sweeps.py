"""The base-mass sweep (eq 81, Fig 11) and active-joint selection (Table 4's use)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsjf.analysis.sampling import RobotSpec, cached_robot, global_indices
from fsjf.analysis.sweeps import candidate_lock_sets, mass_sweep, select_active
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.errors import InvalidArgumentError

SSRMS = RobotSpec.create()
LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


@pytest.fixture(scope="module")
def sweep():
    return mass_sweep(SSRMS, (1e3, 1e5, 1e7), samples=1024, seed=2, jobs=2)


def test_mass_sweep_uses_eq81_base_and_the_global_evaluation(sweep):
    for mass, report in zip(sweep.masses_kg, sweep.reports, strict=True):
        robot = cached_robot(SSRMS.with_base(mass, mass * np.eye(3)))
        assert robot.base_mass_kg == mass
        np.testing.assert_array_equal(robot.base_inertia_kg_m2, mass * np.eye(3))
        direct = global_indices(
            RobotSpec.create(base_mass_kg=mass, base_inertia_kg_m2=[mass] * 3),
            [1],
            samples=1024,
            seed=2,
            jobs=1,
        )
        for form in ("exact", "paper"):
            for name in INDEX_NAMES:
                assert report.indices[form][name].mean == direct.indices[form][name].mean


def test_mass_sweep_shows_fig11_trend(sweep):
    w_paper, _ = sweep.series("paper", "w_pA")
    eta_paper, _ = sweep.series("paper", "eta_pA")
    # w_PA^g falls by orders of magnitude from m_c = 1e3 to 1e7 ...
    assert w_paper[0] / w_paper[-1] > 1e3
    assert np.all(np.diff(w_paper) < 0)
    # ... while eta_PA^g levels off
    assert abs(eta_paper[-1] / eta_paper[-2] - 1.0) < 0.05
    # exact form: joint 1 conserves its momentum (isotropic base), so w_PA^g exists, and
    # with the exact relation J_PA = M_PA
    w_exact, _ = sweep.series("exact", "w_pA")
    eta_exact, _ = sweep.series("exact", "eta_pA")
    np.testing.assert_array_equal(w_exact, eta_exact)
    data = sweep.to_dict()
    assert [row["m_c_kg"] for row in data["rows"]] == [1e3, 1e5, 1e7]
    assert math.isclose(data["rows"][2]["lg_m_c"], 7.0)


def test_mass_sweep_rejects_bad_masses():
    for masses in ([], [1e3, 0.0], [1e3, -5.0], [math.inf]):
        with pytest.raises(InvalidArgumentError):
            mass_sweep(SSRMS, masses, samples=16)


def test_candidate_lock_sets():
    healthy = (2, 3, 4, 5, 6, 7)
    assert len(candidate_lock_sets(healthy, 1)) == 2**6 - 1
    sets = candidate_lock_sets(healthy, 4)
    assert len(sets) == math.comb(6, 0) + math.comb(6, 1) + math.comb(6, 2)
    assert all(len(healthy) - len(s) >= 4 for s in sets)
    assert sets[0] == ()


def test_select_active_ranks_by_the_global_index():
    angles = {4: math.radians(-60.0), 7: 0.0}
    selection = select_active(
        LIGHT, [1], task_dim=4, lock_angles_rad=angles, samples=256, seed=3, jobs=2, rank_by="eta_ptau"
    )
    assert len(selection.candidates) == 22
    scores = [c.score for c in selection.candidates]
    assert scores == sorted(scores, reverse=True)
    for c in selection.candidates:
        assert len(c.active) >= 4
        assert set(c.active) | set(c.locked) == {2, 3, 4, 5, 6, 7}
        assert c.score == c.report.indices["exact"]["eta_ptau"].mean
    # Table 4's choice (joints 4 and 7 locked) is one of them, equal to a direct evaluation
    table4 = next(c for c in selection.candidates if c.locked == (4, 7))
    direct = global_indices(
        RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked=angles),
        [1],
        samples=256,
        seed=3,
        jobs=1,
    )
    assert table4.active == (2, 3, 5, 6)
    assert table4.score == direct.indices["exact"]["eta_ptau"].mean
    text = selection.format_table(top=5)
    assert "eta_ptau^g" in text and "(17 more" in text


def test_select_active_rejects_bad_options():
    with pytest.raises(InvalidArgumentError):
        select_active(LIGHT, [1], task_dim=7, samples=16)
    with pytest.raises(InvalidArgumentError):
        select_active(LIGHT, [1], rank_by="w_xx", samples=16)
    with pytest.raises(InvalidArgumentError):
        select_active(LIGHT, [1], rank_form="both", samples=16)
