"""The two forms' names are checked at the public edge."""

from __future__ import annotations

import pytest

from fsjf.coupling.forms import FORMS, check_form
from fsjf.errors import InvalidArgumentError


def test_the_two_forms_pass():
    assert FORMS == ("exact", "paper")
    assert [check_form(f) for f in FORMS] == list(FORMS)


@pytest.mark.parametrize("bad", ["Paper", "EXACT", "", "both"])
def test_anything_else_is_refused_with_the_choices(bad):
    with pytest.raises(InvalidArgumentError, match="'exact' or 'paper'") as info:
        check_form(bad)
    assert info.value.value == bad
