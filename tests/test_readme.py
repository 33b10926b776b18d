"""The README's Python example runs, in one session, and does what it says.

Each ```python block of README.md is executed in one shared namespace (cwd: a temporary
directory).  After the blocks ran, the physics behind each printed claim is checked by a
second route, so a README that drifts from the code fails here.  The README's other promises
are checked too: its length, the two quick-start commands, one command-table row per
subcommand of ``fsjf --help``, and links that point at files of the repository.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import numpy as np
import pytest

import fsjf
from fsjf.cli.main import get_argument_parser
from fsjf.coupling.terms import mass_matrix

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
#: The results pages another script generates (scripts/results.py): the README may link to
#: them before they exist in a checkout.
RESULTS_PAGES = {"index.md", "reproduction.md", "scenarios.md", "atlas.md", "robust.md", "benchmarks.md"}


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    blocks = python_blocks(README.read_text())
    namespace: dict = {}
    work = tmp_path_factory.mktemp("readme")
    out = io.StringIO()
    cwd = Path.cwd()
    os.chdir(work)
    try:
        with contextlib.redirect_stdout(out):
            for k, block in enumerate(blocks):
                exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)
    finally:
        os.chdir(cwd)
    namespace["_work"] = work
    namespace["_printed"] = out.getvalue().splitlines()
    return namespace


def manipulability(a: np.ndarray) -> float:
    return float(np.sqrt(np.linalg.det(a @ a.T)))


# -- the page itself ----------------------------------------------------------------------------
def test_readme_is_short_and_has_one_example():
    text = README.read_text()
    assert len(text.splitlines()) <= 250
    blocks = python_blocks(text)
    assert len(blocks) == 1 and len(blocks[0].strip().splitlines()) <= 20
    for call in (
        "load_robot",
        "local_indices",
        "momentum_conservation",
        "run_scenario(",
        "passive=[5]",
        "save_result",
        "load_result",
        "write_replay_html",
    ):
        assert call in blocks[0], call


def test_quick_start_is_make_demo_and_make_test():
    section = README.read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"^```sh\n(.*?)^```", section, flags=re.MULTILINE | re.DOTALL)
    commands = [line.split("#")[0].strip() for line in block.strip().splitlines()]
    assert commands == ["make demo", "make test"]
    makefile = (REPO / "Makefile").read_text()
    assert re.search(r"^demo:", makefile, re.MULTILINE) and re.search(r"^test:", makefile, re.MULTILINE)


def test_command_table_has_every_subcommand():
    parser = get_argument_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    section = README.read_text().split("## Command line", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| `fsjf ([a-z-]+)[^`]*` \|", section, flags=re.MULTILINE)
    assert sorted(rows) == sorted(sub.choices), (rows, sorted(sub.choices))


def test_links_point_at_files():
    text = README.read_text()
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert "robots/ssrms-viewer.png" in targets
    for target in targets:
        if target.startswith(("http://", "https://")):
            continue
        path = REPO / target
        if target.startswith("docs/results/"):
            assert path.name in RESULTS_PAGES, target
            continue
        assert path.is_file(), target


# -- the example's claims, by a second route -----------------------------------------------------
def test_paper_w_pA_is_the_minimum_norm_relation(session):
    """Eq 14 by hand: [thetadot_b; thetadot_P] = -pinv(H_bP) H_A, H the momentum rows of M."""
    robot, part, q = session["robot"], session["joint1"], session["q"]
    m = mass_matrix(robot, q)
    bp, act = part.base_passive_indices, part.active_indices
    j = -np.linalg.pinv(m[np.ix_(range(6), bp)]) @ m[np.ix_(range(6), act)]
    assert session["paper"]["w_pA"] == pytest.approx(manipulability(j[6:]), rel=1e-9)
    assert session["paper"]["w_pA"] == pytest.approx(0.1475, rel=0.05)  # Table 3's printed value


def test_exact_w_pA_is_the_zero_torque_elimination(session):
    """With joint 1 conserving its momentum, the exact relation is eq 56's elimination at v = 0:
    [H_bP; M_P,bP] [thetadot_b; thetadot_P] = -[H_A; M_P,A] thetadot_A."""
    robot, part, q = session["robot"], session["joint1"], session["q"]
    m = mass_matrix(robot, q)
    bp, act = part.base_passive_indices, part.active_indices
    j = -np.linalg.solve(m[np.ix_(bp, bp)], m[np.ix_(bp, act)])
    assert session["exact"]["w_pA"] == pytest.approx(manipulability(j[6:]), rel=1e-9)
    assert abs(session["exact"]["w_pA"] - session["paper"]["w_pA"]) > 0.1  # the forms differ


@pytest.mark.parametrize("joint, conserving", [(1, True), (4, False)])
def test_conservation_by_finite_differences(session, joint, conserving):
    """N^T (dM/dtheta_j) N = 0 on the zero-momentum velocities N (null space of M[0:6, :])."""
    robot, q = session["robot"], session["q"]
    m = mass_matrix(robot, q)
    _, s, vt = np.linalg.svd(m[:6])
    n = vt[6:].T  # the momentum rows have rank 6
    h = 1e-6
    plus, minus = q.copy(), q.copy()
    plus[robot.q_index(joint)] += h
    minus[robot.q_index(joint)] -= h
    dm = (mass_matrix(robot, plus) - mass_matrix(robot, minus)) / (2 * h)
    residual = np.linalg.norm(n.T @ dm @ n) / np.linalg.norm(n.T @ m @ n)
    assert bool(residual < 1e-6) is conserving, residual
    if joint == 1:
        assert session["_printed"][1] == "[ True]"


def test_joint_5_reaches_100_deg_under_the_physics(session):
    run = session["run"]
    summary = run.summary
    assert summary["passive_joints"] == [5] and summary["title"].endswith("joint 5 passive")
    final = np.degrees(run.physics.q[-1, run.robot.q_index(5)])  # the record, not the summary
    assert summary["passive"][0]["final"] == pytest.approx(final, abs=1e-12)
    assert abs(final - 100.0) < summary["pd"]["settle_band_deg"]
    assert summary["task_met"] is True and all(e["met"] for e in summary["task"])
    # the closed loop follows e'' + K_D e' + K_P e = 0
    assert summary["pd"]["closed_form_max_deviation"][0]["max"] < 1e-3


def test_saved_result_round_trips_and_the_page_is_written(session):
    run, back = session["run"], session["back"]
    assert np.array_equal(back.q, run.physics.q) and np.array_equal(back.tau, run.physics.tau)
    assert back.metadata["passive"] == [5]
    page = session["_work"] / "pd-5.html"
    assert page.stat().st_size > 100_000 and "<script>" in page.read_text()
    assert fsjf.robot_for_result(session["_work"] / "pd-5.npz").nq == run.robot.nq
