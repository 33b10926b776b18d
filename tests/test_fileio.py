"""Atomic writes never leave a half-written file; an output directory keeps every file that
fsjf did not write."""

from __future__ import annotations

import json
import os
import signal

import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import (
    MANIFEST,
    OutputKind,
    atomic_write_bytes,
    atomic_write_text,
    check_output_directory,
    file_sha256,
    output_directory,
    write_output_files,
)

KIND = OutputKind("demo", "m.json", frozenset({"a.md", "b.png", "m.json"}))


class _Boom(bytes):
    pass


def test_atomic_write_and_failure_keeps_old(tmp_path, monkeypatch):
    path = tmp_path / "f.txt"
    atomic_write_text(path, "old")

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


def _snapshot(directory):
    """``{relative path: bytes}`` of every file under ``directory`` (hidden ones too)."""
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()
    }


def test_a_rerun_replaces_fsjf_files_and_keeps_the_users(tmp_path):
    out = tmp_path / "o"
    paths = write_output_files(out, {"a.md": "é\n", "b.png": b"\x89PNG", "m.json": "{}"}, KIND)
    assert paths == [out / "a.md", out / "b.png", out / "m.json"]
    assert (out / "a.md").read_text(encoding="utf-8") == "é\n" and (out / "b.png").read_bytes() == b"\x89PNG"
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["kind"] == "demo" and manifest["complete"] is True
    assert {e["name"]: e["sha256"] for e in manifest["files"]} == {
        name: file_sha256(out / name) for name in ("a.md", "b.png", "m.json")
    }
    (out / "notebook.ipynb").write_text("the user's work")
    write_output_files(out, {"m.json": "[]", "a.md": "new"}, KIND)  # b.png dropped: it was fsjf's
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "a.md", "m.json", "notebook.ipynb"])
    assert (out / "notebook.ipynb").read_text() == "the user's work"
    assert (out / "m.json").read_text() == "[]" and (out / "a.md").read_text() == "new"
    assert [e["name"] for e in json.loads((out / MANIFEST).read_text())["files"]] == ["a.md", "m.json"]
    assert [p.name for p in tmp_path.iterdir()] == ["o"]  # nothing beside it


def test_a_directory_of_files_fsjf_did_not_write_is_refused(tmp_path, monkeypatch):
    foreign = tmp_path / "thesis"
    foreign.mkdir()
    (foreign / "m.json").write_text("{}")  # the marker, but no manifest
    (foreign / "thesis.tex").write_text("x")
    before = _snapshot(foreign)
    with pytest.raises(InvalidArgumentError, match="thesis.tex, which fsjf does not write") as info:
        write_output_files(foreign, {"m.json": "{}"}, KIND)
    assert "\n" not in str(info.value) and "earlier fsjf demo output" in str(info.value)
    (foreign / "m.json").unlink()  # no marker either: still refused
    with pytest.raises(InvalidArgumentError, match="thesis.tex, which fsjf did not write"):
        check_output_directory(foreign, KIND, option="--out")
    assert _snapshot(foreign) == {"thesis.tex": before["thesis.tex"]}
    monkeypatch.chdir(tmp_path)
    for path in (".", "", tmp_path, tmp_path.parent):
        with pytest.raises(InvalidArgumentError):
            check_output_directory(path, KIND)
    (tmp_path / "file").write_text("")
    with pytest.raises(InvalidArgumentError, match="this path is a file"):
        check_output_directory(tmp_path / "file", KIND)
    with pytest.raises(InvalidArgumentError, match="whose parent exists"):
        check_output_directory(tmp_path / "no" / "o", KIND)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert check_output_directory(empty, KIND) == frozenset()
    assert check_output_directory(tmp_path / "new", KIND) == frozenset()


def test_legacy_outputs_are_taken_over_only_when_they_hold_nothing_else(tmp_path):
    legacy = tmp_path / "legacy"  # written by fsjf before manifests: marker and its names only
    legacy.mkdir()
    for name in ("m.json", "b.png"):
        (legacy / name).write_text("old")
    assert check_output_directory(legacy, KIND) == {"m.json", "b.png"}
    write_output_files(legacy, {"m.json": "new"}, KIND)
    assert sorted(p.name for p in legacy.iterdir()) == [MANIFEST, "m.json"]
    (legacy / MANIFEST).unlink()
    (legacy / "notes.txt").write_text("mine")
    with pytest.raises(InvalidArgumentError, match="no .fsjf-manifest.json, and holds notes.txt"):
        check_output_directory(legacy, KIND)


