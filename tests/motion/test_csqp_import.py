"""The import-order helper: mim_solvers imports in a fresh interpreter only after crocoddyl."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fsjf.motion.csqp_import import INSTALL_HINT, import_mim_solvers


def _fresh(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_helper_imports_mim_solvers_in_a_fresh_interpreter():
    # a fresh process: nothing loaded yet, so the order is the helper's alone
    run = _fresh(
        "import sys\n"
        "assert 'crocoddyl' not in sys.modules and 'mim_solvers' not in sys.modules\n"
        "from fsjf.motion.csqp_import import import_mim_solvers\n"
        "m = import_mim_solvers()\n"
        "assert m.SolverCSQP is not None and 'crocoddyl' in sys.modules\n"
        "print('ok')\n"
    )
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr


def test_importing_fsjf_motion_does_not_load_mim_solvers():
    run = _fresh("import sys, fsjf.motion, fsjf.motion.ocp_constrained\nprint('mim_solvers' in sys.modules)")
    assert run.returncode == 0 and run.stdout.strip() == "False", run.stderr


def test_missing_package_raises_with_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "mim_solvers", None)  # what an absent package looks like
    with pytest.raises(ImportError, match="mim-solvers does not import") as err:
        import_mim_solvers()
    assert INSTALL_HINT in str(err.value) and "\n" not in str(err.value)
