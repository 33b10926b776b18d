"""The batched index path (:mod:`fsjf.coupling.batch`) checked against the single-state one.

Used by the tests and by ``scripts/bench.py``; the tolerance is explained in
:mod:`fsjf.coupling.batch`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsjf.coupling.batch import (
    AGREEMENT_NOISE,
    AGREEMENT_RTOL,
    BatchIndices,
    _check_configurations,
    batch_indices,
)
from fsjf.coupling.forms import FORMS
from fsjf.coupling.indices import INDEX_NAMES, local_indices
from fsjf.coupling.partition import Partition
from fsjf.robot.model import Robot


@dataclass(frozen=True)
class SinglePathComparison:
    """The batched path against :func:`fsjf.coupling.indices.local_indices`, value by value.

    A batched value b of a (k, c) matrix whose single-state value is s, with largest
    singular value sigma_max, agrees when ``|b - s| <= rtol |s| + noise sigma_max^k``
    (module docstring); where s does not exist, b must be NaN.

    Attributes:
        batch: the batched values compared.
        max_normalized_error: the largest ``|b - s| / (rtol |s| + noise sigma_max^k)``
            (agreement: <= 1); ``inf`` if a value exists in one path only or is not finite.
        max_relative_error: the largest ``|b - s| / |s|`` over the genuine values.
        genuine: the number of genuine values (``|s|`` above the noise term), so that a
            path returning zeros cannot pass unnoticed.
        noise: the number of values that are rounding noise (``|s|`` within the noise term).
        mismatches: ``(form, name, state, b, s)`` of every value that does not agree
            (``s`` is ``None`` where it does not exist).
    """

    batch: BatchIndices
    max_normalized_error: float
    max_relative_error: float
    genuine: int
    noise: int
    mismatches: tuple[tuple, ...]

    @property
    def agrees(self) -> bool:
        return not self.mismatches


def compare_with_single_path(
    robot: Robot, partition: Partition, qs, *, rtol: float = AGREEMENT_RTOL, noise: float = AGREEMENT_NOISE
) -> SinglePathComparison:
    """:func:`batch_indices` at the configurations ``qs`` (N, nq) against
    :func:`fsjf.coupling.indices.local_indices` at each, both forms and every index (one single-state
    evaluation per state and form: slow, for tests and benchmarks)."""
    batch = batch_indices(robot, partition, qs, FORMS)
    worst_norm, worst_rel, genuine, n_noise = 0.0, 0.0, 0, 0
    mismatches = []
    for i, q in enumerate(_check_configurations(robot, qs)):
        for form in batch.forms:
            ref = local_indices(robot, partition, q, form)
            for name in INDEX_NAMES:
                m = ref.indices[name]
                got = float(batch.values[form][name][i])
                if m is None or not np.isfinite(got):
                    if m is not None or not np.isnan(got):
                        worst_norm = np.inf
                        mismatches.append((form, name, i, got, None if m is None else m.value))
                    continue
                sigma = m.singular_values[0] if m.singular_values else 0.0
                atol = noise * sigma ** m.shape[0]
                err = abs(got - m.value)
                if not err <= rtol * abs(m.value) + atol:
                    mismatches.append((form, name, i, got, m.value))
                worst_norm = max(worst_norm, err / (rtol * abs(m.value) + atol + 1e-300))
                if abs(m.value) > atol:
                    genuine += 1
                    worst_rel = max(worst_rel, err / abs(m.value))
                else:
                    n_noise += 1
    return SinglePathComparison(batch, worst_norm, worst_rel, genuine, n_noise, tuple(mismatches))


__all__ = ["SinglePathComparison", "compare_with_single_path"]
