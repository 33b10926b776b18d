"""The package's import graph: no circles, and imports point down the layers of ``fsjf.LAYERS``.

The graph is read from the source with :mod:`ast` (every ``import`` statement, at any depth,
including those under ``if TYPE_CHECKING:``), so nothing is imported to build it.  Checked:

- no circle between modules (anywhere, also inside a package);
- no circle between the top-level subpackages (``fsjf.robot``, ``fsjf.coupling``, ...);
- every import between two top-level parts goes to a strictly lower layer (siblings of one
  layer, such as ``analysis`` and ``motion``, may not import each other).

``fsjf/__init__.py`` and ``fsjf/__main__.py`` are the front door: they may import any layer,
and no module of the package may import them (``from fsjf import X`` names a submodule).
"""

from __future__ import annotations

import ast
import re
import textwrap
from pathlib import Path

import pytest
import tomllib

import fsjf

PACKAGE_DIR = Path(fsjf.__file__).resolve().parent
#: Packages installed into fsjf from elsewhere (pyproject's package-dir): the robot files.
MAPPED = {"fsjf.robots": PACKAGE_DIR.parent / "robots" / "__init__.py"}
FRONT_DOOR = {"fsjf", "fsjf.__main__"}


def module_names(package_dir: Path, package: str) -> dict[str, Path]:
    """``{dotted module name: file}`` for every ``.py`` file below ``package_dir``."""
    out = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(package_dir).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([package, *parts])] = path
    return out


def _is_package(name: str, modules: dict[str, Path]) -> bool:
    return name in modules and modules[name].name == "__init__.py"


