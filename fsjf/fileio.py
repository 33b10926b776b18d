"""Atomic writes, and output directories that fsjf shares with its user.

Files: :func:`atomic_write_bytes` writes a file through a temporary file in the same directory
and one rename, so a file is either its old self or completely new, never half-written.

Output directories (``fsjf run --out``, ``fsjf robust``, ``fsjf atlas``): fsjf writes only
its own files there and keeps everything else.  Every output directory holds a manifest,
:data:`MANIFEST` (``.fsjf-manifest.json``: the fsjf version, the kind of output and each file
written with its size and SHA-256).  :func:`check_output_directory` is the one rule for which
directories fsjf may write into (the CLI calls it before any work runs, the writer again
before it writes); :func:`output_directory` writes one output.

What is guaranteed (:func:`output_directory`):

- a file fsjf did not write is never removed or replaced.  fsjf's files are those named in
  the directory's manifest; a directory holding other files is refused unless it has a
  manifest, and then only if none of those other files bears a name fsjf writes (it would
  be replaced);
- the new files are written to a staging directory inside the output directory first.  An
  exception or Ctrl-C while they are written leaves the directory as it was (the staging
  directory is removed, and so is the output directory itself if this call created it);
- then they are renamed in, one ``os.replace`` each (so each file is old or new, never
  half-written), the files of the old manifest that the new output does not have are removed,
  and the new manifest is written last.  Before the first rename a manifest naming the old and
  the new files is written, so an error in this step (a full disk, a kill) leaves every fsjf
  file listed, to be replaced by the next run.  Ctrl-C during this step is held back until
  it ends (main thread), so an interrupted run leaves either the old output or the new one;
- a re-run replaces the files of the old manifest (any content: a user's edit of
  ``summary.json`` is replaced too), never the directory.

Older fsjf wrote no manifest.  Such a directory (it holds the kind's marker file, e.g.
``summary.json``) is taken over only when every entry in it is a file name fsjf writes for
that kind (:attr:`OutputKind.names`); anything else in it, and it is refused.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from fsjf.errors import InvalidArgumentError

#: The manifest of an output directory: which files in it fsjf wrote.
MANIFEST = ".fsjf-manifest.json"
#: Format tag of :data:`MANIFEST`.
MANIFEST_FORMAT = "fsjf output manifest 1"
#: Prefix of the staging directory that :func:`output_directory` makes inside the output
#: directory (one left by a killed run is ignored by the checks; remove it by hand).
STAGING_PREFIX = ".fsjf-staging-"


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


def user_cache_dir(name: str, environ=None) -> Path:
    """``$XDG_CACHE_HOME/fsjf/NAME``, or ``~/.cache/fsjf/NAME`` when XDG_CACHE_HOME is unset,
    empty or relative (the XDG base directory rule); ``environ`` defaults to ``os.environ``."""
    base = (os.environ if environ is None else environ).get("XDG_CACHE_HOME", "")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "fsjf" / name


def file_sha256(path: str | Path) -> str:
    """SHA-256 of the file's bytes, as 64 hex digits (OSError when unreadable)."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


# -- output directories ---------------------------------------------------------------------
@dataclass(frozen=True)
class OutputKind:
    """One kind of output directory.

    Attributes:
        name: ``"run"``, ``"robust"``, ``"atlas"`` (stored in the manifest).
        marker: the file that marked an output of this kind before manifests existed
            (``summary.json``, ...): a directory holding it and no manifest is a legacy output.
        names: every file name fsjf writes, or wrote, into an output of this kind.
    """

    name: str
    marker: str
    names: frozenset[str]


def fsjf_version() -> str:
    """The installed fsjf distribution's version (``"unknown"`` when not installed)."""
    try:
        return metadata.version("fsjf")
    except metadata.PackageNotFoundError:  # pragma: no cover - not installed
        return "unknown"


def _plain_name(name: object) -> bool:
    """Whether ``name`` is a plain file name (no directory part) that fsjf may own."""
    return (
        isinstance(name, str)
        and name not in ("", ".", "..", MANIFEST)
        and "/" not in name
        and "\\" not in name
        and "\0" not in name
        and not name.startswith(STAGING_PREFIX)
    )


