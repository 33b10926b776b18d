"""Sweeps over global indices: the base equivalent mass (Fig 11) and active-joint selection
(Table 4's use case).  Both reuse :func:`fsjf.analysis.sampling.evaluate_requests`, so every
evaluation of a sweep runs as one pool of tasks on the same executor.

- :func:`mass_sweep`: eq 81, ``m_0 = m_c`` and ``I_0 = m_c E``, for each m_c of a list
  (Section 5.2.2: {1e1, ..., 1e7} kg, joint 1 passive, every healthy joint active).
- :func:`select_active`: for a failure set, every subset of the healthy joints that could
  be locked (at given angles), keeping at least ``task_dim`` active joints, ranked by one
  global index (default ``eta_ptau`` in the exact form: higher = stronger coupling from
  the active torques to the passive joints).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from fsjf.analysis.global_report import GlobalReport
from fsjf.analysis.sampling import GlobalRequest, evaluate_requests
from fsjf.coupling.forms import FORMS, check_form
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.robot_spec import RobotSpec, cached_robot

#: Section 5.2.2's equivalent base masses [kg].
PAPER_MASSES_KG = (1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7)
#: The indices Fig 11 plots.
FIG11_INDICES = ("w_pA", "eta_pA")


def _check_masses(masses_kg) -> tuple[float, ...]:
    try:
        values = tuple(float(m) for m in masses_kg)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError("masses_kg", masses_kg, "a list of masses > 0 kg") from exc
    if not values or not all(math.isfinite(m) and m > 0.0 for m in values):
        raise InvalidArgumentError("masses_kg", list(masses_kg), "a non-empty list of finite masses > 0 kg")
    return values


@dataclass(frozen=True)
class MassSweep:
    """Global indices against the base equivalent mass m_c (eq 81).

    Attributes:
        masses_kg: the m_c values [kg], in the order given.
        reports: one :class:`~fsjf.analysis.global_report.GlobalReport` per mass.
    """

    masses_kg: tuple[float, ...]
    reports: tuple[GlobalReport, ...]

    def series(self, form: str, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(global values, standard errors), (n_masses,) each; NaN where undefined."""
        mean = [self._get(r, form, name, "mean") for r in self.reports]
        err = [self._get(r, form, name, "stderr") for r in self.reports]
        return np.array(mean, dtype=float), np.array(err, dtype=float)

    @staticmethod
    def _get(report: GlobalReport, form: str, name: str, attr: str) -> float:
        value = getattr(report.indices[form][name], attr)
        return math.nan if value is None else float(value)

    @property
    def forms(self) -> tuple[str, ...]:
        return self.reports[0].forms

    def to_dict(self) -> dict:
        rows = []
        for mass, report in zip(self.masses_kg, self.reports, strict=True):
            rows.append({"m_c_kg": mass, "lg_m_c": math.log10(mass), "indices": report.global_values()})
        first = self.reports[0]
        return {
            "quantity": "global w_PA^g and eta_PA^g against the base equivalent mass m_c (eq 81, Fig 11)",
            "samples": first.samples,
            "sampler": first.sampler,
            "seed": first.seed,
            "replicates": first.replicates,
            "passive": list(first.passive),
            "active": list(first.active),
            "locked": list(first.locked),
            "rows": rows,
        }

    def format_table(self) -> str:
        first = self.reports[0]
        lines = [
            f"base equivalent mass sweep (eq 81, Fig 11): passive {list(first.passive)}, "
            f"active {list(first.active)}, {first.samples} states per mass ({first.sampler}, "
            f"seed {first.seed})",
            "",
        ]
        head = f"{'m_c [kg]':>10} {'lg m_c':>6}"
        for name in FIG11_INDICES:
            for f in self.forms:
                head += f" {name + '^g ' + f:>24}"
        lines.append(head)
        for mass, report in zip(self.masses_kg, self.reports, strict=True):
            row = f"{mass:>10.3g} {math.log10(mass):>6.2f}"
            for name in FIG11_INDICES:
                for f in self.forms:
                    s = report.indices[f][name]
                    if s.mean is None:
                        row += f" {'-':>24}"
                    else:
                        err = "" if s.stderr is None else f" +- {s.stderr:.1e}"
                        row += f" {f'{s.mean:.4e}{err}':>24}"
            lines.append(row)
        return "\n".join(lines)


