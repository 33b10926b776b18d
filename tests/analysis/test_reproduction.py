"""Table 3/4 reproduction: the verdicts follow the numbers; the reasons cover every mismatch."""

from __future__ import annotations

import pytest

from fsjf.analysis.reproduction import MATCH_RTOL, PAPER_TABLE3, REASONS, reproduce_table
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.errors import InvalidArgumentError


@pytest.mark.parametrize("table", ["table3", "table4"])
def test_rows(table):
    rows = reproduce_table(table)
    assert [r.name for r in rows] == list(INDEX_NAMES)
    assert set(REASONS[table]) == set(INDEX_NAMES)
    for r in rows:
        assert (r.reason == "") == (r.paper_form_matches and r.exact_form_matches)
        if r.paper_form_matches and r.printed > 1e-15:
            assert abs(r.paper_form - r.printed) <= MATCH_RTOL * r.printed


def test_table3_key_rows_match_in_paper_form():
    rows = {r.name: r for r in reproduce_table("table3")}
    assert rows["w_pA"].paper_form_matches and rows["eta_ptau"].paper_form_matches
    assert rows["w_pA"].printed == PAPER_TABLE3["w_pA"][0]
    # the exact first-order relation exists (joint 1 conserves its momentum) and differs
    assert rows["w_pA"].exact_form is not None and not rows["w_pA"].exact_form_matches


def test_unknown_table():
    with pytest.raises(InvalidArgumentError, match="table3 or table4"):
        reproduce_table("table5")
