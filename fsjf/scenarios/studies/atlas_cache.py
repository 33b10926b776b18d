"""A content-addressed cache of failure-atlas cells (:mod:`fsjf.scenarios.studies.atlas`).

A cell's record is stored as one JSON file, ``<key>.json`` in the cache directory, written
atomically (a temporary file and one ``os.replace``) by the worker that ran the cell, as the
cell finishes: an atlas stopped part-way (Ctrl-C, a killed run) keeps the cells it finished,
and the next run over the same cells runs only the rest.  A process pool or a Dask cluster
fills the cache when its workers share the directory's filesystem (a local cluster does).

The key (:func:`cell_key`) is the SHA-256 of the canonical JSON (sorted keys, no spaces,
exact float repr) of :func:`key_content`, which holds everything that decides the record:

- ``scenario``: the cell's :class:`~fsjf.scenarios.spec.Scenario` as data (every field,
  after the failure set and the cell's budget were applied), not just its name;
- ``failure_set``, ``planner`` (the one requested) and ``max_wall_s`` [s];
- ``robot``: the SHA-256 of its URDF file's text (the model's content, wherever the file
  lies), the robot's default ee frame, and the cell's ``ee_frame`` and ``base`` override;
- ``code``: fsjf's version, a SHA-256 over every source file of the fsjf package (its path
  and bytes: any code or shipped-scenario change gives new keys; computed once per process),
  and the versions of the numerical libraries the cells run on.

A ``failed`` cell (it raised, or its worker died) is never stored, so it runs again.  A cell
stopped by its wall-time budget is stored and reused like any other (its reason says
``budget``): the budget is part of the key, so a run with another ``--max-wall-s`` runs it
again (measured: not storing them made a second singles atlas take 96 s instead of about
10, re-running its two budget-stopped cells).  A cache
file that cannot be read, is not one of these files, or stores another key than its name is
ignored and its cell recomputed (one warning line on stderr), never trusted.  The cache
writes ``<key>.json`` files (and their temporary files) and nothing else: it never removes a
file.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import re
import sys
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from fsjf.errors import FsjfError, InvalidArgumentError
from fsjf.fileio import atomic_write_text, file_sha256, fsjf_version, user_cache_dir
from fsjf.robot.catalog import resolve_robot

#: Format tag of a cache file (a change of the file layout changes every key too).
CACHE_FORMAT = "fsjf atlas cell cache 1"
#: Distributions whose versions are part of the key (the cells' numbers come from them).
LIBRARIES = ("numpy", "scipy", "pin", "crocoddyl", "mim-solvers")
_KEY = re.compile(r"^[0-9a-f]{64}$")


def package_digest(root: str | Path) -> str:
    """SHA-256 over the files below ``root``: the relative path and the bytes of each, sorted
    by path (compiled ``__pycache__`` files left out)."""
    root = Path(root)
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        name = path.relative_to(root).as_posix().encode()
        digest.update(len(name).to_bytes(8, "big") + name)
        digest.update(bytes.fromhex(file_sha256(path)))
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """:func:`package_digest` of the fsjf package: the code that makes a record (once per process)."""
    return package_digest(Path(__file__).resolve().parents[2])


@functools.lru_cache(maxsize=1)
def code_version() -> dict:
    """``{"fsjf": version, "source_sha256": source_digest(), "libraries": {name: version}}``.

    ``fsjf`` is the installed distribution's version; ``fsjf.__version__`` is written in
    ``fsjf/__init__.py``, whose bytes the source digest covers (the package's modules may not
    import its front door: tests/test_layers.py)."""
    libraries = {}
    for name in LIBRARIES:
        try:
            libraries[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            libraries[name] = None
    return {"fsjf": fsjf_version(), "source_sha256": source_digest(), "libraries": libraries}


def robot_content(robot: str | None) -> dict:
    """``{"urdf_sha256", "default_ee_frame"}`` of a robot name or URDF path (``None``: SSRMS);
    the SHA ``None`` when the file cannot be read (such a cell fails, and is not stored)."""
    try:
        source = resolve_robot(robot)
        return {"urdf_sha256": file_sha256(source.urdf), "default_ee_frame": source.ee_frame}
    except (OSError, FsjfError):
        return {"urdf_sha256": None, "default_ee_frame": None}


def key_content(cell) -> dict:
    """What a cell's key holds (module docstring): a JSON-able mapping."""
    return {
        "format": CACHE_FORMAT,
        "scenario": dataclasses.asdict(cell.scenario),
        "failure_set": list(cell.failure_set),
        "planner": cell.planner,
        "robot": {**robot_content(cell.robot), "ee_frame": cell.ee_frame, "base": cell.base},
        "max_wall_s": cell.max_wall_s,
        "code": code_version(),
    }


