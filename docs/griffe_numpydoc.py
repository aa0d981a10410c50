"""Griffe extension: the docstrings' Sphinx roles and bare doctests, rendered by mkdocstrings.

The docstrings are numpydoc written for Sphinx: ``:func:`create```, ``:class:`~plant.Vehicle```,
``:meth:`prepare```, and ``>>>`` examples in module docstrings outside an ``Examples`` section.
mkdocstrings renders Markdown, where the roles show literally and the doctests run together as one
paragraph. This extension rewrites each docstring when its package has loaded, before mkdocstrings
parses it; the source files stay as they are.

- A role becomes an optional autorefs cross-reference, ``<autoref identifier="full.path"
  optional><code>title</code></autoref>``: a link where the object is rendered on some page, plain code
  where it is not (numpy's, matplotlib's and private objects), never a broken link or a build warning.
  A bare name is looked up as Sphinx's Python domain does: the object's own members, then each
  enclosing class and module, following imports to where the name is defined; a dotted name is
  looked up the same way by its first part, else taken as a full path. ``~`` shows the last part only;
  ``title <target>`` is honoured.
- A run of ``>>>`` lines and their output, outside an ``Examples`` section (which mkdocstrings already
  renders as code), becomes a fenced ``pycon`` block.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

#: A Sphinx Python-domain role: ``:func:`x```, ``:py:class:`~a.B```, ``:meth:`title <a.B.m>```.
ROLE = re.compile(r":(?:py:)?(?:func|class|data|meth|mod|attr|obj|exc|const|type):`(?P<body>[^`]+)`")
EXPLICIT_TITLE = re.compile(r"^(?P<title>.+?)\s*<(?P<target>[^<>]+)>$")
FENCE = re.compile(r"^\s*(```|~~~)")
DOCTEST = re.compile(r"^(?P<indent>\s*)>>>( |$)")
UNDERLINE = re.compile(r"^\s*-{3,}\s*$")


def resolve(name: str, scope: griffe.Object | None) -> str:
    """The full path ``name`` refers to from ``scope``, or ``name`` itself where no scope defines it.

    The first dotted part is looked up in ``scope``'s members, then its parents' (a class, its module,
    the package); an import is followed to the path it imports, so ``Vehicle`` in a module that does
    ``from plant.vehicles.base import Vehicle`` gives ``plant.vehicles.base.Vehicle``.
    """
    head, _, rest = name.partition(".")
    while scope is not None:
        member = scope.members.get(head) if not scope.is_alias else None
        if member is not None:
            base = member.target_path if member.is_alias else member.path
            return f"{base}.{rest}" if rest else base
        scope = scope.parent
    return name


def crossref(body: str, scope: griffe.Object | None) -> str:
    """The autorefs reference (inline HTML) for one role's body, e.g. ``~allocators.base.Allocator``."""
    explicit = EXPLICIT_TITLE.match(body)
    target = explicit["target"] if explicit else body
    target = target.strip().lstrip("!")
    short = target.startswith("~")
    target = target.lstrip("~.")
    shown = target.rsplit(".", 1)[-1] if short else target
    title = explicit["title"] if explicit else shown
    identifier = resolve(target, scope)
    return (
        f'<autoref identifier="{html.escape(identifier, quote=True)}" optional>'
        f"<code>{html.escape(title)}</code></autoref>"
    )


def fence_doctests(text: str) -> str:
    """``text`` with each bare run of ``>>>`` lines (and the output under it) inside a ``pycon`` fence.

    Runs inside an ``Examples`` section, or already inside a fence, are left alone.
    """
    lines = text.split("\n")
    out: list[str] = []
    section = ""
    in_fence = False
    i = 0
    while i < len(lines):
        line = lines[i]
        if FENCE.match(line):
            in_fence = not in_fence
        elif not in_fence and i + 1 < len(lines) and UNDERLINE.match(lines[i + 1]) and line.strip():
            section = line.strip().lower()
        doctest = DOCTEST.match(line)
        if doctest and not in_fence and section != "examples":
            indent = doctest["indent"]
            out.append(f"{indent}```pycon")
            while i < len(lines) and lines[i].strip():
                out.append(lines[i])
                i += 1
            out.append(f"{indent}```")
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


def rewrite(text: str, scope: griffe.Object | None) -> str:
    """One docstring, its roles as cross-references and its bare doctests fenced."""
    return ROLE.sub(lambda match: crossref(match["body"], scope), fence_doctests(text))


class NumpydocForMarkdown(griffe.Extension):
    """Rewrites every docstring of a package once it has loaded (see the module docstring)."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Walk the package's own objects (not the aliases, whose docstrings are their targets')."""
        pending: list[griffe.Object] = [pkg]
        while pending:
            obj = pending.pop()
            if obj.docstring is not None:
                obj.docstring.value = rewrite(obj.docstring.value, obj)
            pending.extend(member for member in obj.members.values() if not member.is_alias)
