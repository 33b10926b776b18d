"""The robot as picklable data, rebuilt where it runs.

Worker processes (or a Dask cluster's workers) never receive Pinocchio objects: they get a
:class:`RobotSpec`, everything :func:`fsjf.robot.model.load_robot` needs, and rebuild the robot
from it.  :func:`cached_robot` keeps one robot, with its one ``pin.Data`` workspace, per
(thread, spec), so a worker builds each robot once and reuses it for every task.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from fsjf.robot.model import Robot, load_robot

#: Robots kept per thread by :func:`cached_robot` (the oldest is dropped first).
CACHE_SIZE = 16


@dataclass(frozen=True)
class RobotSpec:
    """Everything :func:`fsjf.robot.model.load_robot` needs, picklable (no Pinocchio objects).

    Attributes:
        urdf: robot name or URDF path, as :func:`fsjf.robot.model.load_robot` (``None``: SSRMS).
        base_mass_kg: m_0 override [kg] or ``None``.
        base_inertia_kg_m2: I_0 override, 9 values row-major [kg m^2], or ``None``.
        locked: ((joint number, angle [rad]), ...) joints locked out of the model.
        ee_frame: end-effector frame name (``None``: the robot's default).
    """

    urdf: str | None = None
    base_mass_kg: float | None = None
    base_inertia_kg_m2: tuple[float, ...] | None = None
    locked: tuple[tuple[int, float], ...] = ()
    ee_frame: str | None = None

    @classmethod
    def create(cls, urdf=None, base_mass_kg=None, base_inertia_kg_m2=None, locked=None, ee_frame=None):
        """Normalized spec: the inertia as a 3x3 (a 3-vector is its diagonal), locked sorted."""
        inertia = None
        if base_inertia_kg_m2 is not None:
            arr = np.asarray(base_inertia_kg_m2, dtype=float)
            arr = np.diag(arr) if arr.shape == (3,) else arr
            inertia = tuple(float(x) for x in np.ravel(arr))
        return cls(
            None if urdf is None else str(urdf),
            None if base_mass_kg is None else float(base_mass_kg),
            inertia,
            tuple(sorted((int(k), float(v)) for k, v in dict(locked or {}).items())),
            ee_frame,
        )

    @property
    def inertia_matrix_kg_m2(self) -> np.ndarray | None:
        """The I_0 override as a (3, 3) matrix [kg m^2], or ``None``."""
        return None if self.base_inertia_kg_m2 is None else np.reshape(self.base_inertia_kg_m2, (3, 3))

    def with_base(self, mass_kg: float, inertia_kg_m2) -> RobotSpec:
        """The same robot with another base (eq 81 uses ``m_c`` and ``m_c E``)."""
        return RobotSpec.create(self.urdf, mass_kg, inertia_kg_m2, dict(self.locked), self.ee_frame)

    def with_locked(self, locked: dict[int, float]) -> RobotSpec:
        """The same robot and base with joints ``locked`` ({joint number: angle [rad]})
        instead of this spec's locks."""
        return RobotSpec.create(
            self.urdf, self.base_mass_kg, self.inertia_matrix_kg_m2, locked, self.ee_frame
        )

    def load(self) -> Robot:
        """A fresh :class:`~fsjf.robot.model.Robot` (validates the overrides)."""
        return load_robot(
            self.urdf,
            base_mass_kg=self.base_mass_kg,
            base_inertia_kg_m2=self.inertia_matrix_kg_m2,
            locked=dict(self.locked),
            ee_frame=self.ee_frame,
        )


_THREAD = threading.local()


def cached_robot(spec: RobotSpec) -> Robot:
    """The robot of ``spec`` for the calling thread: built once per (thread, spec), so each
    worker reuses one ``pin.Data``.  At most :data:`CACHE_SIZE` robots are kept per thread."""
    cache = getattr(_THREAD, "robots", None)
    if cache is None:
        cache = _THREAD.robots = {}
    robot = cache.get(spec)
    if robot is None:
        if len(cache) >= CACHE_SIZE:
            cache.pop(next(iter(cache)))
        robot = cache[spec] = spec.load()
    return robot


__all__ = ["CACHE_SIZE", "RobotSpec", "cached_robot"]
