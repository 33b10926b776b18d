"""A content-addressed cache of checked URDFs, so that a fresh process skips yourdfpy.

:func:`fsjf.robot.urdf_reader.read_urdf` parses and checks a URDF through yourdfpy, whose
import pulls in trimesh and scipy.spatial: about 1 s of every ``fsjf`` command and of every
worker process, for the same few files.  What the checks produce is plain data (the XML for
Pinocchio, the root link and its inertia, the 1-DOF joints' limits, each joint's child link),
so it is stored once per file content and read back on the next run.

- **Key**: SHA-256 over the file's screened bytes, the source of the modules that read and
  check it (``urdf_reader``, ``limits``, ``validation``, as this process loaded them), the
  versions of yourdfpy, lxml, numpy and Pinocchio, and :data:`CACHE_FORMAT`.  A changed
  file, check or library is a new key, so an entry is never stale; old entries are left
  (about 10 kB each, and another checkout may use them).
- **What is stored**: only URDFs that passed every check.  A refused file is refused again,
  by the reader, every time.
- **Where**: ``$XDG_CACHE_HOME/fsjf/urdf`` (``~/.cache/fsjf/urdf``), one JSON file per key,
  written atomically.  The cache is an optimization: an unreadable, corrupt or unwritable
  entry is ignored (the file is read by yourdfpy as before), never an error.  Numbers
  round-trip exactly (JSON floats are ``repr``, ``Infinity`` for unbounded limits).
"""

from __future__ import annotations

import hashlib
import json
from importlib import metadata
from pathlib import Path

from fsjf.fileio import atomic_write_text, user_cache_dir

#: Bumped when the stored layout changes.
CACHE_FORMAT = 1
#: The modules whose source is part of the key: the reader and the checks it applies.
_CHECKING_MODULES = ("urdf_reader.py", "limits.py")
#: The libraries whose versions are part of the key: the parser, the object model, and the
#: numerics of the checks and of the stored inertia.
_LIBRARIES = ("yourdfpy", "lxml", "numpy", "pin")


def _code_digest() -> str | None:
    """SHA-256 over the checking modules' source and the versions of the libraries they read
    with; ``None`` when a source cannot be read (then nothing is cached)."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    try:
        for path in [here / name for name in _CHECKING_MODULES] + [here.parent / "validation.py"]:
            digest.update(path.read_bytes())
    except OSError:
        return None
    for package in _LIBRARIES:
        try:
            digest.update(f"{package} {metadata.version(package)};".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{package} missing;".encode())
    return digest.hexdigest()


#: The digest of the code this process loaded: taken once, when the reader is imported, so
#: a long-lived process whose files are edited keeps storing under its own code's key.
_CODE_DIGEST = _code_digest()


def cache_key(raw: bytes) -> str | None:
    """The key (64 hex digits) of a URDF's screened bytes ``raw`` (module docstring), or
    ``None`` when the code's digest is unknown (nothing is then read or stored)."""
    if _CODE_DIGEST is None:
        return None
    digest = hashlib.sha256(f"fsjf-urdf-{CACHE_FORMAT}-{_CODE_DIGEST}".encode())
    digest.update(raw)
    return digest.hexdigest()


def cache_path(key: str, directory: Path | None = None) -> Path:
    """The entry of ``key`` in ``directory`` (default ``$XDG_CACHE_HOME/fsjf/urdf``)."""
    return (user_cache_dir("urdf") if directory is None else Path(directory)) / f"{key}.json"


def store(key: str | None, entry: dict, directory: Path | None = None) -> bool:
    """Write the JSON-ready ``entry`` (the reader's checked data) under ``key``; whether it was
    written (never raises for an unwritable cache)."""
    if key is None:
        return False
    try:
        path = cache_path(key, directory)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps({"format": CACHE_FORMAT, "key": key, "entry": entry}))
    except Exception:  # noqa: BLE001 - a cache that cannot be written is only slower
        return False
    return True


def load(key: str | None, directory: Path | None = None) -> dict | None:
    """The entry stored under ``key``, or ``None`` when there is none, it cannot be read, or
    it is of another format or key."""
    if key is None:
        return None
    try:
        stored = json.loads(cache_path(key, directory).read_text(encoding="utf-8"))
    except (OSError, ValueError, RuntimeError):  # RuntimeError: no home directory to be found
        return None
    if not isinstance(stored, dict) or stored.get("format") != CACHE_FORMAT or stored.get("key") != key:
        return None
    entry = stored.get("entry")
    return entry if isinstance(entry, dict) else None


__all__ = ["CACHE_FORMAT", "cache_key", "cache_path", "load", "store"]
