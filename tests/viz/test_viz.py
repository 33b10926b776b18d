"""fsjf.viz, the package: it re-exports every public name its modules define, as the rest
of fsjf, the scripts and the browser tests use them (``fsjf.viz.<name>``)."""

from __future__ import annotations

import ast
from pathlib import Path

import fsjf.errors
import fsjf.viz
from fsjf.viz import live, page, replay_data, scene, stored_urdf

#: Names used as ``fsjf.viz.<name>`` outside the package (fsjf/commands/view.py,
#: fsjf/scenarios/runner.py, tests/test_browser.py, tests/browser_util.py).
USED_ELSEWHERE = {"ArmScene", "LiveViewer", "load_replay", "play", "robot_for_result", "write_replay_html"}


def defined_names(module) -> set[str]:
    """Public names bound at the top level of ``module``'s source (def, class, assignment)."""
    names = set()
    for node in ast.parse(Path(module.__file__).read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
    return {name for name in names if not name.startswith("_")}


#: Errors of the one hierarchy in fsjf/errors.py that fsjf.viz re-exports for its users.
REEXPORTED_ERRORS = {"ViewerError"}


def test_package_reexports_every_public_name_of_its_modules():
    modules = (replay_data, scene, page, live, stored_urdf)
    defined = {name for module in modules for name in defined_names(module)}
    assert sorted(fsjf.viz.__all__) == sorted(defined | REEXPORTED_ERRORS)
    for name in REEXPORTED_ERRORS:
        assert getattr(fsjf.viz, name) is getattr(fsjf.errors, name)
    assert USED_ELSEWHERE <= set(fsjf.viz.__all__)
    for module in modules:
        for name in defined_names(module):
            assert getattr(fsjf.viz, name) is getattr(module, name), (module.__name__, name)
