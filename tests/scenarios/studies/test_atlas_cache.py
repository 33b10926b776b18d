"""The atlas's cell cache: what its key holds, reuse, resume, untrusted files, failed cells."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import pytest
from fsjf.robots import ssrms_urdf_path

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import load_robot
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies import atlas_cache
from fsjf.scenarios.studies.atlas import build_cells, run_atlas, run_cell
from fsjf.scenarios.studies.atlas_cache import CellCache, cell_key, default_cache_dir, package_digest

SSRMS = load_robot()
#: Three cells decided before running (infeasible: too few active joints), each in ~0.1 s.
FAST_SETS = ((1, 2, 3, 4, 5), (2, 3, 4, 5, 6), (1, 3, 4, 5, 7))


def fast_cells() -> list:
    return build_cells([load_scenario("track-ee-and-regulate")], FAST_SETS, "auto", SSRMS)


class Counting:
    """``run_cell`` that counts its calls (in-process runs) and raises ``stop`` on call ``at``."""

    def __init__(self, at: int | None = None, stop: type[BaseException] = KeyboardInterrupt):
        self.calls, self.at, self.stop = [], at, stop

    def __call__(self, cell):
        self.calls.append(cell.failure_set)
        if len(self.calls) == self.at:
            raise self.stop("stopped")
        return run_cell(cell)


def unmarked(records):
    return [{k: v for k, v in r.items() if k != "cached"} for r in records]


def stored_files(directory) -> list:
    return sorted(p.name for p in directory.iterdir())


def test_key_changes_with_each_ingredient_and_only_then(tmp_path, monkeypatch):
    cell = fast_cells()[0]
    key = cell_key(cell)
    assert len(key) == 64 and key == cell_key(fast_cells()[0])  # the same cell rebuilt: the same key
    sc = cell.scenario
    mass_urdf = ssrms_urdf_path().read_text()
    copies = [tmp_path / "a" / "arm.urdf", tmp_path / "b" / "other.urdf", tmp_path / "c" / "arm.urdf"]
    for path, text in zip(
        copies, [mass_urdf, mass_urdf, mass_urdf.replace('<mass value="', '<mass value="1')], strict=True
    ):
        path.parent.mkdir()
        path.write_text(text)
    assert mass_urdf.count('<mass value="') >= 1
    changed = {
        "scenario content": dataclasses.replace(cell, scenario=dataclasses.replace(sc, duration_s=39.0)),
        "scenario target": dataclasses.replace(
            cell, scenario=dataclasses.replace(sc, plan={**sc.plan, "ee_target_m": (4.0, 2.0, 3.5)})
        ),
        "failure set": dataclasses.replace(cell, failure_set=(1, 2, 3, 4, 6)),
        "planner": dataclasses.replace(cell, planner="exact"),
        "robot": dataclasses.replace(cell, robot=str(copies[0])),
        "robot content": dataclasses.replace(cell, robot=str(copies[2])),
        "ee frame": dataclasses.replace(cell, ee_frame="ee"),
        "base": dataclasses.replace(cell, base="paper-light"),
        "max_wall_s": dataclasses.replace(cell, max_wall_s=59.0),
    }
    keys = {name: cell_key(c) for name, c in changed.items()}
    assert len(set(keys.values()) | {key}) == len(keys) + 1, keys
    # the robot by its content: the same URDF text elsewhere is the same robot
    assert cell_key(dataclasses.replace(cell, robot=str(copies[1]))) == keys["robot"]
    assert cell_key(dataclasses.replace(cell, robot="ssrms")) == key  # the name of the default arm
    version = atlas_cache.code_version()
    for part, value in (("fsjf", "0.2.0"), ("source_sha256", "0" * 64)):
        monkeypatch.setattr(atlas_cache, "code_version", lambda v={**version, part: value}: v)
        assert cell_key(cell) != key, part
    monkeypatch.setattr(atlas_cache, "code_version", lambda: dict(version))
    assert cell_key(cell) == key


def test_package_digest_follows_every_source_file_but_not_compiled_ones(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.toml").write_text("name = 'b'\n")
    first = package_digest(tmp_path)
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"\0compiled")
    assert package_digest(tmp_path) == first
    (tmp_path / "sub" / "b.toml").write_text("name = 'c'\n")
    assert package_digest(tmp_path) != first
    (tmp_path / "sub" / "b.toml").write_text("name = 'b'\n")
    assert package_digest(tmp_path) == first
    (tmp_path / "sub" / "b.toml").rename(tmp_path / "b.toml")  # the same bytes elsewhere
    assert package_digest(tmp_path) != first
    assert atlas_cache.source_digest() == atlas_cache.code_version()["source_sha256"]


def test_second_run_reuses_every_finished_cell(tmp_path):
    cache, cells = CellCache.open(tmp_path / "cache"), fast_cells()
    first_fn, second_fn = Counting(), Counting()
    first = run_atlas(cells, jobs=1, cache=cache, cell_fn=first_fn)
    assert len(first_fn.calls) == 3 and [r["cached"] for r in first] == [False] * 3
    assert stored_files(cache.directory) == sorted(f"{cell_key(c)}.json" for c in cells)
    second = run_atlas(cells, jobs=1, cache=cache, cell_fn=second_fn)
    assert second_fn.calls == [] and [r["cached"] for r in second] == [True] * 3
    assert unmarked(second) == unmarked(first)  # wall and CPU times too: the stored ones
    assert all(r["status"] == "infeasible" for r in first)


def test_an_interrupted_atlas_resumes_where_it_stopped(tmp_path):
    cache, cells = CellCache.open(tmp_path / "cache"), fast_cells()
    with pytest.raises(KeyboardInterrupt):
        run_atlas(cells, jobs=1, cache=cache, cell_fn=Counting(at=3))
    assert stored_files(cache.directory) == sorted(f"{cell_key(c)}.json" for c in cells[:2])
    rest = Counting()
    records = run_atlas(cells, jobs=1, cache=cache, cell_fn=rest)
    assert rest.calls == [cells[2].failure_set]
    assert [r["cached"] for r in records] == [True, True, False]
    assert unmarked(records) == unmarked(run_atlas(cells, jobs=1, cache=cache))


def test_untrusted_cache_files_are_recomputed_with_one_warning_each(tmp_path, capsys):
    cache, cells = CellCache.open(tmp_path / "cache"), fast_cells()
    first = run_atlas(cells, jobs=1, cache=cache)
    paths = [cache.path(cell_key(c)) for c in cells]
    paths[0].write_text('{"format": "fsjf atlas cell cache 1", "key": "a')  # cut short
    moved = json.loads(paths[2].read_text())
    paths[1].write_text(json.dumps({**moved, "record": {**moved["record"], "status": "met"}}))  # another key
    capsys.readouterr()
    again = Counting()
    records = run_atlas(cells, jobs=1, cache=cache, cell_fn=again)
    warnings = capsys.readouterr().err.splitlines()
    assert again.calls == [cells[0].failure_set, cells[1].failure_set]
    assert len(warnings) == 2 and all("warning: ignored the cache file" in w for w in warnings)
    assert str(paths[0]) in warnings[0] and "not JSON" in warnings[0]
    assert str(paths[1]) in warnings[1] and "stores the key" in warnings[1]
    assert [r["cached"] for r in records] == [False, False, True]
    untimed = [{k: v for k, v in r.items() if k not in ("cached", "wall_s", "cpu_s")} for r in records]
    assert untimed == [{k: v for k, v in r.items() if k not in ("cached", "wall_s", "cpu_s")} for r in first]
    assert cache.load(cell_key(cells[0]))["status"] == "infeasible"  # stored again, whole


def test_a_failed_cell_is_not_stored_and_runs_again(tmp_path):
    cache, [good] = CellCache.open(tmp_path / "cache"), fast_cells()[:1]
    [bad] = build_cells([load_scenario("track-ee-and-regulate")], ((4,),), "auto", SSRMS)
    bad = dataclasses.replace(bad, scenario=dataclasses.replace(bad.scenario, q0=(0.0, 0.0)))  # raises
    raising = Counting(at=2, stop=RuntimeError)  # a cell function that raises: on_error's record
    cells = [bad, good, dataclasses.replace(good, max_wall_s=30.0)]
    records = run_atlas(cells, jobs=1, cache=cache, cell_fn=raising)
    assert [r["status"] for r in records] == ["failed", "failed", "infeasible"]
    assert "q0" in records[0]["error"] and "RuntimeError: stopped" in records[1]["error"]
    assert stored_files(cache.directory) == [f"{cell_key(cells[2])}.json"]
    again = Counting()
    run_atlas([bad, good], jobs=1, cache=cache, cell_fn=again)
    assert again.calls == [bad.failure_set, good.failure_set]
    path = cache.path(cell_key(bad))  # a failed record put there by hand is not trusted either
    path.write_text(
        json.dumps({"format": atlas_cache.CACHE_FORMAT, "key": cell_key(bad), "record": records[0]})
    )
    assert cache.load(cell_key(bad)) is None


def test_open_refuses_what_is_not_a_writable_directory(tmp_path):
    (tmp_path / "file").write_text("mine")
    for bad, why in (
        ("", "a directory path"),
        (tmp_path / "file", "not one"),
        (tmp_path / "file" / "x", "create"),
    ):
        with pytest.raises(InvalidArgumentError, match=why) as info:
            CellCache.open(bad, "--cache")
        assert "--cache" in str(info.value) and str(bad) in str(info.value)
    assert (tmp_path / "file").read_text() == "mine"
    assert CellCache.open(tmp_path / "new" / "cache").directory.is_dir()


def test_default_cache_dir_follows_xdg(tmp_path):
    assert default_cache_dir({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "fsjf" / "atlas"
    home = default_cache_dir({})
    assert home.parts[-3:] == (".cache", "fsjf", "atlas")
    assert default_cache_dir({"XDG_CACHE_HOME": "relative/dir"}) == home  # XDG: relative is ignored
    private = Path(os.environ["XDG_CACHE_HOME"])  # conftest's private home, outside ~/.cache
    assert default_cache_dir() == private / "fsjf" / "atlas" and ".cache" not in private.parts


def test_a_cell_stopped_by_its_budget_is_reused_until_the_budget_changes(tmp_path):
    """Its budget is in the key: the same budget reuses it, another one runs it again."""
    cache, [cell] = CellCache.open(tmp_path / "cache"), fast_cells()[:1]
    stopped = {**run_cell(cell), "status": "missed", "reason_kinds": ["budget", "missed"]}
    assert cache.store(cell_key(cell), stopped) and cache.load(cell_key(cell)) == stopped
    longer = dataclasses.replace(cell, max_wall_s=2 * cell.max_wall_s)
    assert cell_key(longer) != cell_key(cell) and cache.load(cell_key(longer)) is None
