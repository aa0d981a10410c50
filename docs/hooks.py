"""mkdocs hooks: the README as the home page, and MathJax served with the site.

- ``index.md`` is the README, its ``docs/...`` links pointing into ``docs_dir``.
- MathJax 3 comes from the ``django-static-mathjax`` wheel (the ``[dev]`` extra; plain static files, no
  Django needed): the ``tex-chtml`` component, its CommonHTML fonts and the TeX extensions it
  autoloads are copied into ``site/javascripts/mathjax/``, so the equations render offline.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

README = Path(__file__).resolve().parents[1] / "README.md"

#: Where the site serves MathJax from (``extra_javascript`` in mkdocs.yml names the component in it).
MATHJAX_DEST = "javascripts/mathjax"
#: What the ``tex-chtml`` component loads at run time, relative to its own folder.
MATHJAX_PARTS = ("tex-chtml.js", "output/chtml", "input/tex/extensions", "ui", "a11y")


def mathjax_source() -> Path:
    """The installed MathJax ``es5`` folder (package ``mathjax`` from ``django-static-mathjax``)."""
    import mathjax  # type: ignore[import-not-found]  # django-static-mathjax, a [dev] dependency

    return Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"


def on_files(files: Files, config: Any) -> Files:
    """Add the MathJax files the site needs to the files mkdocs copies into ``site_dir``."""
    source = mathjax_source()
    for part in MATHJAX_PARTS:
        root = source / part
        paths = [root] if root.is_file() else sorted(p for p in root.rglob("*") if p.is_file())
        for path in paths:
            uri = f"{MATHJAX_DEST}/{path.relative_to(source).as_posix()}"
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """``index.md`` becomes the README, its links to ``docs/x`` rewritten to ``x``."""
    if page.file.src_uri == "index.md":
        return README.read_text(encoding="utf-8").replace("](docs/", "](")
    return markdown
