"""Atomic writes never leave a half-written file."""

from __future__ import annotations

import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import atomic_write_bytes, atomic_write_text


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
