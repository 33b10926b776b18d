"""The base override of a robot: both halves (m_0 and I_0) or a named preset, never one alone.

A base is a mass m_0 [kg] and a rotational inertia I_0 [kg m^2] about the base centroid C_0,
in base axes.  Overriding only the mass would keep the URDF's I_0 (1e6 kg m^2 for SSRMS)
next to a 100 kg mass, a body no paper uses, and every index would silently change (the
paper-form w_pA reads 1.335 instead of 0.492).  So :func:`resolve_base` accepts:

- nothing (the URDF's base);
- ``base_mass_kg`` *and* ``base_inertia_kg_m2`` together;
- ``base=<preset name>`` (:data:`BASE_PRESETS`, e.g. ``"paper-light"``: 100 kg, diag(100));
- ``base={"base_mass_kg": ..., "base_inertia_kg_m2": ...}`` (the same two keys).

Every error names the argument as the caller spelt it: the Python keyword by default, or
the CLI flag when the CLI passes its own names (``names=``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fsjf.errors import IncompleteBaseError, InvalidArgumentError
from fsjf.validation import check_inertia, check_mass

#: Named bases: ``name -> (m_0 [kg], diagonal of I_0 [kg m^2])``.  ``"paper-light"`` is
#: the 100 kg, diag(100) base of the paper's Sections 5.1.2 and 5.2.1; ``"paper-heavy"``
#: Table 2's 1e6 kg, diag(1e6) base (the shipped SSRMS URDF's own).
BASE_PRESETS: dict[str, tuple[float, tuple[float, float, float]]] = {
    "paper-light": (100.0, (100.0, 100.0, 100.0)),
    "paper-heavy": (1e6, (1e6, 1e6, 1e6)),
}
#: The keys a ``base`` mapping may hold (the keyword names of ``load_robot``).
BASE_KEYS = ("base_mass_kg", "base_inertia_kg_m2")
#: The names errors use by default: (preset/mapping, mass, inertia).
PYTHON_NAMES = ("base", "base_mass_kg", "base_inertia_kg_m2")


def resolve_base(
    base: Any = None,
    base_mass_kg: Any = None,
    base_inertia_kg_m2: Any = None,
    *,
    names: tuple[str, str, str] = PYTHON_NAMES,
) -> tuple[float | None, np.ndarray | None]:
    """The checked base override ``(m_0 [kg], I_0 (3, 3) [kg m^2])``, or ``(None, None)``.

    Args:
        base: ``None``, a preset name of :data:`BASE_PRESETS`, or a mapping with exactly the
            keys ``base_mass_kg`` and ``base_inertia_kg_m2``.
        base_mass_kg: m_0 [kg] (> 0), only together with ``base_inertia_kg_m2``.
        base_inertia_kg_m2: I_0 about C_0, base axes [kg m^2]: a 3-vector (the diagonal) or
            a (3, 3) symmetric positive definite matrix.
        names: how errors spell (``base``, ``base_mass_kg``, ``base_inertia_kg_m2``), e.g.
            ``("--base", "--base-mass", "--base-inertia")`` for the CLI.

    Returns:
        ``(mass, inertia)``: both ``None`` (keep the URDF's base) or both set.

    Raises:
        InvalidArgumentError: an unknown preset, a bad mapping key, or ``base`` together
            with the separate halves.
        InvalidMassError, InvalidInertiaError: a bad value.
        IncompleteBaseError: one half without the other.

    Example::

        resolve_base("paper-light")  # (100.0, diag(100, 100, 100))
    """
    base_name, mass_name, inertia_name = names
    if base is not None:
        if base_mass_kg is not None or base_inertia_kg_m2 is not None:
            raise InvalidArgumentError(
                base_name, base, f"either {base_name} or {mass_name} + {inertia_name}, not both"
            )
        if isinstance(base, str):
            if base not in BASE_PRESETS:
                raise InvalidArgumentError(base_name, base, "one of " + ", ".join(map(repr, BASE_PRESETS)))
            mass, diagonal = BASE_PRESETS[base]
            return mass, np.diag(diagonal)
        if not isinstance(base, Mapping):
            raise InvalidArgumentError(
                base_name,
                base,
                "a preset name (" + ", ".join(map(repr, BASE_PRESETS)) + ") or a mapping with "
                "the keys " + ", ".join(BASE_KEYS),
            )
        unknown = sorted(str(k) for k in base if k not in BASE_KEYS)
        if unknown:
            raise InvalidArgumentError(
                f"{base_name} key {unknown[0]!r}", base[unknown[0]], "a key among " + ", ".join(BASE_KEYS)
            )
        base_mass_kg, base_inertia_kg_m2 = base.get(BASE_KEYS[0]), base.get(BASE_KEYS[1])
        if base_mass_kg is None and base_inertia_kg_m2 is None:
            return None, None
    mass = None if base_mass_kg is None else check_mass(mass_name, base_mass_kg)
    inertia = None if base_inertia_kg_m2 is None else check_inertia(inertia_name, base_inertia_kg_m2)
    if (mass is None) != (inertia is None):
        cli = base_name.startswith("--")
        preset = f"{base_name} paper-light" if cli else f"{base_name}='paper-light'"
        if inertia is None:
            value, missing = base_mass_kg, inertia_name
            example = f"{inertia_name} 100,100,100" if cli else f"{inertia_name}=[100, 100, 100]"
        else:
            value, missing = base_inertia_kg_m2, mass_name
            example = f"{mass_name} 100" if cli else f"{mass_name}=100"
        given = mass_name if inertia is None else inertia_name
        raise IncompleteBaseError(
            given, value, missing, f"{example}, or {preset} for 100 kg, diag(100) kg m^2"
        )
    return mass, inertia


__all__ = ["BASE_KEYS", "BASE_PRESETS", "PYTHON_NAMES", "resolve_base"]