def read_manifest(directory: str | Path) -> dict | None:
    """The manifest of an output directory (``{"kind", "files": [{"name", "sha256", "bytes"}],
    ...}``), or ``None`` when it has none; ValueError when it is not one fsjf wrote."""
    path = Path(directory) / MANIFEST
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
        files = manifest["files"]
        names = [entry["name"] for entry in files]
        kind = manifest["kind"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"its {MANIFEST} is unreadable ({type(exc).__name__})") from exc
    if manifest.get("format") != MANIFEST_FORMAT or not isinstance(kind, str):
        raise ValueError(f"its {MANIFEST} is not an fsjf manifest")
    if not all(_plain_name(n) for n in names):
        raise ValueError(f"its {MANIFEST} names a file outside the directory")
    return manifest


def _listing(directory: Path) -> dict[str, bool]:
    """``{name: is a regular file}`` of the entries of ``directory``, leaving out the
    manifest and staging directories."""
    with os.scandir(directory) as entries:
        return {
            e.name: e.is_file(follow_symlinks=False)
            for e in entries
            if e.name != MANIFEST and not e.name.startswith(STAGING_PREFIX)
        }


def _refuse(option: str, path: Path, kind: OutputKind, why: str) -> InvalidArgumentError:
    return InvalidArgumentError(
        option,
        str(path),
        f"a new or empty directory, or an earlier fsjf {kind.name} output ({why})",
    )


def _few(names) -> str:
    names = sorted(names)
    return ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def check_output_directory(
    path: str | Path, kind: OutputKind, option: str = "output directory"
) -> frozenset[str]:
    """Check that fsjf may write an output of ``kind`` into ``path``; the names of the files
    there that fsjf owns (those a new output may replace or remove).

    Allowed: a missing directory whose parent exists, an empty directory, a directory with a
    manifest of this kind (other files in it are kept, unless one bears a name fsjf writes:
    then it is refused, since that file would be replaced), or a legacy output of this kind
    (``kind.marker`` and nothing but ``kind.names`` in it, no manifest).  Refused: ``""``, the
    working directory or one of its parents, a file, a missing parent, a directory of another
    output kind, a damaged manifest, and any directory holding files fsjf did not write.

    Raises:
        InvalidArgumentError: naming ``option`` (e.g. ``--out``) and the directory.
    """
    if str(path) == "":
        raise InvalidArgumentError(option, "", "a directory path")
    path = Path(path)
    here = Path.cwd().resolve()
    if path.resolve() == here or path.resolve() in here.parents:
        raise InvalidArgumentError(option, str(path), "a directory other than the working directory")
    if path.exists() and not path.is_dir():
        raise InvalidArgumentError(option, str(path), "a directory (this path is a file)")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidArgumentError(option, str(path), "a directory whose parent exists")
    if not path.exists():
        return frozenset()
    try:
        listing = _listing(path)
        manifest = read_manifest(path)
    except OSError as exc:
        raise _refuse(option, path, kind, f"it cannot be read: {exc.strerror or exc}") from exc
    except ValueError as exc:
        raise _refuse(option, path, kind, str(exc)) from exc
    if manifest is None:
        if not listing:
            return frozenset()
        if kind.marker not in listing:
            raise _refuse(option, path, kind, f"it holds {_few(listing)}, which fsjf did not write")
        foreign = [n for n, is_file in listing.items() if n not in kind.names or not is_file]
        if foreign:
            why = f"it has {kind.marker} but no {MANIFEST}, and holds {_few(foreign)}, which fsjf does not write"
            raise _refuse(option, path, kind, why)
        return frozenset(listing)  # a legacy output: every file in it is one fsjf writes
    if manifest["kind"] != kind.name:
        raise _refuse(option, path, kind, f"it holds an fsjf {manifest['kind']} output")
    listed = {entry["name"] for entry in manifest["files"]}
    not_files = [n for n in listed if n in listing and not listing[n]]
    if not_files:
        raise _refuse(option, path, kind, f"{_few(not_files)} in it is no longer a file")
    clashes = [n for n in listing if n in kind.names and n not in listed]
    if clashes:
        why = f"it holds {_few(clashes)}, which fsjf writes but did not write there: move it away"
        raise _refuse(option, path, kind, why)
    return frozenset(n for n in listed if n in listing)


