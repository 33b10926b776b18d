"""`fsjf atlas`: failure sets, bad input (exit 2, one line), a small atlas and its files."""

from __future__ import annotations

import json
import math

import pytest

from fsjf.cli.atlas_cmd import parse_failures
from fsjf.cli.main import main
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.fileio import MANIFEST
from fsjf.scenarios.spec import scenario_dir
from fsjf.scenarios.studies.atlas_report import markdown_table, write_report


def test_failure_sets_singles_pairs_and_explicit():
    assert parse_failures("singles", 7) == tuple((j,) for j in range(1, 8))
    pairs = parse_failures("pairs", 7)
    assert len(pairs) == math.comb(7, 2) and len(set(pairs)) == len(pairs)
    assert all(a < b for a, b in pairs)
    assert parse_failures("4,1;2; 3,5", 7) == ((1, 4), (2,), (3, 5))


@pytest.mark.parametrize(
    ("text", "error", "named"),
    [
        ("8", JointNumberError, "8"),
        ("0", JointNumberError, "0"),
        ("1,8;2", JointNumberError, "8"),
        ("", InvalidArgumentError, "--failures"),
        ("1,4;;2", InvalidArgumentError, "1,4;;2"),
        ("1,2,3,4,5,6,7", InvalidArgumentError, "one must stay active"),
        ("1,1", InvalidArgumentError, "each joint once"),
        ("1,4;4,1", InvalidArgumentError, "each failure set once"),
        ("one", InvalidArgumentError, "one"),
    ],
)
def test_bad_failure_sets_are_named(text, error, named):
    with pytest.raises(error, match="--failures") as info:
        parse_failures(text, 7)
    assert named in str(info.value)


