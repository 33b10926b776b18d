"""The one exception hierarchy of fsjf.

Every error that fsjf raises on bad input is an :class:`FsjfError`.  Each class
keeps the offending value and, where there is a finite set of them, the allowed
choices, so that callers can react programmatically and the CLI can print a
one-line message (exit status 2) instead of a traceback.

The classes also derive from the closest built-in exception (``ValueError``,
``FileNotFoundError``, ...) so that generic ``except ValueError`` code keeps working.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def _fmt_choices(choices: Iterable[Any]) -> str:
    return ", ".join(str(c) for c in choices)


def _rebuild(cls: type, args: tuple, state: dict) -> Exception:
    """Unpickle an :class:`FsjfError` without calling its ``__init__`` (see ``__reduce__``)."""
    err = cls.__new__(cls)
    Exception.__init__(err, *args)
    err.__dict__.update(state)
    return err


class FsjfError(Exception):
    """Base class of every fsjf error.  ``str(err)`` is a one-line message.

    Every fsjf error pickles with its message and attributes (``__reduce__``), so that one
    raised in a worker or child process is raised again, whole, in the parent: the
    subclasses' ``__init__`` take other arguments than ``args`` (the message), which
    pickle's default would pass them."""

    def __reduce__(self):
        return _rebuild, (type(self), self.args, dict(self.__dict__))


class InvalidArgumentError(FsjfError, ValueError):
    """An argument has a value outside what is allowed.

    Attributes:
        name: the argument's name, as the user wrote it (e.g. ``"--base-mass"``).
        value: the bad value.
        allowed: a human description of what is allowed.
    """

    def __init__(self, name: str, value: Any, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name}={_plain(value)!r} is not allowed: expected {allowed}")


def _plain(value: Any) -> Any:
    """``value`` with numpy arrays and scalars as Python lists and numbers (inside lists and
    tuples too), so a message shows ``[400.0, 2.0]``, not ``[np.float64(400.0), ...]``."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, list | tuple):  # a subclass (a namedtuple) becomes a plain list or tuple
        return (list if isinstance(value, list) else tuple)(_plain(v) for v in value)
    return value


class ShapeError(InvalidArgumentError):
    """An array has the wrong shape."""

    def __init__(self, name: str, shape: tuple[int, ...], expected: str):
        self.shape = tuple(shape)
        InvalidArgumentError.__init__(self, name, f"<array of shape {self.shape}>", expected)


class NonFiniteError(InvalidArgumentError):
    """An array that must be finite holds NaN or inf."""

    def __init__(self, name: str, indices: list[int]):
        self.indices = list(indices)
        FsjfError.__init__(
            self,
            f"{name} holds NaN or inf at index {self.indices[:10]}: every entry must be finite",
        )
        self.name, self.value, self.allowed = name, None, "finite values"


class InvalidMassError(InvalidArgumentError):
    """A mass is not a finite positive number [kg]."""

    def __init__(self, name: str, value: Any):
        InvalidArgumentError.__init__(self, name, value, "a finite mass > 0 kg")


class InvalidInertiaError(InvalidArgumentError):
    """An inertia matrix is not symmetric positive definite (or breaks the triangle inequality)."""

    def __init__(self, name: str, value: Any, reason: str):
        self.reason = reason
        FsjfError.__init__(self, f"{name}={value!r} is not a valid inertia [kg m^2]: {reason}")
        self.name, self.value, self.allowed = name, value, "a symmetric positive definite 3x3"


class JointNumberError(InvalidArgumentError):
    """A joint number (1-based, paper numbering) is out of range."""

    def __init__(self, name: str, value: Any, n_joints: int, allowed: str | None = None):
        self.n_joints = n_joints
        InvalidArgumentError.__init__(self, name, value, allowed or f"a joint number in 1..{n_joints}")


class IncompleteBaseError(InvalidArgumentError):
    """One half of a base override (m_0 or I_0) was given without the other.

    Attributes:
        name: the half that was given (as the caller spelt it); ``value``: its value;
        missing: the half that is missing.
    """

    def __init__(self, name: str, value: Any, missing: str, example: str):
        self.missing = missing
        FsjfError.__init__(
            self,
            f"{name}={value!r} needs {missing} too (else the URDF's would be kept silently): "
            f"pass e.g. {example}",
        )
        self.name, self.value, self.allowed = name, value, f"{name} together with {missing}"


class PartitionError(FsjfError, ValueError):
    """Passive / active / locked joint sets that do not form a valid partition."""


class RobotFileError(FsjfError, OSError):
    """A robot description (URDF or parameter table) that cannot be read or parsed."""

    def __init__(self, path: Any, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"cannot use robot file {str(path)!r}: {reason}")


class FrameNotFoundError(FsjfError, KeyError):
    """A frame name that the model does not have."""

    def __init__(self, name: str, frames: Iterable[str]):
        self.frame = name
        self.frames = list(frames)
        super().__init__(f"frame {name!r} is not in the model; frames: {_fmt_choices(self.frames)}")

    def __str__(self) -> str:  # KeyError quotes its message otherwise
        return self.args[0]


class StaleArtifactError(FsjfError):
    """A generated file differs from what its generator writes now."""


class TimeSpanError(InvalidArgumentError):
    """A time span whose end is not after its start [s]."""

    def __init__(self, name: str, t0: float, t1: float):
        self.t0, self.t1 = t0, t1
        InvalidArgumentError.__init__(self, name, (t0, t1), f"t1 > t0 (got t0={t0}, t1={t1})")


class ResultFileError(FsjfError, OSError):
    """A result file (``.npz``) that is missing, corrupt, or does not fit the robot."""

    def __init__(self, path: Any, reason: str):
        self.path = path
        self.reason = reason
        super().__init__(f"cannot use result file {str(path)!r}: {reason}")


class ScenarioError(FsjfError, ValueError):
    """A malformed scenario file; the message names the key."""

    @classmethod
    def for_key(cls, source: str, key: str, reason: str) -> ScenarioError:
        """``scenario SOURCE: key 'KEY': REASON``, with ``key`` and ``reason`` as attributes."""
        err = cls(f"scenario {source}: key {key!r}: {reason}")
        err.key, err.reason = key, reason
        return err


class UnknownScenarioError(FsjfError, KeyError):
    """A scenario name that fsjf does not know."""

    def __init__(self, name: str, known: Iterable[str]):
        self.scenario = name
        self.known = sorted(known)
        super().__init__(f"unknown scenario {name!r}; known scenarios: {_fmt_choices(self.known)}")

    def __str__(self) -> str:
        return self.args[0]


class NoExactFirstOrderRelation(FsjfError):
    """The exact first-order relation does not exist at this state.

    A passive joint does not conserve its generalized momentum, so first-order matrices in
    the exact form are undefined.
    """


class NoDenseOutputError(FsjfError):
    """A result without dense output (e.g. loaded from a file) was asked for a state between samples."""


class ViewerError(FsjfError, RuntimeError):
    """A view could not be set up.

    The robot's visuals are unreadable, or the meshcat server did not start or stopped
    answering.
    """
