import pathlib

import nbclient
import nbformat
import pytest

NOTEBOOKS = sorted((pathlib.Path(__file__).parent.parent / "notebooks")
                   .glob("*.ipynb"))


def test_all_notebooks_found():
    names = [nb.name for nb in NOTEBOOKS]
    for expected in ["01_case1.ipynb", "02_case2.ipynb", "03_case3.ipynb",
                     "04_swap_blocks.ipynb", "05_fault_gallery.ipynb"]:
        assert expected in names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom(path):
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}})
    client.execute()                   # raises CellExecutionError on failure
    errors = [o for c in nb.cells if c.cell_type == "code"
              for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
