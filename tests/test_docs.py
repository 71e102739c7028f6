"""The documentation: the docstring examples run, and the Sphinx build
(warnings as errors, notebooks executed) shows every public name and
every notebook's figures.

The build runs once per test session in a subprocess, as
``python -m sphinx -W -b html <copy of docs> <tmp>/html``, into a fresh
directory: the pages with code cells are executed by it, the notebooks
are those the notebook tests executed (one execution each per session).
Its tests are marked ``docs``: ``pytest -m 'not docs'`` leaves them out
where the docs extra is not installed.
"""

import doctest
import importlib
import os
import pathlib
import pkgutil
import re
import shutil
import subprocess
import sys
import zlib

import nbformat
import pytest

import adsc_control

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

#: What the build needs: the ``docs`` extra.
DOCS_PACKAGES = ("sphinx", "myst_nb", "numpydoc", "furo")


# -- docstring examples -------------------------------------------------------

def package_modules():
    """Every module of the package (``__main__`` aside: importing it runs
    the command line)."""
    names = ["adsc_control"] + [
        info.name for info in pkgutil.walk_packages(
            adsc_control.__path__, "adsc_control.",
            onerror=lambda name: None)]
    return sorted(n for n in names if not n.endswith("__main__"))


@pytest.mark.parametrize("name", package_modules())
def test_docstring_examples(name):
    try:
        module = importlib.import_module(name)
    except ImportError as exc:          # an optional dependency (numba)
        pytest.skip(f"{name} does not import: {exc}")
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report = []
    for test in finder.find(module, name):
        if test.examples:
            runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


