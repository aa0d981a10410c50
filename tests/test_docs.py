"""The documentation site's build-time pieces: roles as links, doctests as code, every module on a page.

The site itself is built by CI (``mkdocs build --strict``); these tests pin what that build relies on
without running it: the griffe extension on a small package written here, the API pages against the
modules on disk, and MathJax served from the site rather than a CDN.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import textwrap
from pathlib import Path
from types import ModuleType

import griffe
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("allocators", "qpso", "plant", "controllers", "estimation", "closedloop", "benchmarks")
PACKAGES += ("auv_alloc",)


def load_docs_module(name: str) -> ModuleType:
    """``docs/<name>.py`` (the docs folder is not a package)."""
    spec = importlib.util.spec_from_file_location(f"docs_{name}", ROOT / "docs" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


numpydoc = load_docs_module("griffe_numpydoc")


@pytest.fixture()
def package(tmp_path: Path) -> griffe.Module:
    """A two-module package whose docstrings use Sphinx roles, loaded with the extension."""
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "__init__.py").write_text(
        textwrap.dedent('''\
            """The package: :class:`Thing` and :func:`~pkg.base.helper`.

            >>> import pkg
            >>> pkg.Thing()
            Thing()
            """
            from pkg.base import Thing, helper
            ''')
    )
    (root / "base.py").write_text(
        textwrap.dedent('''\
            """The base module."""
            import numpy as np


            def helper() -> None:
                """See :meth:`Thing.go`, :data:`np.pi`, :class:`the thing <Thing>` and :func:`missing`."""


            class Thing:
                """A thing; :meth:`go` moves it.

                Examples
                --------
                >>> Thing().go()
                """

                def go(self) -> None:
                    """Calls :func:`helper`; see :mod:`pkg`."""
            ''')
    )
    extensions = griffe.load_extensions(numpydoc.NumpydocForMarkdown)
    return griffe.load("pkg", search_paths=[str(tmp_path)], extensions=extensions, docstring_parser="numpy")


def references(text: str) -> list[tuple[str, str]]:
    """(identifier, title) of each autorefs reference in ``text``."""
    pattern = r'<autoref identifier="([^"]+)" optional><code>([^<]+)</code></autoref>'
    return re.findall(pattern, text)


def test_roles_become_references_to_the_full_path_through_imports(package: griffe.Module) -> None:
    assert references(package.docstring.value) == [("pkg.base.Thing", "Thing"), ("pkg.base.helper", "helper")]


def test_roles_resolve_in_class_scope_and_keep_explicit_titles(package: griffe.Module) -> None:
    thing = package["base.Thing"]
    assert references(thing.docstring.value) == [("pkg.base.Thing.go", "go")]
    assert references(thing.members["go"].docstring.value) == [("pkg.base.helper", "helper"), ("pkg", "pkg")]
    assert references(package["base.helper"].docstring.value) == [
        ("pkg.base.Thing.go", "Thing.go"),
        ("numpy.pi", "np.pi"),  # an import followed: a link only where numpy is rendered, else code
        ("pkg.base.Thing", "the thing"),
        ("missing", "missing"),  # nothing defines it: optional, so plain code, never a broken link
    ]


def test_no_role_is_left_literal(package: griffe.Module) -> None:
    assert ":class:`" not in package.docstring.value
    for path in ("base", "base.Thing", "base.Thing.go", "base.helper"):
        obj = package[path]
        assert ":func:`" not in obj.docstring.value and ":class:`" not in obj.docstring.value


def test_bare_doctests_are_fenced_and_examples_sections_left_to_the_parser(package: griffe.Module) -> None:
    assert "```pycon\n>>> import pkg\n>>> pkg.Thing()\nThing()\n```" in package.docstring.value
    thing = package["base.Thing"]
    assert "```" not in thing.docstring.value
    examples = [s for s in thing.docstring.parsed if s.kind is griffe.DocstringSectionKind.examples]
    assert len(examples) == 1


def test_fences_already_in_a_docstring_are_not_fenced_again() -> None:
    text = "Intro.\n\n```python\n>>> 1\n```\n"
    assert numpydoc.fence_doctests(text) == text


def api_directives() -> dict[str, bool]:
    """Each ``::: name`` on an API page, and whether it renders its submodules."""
    directives: dict[str, bool] = {}
    for page in (ROOT / "docs" / "api").rglob("*.md"):
        for block in re.split(r"\n(?=::: )", page.read_text()):
            if match := re.match(r"::: (\S+)", block):
                directives[match[1]] = "show_submodules: true" in block
    return directives


def modules_on_disk() -> list[str]:
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if parts[-1] != "__main__":
                names.append(".".join(parts))
    return names


def test_every_module_is_on_an_api_page() -> None:
    directives = api_directives()

    def shown(module: str) -> bool:
        return module in directives or any(
            module.startswith(f"{name}.") and whole for name, whole in directives.items()
        )

    missing = [module for module in modules_on_disk() if not shown(module)]
    assert not missing, f"add these modules to a page under docs/api/: {missing}"


def nav_pages(node: object) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [page for value in node.values() for page in nav_pages(value)]
    if isinstance(node, list):
        return [page for item in node for page in nav_pages(item)]
    return []


def test_every_package_has_api_pages_in_the_nav_including_estimation() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    pages = nav_pages(config["nav"])
    api_pages = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs" / "api").rglob("*.md")}
    assert api_pages <= set(pages)
    for package in PACKAGES:
        assert any(page.startswith((f"api/{package}/", f"api/{package}.md")) for page in pages), package


def test_mathjax_is_served_with_the_site_not_from_a_cdn() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    scripts = config["extra_javascript"]
    assert not [s for s in scripts if "://" in s]
    assert config["theme"].get("highlightjs") is False  # the theme's highlight.js is a CDN script too
    hooks = load_docs_module("hooks")
    assert f"{hooks.MATHJAX_DEST}/startup.js" in scripts
    served = dict(hooks.mathjax_files())
    assert f"{hooks.MATHJAX_DEST}/startup.js" in served and f"{hooks.MATHJAX_DEST}/core.js" in served
    # no network address in what the site serves (the combined tex-chtml.js bundles a speech engine
    # that fetches its maps from cdn.jsdelivr.net)
    for uri, path in served.items():
        if path.suffix == ".js":
            assert not re.search(r"https?://[^\s\"']*(cdn|jsdelivr|unpkg|cloudflare)", path.read_text()), uri


#: Node loads the served MathJax from a folder laid out as the site's (argv[2]), with the wheel's liteDOM
#: adaptor in place of a browser's DOM (argv[3]), and typesets TeX that needs two autoloaded extensions.
TYPESET_IN_NODE = r"""
const site = process.argv[2], adaptor = process.argv[3];
global.MathJax = {
  loader: {
    paths: { mathjax: site },
    source: { "adaptors/liteDOM": adaptor },
    load: ["adaptors/liteDOM", "input/tex", "output/chtml"],
    require: require,
  },
  startup: { typeset: false },
};
require(site + "/startup.js");
MathJax.startup.promise
  .then(() => MathJax.tex2chtmlPromise(
    "\\|T\\|_\\infty \\le 1, \\boldsymbol{\\tau} \\cancel{x} \\tag{12}", { display: true }
  ))
  .then((node) => {
    const html = MathJax.startup.adaptor.outerHTML(node);
    console.log(html.includes("mjx-container") && !html.includes("merror") ? "typeset" : html);
  })
  .catch((error) => console.log(error.message));
"""


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run MathJax without a browser")
def test_the_served_mathjax_loads_its_components_and_extensions_from_the_site_alone(tmp_path) -> None:
    hooks = load_docs_module("hooks")
    for uri, path in hooks.mathjax_files():
        target = tmp_path / uri
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    adaptor = hooks.mathjax_source() / "adaptors" / "liteDOM.js"
    site = tmp_path / hooks.MATHJAX_DEST
    done = subprocess.run(
        ["node", "-e", TYPESET_IN_NODE, "-", str(site), str(adaptor)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.stdout.strip() == "typeset", done.stdout + done.stderr


def test_every_table_of_a_page_is_wrapped_in_a_container_that_scrolls_sideways() -> None:
    hooks = load_docs_module("hooks")
    html = "<p>a</p><table><tr><td>1</td></tr></table><p>b</p><table class='x'>\n<tr><td>2</td></tr></table>"
    wrapped = hooks.on_page_content(html, None, None, None)
    assert wrapped.count('<div class="table-scroll"><table') == 2 and wrapped.count("</table></div>") == 2
    css = (ROOT / "docs" / "css" / "extra.css").read_text()
    assert re.search(r"\.table-scroll \{[^}]*overflow-x: auto", css)
