"""The samples of a simulation (:class:`SimulationResult`) and its ``.npz`` result files.

State and frames (DESIGN.md): Pinocchio's free-flyer layout, ``q = [r_0 (3) inertial
frame [m], quaternion x y z w (4), joint angles [rad]]`` and ``v = [v_0, omega_0 (LOCAL
base frame) [m/s, rad/s], joint rates [rad/s]]``.

Files (:func:`save_result`, :func:`load_result`): ``.npz`` with the keys ``t, q, v,
tau, status, message`` (Pinocchio's layout) and ``metadata`` (a JSON string), and
``tau_cmd`` (the commanded torques) where the run recorded them; files written before fsjf
recorded ``tau_cmd`` still load (``tau_cmd`` is ``None``).  Loading never unpickles; a
loaded result has no dense output.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fsjf.errors import InvalidArgumentError, NoDenseOutputError, ResultFileError
from fsjf.fileio import atomic_write_bytes, file_sha256
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

RESULT_KEYS = ("t", "q", "v", "tau", "status", "message", "metadata")
#: Keys a result file may have besides :data:`RESULT_KEYS`.
OPTIONAL_RESULT_KEYS = ("tau_cmd",)


@dataclass(eq=False)
class SimulationResult:
    """Samples of a simulation, with solve_ivp's status.

    Attributes:
        t: (N,) sample times [s].
        q: (N, nq) configurations, Pinocchio layout, unit quaternions.
        v: (N, nv) velocities, Pinocchio layout (base twist in the LOCAL base frame).
        tau: (N, nv) generalized forces acting: torque mode, ``tau_A`` on the active rows
            and exactly zero elsewhere; motion mode, ``pin.rnea(q, v, a)``, whose base
            (local spatial wrench [N, N m]) and passive rows are the residual that should
            be ~0.  Joint rows [N m].
        status: solve_ivp's status (0: reached the end, -1: integration failed), or
            -2 (:data:`fsjf.sim.budget.BUDGET_STATUS`): the wall-time budget ran out.
        message: solve_ivp's message.
        metadata: JSON-ready dict: robot, base mass, partition (1-based joint numbers),
            scenario, mode, solver settings, ``nfev``; motion mode adds
            ``active_consistency``.
        wall_s: wall-clock time of the simulation [s].
        dense: ``t -> (q, v)`` normalized dense output, or ``None`` (loaded results).
        source: the file it was loaded from (``""`` for a fresh simulation).
        tau_cmd: (N, nv) the torques the controller COMMANDED [N m] (zero on the base rows),
            or ``None`` where the run did not record them (motion mode, older files).  It
            equals ``tau`` on the rows of joints that are active; on a joint that has failed
            (free: ``tau`` = 0; locked: ``tau`` = the brake torque) a controller that has not
            noticed keeps commanding it, and the two differ.  The telemetry of fault
            detection (:mod:`fsjf.diagnosis`).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    status: int
    message: str
    metadata: dict = field(default_factory=dict)
    wall_s: float = 0.0
    dense: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = field(default=None, repr=False)
    source: str = ""
    tau_cmd: np.ndarray | None = None

    @property
    def success(self) -> bool:
        """True when the integration reached the end of the span (``status >= 0``)."""
        return self.status >= 0

    @property
    def passive_indices(self) -> np.ndarray:
        """(p,) indices into v of the passive joints (from ``metadata``)."""
        return self._indices("passive")

    @property
    def active_indices(self) -> np.ndarray:
        """(a,) indices into v of the active joints (from ``metadata``)."""
        return self._indices("active")

    def _indices(self, key: str) -> np.ndarray:
        try:
            order = sorted(self.metadata["passive"] + self.metadata["active"])
            return np.array([6 + order.index(k) for k in self.metadata[key]], dtype=int)
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidArgumentError(
                "result.metadata", self.metadata, "passive/active joint lists"
            ) from exc

    def state_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q (nq,), v (nv,))`` at scalar time ``t`` [s] in the span, from the dense output.

        Unit quaternion; in motion mode the active entries are the prescribed ones.
        Raises :class:`NoDenseOutputError` when there is no dense output and
        :class:`InvalidArgumentError` when ``t`` is outside the simulated span.
        """
        t = float(as_finite_array("t", t, ()))
        if self.dense is None:
            raise NoDenseOutputError(
                "this result has no dense output (loaded from a file?): use the samples t, q, v"
            )
        lo, hi = float(self.t[0]), float(self.t[-1])
        slack = 1e-12 * max(1.0, abs(lo), abs(hi))
        if not lo - slack <= t <= hi + slack:
            raise InvalidArgumentError("t", t, f"a time in the simulated span [{lo}, {hi}] s")
        return self.dense(min(max(t, lo), hi))


# -- files --------------------------------------------------------------------------------
def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def save_result(path: str | Path, result: SimulationResult) -> Path:
    """Write a simulation result to an ``.npz`` file atomically (read it with :func:`load_result`).

    Args:
        path: the file to write (an earlier file there is replaced whole, never half-written).
        result: the :class:`SimulationResult`.

    Returns:
        The path written.  Keys: ``t (N,)`` [s], ``q (N, nq)``, ``v (N, nv)``, ``tau (N, nv)``
        (Pinocchio's layout, SI), ``status`` (int), ``message`` (str) and ``metadata`` (JSON
        string of ``result.metadata`` plus ``wall_s``), and ``tau_cmd (N, nv)`` [N m] when
        the result has it.  The dense output is not saved.

    Raises:
        InvalidArgumentError: the directory of ``path`` does not exist; OSError on a failed write.
    """
    meta = dict(result.metadata)
    meta["wall_s"] = float(result.wall_s)
    buffer = io.BytesIO()
    commanded = {} if result.tau_cmd is None else {"tau_cmd": np.asarray(result.tau_cmd, float)}
    np.savez(
        buffer,
        **commanded,
        t=np.asarray(result.t, float),
        q=np.asarray(result.q, float),
        v=np.asarray(result.v, float),
        tau=np.asarray(result.tau, float),
        status=np.array(int(result.status)),
        message=np.array(str(result.message)),
        metadata=np.array(json.dumps(meta, default=_json_default, sort_keys=True, allow_nan=False)),
    )
    return atomic_write_bytes(path, buffer.getvalue())


def load_result(path: str | Path, robot: Robot | None = None, force: bool = False) -> SimulationResult:
    """Read a result file written by :func:`save_result` (the one loader; never unpickles).

    Args:
        path: the ``.npz`` file (keys ``t (N,), q (N, nq), v (N, nv), tau (N, nv), status,
            message, metadata``, and ``tau_cmd (N, nv)`` if the run recorded it; Pinocchio's
            layout, SI units).
        robot: when given, the arrays must fit it (q (N, nq), v and tau (N, nv)), and its
            URDF must be the run's: a file whose SHA-256 differs from the metadata's
            ``urdf_sha256`` (the URDF changed since the run) is refused.
        force: accept a ``robot`` whose URDF changed since the run.

    Returns:
        A :class:`SimulationResult` without dense output; ``source`` is the file; ``tau_cmd``
        is ``None`` for a file without it.

    Raises:
        ResultFileError: missing or corrupt file, missing keys, bad shapes, NaN/inf in t or
            q, decreasing times, a zero base quaternion, a ``tau_cmd`` that is not (N, nv) or
            not finite, metadata that is not a JSON object,
            or arrays that do not fit ``robot``, or a ``robot`` whose URDF
            changed since the run (unless ``force``).

    Example::

        result = load_result("out/pd-regulate-exact/result.npz")
    """
    path = Path(path)
    arrays = _read_arrays(path)
    try:
        t = np.asarray(arrays["t"], dtype=float)
        q = np.asarray(arrays["q"], dtype=float)
        v = np.asarray(arrays["v"], dtype=float)
        tau = np.asarray(arrays["tau"], dtype=float)
        status = int(arrays["status"])
        message = str(arrays["message"][()])
        meta_text = str(arrays["metadata"][()])
        tau_cmd = None if "tau_cmd" not in arrays else np.asarray(arrays["tau_cmd"], dtype=float)
    except (TypeError, ValueError) as exc:
        raise ResultFileError(path, f"bad value ({exc})") from exc
    try:
        meta = json.loads(meta_text)
    except ValueError as exc:
        raise ResultFileError(path, f"metadata is not JSON ({exc})") from exc
    if not isinstance(meta, dict):
        raise ResultFileError(path, "metadata is not a JSON object")
    _check_samples(path, t, q, v, tau)
    if tau_cmd is not None and (tau_cmd.shape != v.shape or not np.isfinite(tau_cmd).all()):
        raise ResultFileError(
            path, f"tau_cmd has shape {tau_cmd.shape} or holds NaN/inf: expected finite {v.shape} like v"
        )
    if robot is not None and (q.shape[1] != robot.nq or v.shape[1] != robot.nv):
        raise ResultFileError(
            path,
            f"q has {q.shape[1]} and v {v.shape[1]} columns but the robot has nq = {robot.nq}, "
            f"nv = {robot.nv} (another robot or locked joints?)",
        )
    if robot is not None:
        check_urdf_unchanged(path, meta, robot.source, force, how="force=True")
    wall_s = float(meta.pop("wall_s", 0.0))
    return SimulationResult(
        t=t,
        q=q,
        v=v,
        tau=tau,
        status=status,
        message=message,
        metadata=meta,
        wall_s=wall_s,
        source=str(path),
        tau_cmd=tau_cmd,
    )


def check_urdf_unchanged(source: Any, meta: dict, urdf_path: str | Path, force: bool, how: str) -> None:
    """Raise :class:`ResultFileError` (naming ``source``) when the URDF file ``urdf_path`` is
    not the one the run recorded (metadata ``urdf_sha256``), unless ``force`` (``how``: the
    way to say so, e.g. ``"--force"``).  Nothing is checked for files written before fsjf
    recorded the digest, nor when ``urdf_path`` is not a readable file."""
    recorded = meta.get("urdf_sha256")
    if force or not isinstance(recorded, str) or not Path(urdf_path).is_file():
        return
    try:
        digest = file_sha256(urdf_path)
    except OSError:
        return
    if digest != recorded:
        raise ResultFileError(
            source,
            f"the URDF {str(urdf_path)!r} changed since the run (SHA-256 {digest[:12]}... now, "
            f"{recorded[:12]}... in the run): restore it, or pass {how} to use it as it is now",
        )


def _read_arrays(path: Path) -> dict:
    """The arrays of :data:`RESULT_KEYS` (and those of :data:`OPTIONAL_RESULT_KEYS` it has)
    from ``path`` (no pickle), or :class:`ResultFileError`."""
    if not path.is_file():
        raise ResultFileError(path, "no such file")
    try:
        with path.open("rb") as fh:
            magic = fh.read(6)
    except OSError as exc:
        raise ResultFileError(path, f"unreadable ({exc.strerror or exc})") from exc
    if magic == b"\x93NUMPY":
        raise ResultFileError(path, "a single .npy array, not an .npz archive")
    if not magic.startswith(b"PK"):
        raise ResultFileError(path, "corrupt: not an .npz (zip) archive")
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in RESULT_KEYS if k not in npz.files]
            if missing:
                raise ResultFileError(path, f"missing keys {missing} (it has {sorted(npz.files)})")
            return {k: npz[k] for k in (*RESULT_KEYS, *OPTIONAL_RESULT_KEYS) if k in npz.files}
    except ResultFileError:
        raise
    except Exception as exc:  # BadZipFile, zlib.error, ValueError (object arrays), OSError ...
        kind = "truncated or damaged archive" if isinstance(exc, zipfile.BadZipFile) else "unreadable"
        raise ResultFileError(path, f"corrupt .npz file, {kind} ({type(exc).__name__}: {exc})") from exc


def _check_samples(path: Path, t: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> None:
    check_trajectory(path, t, q)
    if v.ndim != 2 or v.shape[0] != t.size or tau.shape != v.shape:
        raise ResultFileError(
            path, f"v has shape {v.shape} and tau {tau.shape} for {t.size} samples: expected (N, nv) both"
        )


def check_trajectory(source: Any, t: np.ndarray, q: np.ndarray) -> None:
    """Raise :class:`ResultFileError` (naming ``source``) unless ``t`` (N,) [s] and ``q``
    (N, nq >= 7) are finite, ``t`` is non-decreasing and no base quaternion is zero."""
    if t.ndim != 1 or t.size == 0 or q.ndim != 2 or q.shape[0] != t.size or q.shape[1] < 7:
        raise ResultFileError(
            source, f"t has shape {t.shape} and q {q.shape}: expected (N,) and (N, nq >= 7)"
        )
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        bad = int(np.flatnonzero(~(np.isfinite(t) & np.isfinite(q).all(axis=1)))[0])
        raise ResultFileError(source, f"t or q holds NaN or inf (first at sample {bad})")
    if np.any(np.diff(t) < 0):
        raise ResultFileError(source, "t is not non-decreasing")
    if np.any(np.linalg.norm(q[:, 3:7], axis=1) < 1e-9):
        raise ResultFileError(source, "q holds a zero base quaternion (q[:, 3:7])")


__all__ = [
    "OPTIONAL_RESULT_KEYS",
    "RESULT_KEYS",
    "NoDenseOutputError",
    "SimulationResult",
    "check_trajectory",
    "check_urdf_unchanged",
    "load_result",
    "save_result",
]
