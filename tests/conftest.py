import pathlib

import numpy as np
import pytest

import adsc_control as ac


@pytest.fixture(scope="session")
def case1():
    return ac.paper_case(1)


@pytest.fixture(scope="session")
def case1_response(case1):
    """Case 1 at the paper's parameters, default tolerances."""
    return case1.simulate()


@pytest.fixture(scope="session")
def responses(case1_response):
    """Each case's default response, keyed by case number."""
    return {1: case1_response, 2: ac.paper_case(2).simulate(),
            3: ac.paper_case(3).simulate()}


def signal(response, name):
    """One named output of a TimeResponseData as a 1-D array."""
    return np.asarray(response.outputs[response.output_labels.index(name)])


# -- the notebooks, executed once per test session -----------------------------
#
# tests/test_notebooks.py checks the executed notebooks; tests/test_docs.py
# builds the docs from the same executed copies (myst-nb renders their
# stored outputs and executes only the pages), so each notebook runs once.
# Under pytest-xdist both modules' users of this fixture are in the group
# "notebooks" (one worker), so the executions are shared there too.

class NotebookRuns:
    """Each notebook of notebooks/, executed at most once (nbclient, a
    default python3 kernel, the notebook's folder as working directory)."""

    def __init__(self, root):
        self.root = root
        self.paths = sorted((root / "notebooks").glob("*.ipynb"))
        self._runs = {}

    def run(self, path):
        """``(executed notebook, CellExecutionError or None)``."""
        import nbclient
        import nbformat
        if path not in self._runs:
            nb = nbformat.read(path, as_version=4)
            client = nbclient.NotebookClient(
                nb, timeout=300, kernel_name="python3",
                resources={"metadata": {"path": str(path.parent)}})
            try:
                client.execute()
                error = None
            except nbclient.exceptions.CellExecutionError as exc:
                error = exc
            self._runs[path] = (nb, error)
        return self._runs[path]

    def executed(self, path):
        """The executed notebook; raises its CellExecutionError."""
        nb, error = self.run(path)
        if error is not None:
            raise error
        return nb

    def write_all(self, folder):
        """Write every executed notebook into `folder`; the names of those
        that failed."""
        import nbformat
        folder.mkdir(parents=True, exist_ok=True)
        failed = []
        for path in self.paths:
            nb, error = self.run(path)
            if error is not None:
                failed.append(path.name)
            nbformat.write(nb, folder / path.name)
        return failed


@pytest.fixture(scope="session")
def notebook_runs():
    return NotebookRuns(pathlib.Path(__file__).resolve().parent.parent)
