"""The one place that imports mim-solvers (CSQP): after crocoddyl, always.

The mim-solvers 0.3.0 wheel's ``libmim_solvers`` finds ``libboost_atomic`` only once
crocoddyl's bindings have loaded it; imported first, ``import mim_solvers`` fails with
``ImportError: libboost_atomic.so...: cannot open shared object file``.  Every fsjf module
that needs the solver calls :func:`import_mim_solvers` instead of importing it.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: What to tell a user whose environment lacks the package.
INSTALL_HINT = "pip install 'mim-solvers>=0.3,<0.4' (without upgrading pin: crocoddyl 3.2.1 needs pin < 4.1)"


def import_mim_solvers() -> ModuleType:
    """The ``mim_solvers`` module, imported after ``crocoddyl``.

    Raises:
        ImportError: mim-solvers is missing or does not load (the message carries
            :data:`INSTALL_HINT` and the original error).
    """
    importlib.import_module("crocoddyl")  # loads the boost libraries libmim_solvers links to
    try:
        return importlib.import_module("mim_solvers")
    except ImportError as exc:
        raise ImportError(f"mim-solvers does not import ({exc}): {INSTALL_HINT}") from exc


__all__ = ["INSTALL_HINT", "import_mim_solvers"]
