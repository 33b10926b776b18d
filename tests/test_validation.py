"""Shared input checks."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.errors import InvalidInertiaError, InvalidMassError, NonFiniteError, ShapeError
from fsjf.validation import as_finite_array, check_gain, check_inertia, check_mass, check_positive


def test_as_finite_array():
    np.testing.assert_array_equal(as_finite_array("x", [1, 2], (2,)), [1.0, 2.0])
    assert as_finite_array("x", np.zeros((4, 3)), (-1, 3)).shape == (4, 3)
    with pytest.raises(ShapeError, match=r"x=.*shape \(3,\).*expected shape \(2,\)"):
        as_finite_array("x", [1, 2, 3], (2,))
    with pytest.raises(NonFiniteError, match=r"index \[1\]"):
        as_finite_array("x", [1, np.inf])


def test_gain():
    from fsjf.errors import InvalidArgumentError

    assert check_gain("kp", "0.5") == 0.5 and check_gain("kd", 0) == 0.0
    for bad in (-1e-9, np.nan, np.inf, "abc", None):
        with pytest.raises(InvalidArgumentError, match="kp.*a finite gain >= 0"):
            check_gain("kp", bad)


def test_mass_and_inertia():
    assert check_mass("m", "2.5") == 2.5
    for bad in (0, -1, np.nan, np.inf, "abc", None):
        with pytest.raises(InvalidMassError):
            check_mass("m", bad)
    np.testing.assert_array_equal(check_inertia("I", [1, 2, 2]), np.diag([1.0, 2.0, 2.0]))
    with pytest.raises(InvalidInertiaError, match="symmetric"):
        check_inertia("I", [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(InvalidInertiaError, match="triangle"):
        check_inertia("I", [1, 1, 3])
    assert check_inertia("I", [1, 1, 3], triangle=False).shape == (3, 3)
    with pytest.raises(ShapeError):
        check_inertia("I", [1, 2])


def test_physical_ranges():
    from fsjf.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match=r"\[1e-09, 1e\+12\] kg"):
        check_mass("m", 1e300)
    with pytest.raises(InvalidArgumentError, match="kg"):
        check_mass("m", 1e-300)
    with pytest.raises(InvalidInertiaError, match="above"):
        check_inertia("I", [1e300, 1e300, 1e300])


def test_positive():
    from fsjf.errors import InvalidArgumentError

    assert check_positive("rate_hz", "100", "a rate > 0 Hz") == 100.0
    for bad in (0.0, -1.0, float("nan"), float("inf"), "x", None):
        with pytest.raises(InvalidArgumentError, match="rate_hz.*a rate > 0 Hz"):
            check_positive("rate_hz", bad, "a rate > 0 Hz")
