"""The notebooks run top to bottom, show their figures, and point only at
files of the repository.

A code cell meant to show figures carries the cell tag ``figure`` and the
number of images it shows as ``metadata["images"]`` (default 1).

Each notebook is executed once per session (the ``notebook_runs`` fixture
of conftest.py); the docs build renders the same executed copies.
"""

import pathlib
import re

import nbformat
import pytest

ROOT = pathlib.Path(__file__).parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

#: A code cell that draws: a paper figure, or a pyplot figure or plot.
DRAWS = re.compile(r"\bfigures\.(?:figure_\d+|make_figure)\("
                   r"|\bplt\.(?:subplots|figure|plot)\(|\.(?:plot|semilogy)\(")
#: A file named in the text: a path ending in a known extension ...
FILE = re.compile(r"(?<![\w./:-])([\w./-]*\w\.(?:md|py|ipynb|json|png|txt|toml"
                  r"|csv|cfg|rst|pdf|html))\b")
#: ... or the target of a markdown link.
LINK = re.compile(r"\]\(([^)\s]+)\)")


def is_figure_cell(cell):
    return "figure" in cell.metadata.get("tags", [])


def images(cell):
    return sum("image/png" in o.get("data", {}) for o in cell.get("outputs", [])
               if o.get("output_type") in ("display_data", "execute_result"))


def test_all_notebooks_found():
    names = [nb.name for nb in NOTEBOOKS]
    for expected in ["01_case1.ipynb", "02_case2.ipynb", "03_case3.ipynb",
                     "04_swap_blocks.ipynb", "05_fault_gallery.ipynb"]:
        assert expected in names


@pytest.mark.xdist_group("notebooks")
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom(path, notebook_runs):
    nb = notebook_runs.executed(path)
    errors = [o for c in nb.cells if c.cell_type == "code"
              for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_cells_that_draw_are_tagged(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    drawing = [c for c in code if DRAWS.search(c.source)]
    if drawing:
        assert any(is_figure_cell(c) for c in code), (
            f"{path.name} draws figures but tags no cell 'figure'")
    untagged = [c.source.splitlines()[0] for c in drawing
                if not is_figure_cell(c)]
    assert not untagged, f"cells that draw without the tag: {untagged}"
    for c in code:
        if is_figure_cell(c):
            assert int(c.metadata.get("images", 1)) >= 1


@pytest.mark.xdist_group("notebooks")
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_figure_cells_show_their_images(path, notebook_runs):
    """Each tagged cell shows exactly its images (PNG) in a default kernel;
    no other cell shows any."""
    nb = notebook_runs.executed(path)
    for i, c in enumerate(nb.cells):
        if c.cell_type != "code":
            continue
        want = int(c.metadata.get("images", 1)) if is_figure_cell(c) else 0
        shown = images(c)
        texts = [o["data"].get("text/plain", "") for o in c.get("outputs", [])
                 if "data" in o and "image/png" not in o["data"]]
        assert shown == want, (
            f"{path.name} cell {i} ({c.source.splitlines()[0]!r}) shows "
            f"{shown} images, not {want}; other outputs {texts}")


def referenced_files(text):
    found = set(FILE.findall(text))
    found |= {t for t in LINK.findall(text)
              if not re.match(r"[a-z]+:|#", t)}   # URLs and anchors are fine
    return found


def exists_in_repo(name, notebook):
    name = name.split("#")[0]
    for base in (notebook.parent, ROOT):
        if (base / name).exists():
            return True
    if "/" not in name:                # a bare file name: anywhere in the repo
        return any(p for p in ROOT.rglob(name)
                   if not {".venv", ".git"} & set(p.relative_to(ROOT).parts))
    return False


def test_reference_scan_catches_missing_files():
    nb = NOTEBOOKS[0]
    assert referenced_files("see `SPEC.md` and [x](docs/a.py), "
                            "matplotlib.pyplot, https://x.org/a.md") == {
        "SPEC.md", "docs/a.py"}
    assert not exists_in_repo("SPEC.md", nb)
    assert exists_in_repo("README.md", nb)
    assert exists_in_repo("faults.py", nb)
    assert exists_in_repo("adsc_control/faults.py", nb)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_points_only_at_files_in_the_repo(path):
    nb = nbformat.read(path, as_version=4)
    missing = sorted({name for c in nb.cells
                      for name in referenced_files(c.source)
                      if not exists_in_repo(name, path)})
    assert not missing, f"{path.name} refers to files not in the repo: {missing}"
