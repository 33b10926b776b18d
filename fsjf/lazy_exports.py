"""Lazy re-exports for the packages' ``__init__``: a public name's module is imported on first use.

``import fsjf`` (and ``import fsjf.<package>``) imports none of the modules behind the names
it offers, so that ``fsjf --help`` starts without numpy, Pinocchio, Crocoddyl or matplotlib
(issue 24).  A package declares which module defines each of its names and takes its module
``__getattr__`` and ``__dir__`` (PEP 562) from :func:`lazy_attributes`::

    from fsjf.lazy_exports import exports_by_module, lazy_attributes

    _LAZY = exports_by_module({"fsjf.analysis.sampling": ("global_indices",), ...})
    __getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)

Every name of the package's ``__all__`` resolves, ``dir()`` lists them, a resolved name is
stored in the package's namespace (later look-ups are plain attribute reads), and a
submodule is reachable as an attribute, as it was when the imports were eager.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping
from typing import Any


def exports_by_module(table: Mapping[str, tuple[str, ...]]) -> dict[str, str]:
    """``{module: (name, ...)}`` -> ``{name: module}`` (a name given twice is an error)."""
    lazy: dict[str, str] = {}
    for module, names in table.items():
        for name in names:
            if name in lazy:
                raise ValueError(f"{name!r} is exported by both {lazy[name]} and {module}")
            lazy[name] = module
    return lazy


def lazy_attributes(
    package: str, namespace: dict[str, Any], lazy: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package``, whose globals are ``namespace``.

    ``lazy``: public name -> the module that defines it.  ``__getattr__`` imports that module
    on first use; else it returns the submodule ``package.name`` where one exists; else it
    raises ``AttributeError``.  ``__dir__`` lists the namespace and ``__all__``.
    """

    def __getattr__(name: str) -> Any:
        if name in lazy:
            value = getattr(importlib.import_module(lazy[name]), name)
            namespace[name] = value  # later look-ups are plain attribute reads
            return value
        if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}") is not None:
            return importlib.import_module(f"{package}.{name}")  # a submodule, as an eager import left it
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__


__all__ = ["exports_by_module", "lazy_attributes"]
