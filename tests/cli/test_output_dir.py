"""``--out`` of ``fsjf run``, ``robust`` and ``atlas`` (:func:`fsjf.cli.options.output_dir`): a
directory holding files fsjf did not write is refused (exit 2, one line) before any work runs,
and a re-run into an earlier output keeps the user's files."""

from __future__ import annotations

import json

import pytest

from fsjf.cli.main import main
from fsjf.fileio import MANIFEST
from fsjf.scenarios.spec import scenario_dir


def _short_pd(tmp_path, duration_s: float = 0.5):
    path = tmp_path / "short-pd.toml"
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    path.write_text(text.replace("duration_s = 40.0", f"duration_s = {duration_s}"))
    return path


def _no_work(*args, **kwargs):
    raise AssertionError("the work ran although --out is refused")


def _snapshot(directory):
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


@pytest.fixture
def thesis_dir(tmp_path):
    """``mkdir d; echo '{}' > d/summary.json; echo x > d/thesis.tex``."""
    d = tmp_path / "d"
    d.mkdir()
    (d / "summary.json").write_text("{}\n")
    (d / "thesis.tex").write_text("x\n")
    return d


@pytest.mark.parametrize(
    ("command", "work"),
    [
        (["run", "pd-regulate"], "fsjf.cli.run_cmd.run_scenario"),
        (["robust", "pd-regulate", "--trials", "1", "--quiet"], "fsjf.cli.robust_cmd.run_study"),
        (
            ["atlas", "--scenario", "regulate-passive", "--failures", "1", "--quiet"],
            "fsjf.cli.atlas_cmd.run_atlas",
        ),
    ],
)
def test_a_directory_fsjf_did_not_write_is_refused_before_any_work(
    thesis_dir, monkeypatch, capsys, command, work
):
    """The fake ``{}`` summary.json has no manifest and sits beside thesis.tex: not an fsjf
    output, so every writer refuses it and thesis.tex (and the fake summary) survive."""
    monkeypatch.setattr(work, _no_work)
    before = _snapshot(thesis_dir)
    status = main([*command, "--out", str(thesis_dir)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert f"--out='{thesis_dir}' is not allowed" in err[0] and "thesis.tex" in err[0], err
    assert _snapshot(thesis_dir) == before


@pytest.mark.slow  # two CLI runs with figures and a page: ~9 s; make test-slow (and .ci/run) runs it
def test_a_rerun_keeps_the_users_notebook_and_replaces_fsjf_files(tmp_path, capsys):
    out = tmp_path / "run"
    scenario = str(_short_pd(tmp_path))
    status = main(["run", scenario, "--out", str(out), "--html"])
    capsys.readouterr()
    first_summary = json.loads((out / "summary.json").read_text())
    assert status == (0 if first_summary["task_met"] else 1)
    first = set(first_summary["files"])
    assert str(out / "replay.html") in first
    (out / "notebook.ipynb").write_text('{"cells": []}\n')
    (out / "summary.json").write_text("stale")
    status = main(["run", scenario, "--out", str(out), "--json"])  # no page this time
    summary = json.loads(capsys.readouterr().out)
    assert status == (0 if summary["task_met"] else 1)
    assert json.loads((out / "summary.json").read_text()) == summary  # fsjf's file replaced
    assert (out / "notebook.ipynb").read_text() == '{"cells": []}\n'  # the user's kept
    assert not (out / "replay.html").exists()  # fsjf's, and not written this time: removed
    names = {p.name for p in out.iterdir()}
    assert names == {p.rsplit("/", 1)[-1] for p in summary["files"]} | {"notebook.ipynb", MANIFEST}
