"""Checked inputs of a simulation and the metadata its result records.

The simulators (:mod:`fsjf.sim.simulate`) check every argument before they integrate, with
messages that name the bad argument and its shape: the time span ``(t0, t1)`` [s], the
solve_ivp options, the output times, the initial state ``q0 (nq,)``, ``v0 (nv,)`` in
Pinocchio's free-flyer layout (base twist in the LOCAL base frame; the quaternion is
normalized here) and, while integrating, every value a callback returns
(:func:`check_vector`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, NonFiniteError, ShapeError, TimeSpanError
from fsjf.robot.free_flyer import normalize_configuration
from fsjf.robot.model import Robot
from fsjf.robot.resolve import as_robot
from fsjf.robot.summary import robot_identity
from fsjf.validation import as_finite_array, joint_numbers_arg, per_joint_values

METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
MODES = ("torque", "motion")


def check_vector(name: str, value: Any, size: int) -> np.ndarray:
    """Fast check of a callback's output: a finite (size,) float array."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, value, f"an array of {size} real numbers") from exc
    if arr.shape != (size,):
        if arr.size == size and arr.ndim <= 1:
            arr = arr.reshape(size)
        else:
            raise ShapeError(name, arr.shape, f"({size},)")
    if not np.isfinite(arr).all():
        raise NonFiniteError(name, np.flatnonzero(~np.isfinite(arr)).tolist())
    return arr


def check_span(t_span: Any) -> tuple[float, float]:
    """``(t0, t1)`` [s] from a finite (2,) ``t_span`` with ``t1 > t0``."""
    span = as_finite_array("t_span", t_span, (2,))
    t0, t1 = float(span[0]), float(span[1])
    if not t1 > t0:
        raise TimeSpanError("t_span", t0, t1)
    return t0, t1


def check_options(rtol: Any, atol: Any, method: str, max_step: Any) -> dict:
    """``{"rtol", "atol", "max_step"}`` as floats: tolerances > 0, ``max_step`` > 0 [s] (``inf`` allowed)."""
    if method not in METHODS:
        raise InvalidArgumentError("method", method, " or ".join(repr(m) for m in METHODS))
    out = {}
    for name, value in (("rtol", rtol), ("atol", atol)):
        x = float(as_finite_array(name, value, ()))
        if not x > 0.0:
            raise InvalidArgumentError(name, value, "a finite tolerance > 0")
        out[name] = x
    step = float(np.asarray(max_step, dtype=float))
    if np.isnan(step) or not step > 0.0:
        raise InvalidArgumentError("max_step", max_step, "a step > 0 [s] (inf for no limit)")
    out["max_step"] = step
    return out


def check_t_eval(t_eval: Any, t0: float, t1: float) -> np.ndarray | None:
    """(N,) increasing output times inside ``[t0, t1]`` [s], or ``None``."""
    if t_eval is None:
        return None
    te = as_finite_array("t_eval", t_eval, (-1,))
    if te.size == 0 or te[0] < t0 or te[-1] > t1 or np.any(np.diff(te) <= 0.0):
        raise InvalidArgumentError(
            "t_eval", f"<array of {te.size} times>", f"increasing times inside t_span [{t0}, {t1}] s"
        )
    return te


def as_partition(robot: Robot, partition: Any) -> Partition:
    """``partition`` as a :class:`Partition` of ``robot``: a Partition as it is, or the passive
    joint numbers (an int or an iterable of ints; every other healthy joint is active)."""
    if isinstance(partition, Partition):
        return partition
    return Partition.for_robot(robot, joint_numbers_arg("partition", partition))


def active_torques(robot: Robot, partition: Partition, name: str, value: Any) -> np.ndarray:
    """(a,) active torques [N m] in the partition's active order from a callback's output:
    an array in that order, or a ``{joint number: torque [N m]}`` mapping (active joints it
    leaves out get 0).  A mapping naming a passive, locked or unknown joint is refused."""
    if isinstance(value, Mapping):
        return per_joint_values(name, value, partition.active, robot.n_joints, what="active joint")
    return check_vector(name, value, len(partition.active))


