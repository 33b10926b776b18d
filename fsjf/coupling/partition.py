"""Passive / active / locked joint sets and the blocks of M, c and H they induce.

Joints are numbered 1..n as in the paper.  Locked joints are removed from the model
(``load_robot(locked=...)``), so ``v = [base (6), joints in the model in number order]``
and a joint's index into v is 6 + its position among the non-locked joints.

Block layout (eq 25)::

    M = [[M_b,   M_bmP, M_bmA],
         [M_mbP, M_mPP, M_mPA],
         [M_mbA, M_mAP, M_mAA]]

with rows/columns taken at the base, passive and active indices of v.  The blocks are
index selections: whatever frame the whole matrix is in, its blocks are in too.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from fsjf.errors import JointNumberError, PartitionError, ShapeError
from fsjf.robot.model import Robot
from fsjf.validation import joint_numbers_arg

BASE_INDICES = np.arange(6)


def _as_numbers(name: str, values: Iterable[int] | int | None, n_joints: int) -> tuple[int, ...]:
    out = []
    for value in joint_numbers_arg(name, values) or ():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise JointNumberError(name, value, n_joints)
        if not 1 <= int(value) <= n_joints:
            raise JointNumberError(name, int(value), n_joints)
        out.append(int(value))
    if len(set(out)) != len(out):
        raise PartitionError(f"{name} lists a joint twice: {out}")
    return tuple(sorted(out))


@dataclass(frozen=True)
class Partition:
    """A validated split of joints 1..n into passive, active and locked sets.

    Build it with :meth:`create` or :meth:`for_robot`; a joint set may be given as one int
    (``passive=4``) or any iterable of ints.  Index properties give positions in
    Pinocchio's v (nv,) (and the rows/columns of M (nv, nv)).

    Attributes:
        n_joints: the arm's number of joints n.
        passive: sorted joint numbers (1..n) of the free-swinging joints (tau = 0).
        active: sorted joint numbers of the actuated joints.
        locked: sorted joint numbers of the joints locked out of the model.
    """

    n_joints: int
    passive: tuple[int, ...]
    active: tuple[int, ...]
    locked: tuple[int, ...] = ()

    @classmethod
    def create(
        cls,
        n_joints: int,
        passive: Iterable[int],
        active: Iterable[int] | None = None,
        locked: Iterable[int] = (),
    ) -> Partition:
        """Validate and build.  ``active=None`` means every joint that is neither passive nor locked.

        Raises:
            JointNumberError: a number outside 1..n_joints.
            PartitionError: overlapping sets, sets that do not cover every joint, or no
                active joint.
        """
        passive_t = _as_numbers("passive joint", passive, n_joints)
        locked_t = _as_numbers("locked joint", locked, n_joints)
        both = sorted(set(passive_t) & set(locked_t))
        if both:
            raise PartitionError(f"joints {both} are both passive and locked")
        if active is None:
            active_t = tuple(k for k in range(1, n_joints + 1) if k not in passive_t and k not in locked_t)
        else:
            active_t = _as_numbers("active joint", active, n_joints)
            if not active_t:
                raise PartitionError("the active set is empty: at least one joint must be active")
            for other, label in ((passive_t, "passive"), (locked_t, "locked")):
                overlap = sorted(set(active_t) & set(other))
                if overlap:
                    raise PartitionError(f"joints {overlap} are both active and {label}")
            missing = sorted(set(range(1, n_joints + 1)) - set(passive_t + active_t + locked_t))
            if missing:
                raise PartitionError(
                    f"joints {missing} are in no set: every joint 1..{n_joints} must be "
                    "passive, active or locked"
                )
        if not active_t:
            raise PartitionError(
                f"no active joint (passive {list(passive_t)}, locked {list(locked_t)}): "
                "at least one joint must be active"
            )
        return cls(n_joints, passive_t, active_t, locked_t)

    @classmethod
    def for_robot(
        cls, robot: Robot, passive: Iterable[int], active: Iterable[int] | None = None
    ) -> Partition:
        """A partition of ``robot``'s joints whose locked set is the robot's locked joints."""
        return cls.create(robot.n_joints, passive, active, tuple(robot.locked))

    # -- index arrays into v ------------------------------------------------------------
    @cached_property
    def model_joints(self) -> tuple[int, ...]:
        """Numbers of the joints in the (reduced) model, in v order."""
        return tuple(sorted(self.passive + self.active))

    @property
    def nv(self) -> int:
        return 6 + len(self.model_joints)

    def _v_indices(self, numbers: tuple[int, ...]) -> np.ndarray:
        order = self.model_joints
        return np.array([6 + order.index(k) for k in numbers], dtype=int)

    @cached_property
    def passive_indices(self) -> np.ndarray:
        """(p,) indices into v of the passive joints."""
        return self._v_indices(self.passive)

    @cached_property
    def active_indices(self) -> np.ndarray:
        """(a,) indices into v of the active joints."""
        return self._v_indices(self.active)

    @cached_property
    def base_passive_indices(self) -> np.ndarray:
        """(6 + p,) base then passive indices: the unknowns of eqs 14 and 56."""
        return np.concatenate([BASE_INDICES, self.passive_indices])

    def check_robot(self, robot: Robot) -> None:
        """Raise :class:`PartitionError` unless this partition fits ``robot``."""
        if robot.n_joints != self.n_joints:
            raise PartitionError(f"partition is for {self.n_joints} joints, robot has {robot.n_joints}")
        if tuple(sorted(robot.locked)) != self.locked:
            raise PartitionError(
                f"partition locks joints {list(self.locked)} but the robot model locks "
                f"{sorted(robot.locked)}; load the robot with the same locked joints"
            )

    # -- blocks -------------------------------------------------------------------------
    def _check_shape(self, name: str, array: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        array = np.asarray(array)
        if array.shape != shape:
            raise ShapeError(name, array.shape, f"{shape} for nv = {self.nv}")
        return array

    def split_mass(self, mass_matrix: np.ndarray) -> MassBlocks:
        """The nine blocks of eq 25 from an (nv, nv) mass matrix."""
        m = self._check_shape("mass_matrix", mass_matrix, (self.nv, self.nv))
        idx = {"b": BASE_INDICES, "P": self.passive_indices, "A": self.active_indices}
        return MassBlocks(**{f"{r}{c}": m[np.ix_(idx[r], idx[c])].copy() for r in "bPA" for c in "bPA"})

    def split_bias(self, bias: np.ndarray) -> BiasBlocks:
        """c_b, c_P, c_A of eq 30 from an (nv,) bias vector."""
        c = self._check_shape("bias", bias, (self.nv,))
        return BiasBlocks(
            b=c[BASE_INDICES].copy(),
            P=c[self.passive_indices].copy(),
            A=c[self.active_indices].copy(),
        )

    def split_columns(self, matrix: np.ndarray) -> ColumnBlocks:
        """Column blocks [X_b X_P X_A] of a (rows, nv) matrix, e.g. the momentum matrix H (eq 9)."""
        x = np.asarray(matrix)
        if x.ndim != 2 or x.shape[1] != self.nv:
            raise ShapeError("matrix", x.shape, f"(rows, {self.nv})")
        return ColumnBlocks(
            b=x[:, BASE_INDICES].copy(),
            P=x[:, self.passive_indices].copy(),
            A=x[:, self.active_indices].copy(),
        )

    def assemble_mass(self, blocks: MassBlocks) -> np.ndarray:
        """(nv, nv) M from its nine blocks (inverse of :meth:`split_mass`)."""
        idx = {"b": BASE_INDICES, "P": self.passive_indices, "A": self.active_indices}
        out = np.zeros((self.nv, self.nv))
        for r in "bPA":
            for c in "bPA":
                out[np.ix_(idx[r], idx[c])] = getattr(blocks, f"{r}{c}")
        return out

    def assemble_bias(self, blocks: BiasBlocks) -> np.ndarray:
        """(nv,) c from its blocks (inverse of :meth:`split_bias`)."""
        out = np.zeros(self.nv)
        out[BASE_INDICES] = blocks.b
        out[self.passive_indices] = blocks.P
        out[self.active_indices] = blocks.A
        return out

    def assemble_columns(self, blocks: ColumnBlocks) -> np.ndarray:
        """(rows, nv) matrix from its column blocks (inverse of :meth:`split_columns`)."""
        out = np.zeros((blocks.b.shape[0], self.nv))
        out[:, BASE_INDICES] = blocks.b
        out[:, self.passive_indices] = blocks.P
        out[:, self.active_indices] = blocks.A
        return out


@dataclass(frozen=True)
class MassBlocks:
    """The blocks of eq 25.  ``bP`` is the paper's M_bmP, ``PA`` is M_mPA, and so on."""

    bb: np.ndarray
    bP: np.ndarray
    bA: np.ndarray
    Pb: np.ndarray
    PP: np.ndarray
    PA: np.ndarray
    Ab: np.ndarray
    AP: np.ndarray
    AA: np.ndarray


@dataclass(frozen=True)
class BiasBlocks:
    """c_b (6,), c_P (p,), c_A (a,) of eq 30."""

    b: np.ndarray
    P: np.ndarray
    A: np.ndarray


@dataclass(frozen=True)
class ColumnBlocks:
    """Column blocks of a (rows, nv) matrix: ``b`` (rows, 6), ``P`` (rows, p), ``A`` (rows, a)."""

    b: np.ndarray
    P: np.ndarray
    A: np.ndarray
