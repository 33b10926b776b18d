"""Scenario figures: the expected PNGs, valid, of the stated size, not blank, written atomically."""

from __future__ import annotations

import dataclasses
import os
import sys

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from fsjf.scenarios import load_scenario
from fsjf.scenarios.figures import figure_names, figure_size_px, scenario_figures
from fsjf.scenarios.runner import run_scenario

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EXPECTED = {
    # second-order PD run (no plan)
    "pd-regulate": ["fig12_passive_pd.png", "fig13_active_pd.png", "physics_check.png"],
    # first-order plan + physics replay (plan dashed, physics solid)
    "track-ee-and-regulate": ["fig08_ee_position_passive.png", "fig09_ee_path.png", "physics_check.png"],
    # exact planner with joint 4 passive: second-order fallback, run.plan is None
    "regulate-passive": ["fig06_passive_joints.png", "fig07_active_joints.png", "physics_check.png"],
}


#: Run length [s]: the figures need a run, not the paper's whole 40 s (that is the results pages').
FIGURE_RUN_S = 6.0


class _Lazy(dict):
    """``{scenario: value}`` computed on first use, so that the tests of one scenario (the
    PD run, 0.4 s, in make test) do not pay for the others (5-15 s each, make test-slow)."""

    def __init__(self, make):
        super().__init__()
        self.make = make

    def __missing__(self, name):
        self[name] = self.make(name)
        return self[name]


#: pd-regulate in make test; the plan and fallback runs in make test-slow (and .ci/run).
NAMES = [n if n == "pd-regulate" else pytest.param(n, marks=pytest.mark.slow) for n in sorted(EXPECTED)]


@pytest.fixture(scope="module")
def runs():
    return _Lazy(
        lambda name: run_scenario(dataclasses.replace(load_scenario(name), duration_s=FIGURE_RUN_S), "exact")
    )


@pytest.fixture(scope="module")
def written(runs, tmp_path_factory):
    """{scenario: (out_dir, returned paths, rcParams before)}, each written on first use."""

    def write(name):
        directory = tmp_path_factory.mktemp(name)
        before = dict(matplotlib.rcParams)
        return directory, scenario_figures(runs[name], directory), before

    return _Lazy(write)


@pytest.mark.slow  # runs all three scenarios: make test-slow (and .ci/run) runs it
def test_runs_are_the_intended_kinds(runs):
    assert runs["pd-regulate"].plan is None and runs["pd-regulate"].scenario.kind == "pd"
    assert runs["track-ee-and-regulate"].plan is not None
    fallback = runs["regulate-passive"]
    assert fallback.plan is None and fallback.scenario.kind == "plan" and fallback.reference is not None


@pytest.mark.parametrize("name", NAMES)
def test_expected_files_written(name, runs, written):
    directory, paths, _ = written[name]
    assert figure_names(runs[name]) == EXPECTED[name]
    assert [p.name for p in paths] == EXPECTED[name]
    assert sorted(p.name for p in directory.iterdir()) == sorted(EXPECTED[name])  # no temporary left over


@pytest.mark.parametrize("name", NAMES)
def test_pngs_valid_sized_and_not_blank(name, written):
    _, paths, _ = written[name]
    for path in paths:
        raw = path.read_bytes()
        assert raw.startswith(PNG_SIGNATURE), path.name
        image = matplotlib.image.imread(path)
        width, height = figure_size_px(path.name)
        assert image.shape[:2] == (height, width), path.name
        rgb = image[..., :3]
        assert float(rgb.var()) > 1e-3, f"{path.name} looks blank"
        ink = np.mean(rgb.min(axis=2) < 0.9)  # fraction of pixels that are not (near) white
        assert 0.01 < ink < 0.6, f"{path.name}: ink fraction {ink:.3f}"
        assert width >= 800 and height >= 500


def test_no_global_matplotlib_state(written):
    written["pd-regulate"]  # at least one scenario's figures written in this process
    for _, _, before in written.values():
        assert dict(matplotlib.rcParams) == before
    if "matplotlib.pyplot" in sys.modules:  # imported by someone else: no figure of ours is registered
        assert sys.modules["matplotlib.pyplot"].get_fignums() == []


def test_failed_write_leaves_no_partial_file(runs, tmp_path, monkeypatch):
    run = runs["pd-regulate"]
    old = tmp_path / "fig12_passive_pd.png"
    old.write_bytes(b"old")

    def failing_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        scenario_figures(run, tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["fig12_passive_pd.png"]
    assert old.read_bytes() == b"old"