def _resolve(node: ast.ImportFrom, importer: str, modules: dict[str, Path]) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".")
    if not _is_package(importer, modules):
        base = base[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(
    package_dir: Path, package: str, mapped: dict[str, Path] | None = None
) -> dict[str, set[str]]:
    """``{module: modules of the package it imports}`` (edges to the package's own modules only).

    ``mapped``: further ``{module name: file}`` that belong to the package (package-dir mappings).
    """
    modules = {**module_names(package_dir, package), **(mapped or {})}
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(node, name, modules)
                # `from pkg import sub` imports the submodule pkg.sub where there is one
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for target in targets:
                while target and target not in modules:  # `import a.b.c` of a function-less path
                    target = target.rpartition(".")[0]
                if target and target != name:
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One circle ``[a, b, ..., a]`` of ``graph``, or ``None`` (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    for start in sorted(graph):
        if state.get(start):
            continue
        stack = [(start, iter(sorted(graph[start])))]
        path = [start]
        state[start] = 1
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                state[node] = 2
                stack.pop()
                path.pop()
            elif state.get(child) == 1:
                return path[path.index(child) :] + [child]
            elif not state.get(child):
                state[child] = 1
                stack.append((child, iter(sorted(graph.get(child, ())))))
                path.append(child)
    return None


def top_part(module: str) -> str:
    """``fsjf.coupling.batch`` -> ``coupling``; ``fsjf.errors`` -> ``errors``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The module graph collapsed to top-level parts (front door left out)."""
    out: dict[str, set[str]] = {}
    for src, targets in graph.items():
        if src in FRONT_DOOR:
            continue
        out.setdefault(top_part(src), set())
        for dst in targets:
            if top_part(dst) != top_part(src):
                out[top_part(src)].add(top_part(dst))
    return out


def layer_violations(graph: dict[str, set[str]], layers) -> list[str]:
    """Every import that does not go to a strictly lower layer, as ``'a -> b'`` lines."""
    rank = {part: i for i, group in enumerate(layers) for part in group}
    bad = []
    for src, targets in sorted(graph.items()):
        if src in FRONT_DOOR:
            continue
        for dst in sorted(targets):
            if dst in FRONT_DOOR:
                bad.append(f"{src} -> {dst} (the front door is for users, not for the package)")
                continue
            a, b = top_part(src), top_part(dst)
            if a == b:
                continue
            if a not in rank or b not in rank:
                bad.append(f"{src} -> {dst} ({a if a not in rank else b!r} is in no layer of fsjf.LAYERS)")
            elif rank[b] >= rank[a]:
                bad.append(f"{src} -> {dst} ({a} is layer {rank[a]}, {b} is layer {rank[b]})")
    return bad


@pytest.fixture(scope="module")
def graph():
    return import_graph(PACKAGE_DIR, "fsjf", MAPPED)


def test_the_graph_sees_the_package(graph):
    # a reader that found nothing would pass every check below
    assert len(graph) > 40
    assert "fsjf.coupling.terms" in graph["fsjf.coupling.second_order"]
    assert "fsjf.robot.model" in graph["fsjf.coupling.partition"]


def test_no_module_circle(graph):
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_no_package_circle(graph):
    cycle = find_cycle(package_graph(graph))
    assert cycle is None, " -> ".join(cycle)


def test_imports_point_down_the_layers(graph):
    assert layer_violations(graph, fsjf.LAYERS) == []


def test_every_part_of_the_package_has_a_layer(graph):
    named = {part for group in fsjf.LAYERS for part in group}
    parts = {top_part(m) for m in graph if m not in FRONT_DOOR}
    assert parts <= named, parts - named


def test_the_docstring_lists_the_layers_in_order():
    listed = re.findall(r"^\d+\. (.+?):", fsjf.__doc__, flags=re.MULTILINE)
    in_doc = [tuple(re.findall(r"``(\w+)``", line)) for line in listed]
    assert [sorted(g) for g in in_doc] == [sorted(g) for g in fsjf.LAYERS]


def test_top_level_stays_small_and_modules_short():
    top = [p.name for p in PACKAGE_DIR.glob("*.py")]
    assert len(top) <= 8, top
    long = {
        str(p.relative_to(PACKAGE_DIR)): n
        for p in PACKAGE_DIR.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > 450
    }
    assert long == {}


# -- the checks can fail: a throwaway package with a circle and an upward import ---------
def _write_package(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / "demo" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    return root / "demo"


def test_a_module_circle_is_found(tmp_path):
    pkg = _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "low/__init__.py": "",
            "low/a.py": "from demo.low.b import f\n",
            "low/b.py": "def f():\n    from demo.low import a  # a lazy import is a circle too\n",
        },
    )
    cycle = find_cycle(import_graph(pkg, "demo"))
    assert cycle is not None and {"demo.low.a", "demo.low.b"} <= set(cycle)


def test_a_package_circle_and_an_upward_import_are_found(tmp_path):
    pkg = _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "low/__init__.py": "",
            "low/x.py": "from demo.high.y import g\n",
            "high/__init__.py": "",
            "high/y.py": "from ..low.x import h\n",  # relative import, resolved
        },
    )
    graph = import_graph(pkg, "demo")
    assert find_cycle(graph) is not None  # x <-> y
    assert find_cycle(package_graph(graph)) in (["high", "low", "high"], ["low", "high", "low"])
    assert layer_violations(graph, (("low",), ("high",))) == [
        "demo.low.x -> demo.high.y (low is layer 0, high is layer 1)"
    ]


def test_siblings_may_not_import_each_other(tmp_path):
    pkg = _write_package(
        tmp_path,
        {
            "__init__.py": "",
            "a/__init__.py": "",
            "a/m.py": "import demo.b.n\n",
            "b/__init__.py": "",
            "b/n.py": "",
        },
    )
    graph = import_graph(pkg, "demo")
    assert find_cycle(graph) is None
    assert layer_violations(graph, (("a", "b"),)) == ["demo.a.m -> demo.b.n (a is layer 0, b is layer 0)"]


def test_every_subpackage_is_in_the_wheel():
    """pyproject's explicit ``packages`` list names every package of the tree: a package left
    out is missing from a non-editable install (fsjf.diagnosis and fsjf.identify were)."""
    listed = set(
        tomllib.loads((PACKAGE_DIR.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    tree = {name for name, path in module_names(PACKAGE_DIR, "fsjf").items() if path.name == "__init__.py"}
    assert tree - listed == set()
    assert listed - tree - set(MAPPED) == set()
