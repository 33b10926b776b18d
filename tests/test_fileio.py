"""Atomic writes never leave a half-written file."""

from __future__ import annotations

import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import atomic_write_bytes, atomic_write_text, write_output_files


class _Boom(bytes):
    pass


def test_atomic_write_and_failure_keeps_old(tmp_path, monkeypatch):
    path = tmp_path / "f.txt"
    atomic_write_text(path, "old")
    import os

    def failing_replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(path, b"new")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_missing_directory(tmp_path):
    with pytest.raises(InvalidArgumentError, match="existing directory"):
        atomic_write_text(tmp_path / "no" / "f.txt", "x")


def test_output_file_path_checks(tmp_path):
    with pytest.raises(InvalidArgumentError, match="a file path"):
        atomic_write_text("", "x")
    with pytest.raises(InvalidArgumentError, match="this is a directory"):
        atomic_write_text(tmp_path, "x")


def test_atomic_output_dir_all_or_nothing(tmp_path):
    from fsjf.fileio import atomic_output_dir

    out = tmp_path / "run"
    with atomic_output_dir(out) as tmp:
        (tmp / "a.txt").write_text("1")
        (tmp / "summary.json").write_text("{}")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "summary.json"]
    # a second run that fails part-way leaves the first one untouched
    with pytest.raises(KeyboardInterrupt), atomic_output_dir(out) as tmp:
        (tmp / "b.txt").write_text("2")
        raise KeyboardInterrupt
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "summary.json"]
    # a successful run replaces the whole directory; nothing else is left beside it
    with atomic_output_dir(out) as tmp:
        (tmp / "summary.json").write_text("{}")
    assert [p.name for p in out.iterdir()] == ["summary.json"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_atomic_output_dir_refuses_foreign_directories(tmp_path, monkeypatch):
    from fsjf.fileio import atomic_output_dir

    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "cat.jpg").write_text("meow")
    with pytest.raises(InvalidArgumentError, match="earlier fsjf output"), atomic_output_dir(foreign):
        pass
    assert (foreign / "cat.jpg").read_text() == "meow"
    monkeypatch.chdir(tmp_path)
    for path in (".", "", tmp_path):
        with pytest.raises(InvalidArgumentError), atomic_output_dir(path):
            pass


def test_write_output_files_replaces_an_earlier_output_whole(tmp_path):
    out = tmp_path / "o"
    paths = write_output_files(out, {"a.md": "é\n", "b.png": b"\x89PNG", "m.json": "{}"}, marker="m.json")
    assert paths == [out / "a.md", out / "b.png", out / "m.json"]
    assert (out / "a.md").read_text(encoding="utf-8") == "é\n" and (out / "b.png").read_bytes() == b"\x89PNG"
    (out / "stale.txt").write_text("from the earlier run")
    write_output_files(out, {"m.json": "[]"}, marker="m.json")
    assert sorted(p.name for p in out.iterdir()) == ["m.json"]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("not ours")
    with pytest.raises(InvalidArgumentError, match="m.json"):
        write_output_files(foreign, {"m.json": "{}"}, marker="m.json")
    assert [p.name for p in foreign.iterdir()] == ["keep.txt"]
