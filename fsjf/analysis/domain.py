"""The sampled state space of eq 79 and its seeded samplers.

The domain (:class:`SamplingDomain`) is a box: joint ranges, base position bounds (default +-1 m per axis) and base attitude bounds (roll, pitch, yaw,
default +-20 deg), as in Section 5.2.1.  For a robot (:meth:`SamplingDomain.for_robot`) each
joint's default range is its own position range (:attr:`fsjf.robot.model.Robot.limits`), and
[-180, 180] deg (Section 5.2.1) where that is unbounded; a requested range is clipped to the
limits unless they are ignored.  The indices do not depend on the base pose, but it
is sampled anyway, so that the reported states are states of the whole system.

Samplers (both seeded): ``"random"`` (uniform, PCG64) and ``"sobol"`` (scrambled Sobol',
:class:`scipy.stats.qmc.Sobol`, LMS + digital shift; use a power of 2 samples for its
balance properties).  The point with index i of replicate r is a function of
(sampler, seed, r, i) only: every chunk regenerates its own points (``PCG64.advance``,
``Sobol.fast_forward``), so the samples do not depend on how a stream is cut into chunks.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot

SAMPLERS = ("random", "sobol")
#: Section 5.2.1's domain: joint range [deg], base position bound [m], attitude bound [deg].
DEFAULT_JOINT_RANGE_DEG = (-180.0, 180.0)
DEFAULT_BASE_POSITION_BOUND_M = (-1.0, 1.0)
DEFAULT_BASE_ATTITUDE_BOUND_DEG = (-20.0, 20.0)


def check_int(name: str, value, minimum: int) -> int:
    """``value`` as an ``int`` >= ``minimum`` (a bool or a float is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InvalidArgumentError(name, value, f"an integer >= {minimum}")
    return int(value)


def _bounds(name: str, value, rows: int) -> tuple[tuple[float, float], ...]:
    """``rows`` (min, max) pairs from one pair (repeated) or ``rows`` pairs; min <= max."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (2,):
        arr = np.tile(arr, (rows, 1))
    if arr.shape != (rows, 2):
        raise InvalidArgumentError(name, value, f"a (min, max) pair or {rows} of them")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(name, value, "finite bounds")
    bad = np.flatnonzero(arr[:, 0] > arr[:, 1])
    if bad.size:
        raise InvalidArgumentError(
            name, value, f"min <= max in every (min, max) pair (row {int(bad[0]) + 1} has min > max)"
        )
    return tuple((float(lo), float(hi)) for lo, hi in arr)


@dataclass(frozen=True)
class SamplingDomain:
    """The box of states sampled (Section 5.2.1).  Build it with :meth:`create`.

    Attributes:
        joint_ranges_rad: (min, max) [rad] for every arm joint 1..n (locked joints' ranges
            are ignored: they stay at their locked angle).
        base_position_bounds_m: (min, max) [m] of r_0 along x, y, z (inertial frame).
        base_attitude_bounds_rad: (min, max) [rad] of roll, pitch, yaw (``pin.rpy``).
        joint_range_sources: for each joint, where its range came from (``limits``,
            ``default``, ``requested``, ``requested, clipped to limits``, ``locked``), or
            empty when not known.
    """

    joint_ranges_rad: tuple[tuple[float, float], ...]
    base_position_bounds_m: tuple[tuple[float, float], ...]
    base_attitude_bounds_rad: tuple[tuple[float, float], ...]
    joint_range_sources: tuple[str, ...] = ()

    @classmethod
    def create(
        cls,
        n_joints: int,
        joint_range_rad=None,
        base_position_bounds_m=None,
        base_attitude_bounds_rad=None,
    ) -> SamplingDomain:
        """Validated domain.  Each bound is one (min, max) pair for all rows or one per row
        (n joints; 3 axes); defaults are Section 5.2.1's.  min > max raises
        :class:`InvalidArgumentError`."""
        n_joints = check_int("n_joints", n_joints, 1)
        if joint_range_rad is None:
            joint_range_rad = np.radians(DEFAULT_JOINT_RANGE_DEG)
        if base_position_bounds_m is None:
            base_position_bounds_m = DEFAULT_BASE_POSITION_BOUND_M
        if base_attitude_bounds_rad is None:
            base_attitude_bounds_rad = np.radians(DEFAULT_BASE_ATTITUDE_BOUND_DEG)
        return cls(
            _bounds("joint_range_rad", joint_range_rad, n_joints),
            _bounds("base_position_bounds_m", base_position_bounds_m, 3),
            _bounds("base_attitude_bounds_rad", base_attitude_bounds_rad, 3),
        )

    @classmethod
    def for_robot(
        cls,
        robot: Robot,
        joint_range_rad=None,
        *,
        ignore_limits: bool = False,
        base_position_bounds_m=None,
        base_attitude_bounds_rad=None,
    ) -> SamplingDomain:
        """The domain for ``robot``: each joint's range is

        - without ``joint_range_rad``: its position limits (``robot.limits``), with
          [-180, 180] deg (Section 5.2.1) for an unbounded side (continuous joints), or that
          default for every joint with ``ignore_limits``;
        - with ``joint_range_rad`` (one (min, max) pair [rad] or one per joint 1..n): that
          range clipped to the limits, or as given with ``ignore_limits``.

        Locked joints keep their lock angle (their range is not used).

        Raises:
            InvalidArgumentError: bad bounds, or a requested range outside a joint's limits
                (naming the joint).
        """
        n = robot.n_joints
        requested = None if joint_range_rad is None else _bounds("joint_range_rad", joint_range_rad, n)
        default = tuple(float(x) for x in np.radians(DEFAULT_JOINT_RANGE_DEG))
        ranges, sources = [], []
        for k in range(1, n + 1):
            wanted = default if requested is None else requested[k - 1]
            if k in robot.locked:
                ranges.append(wanted)
                sources.append("locked")
                continue
            if ignore_limits:
                ranges.append(wanted)
                sources.append("default" if requested is None else "requested")
                continue
            lower, upper = robot.limits.position_range_rad(k)
            if requested is None:
                lo = lower if np.isfinite(lower) else default[0]
                hi = upper if np.isfinite(upper) else default[1]
                source = "limits" if np.isfinite(lower) and np.isfinite(upper) else "default"
            else:
                lo, hi = max(wanted[0], lower), min(wanted[1], upper)
                source = "requested" if (lo, hi) == wanted else "requested, clipped to limits"
                if lo > hi:
                    raise InvalidArgumentError(
                        f"joint {k} range [deg]",
                        np.degrees(wanted).tolist(),
                        f"a range that meets joint {k}'s limits {np.degrees([lower, upper]).tolist()} deg "
                        "(or ignore the limits)",
                    )
            ranges.append((float(lo), float(hi)))
            sources.append(source)
        plain = cls.create(n, ranges, base_position_bounds_m, base_attitude_bounds_rad)
        return cls(
            plain.joint_ranges_rad,
            plain.base_position_bounds_m,
            plain.base_attitude_bounds_rad,
            tuple(sources),
        )

    @property
    def n_joints(self) -> int:
        return len(self.joint_ranges_rad)

    def dimension(self, joint_numbers: Sequence[int]) -> int:
        """Dimension of the unit cube sampled for a model with ``joint_numbers``."""
        return len(joint_numbers) + 6

    def configurations(self, unit: np.ndarray, joint_numbers: Sequence[int]) -> np.ndarray:
        """(N, 7 + n_model) Pinocchio ``q`` from points ``unit`` (N, n_model + 6) of [0, 1)^d.

        Columns of ``unit``: the model's joints (in ``joint_numbers`` order), then x, y, z,
        then roll, pitch, yaw: joints first, so that the best Sobol' coordinates go to the
        variables the indices depend on.
        """
        unit = np.asarray(unit, dtype=float)
        nj = len(joint_numbers)
        if unit.ndim != 2 or unit.shape[1] != nj + 6:
            raise InvalidArgumentError("unit", f"<array of shape {unit.shape}>", f"shape (N, {nj + 6})")
        joint = np.array([self.joint_ranges_rad[k - 1] for k in joint_numbers]).reshape(nj, 2)
        box = np.vstack([joint, self.base_position_bounds_m, self.base_attitude_bounds_rad])
        x = box[:, 0] + unit * (box[:, 1] - box[:, 0])
        out = np.empty((unit.shape[0], 7 + nj))
        out[:, :3] = x[:, nj : nj + 3]
        out[:, 3:7] = quaternion_from_rpy(x[:, nj + 3 :])
        out[:, 7:] = x[:, :nj]
        return out

    def to_dict(self) -> dict:
        """JSON-ready, in the units people read: joint ranges and attitude bounds [deg],
        position bounds [m]; ``joints`` lists the joint ranges joint by joint (1..n) with
        where each came from."""
        joints = [
            {
                "joint": k,
                "min_deg": float(np.degrees(lo)),
                "max_deg": float(np.degrees(hi)),
                **({"source": self.joint_range_sources[k - 1]} if self.joint_range_sources else {}),
            }
            for k, (lo, hi) in enumerate(self.joint_ranges_rad, start=1)
        ]
        return {
            "joints": joints,
            "joint_ranges_deg": np.degrees(self.joint_ranges_rad).tolist(),
            "base_position_bounds_m": [list(b) for b in self.base_position_bounds_m],
            "base_attitude_bounds_deg": np.degrees(self.base_attitude_bounds_rad).tolist(),
        }


def quaternion_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions (x, y, z, w) of ``R = Rz(yaw) Ry(pitch) Rx(roll)``; rpy (N, 3) [rad]."""
    half = 0.5 * np.asarray(rpy, dtype=float)
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def _seed_sequence(seed: int, replicate: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(replicate,))


def unit_samples(sampler: str, dimension: int, seed: int, start: int, count: int, replicate: int = 0):
    """(count, dimension) points ``start .. start + count - 1`` of stream ``replicate``, in [0, 1).

    Point i of a stream does not depend on how the stream is cut into calls.
    """
    check_sampler(sampler)
    if sampler == "random":
        bits = np.random.PCG64(_seed_sequence(seed, replicate))
        bits.advance(start * dimension)  # one 64-bit draw per double
        return np.random.Generator(bits).random((count, dimension))
    from scipy.stats import qmc

    engine = qmc.Sobol(dimension, scramble=True, rng=np.random.default_rng(_seed_sequence(seed, replicate)))
    if start:
        engine.fast_forward(start)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*balance properties of Sobol.*")
        return engine.random(count)


def check_sampler(sampler: str) -> str:
    """``sampler`` if it is one of :data:`SAMPLERS`, else :class:`InvalidArgumentError`."""
    if sampler not in SAMPLERS:
        raise InvalidArgumentError("sampler", sampler, " or ".join(SAMPLERS))
    return sampler


__all__ = [
    "DEFAULT_BASE_ATTITUDE_BOUND_DEG",
    "DEFAULT_BASE_POSITION_BOUND_M",
    "DEFAULT_JOINT_RANGE_DEG",
    "SAMPLERS",
    "SamplingDomain",
    "check_int",
    "check_sampler",
    "quaternion_from_rpy",
    "unit_samples",
]