def mass_sweep(
    spec: RobotSpec,
    masses_kg: Sequence[float] = PAPER_MASSES_KG,
    passive: Sequence[int] = (1,),
    active: Sequence[int] | None = None,
    *,
    executor: Executor | None = None,
    jobs: int | None = None,
    progress: bool = False,
    **sampling,
) -> MassSweep:
    """Global indices for ``m_0 = m_c``, ``I_0 = m_c E`` [kg, kg m^2] for each m_c (eq 81).

    ``spec``'s own base override is replaced; its URDF and locked joints are kept.  Every
    mass uses the same samples (same sampler and seed).  ``executor``, ``jobs``,
    ``progress`` and the sampling keywords (``samples`` (required), ``domain``,
    ``sampler``, ``seed``, ``replicates``, ``forms``, ``chunk_size``) as
    :func:`fsjf.analysis.sampling.global_indices`.
    """
    masses = _check_masses(masses_kg)
    requests = [
        GlobalRequest.create(spec.with_base(m, m * np.eye(3)), passive, active, **sampling) for m in masses
    ]
    reports = evaluate_requests(
        requests, executor=executor, jobs=jobs, progress=progress, desc="fsjf sweep-mass"
    )
    return MassSweep(masses, tuple(reports))


# -- active-joint selection -----------------------------------------------------------------
@dataclass(frozen=True)
class ActiveCandidate:
    """One choice of active joints.

    Attributes:
        locked: the healthy joints locked by this choice (besides the robot's own locks).
        active: the active joints left.
        score: the ranking index's global value (``None`` where it does not exist).
        report: the full :class:`~fsjf.analysis.global_report.GlobalReport`.
    """

    locked: tuple[int, ...]
    active: tuple[int, ...]
    score: float | None
    report: GlobalReport


@dataclass(frozen=True)
class ActiveSelection:
    """Candidates ranked best first (see :func:`select_active`)."""

    passive: tuple[int, ...]
    base_locked: tuple[int, ...]
    task_dim: int
    rank_by: str
    rank_form: str
    candidates: tuple[ActiveCandidate, ...]

    def to_dict(self) -> dict:
        first = self.candidates[0].report
        return {
            "passive": list(self.passive),
            "locked_always": list(self.base_locked),
            "task_dim": self.task_dim,
            "rank_by": self.rank_by,
            "rank_form": self.rank_form,
            "samples": first.samples,
            "sampler": first.sampler,
            "seed": first.seed,
            "candidates": [
                {
                    "rank": i + 1,
                    "locked": list(c.locked),
                    "active": list(c.active),
                    "n_active": len(c.active),
                    "score": c.score,
                    "indices": c.report.global_values(),
                }
                for i, c in enumerate(self.candidates)
            ],
        }

    def format_table(self, top: int | None = None) -> str:
        first = self.candidates[0].report
        shown = self.candidates if top is None else self.candidates[:top]
        lines = [
            f"active-joint selection: passive {list(self.passive)}, always locked "
            f"{list(self.base_locked)}, task needs >= {self.task_dim} active joints; "
            f"{len(self.candidates)} candidates ranked by {self.rank_by}^g ({self.rank_form} form), "
            f"{first.samples} states each ({first.sampler}, seed {first.seed})",
            "",
        ]
        names = ("w_pA", "eta_pA", "eta_ptau", "w_eA", "eta_etau")
        head = f"{'rank':>4}  {'locked':<16} {'active':<16} {'a':>2} {self.rank_by + '^g':>12}"
        head += "".join(f" {n + '^g':>11}" for n in names if n != self.rank_by)
        lines.append(head)
        for i, c in enumerate(shown):
            score = "-" if c.score is None else f"{c.score:.4e}"
            row = (
                f"{i + 1:>4}  {_joints(c.locked):<16} {_joints(c.active):<16} {len(c.active):>2} {score:>12}"
            )
            for n in names:
                if n == self.rank_by:
                    continue
                value = c.report.indices[self.rank_form][n].mean
                row += f" {'-':>11}" if value is None else f" {value:>11.3e}"
            lines.append(row)
        if top is not None and len(self.candidates) > top:
            lines.append(f"({len(self.candidates) - top} more; --top 0 shows all)")
        return "\n".join(lines)


