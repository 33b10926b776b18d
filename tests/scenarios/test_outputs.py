"""The files of a scenario run: written all or nothing, the HTML page only when a writer is handed
in, and a re-run replaces only what fsjf wrote."""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import MANIFEST
from fsjf.scenarios import load_scenario, outputs, run_scenario, write_outputs
from fsjf.sim.results import load_result


@pytest.fixture(scope="module")
def short_run():
    scenario = dataclasses.replace(load_scenario("pd-regulate"), duration_s=2.0)
    return run_scenario(scenario, "exact")


@pytest.fixture
def stub_figures(monkeypatch):
    """write_outputs with one tiny stand-in figure instead of the scenario's (matplotlib takes
    ~1 s a figure here): the tests that use it check how files are replaced and kept, which
    does not depend on what a figure shows (test_files_without_a_page writes the real ones)."""

    def one_figure(run, directory):
        path = pathlib.Path(directory) / "stub_figure.png"
        path.write_bytes(b"\x89PNG stand-in")
        return [path]

    monkeypatch.setattr(outputs, "scenario_figures", one_figure)


def test_files_without_a_page(short_run, tmp_path):
    out = tmp_path / "run"
    written = write_outputs(short_run, out)
    names = [p.name for p in written]
    assert names[0] == "result.npz" and names[-1] == "summary.json" and "replay.html" not in names
    assert sorted(p.name for p in out.iterdir()) == sorted([*names, MANIFEST])
    assert [e["name"] for e in json.loads((out / MANIFEST).read_text())["files"]] == sorted(names)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["files"] == [str(p) for p in written]
    np.testing.assert_array_equal(load_result(out / "result.npz").q, short_run.physics.q)


def test_no_figures_writes_the_record_and_no_png(short_run, tmp_path):
    out = tmp_path / "run"
    written = write_outputs(short_run, out, figures=False)
    assert [p.name for p in written] == ["result.npz", "summary.json"] and not list(out.glob("*.png"))
    assert json.loads((out / "summary.json").read_text())["files"] == [str(p) for p in written]


def test_the_handed_in_writer_makes_the_page(short_run, tmp_path, stub_figures):
    seen = []

    def writer(robot, npz, html):
        seen.append((robot, npz.name))
        html.write_text("<html></html>")
        return html

    names = [p.name for p in write_outputs(short_run, tmp_path / "run", html_writer=writer)]
    assert "replay.html" in names and seen == [(short_run.robot, "result.npz")]


def test_a_failing_writer_leaves_the_earlier_run_as_it_was(short_run, tmp_path, stub_figures):
    out = tmp_path / "run"
    write_outputs(short_run, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(robot, npz, html):
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_outputs(short_run, out, html_writer=broken)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no stray temporary directory


def _page_writer(robot, npz, html):
    html.write_text("<html></html>")
    return html


def test_a_rerun_keeps_the_users_notebook_and_drops_fsjf_files_it_no_longer_writes(
    short_run, tmp_path, stub_figures
):
    out = tmp_path / "run"
    first = {p.name for p in write_outputs(short_run, out, html_writer=_page_writer)}
    assert "replay.html" in first
    (out / "notebook.ipynb").write_text('{"cells": []}')
    (out / "summary.json").write_text("edited")  # fsjf's file: a re-run replaces it
    written = write_outputs(short_run, out)  # no page this time
    second = {p.name for p in written}
    assert {p.name for p in out.iterdir()} == second | {"notebook.ipynb", MANIFEST}
    assert "replay.html" not in second and not (out / "replay.html").exists()
    assert (out / "notebook.ipynb").read_text() == '{"cells": []}'
    assert json.loads((out / "summary.json").read_text())["files"] == [str(p) for p in written]


def test_a_directory_that_is_not_an_fsjf_output_is_refused_before_writing(short_run, tmp_path):
    out = tmp_path / "d"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    (out / "thesis.tex").write_text("x")
    with pytest.raises(InvalidArgumentError, match="thesis.tex"):
        write_outputs(short_run, out)
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "thesis.tex"]
    assert (out / "thesis.tex").read_text() == "x" and (out / "summary.json").read_text() == "{}"
