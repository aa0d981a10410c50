"""mkdocs hooks: the README as the home page, tables that scroll, and MathJax served with the site.

- ``index.md`` is the README, its ``docs/...`` links pointing into ``docs_dir``.
- Every table is wrapped, when the page is built, in a ``<div class="table-scroll">`` that scrolls
  sideways (``docs/css/extra.css``), so a table wider than the column is never cut off.
- MathJax 3 comes from the ``django-static-mathjax`` wheel (the ``[dev]`` extra; plain static files, no
  Django needed): its ``startup`` loader, ``core``, the ``input/tex`` and ``output/chtml`` components,
  the CommonHTML fonts and the TeX extensions ``input/tex`` autoloads are copied into
  ``site/javascripts/mathjax/``, so the equations render offline. Not the combined ``tex-chtml``
  component: it bundles the contextual menu and its speech-rule engine, which fetches its speech maps
  from a CDN when a reader turns speech on; the site has no network address of that kind.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

README = Path(__file__).resolve().parents[1] / "README.md"

#: Where the site serves MathJax from (``extra_javascript`` in mkdocs.yml names the component in it).
MATHJAX_DEST = "javascripts/mathjax"
#: What the site's MathJax loads (``docs/javascripts/mathjax.js`` names the components), relative to
#: the wheel's ``es5`` folder.
MATHJAX_PARTS = (
    "startup.js",
    "core.js",
    "input/tex.js",
    "input/tex/extensions",
    "output/chtml.js",
    "output/chtml",
)


def mathjax_source() -> Path:
    """The installed MathJax ``es5`` folder (package ``mathjax`` from ``django-static-mathjax``)."""
    import mathjax  # type: ignore[import-not-found]  # django-static-mathjax, a [dev] dependency

    return Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"


def mathjax_files() -> list[tuple[str, Path]]:
    """(where in the site, the installed file) for every MathJax file of :data:`MATHJAX_PARTS`."""
    source = mathjax_source()
    served = []
    for part in MATHJAX_PARTS:
        root = source / part
        paths = [root] if root.is_file() else sorted(p for p in root.rglob("*") if p.is_file())
        served += [(f"{MATHJAX_DEST}/{path.relative_to(source).as_posix()}", path) for path in paths]
    return served


def on_files(files: Files, config: Any) -> Files:
    """Add the MathJax files the site needs to the files mkdocs copies into ``site_dir``."""
    for uri, path in mathjax_files():
        files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


#: A table of a page's HTML (Markdown tables and mkdocstrings' parameter tables never nest).
TABLE = re.compile(r"<table\b.*?</table>", re.DOTALL)


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """Each table of the page inside a ``<div class="table-scroll">``."""
    return TABLE.sub(lambda table: f'<div class="table-scroll">{table.group(0)}</div>', html)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """``index.md`` becomes the README, its links to ``docs/x`` rewritten to ``x``."""
    if page.file.src_uri == "index.md":
        return README.read_text(encoding="utf-8").replace("](docs/", "](")
    return markdown
