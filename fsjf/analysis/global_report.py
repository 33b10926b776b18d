"""The report of a global evaluation (eq 79) and the statistics it is made from.

Report per index, in Table 3's layout (:class:`IndexSummary`): the value at a given state
(``single``), the maximum and minimum over the samples with the states where they occur,
the global value (the mean) and its standard error:

- one replicate: ``std / sqrt(n)``, the i.i.d. formula.  For Sobol' points this is an
  upper estimate (their error falls faster than ``1/sqrt(n)``);
- ``replicates = R >= 2``: the samples are split into R independent streams (independent
  scrambles for Sobol') and the standard error is the spread of their R means,
  ``std(means) / sqrt(R)``: an honest estimate for both samplers.

Statistics are accumulated per chunk (:class:`Moments`) and merged in a fixed order, so the
counts, maxima, minima and their states do not depend on the chunking; the means and
standard errors depend on it only through floating-point rounding of the merge.

Undefined values (NaN in the batch: the exact form's first-order indices where no exact
first-order relation exists) are left out of the statistics; ``count`` says at how many
states an index existed, and every statistic but ``single`` is ``None`` where it never did.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.analysis.domain import SamplingDomain
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation


# -- statistics ---------------------------------------------------------------------------
@dataclass
class Moments:
    """Running statistics of one index (Chan et al.'s parallel merge).

    Attributes:
        count: number of values (NaN values are not counted).
        mean: their mean; ``m2``: the sum of squared deviations from it.
        max, min: the extreme values; ``max_q``/``min_q``: (nq,) the Pinocchio ``q`` where
            they occur (``None`` while ``count == 0``).
    """

    count: int = 0
    mean: float = 0.0
    m2: float = 0.0
    max: float = -math.inf
    max_q: np.ndarray | None = None
    min: float = math.inf
    min_q: np.ndarray | None = None

    @classmethod
    def of(cls, values: np.ndarray, qs: np.ndarray) -> Moments:
        """Statistics of ``values`` (N,) at configurations ``qs`` (N, nq), NaN left out."""
        keep = ~np.isnan(values)
        if not np.any(keep):
            return cls()
        v = values[keep]
        q = qs[keep]
        mean = float(np.mean(v))
        i_max, i_min = int(np.argmax(v)), int(np.argmin(v))
        return cls(
            int(v.size),
            mean,
            float(np.sum((v - mean) ** 2)),
            float(v[i_max]),
            q[i_max].copy(),
            float(v[i_min]),
            q[i_min].copy(),
        )

    def merge(self, other: Moments) -> None:
        """Add ``other``'s values to these (in place); ties keep this side's states."""
        if other.count == 0:
            return
        if self.count == 0:
            self.__dict__.update(other.__dict__)
            return
        n = self.count + other.count
        delta = other.mean - self.mean
        self.mean += delta * other.count / n
        self.m2 += other.m2 + delta * delta * self.count * other.count / n
        self.count = n
        if other.max > self.max:  # ties keep the earlier state
            self.max, self.max_q = other.max, other.max_q
        if other.min < self.min:
            self.min, self.min_q = other.min, other.min_q


# -- the report ---------------------------------------------------------------------------
@dataclass(frozen=True)
class IndexSummary:
    """One row of Table 3 for one index in one form.

    Attributes:
        single: the value at the given state (``None`` when no state was given or the
            index does not exist there).
        max, min: extreme values over the samples; ``max_state``/``min_state`` say where
            (``{"q": [...] Pinocchio q, "joint_angles_deg", "base_position_m",
            "base_rpy_deg"}``).
        mean: the global value (eq 79's average).
        stderr: its standard error (see the module docstring), ``None`` if not estimable.
        count: the number of sampled states where the index exists.
    """

    single: float | None
    max: float | None
    min: float | None
    mean: float | None
    stderr: float | None
    count: int
    max_state: dict | None = None
    min_state: dict | None = None

    @classmethod
    def of(
        cls, robot: Robot, total: Moments, per_replicate: list[Moments], single: float | None
    ) -> IndexSummary:
        """The row from the merged statistics ``total`` and those of each replicate (the
        standard error: module docstring); ``single`` is the value at the given state."""
        if total.count == 0:
            return cls(single, None, None, None, None, 0)
        if len(per_replicate) >= 2:
            means = [m.mean for m in per_replicate if m.count > 0]
            stderr = float(np.std(means, ddof=1) / math.sqrt(len(means))) if len(means) >= 2 else None
        else:
            stderr = math.sqrt(total.m2 / (total.count - 1) / total.count) if total.count >= 2 else None
        return cls(
            single,
            total.max,
            total.min,
            total.mean,
            stderr,
            total.count,
            state_dict(robot, total.max_q),
            state_dict(robot, total.min_q),
        )

    def to_dict(self) -> dict:
        return {
            "single": self.single,
            "max": self.max,
            "min": self.min,
            "global": self.mean,
            "stderr": self.stderr,
            "count": self.count,
            "max_state": self.max_state,
            "min_state": self.min_state,
        }


@dataclass(frozen=True)
class GlobalReport:
    """Global indices of one robot and partition (see the module docstring).

    Attributes:
        samples: number of sampled states; ``replicates`` streams of them.
        sampler, seed: how they were drawn.
        passive, active, locked: the joint sets (1-based).
        forms: the forms evaluated.
        indices: ``{form: {name: IndexSummary}}``.
        stderr_method: ``"iid"`` (one replicate) or ``"replicates"``.
        domain: the sampled box.
        base_mass_kg: m_0 of the robot [kg].
        notes: remarks for the reader (e.g. at how many states the exact first order exists).
        robot: the robot's identity (:func:`fsjf.robot.summary.robot_identity`: name, URDF and
            its sha256 digest, base mass and inertia, ee frame, locked joints).
        fsjf_version: the fsjf release that computed the report.
    """

    samples: int
    sampler: str
    seed: int
    replicates: int
    passive: tuple[int, ...]
    active: tuple[int, ...]
    locked: tuple[int, ...]
    forms: tuple[str, ...]
    indices: dict
    stderr_method: str
    domain: SamplingDomain
    base_mass_kg: float
    notes: tuple[str, ...] = field(default=())
    robot: dict = field(default_factory=dict)
    fsjf_version: str = ""

    def value(self, form: str, name: str) -> float | None:
        """The global value (mean) of index ``name`` in ``form``."""
        return self.indices[form][name].mean

    def global_values(self) -> dict:
        """``{form: {name: {"global", "stderr", "count"}}}``: the summary without the
        extremes, as the sweeps report it."""
        return {
            f: {
                name: {
                    "global": self.indices[f][name].mean,
                    "stderr": self.indices[f][name].stderr,
                    "count": self.indices[f][name].count,
                }
                for name in INDEX_NAMES
            }
            for f in self.forms
        }

    def to_dict(self) -> dict:
        """JSON-ready: ``{"samples": N, "indices": {form: {name: {...}}}, ...}``."""
        return {
            "samples": self.samples,
            "sampler": self.sampler,
            "seed": self.seed,
            "replicates": self.replicates,
            "stderr_method": self.stderr_method,
            "passive": list(self.passive),
            "active": list(self.active),
            "locked": list(self.locked),
            "base_mass_kg": self.base_mass_kg,
            "domain": self.domain.to_dict(),
            "indices": {f: {n: s.to_dict() for n, s in self.indices[f].items()} for f in self.forms},
            "notes": list(self.notes),
            "robot": dict(self.robot),
            "fsjf_version": self.fsjf_version,
        }

    def format_table(self) -> str:
        """Table 3's layout, one block per form."""
        lines = [
            f"global coupling indices (eq 79): {self.samples} states, sampler {self.sampler}, "
            f"seed {self.seed}, replicates {self.replicates} (stderr: {self.stderr_method})",
            f"passive {list(self.passive)}, active {list(self.active)}, locked {list(self.locked)}, "
            f"m_0 = {self.base_mass_kg:g} kg",
        ]
        for f in self.forms:
            lines.append("")
            lines.append(f"[{f} form]")
            lines.append(
                f"{'index':<9} {'single':>11} {'maximum':>11} {'minimum':>11} {'global':>11} "
                f"{'stderr':>10} {'states':>8}"
            )
            for name in INDEX_NAMES:
                s = self.indices[f][name]
                cells = " ".join(_fmt(x, 11) for x in (s.single, s.max, s.min, s.mean))
                lines.append(f"{name:<9} {cells} {_fmt(s.stderr, 10)} {s.count:>8}")
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)


def _fmt(value: float | None, width: int) -> str:
    if value is None:
        return f"{'-':>{width}}"
    return f"{value:>{width}.4e}"


def state_dict(robot: Robot, q: np.ndarray | None) -> dict | None:
    """A sampled state for people: ``{"q": (nq,) Pinocchio q, "joint_numbers",
    "joint_angles_deg" [deg], "base_position_m" [m] (inertial frame), "base_rpy_deg"
    [deg] (``pin.rpy``)}``, or ``None`` for ``q=None``."""
    if q is None:
        return None
    rpy = pin.rpy.matrixToRpy(base_rotation(q))
    return {
        "q": [float(x) for x in q],
        "joint_numbers": list(robot.joint_numbers),
        "joint_angles_deg": np.degrees(q[7:]).tolist(),
        "base_position_m": [float(x) for x in q[:3]],
        "base_rpy_deg": np.degrees(rpy).tolist(),
    }


__all__ = ["GlobalReport", "IndexSummary", "Moments", "state_dict"]
