"""The ``fsjf`` command starts fast: what it imports, not how long it takes (machines are noisy;
``scripts/bench_cli_start.py`` measures the seconds).

- ``import fsjf`` and ``import fsjf.cli`` import no numerics (the package ``__init__``\\ s are lazy);
- ``fsjf --help`` builds no subcommand's parser, so it imports none of them either;
- ``fsjf info`` imports what a robot needs (numpy, Pinocchio), never matplotlib or Crocoddyl;
- ``fsjf CMD --help`` imports CMD's module and no other subcommand's.
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys

import pytest

#: Heavy third-party packages: none of them is needed to show the usage.
NUMERICS = ("numpy", "pinocchio", "scipy", "matplotlib", "crocoddyl", "trimesh", "meshcat")
#: What only the scenarios, their figures and optimal control need.
PLOTS_AND_OCP = ("matplotlib", "crocoddyl", "mim_solvers")

_PROBE = """
import contextlib, io, json, sys
{code}
print(json.dumps(sorted(sys.modules)))
"""


def modules_after(code: str) -> set[str]:
    """The names in ``sys.modules`` of a fresh interpreter after it ran ``code``."""
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE.format(code=code)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stdout.splitlines()[-1]))


def _main(argv: list[str]) -> str:
    """Code that runs ``fsjf.cli.main(argv)`` quietly and checks its exit status is 0."""
    return (
        "from fsjf.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        status = main({argv!r})\n"
        "    except SystemExit as exc:  # --help\n"
        "        status = exc.code\n"
        "assert status == 0, status\n"
    )


def test_import_fsjf_imports_no_numerics():
    loaded = modules_after("import fsjf, fsjf.cli")
    assert not loaded & set(NUMERICS), sorted(loaded & set(NUMERICS))


def test_fsjf_help_builds_the_parser_without_numerics():
    loaded = modules_after("import fsjf.cli; fsjf.cli.get_argument_parser()\n" + _main(["--help"]))
    assert not loaded & set(NUMERICS), sorted(loaded & set(NUMERICS))
    assert not {m for m in loaded if m.endswith("_cmd")}, "fsjf --help imported a subcommand"


def test_fsjf_info_imports_neither_matplotlib_nor_crocoddyl():
    loaded = modules_after(_main(["info", "--json"]))
    assert {"numpy", "pinocchio", "fsjf.cli.info_cmd"} <= loaded  # it did the work
    assert not loaded & set(PLOTS_AND_OCP), sorted(loaded & set(PLOTS_AND_OCP))
    assert not {m for m in loaded if m.startswith("fsjf.scenarios")}


@pytest.mark.parametrize("command", ["info", "indices", "urdf"])
def test_a_commands_help_imports_its_module_only(command):
    from fsjf.cli.main import COMMANDS

    loaded = modules_after(_main([command, "--help"]))
    commands = {m for m in loaded if m.startswith("fsjf.cli.") and m.endswith("_cmd")}
    assert commands == {COMMANDS[command][0]}


def test_commands_lists_every_command_module():
    from fsjf.cli.main import COMMANDS, command_modules

    assert sorted(module for module, _ in COMMANDS.values()) == command_modules()
    assert list(COMMANDS) == sorted(COMMANDS)  # fsjf --help lists them alphabetically, as before


@pytest.mark.parametrize("package", ["robot", "coupling", "analysis", "motion", "sim", "scenarios", "viz"])
def test_a_lazy_package_still_offers_every_name(package):
    """Each subpackage's ``__all__`` resolves on attribute access, ``dir()`` lists it, and the
    lazy table names exactly ``__all__`` (a name added to one and not the other fails here)."""
    module = importlib.import_module(f"fsjf.{package}")
    assert set(module._LAZY) == set(module.__all__)
    assert set(module.__all__) <= set(dir(module))
    for name in module.__all__:
        assert getattr(module, name) is getattr(importlib.import_module(module._LAZY[name]), name)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        module.not_a_name  # noqa: B018