def _joints(numbers: Sequence[int]) -> str:
    return ",".join(str(k) for k in numbers) if numbers else "none"


def candidate_lock_sets(healthy: Sequence[int], task_dim: int) -> list[tuple[int, ...]]:
    """Every subset L of ``healthy`` with ``len(healthy) - len(L) >= task_dim``, smallest first."""
    healthy = tuple(sorted(healthy))
    out = []
    for size in range(0, len(healthy) - task_dim + 1):
        out.extend(itertools.combinations(healthy, size))
    return out


def select_active(
    spec: RobotSpec,
    passive: Sequence[int],
    *,
    task_dim: int | None = None,
    lock_angles_rad: Mapping[int, float] | None = None,
    rank_by: str = "eta_ptau",
    rank_form: str = "exact",
    forms: Sequence[str] = FORMS,
    executor: Executor | None = None,
    jobs: int | None = None,
    progress: bool = False,
    **sampling,
) -> ActiveSelection:
    """Rank every choice of active joints for the failure set ``passive`` (Table 4's use).

    The healthy joints are those neither passive nor locked in ``spec``.  A candidate locks
    a subset L of them at ``lock_angles_rad[j]`` (default 0 rad) and keeps the rest active;
    only candidates with at least ``task_dim`` active joints count (default: the number of
    passive joints, e.g. regulating them).  Candidates are ranked by the global value of
    ``rank_by`` in ``rank_form``, highest first; ties (and ``None`` scores, last) by fewer
    active joints, then joint numbers.  Every candidate is sampled with the same sampler and
    seed.  ``forms``, ``executor``, ``jobs``, ``progress`` and the sampling keywords
    (``samples`` (required), ``domain``, ``sampler``, ``seed``, ``replicates``,
    ``chunk_size``) as :func:`fsjf.analysis.sampling.global_indices`.
    """
    if rank_by not in INDEX_NAMES:
        raise InvalidArgumentError("rank_by", rank_by, f"one of {', '.join(INDEX_NAMES)}")
    check_form(rank_form)
    forms = tuple(dict.fromkeys(forms))
    if rank_form not in forms:
        raise InvalidArgumentError("rank_form", rank_form, f"one of the forms evaluated {forms}")
    robot = cached_robot(spec)
    base = Partition.for_robot(robot, passive)  # validates passive against the robot's locks
    healthy = base.active
    if task_dim is None:
        task_dim = len(base.passive)
    if isinstance(task_dim, bool) or not isinstance(task_dim, (int, np.integer)):
        raise InvalidArgumentError("task_dim", task_dim, "an integer >= 1")
    if not 1 <= task_dim <= len(healthy):
        raise InvalidArgumentError(
            "task_dim", task_dim, f"1..{len(healthy)} (the number of healthy joints {list(healthy)})"
        )
    angles = dict(lock_angles_rad or {})
    fixed = dict(spec.locked)
    lock_sets = candidate_lock_sets(healthy, task_dim)
    requests = []
    for lock in lock_sets:
        locked = dict(fixed)
        locked.update({j: float(angles.get(j, 0.0)) for j in lock})
        requests.append(
            GlobalRequest.create(spec.with_locked(locked), base.passive, None, forms=forms, **sampling)
        )
    reports = evaluate_requests(
        requests, executor=executor, jobs=jobs, progress=progress, desc="fsjf select-active"
    )
    candidates = [
        ActiveCandidate(lock, report.active, report.indices[rank_form][rank_by].mean, report)
        for lock, report in zip(lock_sets, reports, strict=True)
    ]
    candidates.sort(key=lambda c: (c.score is None, -(c.score or 0.0), len(c.active), c.active))
    return ActiveSelection(
        base.passive, tuple(sorted(fixed)), int(task_dim), rank_by, rank_form, tuple(candidates)
    )


__all__ = [
    "FIG11_INDICES",
    "PAPER_MASSES_KG",
    "ActiveCandidate",
    "ActiveSelection",
    "MassSweep",
    "candidate_lock_sets",
    "mass_sweep",
    "select_active",
]
