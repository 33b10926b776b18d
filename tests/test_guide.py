"""The user guide's Python examples run and do what they say.

Every ```python block of each page of docs/ (the API and results pages aside) runs, page by
page, in one namespace per page, with a temporary directory as the working directory.  The
claims the blocks print are then checked, where that is cheap, by a second route.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import fsjf
from fsjf.coupling.terms import mass_matrix

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: Pages written by hand (docs/results/ is generated, docs/api/ has no examples).
PAGES = sorted(p for p in DOCS.glob("*.md"))


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


_RUNS: dict[str, dict] = {}


def run_page(name: str, tmp_path_factory) -> dict:
    """The namespace after every block of ``docs/<name>`` ran (once per test session)."""
    if name not in _RUNS:
        namespace: dict = {}
        work = tmp_path_factory.mktemp(name.replace(".md", ""))
        out = io.StringIO()
        cwd = Path.cwd()
        os.chdir(work)
        try:
            with contextlib.redirect_stdout(out):
                for k, block in enumerate(python_blocks((DOCS / name).read_text())):
                    exec(compile(block, f"docs/{name} python block {k + 1}", "exec"), namespace)
        finally:
            os.chdir(cwd)
        namespace["_work"] = work
        namespace["_printed"] = out.getvalue().splitlines()
        _RUNS[name] = namespace
    return _RUNS[name]


@pytest.fixture
def page(request, tmp_path_factory):
    return run_page(request.param, tmp_path_factory)


def manipulability(a: np.ndarray) -> float:
    return float(np.sqrt(np.linalg.det(a @ a.T)))


def test_the_guide_has_its_pages():
    names = {p.name for p in PAGES}
    for name in (
        "index.md",
        "conventions.md",
        "forms.md",
        "coupling.md",
        "tasks.md",
        "planners.md",
        "events.md",
        "robust.md",
        "atlas.md",
        "robots.md",
        "viewer.md",
        "contributing.md",
    ):
        assert name in names, name


@pytest.mark.parametrize("page", [p.name for p in PAGES if python_blocks(p.read_text())], indirect=True)
def test_every_block_runs(page):
    assert "fsjf" in page  # each page's examples import fsjf and ran to the end


# -- the claims, page by page --------------------------------------------------------------------
@pytest.mark.parametrize("page", ["index.md"], indirect=True)
def test_index_w_pA_is_eq_14_and_near_table_3(page):
    robot, part, q = page["robot"], page["joint1"], page["q"]
    m = mass_matrix(robot, q)
    j = -np.linalg.pinv(m[:6, part.base_passive_indices]) @ m[:6, part.active_indices]
    printed = float(page["_printed"][0])
    assert printed == pytest.approx(manipulability(j[6:]), rel=1e-6)
    assert printed == pytest.approx(0.1475, rel=0.05)  # the paper's printed value


@pytest.mark.parametrize("page", ["conventions.md"], indirect=True)
def test_conventions_layout_and_frames(page):
    robot, q, v, state = page["robot"], page["q"], page["v"], page["state"]
    assert (robot.nq, robot.nv) == (14, 13) and (robot.q_index(1), robot.v_index(1)) == (7, 6)
    assert page["_printed"][:2] == ["14 13", "7 6"]
    # the local x axis of a base turned 90 deg about z is the inertial y axis
    assert np.allclose(state.base_twist_world[:3], [0.0, 0.1, 0.0], atol=1e-12)
    # and back again
    q2, v2 = fsjf.pinocchio_from_paper(robot, state)
    assert np.allclose(v2, v, atol=1e-12) and np.allclose(q2[7:], q[7:], atol=1e-12)


@pytest.mark.parametrize("page", ["forms.md"], indirect=True)
def test_forms_claims(page):
    check = page["check"]
    assert dict(zip(check.joints, map(bool, check.conserving), strict=True)) == {1: True, 4: False, 7: True}
    assert float(page["_printed"][1]) > 0.1  # the paper's J_PA is far from the exact one
    assert page["_printed"][2] == "False"
    assert "[4]" in page["_printed"][3] and "do not conserve" in page["_printed"][3]  # the error's text
    # the exact J_bPA keeps the momentum and joint 1's generalized momentum at zero
    robot, q, exact = page["robot"], page["q"], page["exact"]
    m = mass_matrix(robot, q)
    part = page["joint1"]
    rate = np.random.default_rng(0).normal(size=len(part.active))
    bp = exact.J_bPA @ rate  # base rows inertial
    v = np.zeros(robot.nv)
    r0 = pin.Quaternion(q[3:7]).toRotationMatrix()  # base rows: inertial -> local
    v[:3], v[3:6] = r0.T @ bp[:3], r0.T @ bp[3:6]
    v[part.passive_indices] = bp[6:]
    v[part.active_indices] = rate
    assert np.allclose(m[:6] @ v, 0.0, atol=1e-9) and np.allclose(m[part.passive_indices] @ v, 0.0, atol=1e-9)


@pytest.mark.parametrize("page", ["coupling.md"], indirect=True)
def test_coupling_claims(page):
    robot, part, q = page["robot"], page["joint4"], page["q"]
    assert page["indices"]["w_pA"] is None and page["indices"]["eta_ptau"] > 0
    m = mass_matrix(robot, q)
    bp, act = part.base_passive_indices, part.active_indices
    elimination = -np.linalg.solve(m[np.ix_(bp, bp)], m[np.ix_(bp, act)])
    assert page["M_PA"].shape == (1, 6) and part.active == (1, 2, 3, 5, 6, 7)
    assert np.allclose(page["M_PA"], elimination[6:], rtol=1e-9, atol=1e-12)
    report = page["report"]
    assert report.samples == 64 and report.passive == (1,)
    assert report.to_dict()["robot"]["name"] == "ssrms"


@pytest.mark.parametrize("page", ["tasks.md"], indirect=True)
def test_tasks_claims(page):
    scenario = page["scenario"]
    assert (scenario.kind, scenario.passive, scenario.duration_s) == ("pd", (1,), 40.0)
    assert scenario.pd["passive_target"] == (-30.0,) and scenario.targets == {"passive_final_deg": 0.1}
    assert fsjf.known_scenarios() == eval(page["_printed"][0])
    run = page["run"]
    verdict = {t["name"]: t for t in run.summary["task"]}
    assert verdict["passive_final_joint_1"]["met"] and not verdict["joint_position_limits"]["met"]
    assert run.summary["task_met"] is False
    # by the record: joint 2 leaves [-180, 180] deg, joint 1 ends in its 0.1 deg band
    angles = np.degrees(run.physics.q[:, [run.robot.q_index(1), run.robot.q_index(2)]])
    assert angles[:, 1].min() < -180.0 and abs(angles[-1, 0] + 30.0) < 0.1


@pytest.mark.parametrize("page", ["planners.md"], indirect=True)
def test_planners_paper_plan_misses_under_the_physics(page):
    run = page["run"]
    for joint in run.summary["passive"]:
        final = np.degrees(run.physics.q[-1, run.robot.q_index(joint["joint"])])
        assert joint["final"] == pytest.approx(final, abs=1e-9)
        assert joint["plan_final"] == pytest.approx(-30.0, abs=1e-6)
        assert abs(final + 30.0) > 1.0  # the physics does not follow the paper's plan


@pytest.mark.parametrize("page", ["events.md"], indirect=True)
def test_events_conserve_momentum_and_the_lock_loses_energy(page):
    robot, run = page["robot"], page["run"]
    lock, failure = run.events
    assert (lock.joint, lock.old_mode, lock.new_mode, lock.t_s) == (4, "free", "locked", 1.0)
    assert (failure.joint, failure.old_mode, failure.new_mode, failure.t_s) == (6, "active", "free", 1.5)
    for change in run.events:
        m = mass_matrix(robot, change.q)
        # every generalized momentum but the braked row's is unchanged
        jump = m @ (change.v_after - change.v_before)
        others = [
            i for i in range(robot.nv) if i != robot.v_index(change.joint) or change.new_mode != "locked"
        ]
        assert np.allclose(jump[others], 0.0, atol=1e-9 * max(1.0, np.abs(m @ change.v_before).max()))
        for v, energy in (
            (change.v_before, change.kinetic_energy_before_J),
            (change.v_after, change.kinetic_energy_after_J),
        ):
            assert energy == pytest.approx(0.5 * v @ m @ v, rel=1e-9)
    assert abs(lock.v_after[robot.v_index(4)]) < 1e-12  # the brake stops the joint
    assert lock.kinetic_energy_after_J < lock.kinetic_energy_before_J
    assert np.array_equal(failure.v_after, failure.v_before)
    assert float(page["_printed"][-1]) < 1e-5


@pytest.mark.parametrize("page", ["robots.md"], indirect=True)
def test_robots_claims(page):
    ur5 = page["ur5"]
    assert "ssrms" in eval(page["_printed"][0]) and "ur5" in eval(page["_printed"][0])
    assert (ur5.n_joints, ur5.ee_frame, ur5.joint_names[1]) == (6, "tool0", "shoulder_lift_joint")
    assert float(page["_printed"][-1]) > 0


@pytest.mark.parametrize("page", ["viewer.md"], indirect=True)
def test_viewer_page_written_for_the_stored_robot(page):
    html = page["_work"] / "run.html"
    assert html.stat().st_size > 100_000 and "<script>" in html.read_text()
    assert page["again"].name == "ssrms" and page["again"].base_mass_kg == pytest.approx(100.0)
    assert page["_printed"][-1] == "run.html True"
