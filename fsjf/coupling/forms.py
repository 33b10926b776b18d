"""The two forms of every coupling quantity (DESIGN.md): ``"exact"`` (physics, the default)
and ``"paper"`` (the equations as printed)."""

from __future__ import annotations

from fsjf.errors import InvalidArgumentError

FORMS = ("exact", "paper")


def check_form(form: str) -> str:
    """``form`` if it is ``"exact"`` or ``"paper"``, else :class:`InvalidArgumentError`."""
    if form not in FORMS:
        raise InvalidArgumentError("form", form, " or ".join(repr(f) for f in FORMS))
    return form
