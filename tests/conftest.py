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


# -- scheduling under pytest-xdist ---------------------------------------------
#
# pyproject.toml runs the suite with ``--dist loadgroup --no-loadscope-reorder``:
# a worker takes one work unit at a time, in the order of the collection.
# Here every test module becomes one unit (an ``xdist_group`` named after the
# module; the notebook runs and the docs build keep their shared group
# "notebooks"), so that a module's fixtures are built, and its diagrams
# compiled, on one worker only, not on both at once; and the units are
# collected in the order of `UNITS`. Only the order and the placement of
# the tests change: every test runs, as it is, and within a unit the tests
# keep their order.

#: The order of the units, with the seconds each took on one worker (a
#: clean clone, cold caches, 2 workers on 2 cores). First the longest, the
#: notebooks and the docs build; beside it, on the other worker, the modules
#: that compile none of the notebooks' diagrams (the python engine,
#: python-control), so that no diagram is compiled by both workers at once
#: (the first to finish writes it to the disk cache, the other loads it);
#: then the longest first, so that the short modules fill the end of the
#: run and both workers finish together. A module not named here goes
#: after these, in collection order.
UNITS = [
    'notebooks',                                    # 320
    'test_sweeps', 'test_sweeps_robust', 'test_cases',     # 130, 70, 38
    'test_simulation', 'test_engine_python',        # 90, 45
    'test_engine_numba', 'test_baselines_compiled',  # 240, 95
    'test_explore', 'test_baselines_projection',    # 50, 50
    'test_method_family', 'test_blocks', 'test_fuzzy',      # 40, 40, 26
    'test_fault_timing', 'test_cli', 'test_baselines_compare',  # 24, 23, 23
    'test_readme', 'test_dopri5', 'test_faults',    # 22, 19, 19
    'test_convergence', 'test_red_team', 'test_baselines_cli',  # 18, 18, 17
    'test_figures', 'test_engine_cache', 'test_properties',     # 15, 12, 11
    'test_rbf', 'test_baselines_fair', 'test_plant',        # 10, 8, 7
    'test_baselines_command_filtered', 'test_import_time',  # 6, 5
    'test_docs', 'test_diagram',                    # 5, 4
]


def _unit(item):
    """The item's xdist group: its own mark, else its module's name."""
    mark = item.get_closest_marker("xdist_group")
    if mark is not None:
        return str(mark.args[0] if mark.args
                   else mark.kwargs.get("name", "default"))
    return item.path.stem


def pytest_collection_modifyitems(config, items):
    rank = {unit: k for k, unit in enumerate(UNITS)}
    first = {}
    for item in items:
        unit = _unit(item)
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(unit))
        first.setdefault(unit, len(first))
    # stable: within a unit, the collection's order
    items.sort(key=lambda item: (rank.get(_unit(item), len(UNITS)),
                                 first[_unit(item)]))