@pytest.fixture
def short_regulate(tmp_path):
    """regulate-passive cut to 4 s and 100 plan steps (fast cells: the first-order plan's 400
    RK4 steps are most of a cell's cost; the atlas's files do not depend on its resolution)."""
    text = scenario_dir().joinpath("regulate-passive.toml").read_text()
    assert "\nsteps = 400\n" in text  # the edit below takes effect
    path = tmp_path / "short-regulate.toml"
    path.write_text(
        text.replace("duration_s = 40.0", "duration_s = 4.0").replace("\nsteps = 400\n", "\nsteps = 100\n")
    )
    return path


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--failures", "8"], "8"),
        (["--failures", "0"], "0"),
        (["--failures", ""], "--failures"),
        (["--failures", "1,4;;2"], "1,4;;2"),
        (["--failures", "1,2,3,4,5,6,7"], "one must stay active"),
        (["--failures", "2,2"], "each joint once"),
        (["--scenario", "no-such-scenario"], "no-such-scenario"),
        (["--planner", "lqr"], "lqr"),
        (["--max-wall-s", "0"], "--max-wall-s"),
        (["--jobs", "0"], "--jobs"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, options, named):
    out = tmp_path / "o"
    code = main(["atlas", *options, "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and named in err[0], err
    assert err[0].startswith("fsjf atlas: error:")
    assert not out.exists()


def test_small_atlas_writes_its_files(short_regulate, tmp_path, capsys):
    """Joint 1 alone is met (it conserves its momentum: exact); six free-swinging joints leave one
    active joint for six task rows: infeasible, never run."""
    out = tmp_path / "o"
    code = main(
        ["atlas", "--scenario", str(short_regulate), "--failures", "1;1,2,3,4,5,6", "--jobs", "1",
         "--out", str(out), "--quiet", "--json"]
    )  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0, captured.err
    report = json.loads(captured.out)
    assert report == json.loads((out / "atlas.json").read_text())
    assert report["counts"] == {"met": 1, "missed": 0, "infeasible": 1, "failed": 0}
    met, infeasible = report["cells"]
    assert met["failure_set"] == [1] and met["planner"] == "exact" and met["worst_ratio"] <= 1.0
    assert infeasible["reason_kinds"] == ["rows"] and "1 active joints < 6 task rows" in infeasible["reason"]
    table = (out / "atlas.md").read_text().splitlines()
    assert table[2] == "| scenario \\ passive joints | 1 | 1,2,3,4,5,6 |"
    assert table[4].startswith("| regulate-passive | ✓ ") and table[4].endswith("| ∅ rows |")
    assert (out / "atlas.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "warning" not in captured.err
    (out / "notes.md").write_text("mine")  # a re-write keeps the user's file, replaces fsjf's
    (out / "atlas.md").write_text("stale")
    write_report(report, out)
    assert (out / "notes.md").read_text() == "mine"
    assert (out / "atlas.md").read_text() == markdown_table(report)
    assert {p.name for p in out.iterdir()} == {"atlas.json", "atlas.md", "atlas.png", "notes.md", MANIFEST}


def test_a_failed_cell_warns_and_exits_1(tmp_path, capsys):
    """A scenario whose initial angles do not fit the arm raises in every cell: each is reported
    as failed with its error, the atlas is still written, and the exit status is 1."""
    text = scenario_dir().joinpath("regulate-passive.toml").read_text()
    path = tmp_path / "bad-q0.toml"
    path.write_text(
        text.replace("q0_deg = [-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]", "q0_deg = [0.0, 0.0]")
    )
    out = tmp_path / "o"
    code = main(
        ["atlas", "--scenario", str(path), "--failures", "1;2", "--jobs", "2", "--out", str(out), "--quiet"]
    )
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    assert code == 1 and len(warnings) == 2 and all("failed" in w and "q0" in w for w in warnings)
    report = json.loads((out / "atlas.json").read_text())
    assert report["counts"]["failed"] == 2 and "! failed" in (out / "atlas.md").read_text()


#: Cells decided before running (infeasible: 2 active joints < 5 task rows), each in ~0.1 s.
FAST = ["--scenario", "track-ee-and-regulate", "--failures", "1,2,3,4,5;2,3,4,5,6"]


def _atlas(options, capsys):
    code = main(["atlas", *FAST, "--quiet", "--json", *options])
    captured = capsys.readouterr()
    return code, json.loads(captured.out) if code == 0 else None, captured.err


def test_the_cache_is_reused_and_says_so(tmp_path, capsys):
    cache = tmp_path / "cache"
    options = ["--jobs", "1", "--cache", str(cache), "--out", str(tmp_path / "o")]
    code, first, err = _atlas(options, capsys)
    assert code == 0 and first["cache"] == {"dir": str(cache), "reused": 0, "ran": 2}, err
    assert "0 cells reused" in err and len(list(cache.iterdir())) == 2
    code, second, err = _atlas(options, capsys)
    assert code == 0 and second["cache"] == {"dir": str(cache), "reused": 2, "ran": 0}, err
    assert "2 cells reused from the cache" in err
    assert [c["cached"] for c in second["cells"]] == [True, True]
    assert [{**c, "cached": False} for c in second["cells"]] == first["cells"]


def test_the_default_cache_is_the_xdg_one_and_no_cache_stores_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    code, report, err = _atlas(["--jobs", "1", "--out", str(tmp_path / "o")], capsys)
    default = tmp_path / "xdg" / "fsjf" / "atlas"
    assert code == 0 and report["cache"]["dir"] == str(default) and len(list(default.iterdir())) == 2, err
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "other"))
    code, report, err = _atlas(["--jobs", "1", "--no-cache", "--out", str(tmp_path / "o")], capsys)
    assert code == 0 and report["cache"] is None and "reused" not in err
    # no cell stored (the robot's checked URDF may be: fsjf/urdf, robot.urdf_cache, not the atlas's)
    assert [c["cached"] for c in report["cells"]] == [False, False]
    assert not (tmp_path / "other" / "fsjf" / "atlas").exists()


@pytest.mark.parametrize("which", ["file", "under-file", "empty", "both"])
def test_bad_cache_one_line_exit_2(tmp_path, capsys, which):
    mine = tmp_path / "mine.txt"
    mine.write_text("mine")
    value = {"file": str(mine), "under-file": str(mine / "cache"), "empty": "", "both": str(tmp_path / "c")}
    options = ["--cache", value[which]] + (["--no-cache"] if which == "both" else [])
    out = tmp_path / "o"
    try:
        code = main(["atlas", *FAST, "--jobs", "1", "--out", str(out), "--quiet", *options])
    except SystemExit as exc:  # argparse's usage error (one line: main.OneLineErrorParser)
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("fsjf atlas: error:"), err
    assert ("--no-cache" if which == "both" else "--cache") in err[0]
    assert which in ("empty", "both") or value[which] in err[0]
    assert mine.read_text() == "mine" and not out.exists() and not (tmp_path / "c").exists()


@pytest.mark.slow  # a process pool and a Dask LocalCluster: ~6 s; make test-slow (and .ci/run) runs it
def test_process_pool_and_local_dask_cluster_give_the_same_atlas(tmp_path, capsys):
    """Three cells decided before running (2 active joints < 5 task rows), to keep it cheap: the
    cost is the cluster's start and its workers' imports (~15 s on 2 busy cores); a real cell
    adds ~5 s per run (a real cell on Dask: test_atlas.test_dask_executor_gives_the_serial_atlas).
    Each worker stores its cells in the cache as they finish."""
    pytest.importorskip("distributed")
    reports = {}
    for name, where in (("pool", []), ("dask", ["--scheduler", "local"])):
        cache = tmp_path / f"cache-{name}"
        code = main(
            ["atlas", "--scenario", "track-ee-and-regulate", "--failures", "1,2,3,4,5;2,3,4,5,6;1,3,4,5,7",
             "--jobs", "2", *where, "--cache", str(cache), "--out", str(tmp_path / name), "--quiet"]
        )  # fmt: skip
        err = capsys.readouterr().err
        assert code == 0, err
        reports[name] = json.loads((tmp_path / name / "atlas.json").read_text())
        assert reports[name]["cache"] == {"dir": str(cache), "reused": 0, "ran": 3}
        assert len(list(cache.iterdir())) == 3  # stored by the workers
    untimed = ("wall_s", "cpu_s")
    for report in reports.values():
        for key in ("total_wall_s", "slowest_cell", "cache"):
            report.pop(key)
        report["cells"] = [{k: v for k, v in c.items() if k not in untimed} for c in report["cells"]]
    assert reports["pool"] == reports["dask"]
    statuses = [c["status"] for c in reports["pool"]["cells"]]
    assert statuses == ["infeasible"] * 3, statuses
