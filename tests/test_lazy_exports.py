"""lazy_exports: a package's names are imported on first use, stored, listed, and a bad name is refused."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fsjf.lazy_exports import exports_by_module, lazy_attributes


def test_the_table_is_inverted_and_a_name_given_twice_is_refused():
    assert exports_by_module({"json": ("dumps", "loads"), "math": ("pi",)}) == {
        "dumps": "json",
        "loads": "json",
        "pi": "math",
    }
    with pytest.raises(ValueError, match="'pi' is exported by both math and cmath"):
        exports_by_module({"math": ("pi",), "cmath": ("pi",)})


def test_a_name_resolves_on_first_use_and_is_then_a_plain_attribute():
    import math

    namespace = {"__all__": ["pi", "isclose"]}
    getattr_, dir_ = lazy_attributes("email", namespace, {"pi": "math", "isclose": "math"})
    assert "pi" not in namespace
    assert getattr_("pi") is math.pi and namespace["pi"] is math.pi
    assert dir_() == sorted({"__all__", "pi", "isclose"})
    assert getattr_("parser").__name__ == "email.parser"  # a submodule, as an eager import left it
    with pytest.raises(AttributeError, match="module 'email' has no attribute 'nope'"):
        getattr_("nope")
    with pytest.raises(AttributeError):
        getattr_("_private")


def test_fsjf_imports_nothing_behind_its_names_until_asked():
    code = (
        "import sys, fsjf; before = {m for m in sys.modules if m.startswith('fsjf.')}; "
        "fsjf.Partition; after = {m for m in sys.modules if m.startswith('fsjf.')}; "
        "print(sorted(before)); print('fsjf.coupling.partition' in after)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    before, resolved = out.splitlines()
    assert before == "['fsjf.errors', 'fsjf.lazy_exports']" and resolved == "True"
