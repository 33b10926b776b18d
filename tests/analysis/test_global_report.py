"""The statistics of a global evaluation and its report (Table 3's layout)."""

from __future__ import annotations

import math

import numpy as np

from fsjf.analysis.domain import SamplingDomain, unit_samples
from fsjf.analysis.global_report import IndexSummary, Moments
from fsjf.analysis.sampling import global_indices
from fsjf.coupling.batch import batch_indices
from fsjf.coupling.indices import FIRST_ORDER, INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.robot.robot_spec import RobotSpec, cached_robot
from fsjf.robot.state import make_configuration

LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def test_merged_moments_equal_those_of_all_values():
    rng = np.random.default_rng(14)
    values = rng.normal(size=100)
    values[[3, 40]] = np.nan  # undefined: left out
    qs = rng.normal(size=(100, 4))
    merged = Moments()
    for start in (0, 17, 60):
        stop = {0: 17, 17: 60, 60: 100}[start]
        merged.merge(Moments.of(values[start:stop], qs[start:stop]))
    whole = Moments.of(values, qs)
    assert merged.count == whole.count == 98
    np.testing.assert_allclose(merged.mean, np.nanmean(values), rtol=1e-14)
    np.testing.assert_allclose(merged.m2, whole.m2, rtol=1e-12)
    assert (merged.max, merged.min) == (np.nanmax(values), np.nanmin(values))
    np.testing.assert_array_equal(merged.max_q, qs[np.nanargmax(values)])
    np.testing.assert_array_equal(merged.min_q, qs[np.nanargmin(values)])


def test_index_summary_standard_errors():
    robot = cached_robot(LIGHT)
    qs = np.tile(make_configuration(robot, np.zeros(7)), (4, 1))
    streams = [Moments.of(np.array(v), qs[: len(v)]) for v in ([1.0, 2.0], [3.0, 5.0])]
    total = Moments()
    for m in streams:
        total.merge(m)
    iid = IndexSummary.of(robot, total, [total], 0.5)
    assert iid.single == 0.5 and iid.count == 4 and iid.mean == 2.75
    np.testing.assert_allclose(iid.stderr, np.std([1, 2, 3, 5], ddof=1) / 2.0)
    replicated = IndexSummary.of(robot, total, streams, None)
    np.testing.assert_allclose(replicated.stderr, np.std([1.5, 4.0], ddof=1) / math.sqrt(2))
    assert iid.max_state["joint_angles_deg"] == [0.0] * 7 and iid.max_state["base_rpy_deg"] == [0.0] * 3
    empty = IndexSummary.of(robot, Moments(), [Moments()], None)
    assert (empty.mean, empty.stderr, empty.max_state, empty.count) == (None, None, None, 0)


def test_report_table_and_json_layout():
    report = global_indices(LIGHT, [1, 4], samples=64, jobs=1, forms=("exact",))
    text = report.format_table()
    assert "[exact form]" in text and "[paper form]" not in text and "note: exact form" in text
    data = report.to_dict()
    assert list(data["indices"]) == ["exact"] and data["stderr_method"] == "iid"
    assert data["domain"] == report.domain.to_dict()
    values = report.global_values()
    assert values["exact"]["eta_pA"] == {
        "global": report.value("exact", "eta_pA"),
        "stderr": report.indices["exact"]["eta_pA"].stderr,
        "count": 64,
    }


def test_global_statistics_equal_direct_computation():
    """mean, stderr, max, min and their states from the merged chunks equal numpy on all values."""
    n = 3000
    report = global_indices(LIGHT, [1], samples=n, sampler="random", seed=11, jobs=1, chunk_size=700)
    robot = cached_robot(LIGHT)

    domain = SamplingDomain.create(7)
    qs = domain.configurations(unit_samples("random", 13, 11, 0, n), robot.joint_numbers)
    values = batch_indices(robot, Partition.for_robot(robot, [1]), qs)
    for form in ("exact", "paper"):
        for name in INDEX_NAMES:
            v = values.values[form][name]
            s = report.indices[form][name]
            assert s.count == n
            np.testing.assert_allclose(s.mean, np.mean(v), rtol=1e-12)
            np.testing.assert_allclose(s.stderr, np.std(v, ddof=1) / math.sqrt(n), rtol=1e-9, atol=1e-300)
            assert s.max == np.max(v) and s.min == np.min(v)
            np.testing.assert_array_equal(s.max_state["q"], qs[np.argmax(v)])
            np.testing.assert_array_equal(s.min_state["q"], qs[np.argmin(v)])


def test_exact_first_order_excluded_where_it_does_not_exist():
    report = global_indices(LIGHT, [1, 4], samples=256, jobs=1, single_q=None)
    data = report.to_dict()
    for name in FIRST_ORDER:
        s = report.indices["exact"][name]
        assert s.count == 0 and s.mean is None and s.max is None and s.stderr is None
        assert data["indices"]["exact"][name]["global"] is None
        assert report.indices["paper"][name].count == 256  # the paper form always has them
    assert report.indices["exact"]["eta_ptau"].count == 256
    assert any("first-order" in note for note in report.notes)
