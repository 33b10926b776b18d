"""scripts/results.py (``make results``): a cheap page end to end, checked against the fsjf API,
and the bad-input case."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fsjf

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "results.py"
TABLE_Q_DEG = [-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]


def run_script(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )


def table_rows(page: str, heading: str) -> dict[str, list[str]]:
    """``{index name: cells}`` of the table under ``## heading``."""
    section = page.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        m = re.match(r"^\| `(\w+)` \|(.*)\|$", line)
        if m:
            rows[m.group(1)] = [c.strip() for c in m.group(2).split("|")]
    return rows


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    done = run_script("--only", "reproduction", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out, done


@pytest.mark.slow  # runs scripts/results.py: ~10 s; make test-slow (and .ci/run) runs it
def test_page_header(reproduction):
    out, done = reproduction
    assert done.stderr == ""  # progress only on a terminal
    page = (out / "reproduction.md").read_text(encoding="utf-8")
    lines = page.splitlines()
    assert lines[0] == "# Reproduction of the paper's Tables 3 and 4"
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    commit = next(line for line in lines if line.startswith("- **Commit:**"))
    assert head.stdout.strip() in commit and ("(clean)" in commit or "(dirty" in commit)
    machine = next(line for line in lines if line.startswith("- **Machine:**"))
    assert f"{os.cpu_count()} cores, load average " in machine
    assert re.search(r"- \*\*Generated:\*\* \d{4}-\d\d-\d\d \d\d:\d\d UTC, in \d+\.\d s", page)
    assert "python -m fsjf reproduce table3 --json\npython -m fsjf reproduce table4 --json\n" in page
    index = (out / "index.md").read_text(encoding="utf-8")
    assert "[Reproduction](reproduction.md)" in index
    assert "| Scenarios |" in index and "not generated" in index  # the others were not asked for


@pytest.mark.slow  # runs scripts/results.py (the same module fixture); make test-slow (and .ci/run) runs it
def test_numbers_agree_with_the_api(reproduction):
    """Table 3's and Table 4's w_pA and eta_ptau, both forms, recomputed through fsjf's API."""
    out, _ = reproduction
    page = (out / "reproduction.md").read_text(encoding="utf-8")
    for heading, locked in (("Table 3", {}), ("Table 4", {4: math.radians(-60.0), 7: 0.0})):
        rows = table_rows(page, heading)
        assert list(rows) == ["w_eA", "w_pA", "w_bA", "eta_pA", "eta_bA", "eta_ptau", "eta_btau", "eta_etau"]
        robot = fsjf.load_robot("ssrms", base="paper-light", locked=locked)
        part = fsjf.Partition.for_robot(robot, passive=[1])
        q = fsjf.make_configuration(robot, np.radians([TABLE_Q_DEG[j - 1] for j in robot.joint_numbers]))
        for form, column in (("paper", 1), ("exact", 3)):
            ours = fsjf.local_indices(robot, part, q, form)
            for index in ("w_pA", "eta_ptau"):
                assert rows[index][column] == f"{ours[index]:.4g}", (heading, form, index)
    assert table_rows(page, "Table 3")["w_pA"][:5] == ["0.1475", "0.1447", "match", "0.2838", "differs"]


def test_unknown_page_is_one_line_and_exit_2(tmp_path):
    done = run_script("--only", "reproduction,nope", "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert done.stdout == ""
    assert len(done.stderr.splitlines()) == 1 and "unknown page 'nope'" in done.stderr
    assert not (tmp_path / "out").exists()