def test_docstring_examples_exist():
    """The package documents itself by example (a guard against a finder
    that silently finds nothing)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    count = sum(len(t.examples) for name in ("adsc_control.cases",
                                             "adsc_control.faults",
                                             "adsc_control.explore")
                for t in finder.find(importlib.import_module(name)))
    assert count >= 10


# -- the build ----------------------------------------------------------------

def build(fn):
    """Mark a test of the built HTML: ``docs`` (it needs the docs extra) and
    the xdist group of the notebook runs it renders."""
    return pytest.mark.docs(pytest.mark.xdist_group("notebooks")(fn))


@pytest.fixture(scope="module")
def html(tmp_path_factory, notebook_runs):
    """Build the docs once, warnings as errors; the HTML directory.

    The build reads a copy of docs/ whose notebooks/ holds the notebooks
    as the notebook tests executed them (conftest.py's ``notebook_runs``),
    and myst-nb is told not to execute them again; the pages with code
    cells are executed by the build as usual.
    """
    missing = [p for p in DOCS_PACKAGES
               if importlib.util.find_spec(p) is None]
    if missing:
        pytest.fail(f"building the docs needs {missing}: install the docs "
                    f"extra, pip install -e '.[docs]' (or leave these tests "
                    f"out: pytest -m 'not docs')")
    work = tmp_path_factory.mktemp("docs")
    source = work / "src"
    shutil.copytree(DOCS, source, symlinks=True,
                    ignore=shutil.ignore_patterns("_build", "notebooks"))
    failed = notebook_runs.write_all(source / "notebooks")
    assert not failed, f"notebooks that fail to execute: {failed}"
    out = work / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html",
         str(source), str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
        env=dict(os.environ, ADSC_DOCS_NOTEBOOKS_EXECUTED="1"))
    assert proc.returncode == 0, (
        f"sphinx -W failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n"
        f"{proc.stderr[-6000:]}")
    return out


def inventory(html):
    """``{name: type}`` of the objects in the build's objects.inv."""
    raw = (html / "objects.inv").read_bytes()
    body = zlib.decompress(raw.split(b"\n", 4)[4]).decode()
    entries = {}
    for line in body.splitlines():
        m = re.match(r"(\S+) (\S+) -?\d+ ", line)
        if m:
            entries.setdefault(m.group(1), set()).add(m.group(2))
    return entries


def public_modules():
    """Public modules: no component starting with '_'."""
    return [n for n in package_modules()
            if not any(p.startswith("_") for p in n.split("."))]


def public_names(module):
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [n for n, v in vars(module).items() if not n.startswith("_")
            and getattr(v, "__module__", None) == module.__name__]


@build
def test_index_exists(html):
    assert (html / "index.html").is_file()
    text = (html / "index.html").read_text()
    for page in ("getting_started", "method", "theory", "blocks/index",
                 "diagram", "cases", "faults", "engines", "sweeps", "tune",
                 "baselines", "explorer", "notebooks", "api/index"):
        assert (html / f"{page}.html").is_file(), page
        assert f'href="{page}.html"' in text, page


@build
def test_every_public_name_is_in_the_api_reference(html):
    inv = inventory(html)
    documented = {}
    for name, kinds in inv.items():
        if any(k.startswith("py:") for k in kinds):
            documented.setdefault(name.rsplit(".", 1)[-1], set()).add(name)
    missing = []
    for modname in public_modules():
        assert "py:module" in inv.get(modname, ()), \
            f"module {modname} is not in the API reference"
        module = importlib.import_module(modname)
        for name in public_names(module):
            obj = getattr(module, name)
            if isinstance(obj, type(module)):     # a submodule
                continue
            homes = [full for full in documented.get(name, ())
                     if getattr(importlib.import_module(
                         full.rsplit(".", 1)[0]) if full.rsplit(".", 1)[0]
                         in sys.modules else None, name, None) is obj]
            if not homes:
                missing.append(f"{modname}.{name}")
    assert not missing, f"public names not in the API reference: {missing}"


def images_declared(path):
    """Images a notebook's figure cells declare (tests/test_notebooks)."""
    nb = nbformat.read(path, as_version=4)
    return sum(int(c.metadata.get("images", 1)) for c in nb.cells
               if c.cell_type == "code"
               and "figure" in c.metadata.get("tags", []))


def page_images(page):
    return len(re.findall(r'<img [^>]*src="[^"]*_images/', page.read_text()))


@build
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_notebook_page_shows_its_figures(html, path):
    page = html / "notebooks" / f"{path.stem}.html"
    assert page.is_file(), f"no page for {path.name}"
    assert page_images(page) >= images_declared(path) >= 1
    assert 'class="output traceback' not in page.read_text()


@build
def test_block_and_case_pages_show_a_plot(html):
    for page in sorted((html / "blocks").glob("*.html")) + [
            html / "cases.html"]:
        if page.name == "index.html":
            continue
        assert page_images(page) >= 1, page.name


@build
def test_method_page_restates_the_equations(html):
    text = (html / "method.html").read_text()
    for piece in ("Typos resolved", "Stability conditions", "tau2",
                  "explosion of"):
        assert piece in text, piece


def test_docs_point_only_at_files_in_the_repo():
    """No source page names a file outside the repository."""
    sources = [p for p in DOCS.rglob("*") if p.suffix in (".md", ".rst",
                                                          ".py")
               and "_build" not in p.parts and "notebooks" not in p.parts]
    assert sources
    for path in sources:
        text = path.read_text()
        for bad in ("SPEC.md", "DESIGN.md", "paper.md", "/work/", "shared/"):
            assert bad not in text, f"{path.relative_to(ROOT)} names {bad}"


# -- offline: no remote script, stylesheet or image; maths as MathML ----------

#: An element that makes the browser fetch: its URL attribute.
FETCHES = re.compile(r'<(script|link|img|iframe|source)\b[^>]*?\b(src|href)='
                     r'["\']([^"\']*)["\']', re.I)
REMOTE = re.compile(r"^(?:[a-z][a-z0-9+.-]*:)?//", re.I)


def remote_fetches(text):
    """The remote URLs an HTML page (or CSS, for ``url(...)`` and
    ``@import``) loads; anchors (``<a href>``) are not fetched."""
    found = [url for tag, attr, url in FETCHES.findall(text)
             if REMOTE.match(url)
             and not (tag.lower() == 'link' and re.search(
                 r'rel=["\']?(?:canonical|alternate|next|prev)',
                 text[text.find(url) - 200:text.find(url)]))]
    found += [url for url in re.findall(
        r'(?:url\(\s*["\']?|@import\s+["\'])([^"\')\s]+)', text)
        if REMOTE.match(url)]
    return found


def test_the_remote_scan_finds_a_cdn_script():
    page = ('<script defer src="https://cdn.jsdelivr.net/npm/mathjax@4/'
            'tex-mml-chtml.js"></script><link rel="stylesheet" '
            'href="//fonts.example/x.css"><a href="https://x.org">x</a>'
            '<script src="_static/local.js"></script>')
    assert remote_fetches(page) == [
        "https://cdn.jsdelivr.net/npm/mathjax@4/tex-mml-chtml.js",
        "//fonts.example/x.css"]
    assert remote_fetches("@font-face{src:url('https://f.example/a.woff')}"
                          ) == ["https://f.example/a.woff"]


@build
def test_built_pages_load_nothing_remote(html):
    files = [p for p in html.rglob("*") if p.suffix in (".html", ".css",
                                                        ".js")]
    assert any(p.suffix == ".html" for p in files)
    remote = {str(p.relative_to(html)): remote_fetches(p.read_text(
        errors="replace")) for p in files}
    remote = {k: v for k, v in remote.items() if v}
    assert not remote, f"pages that load from the network: {remote}"


@build
def test_maths_is_mathml_in_the_page(html):
    text = (html / "method.html").read_text()
    assert text.count("<math") >= 20
    assert "\\begin{" not in text and "\\frac" not in text


def test_a_formula_mathml_cannot_show_fails_the_build():
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        import mathml
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    from sphinx.errors import ExtensionError

    class Node:
        source, line = "method.md", 12

    assert "<math" in mathml.to_mathml(None, Node(), r"\frac{a}{b}", True)
    with pytest.raises(ExtensionError, match=r"method\.md:12.*\\nosuch"):
        mathml.to_mathml(None, Node(), r"\nosuch x", False)
