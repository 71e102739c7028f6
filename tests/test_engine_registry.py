"""The engine registry, the layering of the engines, the diagram kept per
system, and the memberships the approximators of one grid share."""

import ast
import math
import pathlib

import numpy as np
import pytest

import adsc_control as ac
from adsc_control import engines, fuzzy
from adsc_control.engines.diagram import flatten
from adsc_control.engines.python import PythonEngine

ENGINES_DIR = pathlib.Path(engines.__file__).parent


def test_the_registry_names_the_engines_and_their_runners():
    assert engines.ENGINES == ('python', 'numba') == ac.simulation.ENGINES
    assert engines.runner('python') is PythonEngine
    with pytest.raises(KeyError):
        engines.runner('fortran')


@pytest.mark.parametrize('path', sorted(ENGINES_DIR.glob('*.py')),
                         ids=lambda p: p.name)
def test_no_engine_module_imports_the_front_door(path):
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names = [node.module or ''] + [a.name for a in node.names]
            assert not any('simulation' in n for n in names), \
                f"{path.name}:{node.lineno} imports the simulation module"
        elif isinstance(node, ast.Import):
            assert not any('simulation' in a.name for a in node.names)


def test_the_diagram_is_kept_per_system_and_redone_when_it_changes():
    loop = ac.paper_case(1).closed_loop           # a new one, ours alone
    first = flatten(loop)
    assert flatten(loop) is first
    assert not first.inputs.flags.writeable       # shared: read-only
    cm = np.array(loop.connect_map)
    loop.set_connect_map(cm)                      # the same wiring, anew
    assert flatten(loop) is first
    j = int(np.flatnonzero(cm.any(axis=1))[0])    # a connected input
    cm[j] = 0.0
    loop.set_connect_map(cm)                      # now it differs
    again = flatten(loop)
    assert again is not first
    assert not np.array_equal(again.inputs, first.inputs)


def _grid_p(basis):
    """The head of an approximator's packed parameters (its grid)."""
    grid = basis._grid
    return np.array([1, len(grid.centers), 0.0, 1e-3, *grid.head()])


@pytest.mark.parametrize('room', [0, 1, 3])
def test_shared_memberships_are_the_memberships(room):
    """The memo gives the row of that x, whatever it holds (a stale row,
    a NaN, a full ring), and the plain kernel's row bit for bit."""
    basis = fuzzy.FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=1)
    p, m = _grid_p(basis), 5
    z = np.zeros(1 + room * (m + 1)) if room else np.zeros(0)
    rng = np.random.default_rng(3)
    xs = list(rng.normal(scale=3.0, size=12)) + [0.0, -0.0, math.nan, 0.0,
                                                 1e300, -7.5]
    xs += xs[::-1]                                # repeats, hit and miss
    for x in xs:
        want, got = np.empty(m), np.empty(m)
        fuzzy._kernel_row(x, p, want, m)
        fuzzy._kernel_row_shared(x, p, got, z, m)
        np.testing.assert_array_equal(got, want)
        if room:
            assert int(z[0]) <= len(xs)


def test_approximators_of_one_grid_share_one_memo():
    pytest.importorskip('numba')
    case = ac.paper_case(1)
    from adsc_control.engines.compiler import _spec
    from adsc_control.engines.codegen import generate
    d = flatten(case.closed_loop)
    source, layout = generate(d, [_spec(leaf) for leaf in d.leaves])
    names = [d.leaves[k].name for k in layout.shared[0]]
    assert len(layout.shared) == 1 and sorted(names) == ['approx1',
                                                         'approx2',
                                                         'approx3']
    assert source.count(', Z0)') == 3
