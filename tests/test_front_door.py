"""The front door ``fsjf``: every name of ``__all__`` resolves, and each has a documented
interface with units or shapes.

Docstring rule (checked for every name of ``fsjf.__all__``):

- constants (not a class, not a callable) are exempt: they are documented by a ``#:``
  comment in their module;
- every docstring opens with a one-line summary ending in a period;
- exception classes (subclasses of :class:`fsjf.FsjfError`) need only that summary;
- other classes have an ``Attributes:`` section;
- functions have an ``Args:`` section naming every parameter (when they take any), and a
  ``Returns:`` section;
- every class and function docstring gives units or shapes: a bracketed unit (``[kg]``,
  ``[rad]``, ``[N m]``, ``[s]``, ...), or a shape such as ``(nq,)``, ``(N, nv)``, ``(3, 3)``,
  ``(p, a)``; or it says in so many words that it has "no physical quantities".
"""

from __future__ import annotations

import inspect
import re
import subprocess
import sys

import pytest

import fsjf

UNIT = re.compile(r"\[(?:kg|m|s|rad|deg|N m|N|kg m\^2|m/s|rad/s|rad/s\^2|1/s|1/s\^2)[^\]]*\]")
SHAPE = re.compile(r"\((?:n|N|nq|nv|p|a|\d+|6 \+ p|M|K)(?:, ?(?:n|N|nq|nv|p|a|\d+|M|K))*,?\)")


def problems(name: str, obj) -> list[str]:
    """What is wrong with the documentation of ``fsjf.<name>`` (empty when it meets the rule)."""
    if not (inspect.isclass(obj) or callable(obj)):
        return []
    doc = inspect.getdoc(obj) or ""
    first = doc.splitlines()[0] if doc else ""
    out = []
    if not first.endswith("."):
        out.append("no one-line summary ending in a period")
    if inspect.isclass(obj) and issubclass(obj, fsjf.FsjfError):
        return out
    if inspect.isclass(obj):
        if "Attributes:" not in doc:
            out.append("no Attributes: section")
    else:
        params = [p for p in inspect.signature(obj).parameters.values() if p.kind is not p.VAR_KEYWORD]
        if params:
            if "Args:" not in doc:
                out.append("no Args: section")
            else:
                section = doc.split("Args:", 1)[1].split("Returns:", 1)[0]
                for p in params:
                    if not re.search(rf"(^|[\s,*`]){re.escape(p.name)}[\s,:`=]", section):
                        out.append(f"Args: does not name {p.name}")
        if "Returns:" not in doc:
            out.append("no Returns: section")
    if not (UNIT.search(doc) or SHAPE.search(doc) or "no physical quantities" in doc):
        out.append("no units ([kg], [rad], ...) nor shapes ((nq,), (N, nv), ...)")
    return out


def test_every_name_resolves_and_is_the_modules_own():
    for name in fsjf.__all__:
        obj = getattr(fsjf, name)
        assert obj is not None, name
    assert fsjf.load_result is fsjf.sim.results.load_result
    assert fsjf.run_scenario is fsjf.scenarios.runner.run_scenario
    assert set(fsjf.__all__) <= set(dir(fsjf))


def test_docstrings_have_units_and_shapes():
    failing = {name: p for name in fsjf.__all__ if (p := problems(name, getattr(fsjf, name)))}
    assert failing == {}


def test_the_rule_can_fail():
    def bare(x):
        """does things"""

    def good(mass_kg):
        """Scale a mass.

        Args:
            mass_kg: the mass [kg].

        Returns:
            The mass [kg].
        """

    assert len(problems("bare", bare)) == 4
    assert problems("good", good) == []


def test_import_fsjf_stays_light():
    code = (
        "import sys, fsjf; print(sorted(m for m in ('scipy', 'meshcat', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_internal_helpers_are_not_exported():
    for internal in ("stacked_linalg", "options", "fileio", "cli_options", "validation"):
        assert internal not in fsjf.__all__


@pytest.mark.parametrize("old", ["dynamics", "kinematics"])
def test_deprecated_aliases_still_work(old):
    with pytest.warns(DeprecationWarning):
        assert hasattr(getattr(fsjf, old), "__doc__")