def check_initial(robot: Robot, partition: Partition, q0: Any, v0: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(q0 (nq,) with a unit quaternion, v0 (nv,))`` copies, after checking that ``partition`` fits ``robot``."""
    partition.check_robot(robot)
    if partition.nv != robot.nv:
        raise ShapeError("partition", (partition.nv,), f"nv = {robot.nv} of the robot model")
    q0 = normalize_configuration(as_finite_array("q0", q0, (robot.nq,)))
    v0 = as_finite_array("v0", v0, (robot.nv,)).copy()
    return q0, v0


def metadata(robot: Robot, partition: Partition, mode: str, scenario: str | None, options: dict) -> dict:
    """JSON-ready metadata of a run: robot, base, partition (1-based joints), scenario, mode, solver options.

    The robot is recorded so that the result plays anywhere (:func:`urdf_record`): ``robot``
    (the absolute path of its URDF), ``urdf_sha256`` and ``urdf_text``, with ``robot_name``
    and ``ee_frame``.  The base is recorded twice: ``base_mass_kg`` [kg] and
    ``base_inertia_kg_m2`` (3x3 [kg m^2]) of the whole base body, and ``base_override`` (the
    ``load_robot`` override, or ``None``).
    """
    return {
        **urdf_record(robot),
        "base_mass_kg": float(robot.base_mass_kg),
        "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2, float).tolist(),
        "base_override": _base_override(robot),
        "passive": list(partition.passive),
        "active": list(partition.active),
        "locked": list(partition.locked),
        "locked_angles_rad": {str(k): float(a) for k, a in robot.locked.items()},
        "robot_name": robot.name,
        "ee_frame": robot.ee_frame,
        "scenario": scenario,
        "mode": mode,
        **options,
        "max_step": None if np.isinf(options["max_step"]) else options["max_step"],  # strict JSON
    }


def urdf_record(robot: Robot) -> dict:
    """``{"robot": absolute URDF path, "urdf_sha256": its digest, "urdf_text": its text}``.

    The digest is the one :func:`fsjf.robot.summary.robot_identity` gives (SHA-256 of the
    file's bytes, as the global report carries it); the text is the URDF itself (a few kB,
    meshes are not stored), so that :func:`fsjf.viz.robot_for_result` rebuilds the robot
    where the file is gone and refuses a file that changed since the run.  ``urdf_sha256``
    and ``urdf_text`` are ``None`` when ``robot.source`` is not a readable UTF-8 file.
    """
    path = Path(robot.source)
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return {"robot": robot.source, "urdf_sha256": None, "urdf_text": None}
    return {
        "robot": str(path.absolute()),
        "urdf_sha256": robot_identity(robot)["urdf_sha256"],
        "urdf_text": text,
    }


def _base_override(robot: Robot) -> dict | None:
    """The base override ``robot`` was loaded with (``None``: the URDF's base).  It differs
    from ``base_mass_kg`` / ``base_inertia_kg_m2`` (the whole base body) when links are
    welded to the root link, so it is what rebuilds the same robot."""
    mass, inertia = robot.recipe.get("base_mass_kg"), robot.recipe.get("base_inertia_kg_m2")
    if mass is None:
        return None
    return {"base_mass_kg": float(mass), "base_inertia_kg_m2": np.asarray(inertia, float).tolist()}


def check_callable(name: str, value: Any, expected: str) -> None:
    """Raise :class:`InvalidArgumentError` naming ``name`` unless ``value`` is callable."""
    if not callable(value):
        raise InvalidArgumentError(name, value, expected)


@dataclass(frozen=True)
class SimulationSetup:
    """The checked arguments of one simulation (see :meth:`check`).

    Attributes:
        robot, partition: the arm and its passive / active / locked joints (they fit).
        q0: (nq,) initial configuration, unit quaternion.
        v0: (nv,) initial velocity, base twist in the LOCAL base frame.
        t0, t1: the time span [s], ``t1 > t0``.
        t_eval: (N,) increasing output times inside the span, or ``None``.
        method: the solve_ivp method.
        options: ``{"rtol", "atol", "max_step"}`` (max_step [s], ``inf`` for no limit).
        scenario: a name stored in the metadata, or ``None``.
        start: ``time.perf_counter()`` when the checks began [s] (for ``wall_s``).
    """

    robot: Robot
    partition: Partition
    q0: np.ndarray
    v0: np.ndarray
    t0: float
    t1: float
    t_eval: np.ndarray | None
    method: str
    options: dict
    scenario: str | None
    start: float

    @classmethod
    def check(
        cls,
        robot: Robot,
        partition: Partition,
        q0: Any,
        v0: Any,
        t_span: Any,
        rtol: Any,
        atol: Any,
        method: str,
        t_eval: Any,
        max_step: Any,
        scenario: str | None,
    ) -> SimulationSetup:
        """Check the arguments of :func:`fsjf.sim.simulate.simulate_torque` (same names, same order).

        The checks run in this order: span, solver options, t_eval, initial state.

        Raises:
            TimeSpanError, NonFiniteError, ShapeError, InvalidArgumentError, PartitionError.
        """
        start = time.perf_counter()
        robot = as_robot(robot)
        partition = as_partition(robot, partition)
        t0, t1 = check_span(t_span)
        options = check_options(rtol, atol, method, max_step)
        t_eval = check_t_eval(t_eval, t0, t1)
        q0, v0 = check_initial(robot, partition, q0, v0)
        return cls(robot, partition, q0, v0, t0, t1, t_eval, method, options, scenario, start)

    def metadata(self, mode: str) -> dict:
        """The JSON-ready metadata of a run in ``mode`` (see :func:`metadata`)."""
        return metadata(
            self.robot, self.partition, mode, self.scenario, {**self.options, "method": self.method}
        )


__all__ = [
    "METHODS",
    "MODES",
    "SimulationSetup",
    "active_torques",
    "as_partition",
    "check_callable",
    "check_initial",
    "check_options",
    "check_span",
    "check_t_eval",
    "check_vector",
    "metadata",
    "urdf_record",
]


def quiet_solve_ivp(rhs, t_span, y0, **options):
    """``scipy.integrate.solve_ivp(rhs, t_span, y0, **options)`` with numpy's overflow and
    invalid-value warnings off.  A right-hand side near the float limit (a diverging
    controller) overflows inside solve_ivp's own step-size norms; the run then ends with
    solve_ivp's failed status, which the simulators report as a failed result, instead of a
    RuntimeWarning (seen in CI, where the suite turns it into an error)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return solve_ivp(rhs, t_span, y0, **options)
