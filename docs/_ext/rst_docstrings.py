"""A griffe extension for the API reference: fsjf's docstrings are Google style with a few
reStructuredText habits (Sphinx roles, ``Example::`` literal blocks, double backquotes).
This turns them into Markdown before mkdocstrings parses them, so the pages read cleanly:

- ``:func:`~fsjf.x.y``` and the other roles become a cross-reference where the target is
  in the API reference (a name of ``fsjf.__all__``), else an inline code span;
- a paragraph ending in ``::`` followed by an indented block becomes a fenced code block;
- ````code```` becomes ```code```;
- grouped entries of an ``Args:`` or ``Raises:`` section (``robot, partition: ...``, the
  house style) become one entry per name, and a ``Raises:`` section written as prose
  (``As simulate_torque, plus ...``) becomes a paragraph, so griffe's Google parser reads
  every section without a warning;
- an attribute documented by Sphinx's ``#:`` comments above it gets them as its docstring.

Only the docs build uses it; the docstrings in fsjf/ are not touched.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const|term|ref):`(~?)([^`<]+?)`")

API = Path(__file__).resolve().parents[1] / "api"

#: The objects the API reference documents, from its ``::: path`` lines: name -> path.
_DOCUMENTED: dict[str, str] = {}


def _documented() -> dict[str, str]:
    if not _DOCUMENTED:
        for page in sorted(API.glob("*.md")):
            for path in re.findall(r"^::: ([\w.]+)", page.read_text(), flags=re.MULTILINE):
                _DOCUMENTED[path.rsplit(".", 1)[-1]] = path
    return _DOCUMENTED


def _role(match: re.Match) -> str:
    """A cross-reference where the target is documented, else a code span."""
    tilde, target = match.groups()
    target = target.strip().rstrip("()")
    shown = target.rsplit(".", 1)[-1] if tilde else target
    last = target.rsplit(".", 1)[-1]
    path = _documented().get(last)
    if path and (target == last or target.startswith("fsjf.")):
        return f"[`{shown}`][{path}]"
    return f"`{shown}`"


def _literal_blocks(text: str) -> str:
    lines = text.split("\n")
    out: list[str] = []
    k = 0
    while k < len(lines):
        line = lines[k]
        if line.rstrip().endswith("::") and not line.strip().startswith(">>>"):
            indent = len(line) - len(line.lstrip())
            j = k + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            block_end = j
            while block_end < len(lines) and (
                not lines[block_end].strip()
                or len(lines[block_end]) - len(lines[block_end].lstrip()) > indent
            ):
                block_end += 1
            if j < block_end:
                head = line.rstrip()[:-1]  # "Example::" -> "Example:"
                if head.strip() in ("Example:", "Examples:"):
                    head = head.replace("Example", "For example").replace("Examples", "For example")
                body = textwrap.dedent("\n".join(lines[j:block_end])).strip("\n")
                pad = " " * indent
                out += [head, "", pad + "```python"]
                out += [pad + b if b else "" for b in body.split("\n")]
                out += [pad + "```", ""]
                k = block_end
                continue
        out.append(line)
        k += 1
    return "\n".join(out)


SECTION = re.compile(r"^(\s*)(Args|Arguments|Parameters|Raises|Attributes):\s*$")
NAMES = re.compile(r"^([A-Za-z_*][\w.*]*(?:\s*,\s*[A-Za-z_*][\w.*]*)*)\s*(?:\([^)]*\))?\s*:(\s|$)")


def _items(lines: list[str]) -> list[list[str]]:
    """The entries of a section body: a line at the body's indent and the deeper ones after it."""
    base = len(lines[0]) - len(lines[0].lstrip())
    items: list[list[str]] = []
    for line in lines:
        if line.strip() and len(line) - len(line.lstrip()) <= base:
            items.append([line])
        else:
            items[-1].append(line)
    return items


def _entries(item: list[str]) -> list[list[str]] | None:
    """One entry per name of a (possibly grouped) entry, or None when it is not one."""
    head, rest = item[0], item[1:]
    while head.rstrip().endswith(",") and rest and ":" not in head:  # names over two lines
        head = head.rstrip() + " " + rest.pop(0).strip()
    match = NAMES.match(head.strip())
    if not match:
        return None
    names = [n.strip() for n in match.group(1).split(",")]
    if len(names) == 1:
        return [[head, *rest]]
    indent = head[: len(head) - len(head.lstrip())]
    description = head.strip()[match.end(1) :]
    entries = [[indent + names[0] + description, *rest]]
    for name in names[1:]:
        entries.append([f"{indent}{name}: see `{names[0]}`." if rest else indent + name + description])
    return entries


def _sections(text: str) -> str:
    lines = text.split("\n")
    out: list[str] = []
    k = 0
    while k < len(lines):
        match = SECTION.match(lines[k])
        if not match:
            out.append(lines[k])
            k += 1
            continue
        indent, title = len(match.group(1)), match.group(2)
        j = k + 1
        while j < len(lines) and (not lines[j].strip() or len(lines[j]) - len(lines[j].lstrip()) > indent):
            j += 1
        body = lines[k + 1 : j]
        while body and not body[-1].strip():
            body.pop()
        if not body:
            out.append(lines[k])
            k += 1
            continue
        entries = [_entries(item) for item in _items(body)]
        if all(e is not None for e in entries):
            out.append(lines[k])
            out += [line for group in entries for entry in group for line in entry]
        else:  # prose: a paragraph, not a section griffe would misread
            prose = " ".join(line.strip() for line in body if line.strip())
            out.append(f"{match.group(1)}*{title}:* {prose}")
        out += lines[k + 1 + len(body) : j]
        k = j
    return "\n".join(out)


def markdown_docstring(text: str) -> str:
    """The docstring ``text`` with its reStructuredText habits turned into Markdown."""
    text = ROLE.sub(_role, text)
    text = re.sub(r"``([^`]+?)``", r"`\1`", text)
    return _sections(_literal_blocks(text))


def _sphinx_comment(obj) -> str:
    """The ``#:`` comment lines right above an attribute's assignment, as text."""
    try:
        lines = Path(obj.filepath).read_text().splitlines()
    except (OSError, TypeError):
        return ""
    k = obj.lineno - 2
    comment: list[str] = []
    while k >= 0 and lines[k].strip().startswith("#:"):
        comment.insert(0, lines[k].strip()[2:].strip())
        k -= 1
    return "\n".join(comment)


class RstDocstrings(griffe.Extension):
    """Rewrite every docstring once the tree is loaded."""

    def on_object(self, *, obj, **kwargs) -> None:
        if obj.is_attribute and obj.docstring is None:
            comment = _sphinx_comment(obj)
            if comment:
                obj.docstring = griffe.Docstring(comment, parent=obj)
        if obj.docstring is not None:
            obj.docstring.value = markdown_docstring(obj.docstring.value)