def _manifest_text(kind: OutputKind, files: dict[str, dict], complete: bool) -> str:
    manifest = {
        "format": MANIFEST_FORMAT,
        "fsjf_version": fsjf_version(),
        "kind": kind.name,
        "complete": complete,
        "files": [{"name": name, **files[name]} for name in sorted(files)],
    }
    return json.dumps(manifest, indent=2) + "\n"


@contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold Ctrl-C back until the block ends (main thread only), then deliver it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is None:  # a handler not installed from Python: it cannot be restored
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            signal.raise_signal(signal.SIGINT)


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextmanager
def output_directory(path: str | Path, kind: OutputKind) -> Iterator[Path]:
    """Write one output of ``kind`` into the directory ``path``, keeping what fsjf did not write.

    Yields a staging directory (inside ``path``) to write the new files into, plain files
    only.  When the block ends they replace fsjf's files in ``path`` (see the module
    docstring for what is guaranteed); on an exception or Ctrl-C inside the block ``path``
    is left as it was.

    Raises:
        InvalidArgumentError: ``path`` is refused by :func:`check_output_directory` (before
            the block runs), or it changed meanwhile so that a new file would replace one
            fsjf did not write (after the block, before anything is renamed).
    """
    path = Path(path)
    check_output_directory(path, kind)
    created = not path.exists()
    if created:
        path.mkdir()
    staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=path))
    try:
        os.chmod(staging, 0o777 & ~_umask())
        yield staging
        _commit(path, kind, staging)
    except BaseException:
        if created:
            shutil.rmtree(staging, ignore_errors=True)
            with contextlib.suppress(OSError):
                path.rmdir()  # only if empty: nothing was renamed in
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _commit(path: Path, kind: OutputKind, staging: Path) -> None:
    """Rename the staged files into ``path`` (module docstring: the order and why)."""
    owned = check_output_directory(path, kind)  # again: the directory may have changed
    new: dict[str, dict] = {}
    with os.scandir(staging) as entries:
        for entry in sorted(entries, key=lambda e: e.name):
            if not entry.is_file(follow_symlinks=False) or not _plain_name(entry.name):
                raise InvalidArgumentError("output file", entry.name, "a plain file (no directories)")
            new[entry.name] = {"bytes": entry.stat().st_size, "sha256": file_sha256(entry.path)}
    listing = _listing(path)
    clashes = [n for n in new if n in listing and n not in owned]
    if clashes:
        raise _refuse(
            "output directory", path, kind, f"it now holds {_few(clashes)}, which fsjf did not write"
        )
    old = read_manifest(path)
    old_files = {e["name"]: {k: v for k, v in e.items() if k != "name"} for e in (old or {}).get("files", [])}
    both = {n: old_files.get(n, {}) for n in owned} | new
    with _sigint_held():
        atomic_write_text(path / MANIFEST, _manifest_text(kind, both, complete=False))
        for name in new:
            os.replace(staging / name, path / name)
        for name in owned - set(new):
            (path / name).unlink(missing_ok=True)
        atomic_write_text(path / MANIFEST, _manifest_text(kind, new, complete=True))
        _fsync_dir(path)


def write_output_files(out_dir: str | Path, files: dict[str, str | bytes], kind: OutputKind) -> list[Path]:
    """Write ``files`` (name -> text or bytes) into ``out_dir`` as one output of ``kind``
    (:func:`output_directory`); their final paths, in the order given."""
    out = Path(out_dir)
    with output_directory(out, kind) as staging:
        for name, payload in files.items():
            atomic_write_bytes(
                staging / name, payload.encode("utf-8") if isinstance(payload, str) else payload
            )
    return [out / name for name in files]
