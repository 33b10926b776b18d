"""What the rows and columns of every coupling matrix stand for, by joint number or axis name.

The arrays stay plain numpy; the results that hold them (:class:`FirstOrderCoupling`,
:class:`SecondOrderCoupling`, :class:`LocalIndices`) carry their partition and answer
``result.rows("M_PA")`` and ``result.cols("M_PA")``:

- passive and active rows/columns: joint numbers (1..n, the paper's numbering), in the
  partition's sorted order, e.g. ``M_PA.rows == (4,)`` and ``cols == (1, 2, 3, 5, 6, 7)``
  with joint 4 passive;
- base rows: :data:`BASE_ROWS`, the paper's thetadot_b (or thetaddot_b) = [v_0; omega_0],
  INERTIAL frame;
- end-effector rows: :data:`EE_ROWS`, [v_e; omega_e] (or their rates) in inertial axes.
"""

from __future__ import annotations

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError

#: Base rows [v_0 (m/s); omega_0 (rad/s)], inertial frame (or their rates).
BASE_ROWS = ("v0_x", "v0_y", "v0_z", "omega0_x", "omega0_y", "omega0_z")
#: End-effector rows [v_e (m/s); omega_e (rad/s)], inertial axes (or their rates).
EE_ROWS = ("ve_x", "ve_y", "ve_z", "omegae_x", "omegae_y", "omegae_z")

#: ``{matrix or vector name: (row groups, column group or None)}`` for every coupling quantity.
AXES = {
    # first order (eqs 14-16, 31)
    "J_bPA": (("base", "passive"), "active"),
    "J_eA": (("ee",), "active"),
    "J_bA": (("base",), "active"),
    "J_PA": (("passive",), "active"),
    "J_t": (("base", "passive", "ee"), "active"),
    # second order (eqs 49-63, 75-77)
    "M_PA": (("passive",), "active"),
    "C_PA": (("passive",), None),
    "M_bA": (("base",), "active"),
    "C_bA": (("base",), None),
    "M_tauA": (("active",), "active"),
    "C_tauA": (("active",), None),
    "M_ptau": (("passive",), "active"),
    "C_ptau": (("passive",), None),
    "M_btau": (("base",), "active"),
    "C_btau": (("base",), None),
    "M_etau": (("ee",), "active"),
    "C_etau": (("ee",), None),
    "M_bP": (("base", "passive"), "active"),
    "C_bP": (("base", "passive"), None),
    "M_ttau": (("base", "passive", "ee"), "active"),
    "C_ttau": (("base", "passive", "ee"), None),
}


def _group(partition: Partition, group: str) -> tuple:
    return {"base": BASE_ROWS, "ee": EE_ROWS, "passive": partition.passive, "active": partition.active}[group]


def row_labels(partition: Partition, name: str) -> tuple:
    """Labels of the rows of quantity ``name`` (a key of :data:`AXES`) for ``partition``."""
    groups, _ = _axes(name)
    return tuple(label for group in groups for label in _group(partition, group))


def col_labels(partition: Partition, name: str) -> tuple:
    """Joint numbers of the columns of matrix ``name``; ``()`` for a vector (a C term)."""
    _, group = _axes(name)
    return () if group is None else tuple(_group(partition, group))


def _axes(name: str):
    if name not in AXES:
        raise InvalidArgumentError("name", name, f"one of {', '.join(AXES)}")
    return AXES[name]


class Labelled:
    """Mixin for results that hold coupling quantities and a ``partition`` attribute."""

    partition: Partition | None

    def rows(self, name: str) -> tuple:
        """What the rows of quantity ``name`` stand for (joint numbers or axis names)."""
        return row_labels(self._labelled_partition(), name)

    def cols(self, name: str) -> tuple:
        """Joint numbers of the columns of matrix ``name`` (``()`` for a C vector)."""
        return col_labels(self._labelled_partition(), name)

    def _labelled_partition(self) -> Partition:
        if self.partition is None:
            raise InvalidArgumentError("partition", None, "a result built with its partition")
        return self.partition