def _plain(value: Any) -> Any:
    """JSON for what :func:`json.dumps` does not know: numpy arrays and numbers, paths."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise TypeError(f"{type(value).__name__} is not JSON-able")


def canonical_json(content: Any) -> str:
    """The one JSON text of ``content``: sorted keys, no spaces, floats as their exact repr."""
    return json.dumps(content, sort_keys=True, separators=(",", ":"), default=_plain)


def cell_key(cell) -> str:
    """The cell's key: SHA-256 (64 hex digits) of :func:`canonical_json` of :func:`key_content`."""
    return hashlib.sha256(canonical_json(key_content(cell)).encode()).hexdigest()


def warn(message: str) -> None:
    """One warning line on stderr."""
    print(f"fsjf atlas: warning: {message}", file=sys.stderr)


@dataclasses.dataclass(frozen=True)
class CellCache:
    """The cache directory (picklable: workers store through it).  ``warn(message)`` reports
    a cache file ignored or not written (default: one line on stderr)."""

    directory: Path
    warn: Callable[[str], None] = warn

    @classmethod
    def open(cls, directory: str | Path, option: str = "cache", **kwargs) -> CellCache:
        """The cache in ``directory``, created if missing (its parents too); InvalidArgumentError
        naming ``option`` for an empty path, a path that is not a directory, or one that cannot
        be created or written to."""
        if str(directory) == "":
            raise InvalidArgumentError(option, "", "a directory path")
        path = Path(directory).expanduser()
        if path.exists() and not path.is_dir():
            raise InvalidArgumentError(option, str(directory), "a directory (this is not one)")
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidArgumentError(
                option, str(directory), f"a directory fsjf can create ({exc})"
            ) from exc
        if not os.access(path, os.W_OK | os.X_OK):
            raise InvalidArgumentError(option, str(directory), "a directory fsjf can write to")
        return cls(path.resolve(), **kwargs)

    def path(self, key: str) -> Path:
        """The file of ``key``."""
        if not _KEY.match(key):
            raise InvalidArgumentError("cache key", key, "64 lower-case hex digits (a SHA-256)")
        return self.directory / f"{key}.json"

    def load(self, key: str) -> dict | None:
        """The record stored under ``key``, or ``None`` when there is none; one that cannot be
        trusted (unreadable, not a cache file, another key, a failed cell) warns and is ``None``."""
        path = self.path(key)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            return self._ignored(path, f"unreadable ({exc})")
        try:
            stored = json.loads(text)
        except ValueError as exc:
            return self._ignored(path, f"not JSON ({exc})")
        if not isinstance(stored, dict) or stored.get("format") != CACHE_FORMAT:
            return self._ignored(path, f"not an {CACHE_FORMAT!r} file")
        if stored.get("key") != key:
            return self._ignored(path, f"it stores the key {stored.get('key')!r}, not its name's")
        record = stored.get("record")
        if not isinstance(record, dict) or record.get("status") in (None, "failed"):
            return self._ignored(path, "it holds no finished cell's record")
        return record

    def _ignored(self, path: Path, why: str) -> None:
        self.warn(f"ignored the cache file {path}: {why}; the cell runs again")
        return None

    def store(self, key: str, record: dict) -> bool:
        """Write ``record`` under ``key`` (atomically); a failed cell is not stored.  Whether it
        was written: a write that fails warns and leaves the cell's result alone."""
        if record.get("status") == "failed":
            return False
        stored = {"format": CACHE_FORMAT, "key": key, "record": record}
        try:
            atomic_write_text(self.path(key), json.dumps(stored, indent=1, default=_plain) + "\n")
        except (OSError, ValueError, TypeError, FsjfError) as exc:
            self.warn(f"could not store the cell in {self.directory}: {exc}")
            return False
        return True


@dataclasses.dataclass(frozen=True)
class StoredCellFn:
    """``cell_fn`` over ``(key, cell)`` tasks that stores each finished record in ``cache`` as
    it finishes, in the worker that ran it (picklable, for local processes and Dask)."""

    cell_fn: Callable
    cache: CellCache

    def __call__(self, task: tuple) -> dict:
        key, cell = task
        record = self.cell_fn(cell)
        self.cache.store(key, record)
        return record


def default_cache_dir(environ=os.environ) -> Path:
    """``$XDG_CACHE_HOME/fsjf/atlas``, or ``~/.cache/fsjf/atlas`` when XDG_CACHE_HOME is unset,
    empty or relative (the XDG base directory rule; :func:`fsjf.fileio.user_cache_dir`)."""
    return user_cache_dir("atlas", environ)


__all__ = [
    "CACHE_FORMAT", "CellCache", "StoredCellFn", "canonical_json", "cell_key", "code_version",
    "default_cache_dir", "key_content", "package_digest", "source_digest",
]  # fmt: skip
