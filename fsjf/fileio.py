"""Atomic writes: a file (or an output directory) is either its old self or completely new,
never half-written."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fsjf.errors import InvalidArgumentError


def check_output_dir(path: str | Path) -> Path:
    """``path`` as a Path for a new or replaced *file* whose parent directory exists
    (else :class:`InvalidArgumentError`)."""
    if str(path) == "":
        raise InvalidArgumentError("output path", "", "a file path")
    path = Path(path)
    if path.is_dir():
        raise InvalidArgumentError("output path", str(path), "a file path (this is a directory)")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidArgumentError("output path", str(path), "a path in an existing directory")
    return path


@contextmanager
def atomic_output_dir(path: str | Path, marker: str = "summary.json") -> Iterator[Path]:
    """Fill a temporary sibling directory, then swap it in for ``path`` in one rename.

    Yields the temporary directory.  On success it replaces ``path`` (an earlier output
    directory is removed only after the new one is in place); on any exception, including
    Ctrl-C, ``path`` is left as it was and the temporary directory is removed.  ``path``'s
    parent must exist.  An existing, non-empty ``path`` must be an earlier output directory
    (it holds ``marker``): fsjf never replaces a directory it did not write.
    """
    if str(path) == "":
        raise InvalidArgumentError("output directory", "", "a directory path")
    path = Path(path)
    here = Path.cwd().resolve()
    if path.resolve() == here or path.resolve() in here.parents:
        raise InvalidArgumentError(
            "output directory", str(path), "a directory other than the working directory"
        )
    if path.exists() and not path.is_dir():
        raise InvalidArgumentError("output directory", str(path), "a directory (this path is a file)")
    if path.is_dir() and any(path.iterdir()) and not (path / marker).is_file():
        raise InvalidArgumentError(
            "output directory", str(path), f"a new directory or an earlier fsjf output (one with {marker})"
        )
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidArgumentError("output directory", str(path), "a directory whose parent exists")
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        yield tmp
        old = None
        if path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".old", dir=parent))
            os.rmdir(old)
            os.replace(path, old)
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _default_mode() -> int:
    """0666 less the process umask: the mode ``open()`` would give a new file."""
    return 0o666 & ~_umask()


def atomic_write_bytes(path: str | Path, payload: bytes) -> Path:
    """Write ``payload`` to ``path`` through a temporary file in the same directory and rename.

    An interrupted write leaves ``path`` as it was; the temporary file is removed.
    """
    path = check_output_dir(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _default_mode())  # mkstemp makes 0600; give the file the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_output_files(out_dir: str | Path, files: dict[str, str | bytes], marker: str) -> list[Path]:
    """Write ``files`` (name -> text or bytes, in that order) into ``out_dir`` as one
    :func:`atomic_output_dir` (``marker``: the file that marks an earlier output of this
    kind); their final paths."""
    out = Path(out_dir)
    with atomic_output_dir(out, marker=marker) as tmp:
        for name, payload in files.items():
            atomic_write_bytes(tmp / name, payload.encode("utf-8") if isinstance(payload, str) else payload)
    return [out / name for name in files]
