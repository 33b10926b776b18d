"""The checked-URDF cache: a read through it equals a read by yourdfpy, field for field; a hit
imports no yourdfpy; a changed file or a corrupt entry is read again; refused files are never
stored; an unwritable cache only costs time."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from fsjf.errors import RobotFileError
from fsjf.robot import urdf_cache
from fsjf.robot.catalog import resolve_robot
from fsjf.robot.urdf_reader import read_urdf

CONTINUOUS = (
    '<robot name="t">'
    '<link name="base"><inertial><origin xyz="0.1 0 0"/><mass value="10"/>'
    '<inertia ixx="1" iyy="2" izz="2.5" ixy="0.1" ixz="0" iyz="0"/></inertial></link>'
    '<link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
    '</inertial></link><joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>'
    '<axis xyz="0 0 1"/><limit effort="5" velocity="1e30"/></joint></robot>'
)


@pytest.fixture(autouse=True)
def _own_cache_home(tmp_path, monkeypatch):
    """This file counts entries: a cache home of its own, not the session's shared URDF cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "own-cache"))


def _entries() -> list:
    directory = urdf_cache.cache_path("x").parent
    return sorted(directory.glob("*.json")) if directory.exists() else []


def _same(a, b) -> None:
    assert a.path == b.path and a.xml == b.xml and a.root_link == b.root_link
    assert a.continuous_joints == b.continuous_joints and dict(a.children) == dict(b.children)
    assert dict(a.joint_limits) == dict(b.joint_limits)  # inf == inf: unbounded survives
    assert a.root_inertia.mass == b.root_inertia.mass
    assert np.array_equal(a.root_inertia.lever, b.root_inertia.lever)
    assert np.array_equal(a.root_inertia.inertia, b.root_inertia.inertia)


@pytest.mark.parametrize("which", ["ssrms", "continuous"])
def test_a_cached_read_is_the_read_it_replaces(tmp_path, which):
    path = resolve_robot("ssrms").urdf if which == "ssrms" else tmp_path / "c.urdf"
    if which == "continuous":
        path.write_text(CONTINUOUS)
    assert _entries() == []
    fresh = read_urdf(path)
    assert len(_entries()) == 1
    cached = read_urdf(path)
    _same(fresh, cached)
    if which == "continuous":
        limit = cached.joint_limits["j1"]
        assert limit.lower == -math.inf and limit.velocity == math.inf and limit.effort == 5.0
        assert "revolute" in cached.xml and cached.root_inertia.lever[0] == 0.1


def test_a_hit_imports_no_yourdfpy(tmp_path):
    code = (
        "import sys; from fsjf.robot.urdf_reader import read_urdf; from fsjf.robot.catalog import "
        "resolve_robot; read_urdf(resolve_robot('ssrms').urdf); print('yourdfpy' in sys.modules)"
    )
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    runs = [
        subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        for _ in range(2)
    ]
    assert [r.stdout.strip() for r in runs] == ["True", "False"]


def test_a_changed_file_or_a_corrupt_entry_is_read_again(tmp_path):
    path = tmp_path / "c.urdf"
    path.write_text(CONTINUOUS)
    first = read_urdf(path)
    path.write_text(CONTINUOUS.replace('effort="5"', 'effort="7"'))
    assert read_urdf(path).joint_limits["j1"].effort == 7.0  # a new key, not the old entry
    assert len(_entries()) == 2
    for entry in _entries():
        entry.write_text("{not json")
    path.write_text(CONTINUOUS)
    _same(read_urdf(path), first)  # read by yourdfpy again, and stored whole again
    key = urdf_cache.cache_key(path.read_bytes())
    assert urdf_cache.load(key) is not None
    urdf_cache.store(key, {"root_inertia": [1.0, [0.0, 0.0], [[1.0]]]})  # right key, broken entry
    _same(read_urdf(path), first)


def test_a_refused_file_is_never_stored(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(CONTINUOUS.replace('type="continuous"', 'type="revolute"'))  # no lower/upper
    for _ in range(2):
        with pytest.raises(RobotFileError, match="lower and upper"):
            read_urdf(path)
    assert _entries() == []


def test_an_unwritable_cache_only_costs_time(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    path = tmp_path / "c.urdf"
    path.write_text(CONTINUOUS)
    _same(read_urdf(path), read_urdf(path))
    assert urdf_cache.store("k", {"xml": ""}) is False