def test_a_user_file_with_an_fsjf_name_is_never_replaced(tmp_path):
    out = tmp_path / "o"
    write_output_files(out, {"m.json": "{}"}, KIND)
    (out / "a.md").write_text("the user's own a.md")  # not in the manifest, but a name fsjf writes
    with pytest.raises(InvalidArgumentError, match="a.md, which fsjf writes but did not write there"):
        write_output_files(out, {"m.json": "{}", "a.md": "fsjf"}, KIND)
    assert (out / "a.md").read_text() == "the user's own a.md"


@pytest.mark.parametrize(
    ("manifest", "needle"),
    [
        ("{not json", "unreadable"),
        ('{"format": "something else", "kind": "demo", "files": []}', "not an fsjf manifest"),
        ('{"format": "fsjf output manifest 1", "kind": "demo", "files": [{"name": "../x"}]}', "outside"),
        ('{"format": "fsjf output manifest 1", "kind": "atlas", "files": []}', "fsjf atlas output"),
    ],
)
def test_damaged_or_foreign_manifests_are_refused(tmp_path, manifest, needle):
    out = tmp_path / "o"
    out.mkdir()
    (tmp_path / "x").write_text("outside the directory")
    (out / MANIFEST).write_text(manifest)
    with pytest.raises(InvalidArgumentError, match=needle):
        write_output_files(out, {"m.json": "{}"}, KIND)
    assert (tmp_path / "x").read_text() == "outside the directory"


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, RuntimeError])
def test_a_failure_while_writing_leaves_the_directory_byte_for_byte(tmp_path, interrupt):
    out = tmp_path / "o"
    write_output_files(out, {"a.md": "1", "m.json": "{}"}, KIND)
    (out / "notebook.ipynb").write_text("mine")
    before = _snapshot(out)
    with pytest.raises(interrupt), output_directory(out, KIND) as staging:
        (staging / "a.md").write_text("2")
        (staging / "b.png").write_bytes(b"new")
        raise interrupt
    assert _snapshot(out) == before
    with pytest.raises(interrupt), output_directory(tmp_path / "fresh", KIND) as staging:
        (staging / "m.json").write_text("{}")
        raise interrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]  # the new directory is gone again


def test_ctrl_c_during_the_renames_waits_until_they_end(tmp_path, monkeypatch):
    """SIGINT as the first file is renamed in: the new output is completed, then the
    interrupt is delivered (KeyboardInterrupt), so the directory holds one whole output."""
    out = tmp_path / "o"
    write_output_files(out, {"a.md": "old", "b.png": b"old", "m.json": "old"}, KIND)
    real_replace = os.replace

    def replace_then_interrupt(src, dst):
        if str(dst) == str(out / "a.md"):  # the rename into the output directory
            signal.raise_signal(signal.SIGINT)
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_output_files(out, {"a.md": "new", "m.json": "new"}, KIND)
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "a.md", "m.json"]
    assert (out / "a.md").read_text() == "new" and (out / "m.json").read_text() == "new"
    assert json.loads((out / MANIFEST).read_text())["complete"] is True


def test_an_error_during_the_renames_leaves_every_fsjf_file_listed(tmp_path, monkeypatch):
    out = tmp_path / "o"
    write_output_files(out, {"m.json": "old"}, KIND)
    real_replace = os.replace

    def fail_on_second(src, dst):
        if str(dst) == str(out / "m.json"):  # a.md is renamed in, then this fails
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", fail_on_second)
    with pytest.raises(OSError, match="No space"):
        write_output_files(out, {"a.md": "new", "m.json": "new"}, KIND)
    monkeypatch.setattr(os, "replace", real_replace)
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] is False and {e["name"] for e in manifest["files"]} == {"a.md", "m.json"}
    write_output_files(out, {"m.json": "again"}, KIND)  # the next run takes a.md back as fsjf's
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "m.json"]
