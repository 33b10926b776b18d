"""Input checks shared by every module: finiteness, shapes, masses, inertias.

Each check returns the validated value (as a float or a float ndarray) or raises a
subclass of :class:`fsjf.errors.FsjfError` that names the argument and what is allowed.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from fsjf.errors import (
    InvalidArgumentError,
    InvalidInertiaError,
    InvalidMassError,
    JointNumberError,
    NonFiniteError,
    ShapeError,
)


def as_finite_array(name: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a float64 array, checked for shape (``-1`` is a wildcard) and finiteness."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, value, "an array of real numbers") from exc
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            want in (-1, got) for want, got in zip(shape, arr.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("N" if s == -1 else str(s) for s in shape)
            want += ",)" if len(shape) == 1 else ")"
            raise ShapeError(name, arr.shape, f"shape {want}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr.ravel())).tolist()
        raise NonFiniteError(name, bad)
    return arr


def check_gain(name: str, value: Any) -> float:
    """A finite controller gain >= 0, as a float (its unit is the caller's)."""
    try:
        gain = float(value)
    except (TypeError, ValueError):
        gain = float("nan")
    if not np.isfinite(gain) or gain < 0.0:
        raise InvalidArgumentError(name, value, "a finite gain >= 0")
    return gain


def check_positive(name: str, value: Any, allowed: str) -> float:
    """A finite number > 0, as a float; else InvalidArgumentError naming ``name``, the value
    and ``allowed`` (e.g. ``"a finite sample rate > 0 Hz"``)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not (np.isfinite(number) and number > 0.0):
        raise InvalidArgumentError(name, value, allowed)
    return number


#: Range of masses accepted [kg]: from a gram's millionth to ten times a space station
#: squared; outside it the dynamics overflow or underflow double precision.
MASS_RANGE_KG = (1e-9, 1e12)
#: Largest principal moment of inertia accepted [kg m^2].
MAX_INERTIA_KG_M2 = 1e15


def check_mass(name: str, value: Any) -> float:
    """A finite mass in :data:`MASS_RANGE_KG` [kg] (> 0)."""
    try:
        mass = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidMassError(name, value) from exc
    if not np.isfinite(mass) or mass <= 0.0:
        raise InvalidMassError(name, value)
    low, high = MASS_RANGE_KG
    if not low <= mass <= high:
        raise InvalidArgumentError(name, mass, f"a mass in [{low:g}, {high:g}] kg")
    return mass


def check_inertia(name: str, value: Any, *, triangle: bool = True) -> np.ndarray:
    """A 3x3 rotational inertia [kg m^2] about a centroid: symmetric positive definite.

    ``value`` may be a 3-vector (the diagonal) or a 3x3 matrix.  With ``triangle``
    the principal moments must also satisfy the triangle inequality
    (I1 + I2 >= I3 for every permutation), which every physical body does.
    """
    arr = as_finite_array(name, value)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3):
        raise ShapeError(name, arr.shape, "a 3-vector (diagonal) or a 3x3 matrix")
    scale = max(float(np.abs(arr).max()), 1e-300)
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * scale):
        raise InvalidInertiaError(name, arr.tolist(), "it is not symmetric")
    moments = np.linalg.eigvalsh(0.5 * (arr + arr.T))
    if moments[-1] > MAX_INERTIA_KG_M2:
        raise InvalidInertiaError(
            name, arr.tolist(), f"a principal moment above {MAX_INERTIA_KG_M2:g} kg m^2"
        )
    if moments[0] <= 0.0:
        raise InvalidInertiaError(
            name, arr.tolist(), f"it is not positive definite (eigenvalues {moments.tolist()})"
        )
    if triangle and moments[0] + moments[1] < moments[2] * (1.0 - 1e-9):
        raise InvalidInertiaError(
            name,
            arr.tolist(),
            f"its principal moments {moments.tolist()} break the triangle inequality",
        )
    return 0.5 * (arr + arr.T)


#: Marks a keyword argument the caller did not pass (``None`` may be a real value).
UNSET: Any = type("Unset", (), {"__repr__": lambda self: "<unset>"})()


def renamed_keyword(function: str, old: str, old_value: Any, new: str, new_value: Any) -> Any:
    """The value of keyword ``new`` when the caller may still use its old name ``old``.

    ``old_value`` is :data:`UNSET` unless the old name was passed; then a
    :class:`DeprecationWarning` says to use ``new`` (the old name goes in the next release),
    and passing both is an :class:`InvalidArgumentError`.
    """
    if old_value is UNSET:
        return new_value
    if new_value is not None:
        raise InvalidArgumentError(old, old_value, f"{new}= alone ({old}= is its old name)")
    warnings.warn(
        f"{function}({old}=...) is deprecated: use {new}=...; the old name goes in the next release",
        DeprecationWarning,
        stacklevel=3,
    )
    return old_value


def per_joint_values(
    name: str,
    value: Any,
    numbers: tuple[int, ...],
    n_joints: int,
    *,
    default: float = 0.0,
    what: str = "joint",
) -> np.ndarray:
    """``(len(numbers),)`` floats, one per joint of ``numbers`` (1-based), in that order.

    ``value`` is either an array in the order of ``numbers`` or a ``{joint number: value}``
    mapping; joints the mapping leaves out get ``default``.

    Raises:
        JointNumberError: a mapping key that is not one of ``numbers`` (``what`` says which
            joints are allowed, e.g. ``"active joint"``).
        ShapeError, NonFiniteError, InvalidArgumentError: a bad array or value.
    """
    if isinstance(value, Mapping):
        out = np.full(len(numbers), float(default))
        for key, x in value.items():
            if isinstance(key, bool) or not isinstance(key, (int, np.integer)) or int(key) not in numbers:
                raise JointNumberError(
                    f"{name} key",
                    key,
                    n_joints,
                    f"the number of a{'n' if what[0] in 'aeiou' else ''} {what}: one of {list(numbers)}",
                )
            out[numbers.index(int(key))] = float(as_finite_array(f"{name}[{int(key)}]", x, ()))
        return out
    arr = as_finite_array(name, value)
    if arr.shape != (len(numbers),):
        raise ShapeError(
            name,
            arr.shape,
            f"({len(numbers)},), one value per {what} {list(numbers)}, or a {{joint number: value}} mapping",
        )
    return arr


def joint_numbers_arg(name: str, value: Any) -> tuple[int, ...] | None:
    """A joint-set argument as a tuple of joint numbers: ``None`` stays ``None``, one int is
    a set of one, any iterable of ints is taken as it is (range checks are the caller's).

    Raises:
        InvalidArgumentError: anything else (a string, a float, a mapping ...), naming ``name``.
    """
    if value is None:
        return None
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return (int(value),)
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise InvalidArgumentError(
            name, value, "joint numbers (1-based): a whole number or a list of whole numbers, e.g. [1, 4]"
        )
    out = tuple(value)
    for number in out:
        if isinstance(number, bool) or not isinstance(number, (int, np.integer)):
            raise InvalidArgumentError(
                name, value, "joint numbers (1-based): a whole number or a list of whole numbers, e.g. [1, 4]"
            )
    return tuple(int(k) for k in out)
