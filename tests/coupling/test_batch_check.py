"""fsjf.coupling.batch_check.compare_with_single_path: it passes when the batched path agrees
with the single-state one, and flags every kind of disagreement when it does not.

The disagreements are made by hand: the batched values that ``compare_with_single_path``
obtains from ``batch_indices`` are perturbed (or computed for another partition) before it
compares them with :func:`fsjf.coupling.indices.local_indices`.
"""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.coupling import batch_check
from fsjf.coupling.batch_check import compare_with_single_path
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.robot.state import make_configuration

RTOL = 1e-10
NOISE = 1e-12
#: The batched path itself, before any test replaces it.
REAL_BATCH_INDICES = batch_check.batch_indices


@pytest.fixture(scope="module")
def states(ssrms_light):
    rng = np.random.default_rng(5)
    return np.array(
        [
            make_configuration(
                ssrms_light, rng.uniform(-np.pi, np.pi, 7), rng.uniform(-1, 1, 3), rng.uniform(-0.35, 0.35, 3)
            )
            for _ in range(4)
        ]
    )


def _tamper(monkeypatch, change, partition_for_batch=None):
    """Make compare_with_single_path see batched values changed by ``change(batch)``, or
    computed for ``partition_for_batch`` instead of the partition it is given."""

    def tampered(robot, partition, qs, *args, **kwargs):
        batch = REAL_BATCH_INDICES(robot, partition_for_batch or partition, qs, *args, **kwargs)
        if change is not None:
            change(batch)
        return batch

    monkeypatch.setattr(batch_check, "batch_indices", tampered)


@pytest.mark.parametrize("passive", [[1], [1, 4]])
def test_agreement_passes(ssrms_light, states, passive):
    part = Partition.for_robot(ssrms_light, passive)
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert result.agrees and result.mismatches == ()
    assert result.batch.n_states == len(states)
    assert result.max_normalized_error <= 1.0
    assert result.max_relative_error <= RTOL
    # every value is counted once, as genuine or as noise (NaN where no exact first order)
    missing = sum(
        int((~result.batch.exists(form, name)).sum()) for form in result.batch.forms for name in INDEX_NAMES
    )
    assert result.genuine + result.noise + missing == len(states) * len(result.batch.forms) * len(INDEX_NAMES)
    assert result.genuine >= len(states) * (8 if passive == [1] else 4)
    assert missing == (0 if passive == [1] else len(states) * 3)  # joint 4 does not conserve


def test_a_perturbed_value_is_flagged(ssrms_light, states, monkeypatch):
    part = Partition.for_robot(ssrms_light, [1])
    single = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    reference = float(single.batch.values["exact"]["eta_ptau"][2])

    def perturb(batch):
        batch.values["exact"]["eta_ptau"][2] *= 1.0 + 10 * RTOL  # ten times the tolerance

    _tamper(monkeypatch, perturb)
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert not result.agrees
    assert len(result.mismatches) == 1
    form, name, state, got, want = result.mismatches[0]
    assert (form, name, state) == ("exact", "eta_ptau", 2)
    assert got == pytest.approx(reference * (1.0 + 10 * RTOL), rel=1e-14)
    assert want == pytest.approx(reference, rel=RTOL)
    assert result.max_normalized_error == pytest.approx(10.0, rel=1e-2)
    assert result.max_relative_error == pytest.approx(10 * RTOL, rel=1e-2)


def test_a_perturbation_within_the_tolerance_passes(ssrms_light, states, monkeypatch):
    part = Partition.for_robot(ssrms_light, [1])

    def perturb(batch):
        batch.values["paper"]["w_eA"][0] *= 1.0 + 0.1 * RTOL  # a tenth of the tolerance

    _tamper(monkeypatch, perturb)
    assert compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE).agrees


def test_a_value_missing_in_one_path_is_flagged(ssrms_light, states, monkeypatch):
    # a NaN where the single path has a value
    part = Partition.for_robot(ssrms_light, [1])
    _tamper(monkeypatch, lambda batch: batch.values["paper"]["w_pA"].__setitem__(1, np.nan))
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert not result.agrees and result.max_normalized_error == np.inf
    assert [m[:3] for m in result.mismatches] == [("paper", "w_pA", 1)]

    # a value where the single path says the index does not exist (joint 4 passive: no
    # exact first-order relation, so no exact w_pA)
    part = Partition.for_robot(ssrms_light, [1, 4])
    _tamper(monkeypatch, lambda batch: batch.values["exact"]["w_pA"].__setitem__(3, 0.5))
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert not result.agrees and result.max_normalized_error == np.inf
    assert result.mismatches == (("exact", "w_pA", 3, 0.5, None),)


def test_a_batch_for_the_wrong_partition_is_flagged(ssrms_light, states, monkeypatch):
    part = Partition.for_robot(ssrms_light, [1, 5])
    _tamper(monkeypatch, None, partition_for_batch=Partition.for_robot(ssrms_light, [2, 5]))
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert not result.agrees
    flagged = {(form, name) for form, name, *_ in result.mismatches}
    assert ("exact", "eta_ptau") in flagged and ("paper", "eta_ptau") in flagged
    assert {state for _, _, state, *_ in result.mismatches} == set(range(len(states)))


def test_a_batch_of_zeros_is_flagged(ssrms_light, states, monkeypatch):
    """A path that returns zeros where the values are genuine does not pass."""
    part = Partition.for_robot(ssrms_light, [1])

    def zeros(batch):
        for form in batch.forms:
            for name in INDEX_NAMES:
                batch.values[form][name][:] = 0.0

    _tamper(monkeypatch, zeros)
    result = compare_with_single_path(ssrms_light, part, states, rtol=RTOL, noise=NOISE)
    assert not result.agrees
    assert len(result.mismatches) >= len(states) * 8
