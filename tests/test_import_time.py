"""``import adsc_control`` loads the core only (issue 19).

The optional subpackages (the sweeps, the explorer, the block diagrams,
tune, the Lyapunov view, the RBF approximators, the figures, the
baselines) load on first use, through the package's ``__getattr__``
(PEP 562); the public names stay those of ``__all__``. No timing here:
the import's cost is measured by ``benchmarks/bench_startup.py``.
"""

import importlib
import json
import subprocess
import sys

import pytest

import adsc_control as ac

# every public name of the package -> the module it comes from
HOMES = {
    'Block': 'blocks', 'FuzzyBasis': 'fuzzy', 'fuzzy_approximator': 'fuzzy',
    'strict_feedback_plant': 'plant', 'actuator_fault': 'faults',
    'dsc_filter': 'filters', 'reference_signal': 'reference',
    'ADSCDesign': 'design', 'adsc_design': 'design',
    'default_design': 'design', 'PAPER_CENTERS': 'design',
    'PAPER_WIDTH': 'design', 'PARAMETERS': 'design',
    'adsc_controller': 'controller', 'adsc_closed_loop': 'closed_loop',
    'state_vector': 'closed_loop', 'simulate': 'simulation',
    'SimulationError': 'simulation', 'SimulationResponse': 'simulation',
    'check_param_keys': 'simulation', 'param_keys': 'simulation',
    'PaperCase': 'cases', 'paper_case': 'cases',
    'stability_conditions': 'theory', 'explore': 'explore',
    'sweep': 'sweeps', 'grid': 'sweeps', 'random_faults': 'sweeps',
    'ClosedLoop': 'sweeps', 'SerialExecutor': 'sweeps',
    'convergence': 'convergence', 'AdscWarning': 'exceptions',
    'ParameterWarning': 'exceptions', 'SolverWarning': 'exceptions',
    'EngineWarning': 'exceptions', 'CacheWarning': 'exceptions',
    'AdscDeprecationWarning': 'exceptions', 'block_diagram': 'diagram',
    'RBFBasis': 'rbf', 'rbf_approximator': 'rbf',
    'rbf_approximators': 'rbf', 'lyapunov_view': 'lyapunov',
    'LyapunovView': 'lyapunov', 'tune': 'tune',
}

# the submodules reachable as attributes of the package
SUBMODULES = ('faults', 'plants', 'figures', 'lyapunov', 'metrics', 'rbf',
              'sweeps', 'diagram', 'theory', 'baselines')

# what ``import adsc_control`` must not import
LAZY_MODULES = (
    'adsc_control.explore', 'adsc_control.sweeps', 'adsc_control.diagram',
    'adsc_control.tune', 'adsc_control.lyapunov', 'adsc_control.theory',
    'adsc_control.rbf', 'adsc_control.figures', 'adsc_control.metrics',
    'adsc_control.baselines', 'adsc_control.report', 'adsc_control.cli',
    'ipywidgets', 'traitlets', 'pandas', 'dask', 'distributed', 'sympy',
    'xarray', 'tqdm',
)


def fresh(code):
    """Run `code` in a fresh interpreter; the JSON it prints last."""
    done = subprocess.run([sys.executable, '-c', code], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_all_lists_the_names_of_their_homes():
    assert sorted(ac.__all__) == sorted(HOMES)
    assert len(set(ac.__all__)) == len(ac.__all__)


@pytest.mark.parametrize('name', sorted(HOMES))
def test_every_public_name_is_the_object_of_its_home_module(name):
    home = importlib.import_module(f'adsc_control.{HOMES[name]}')
    obj = getattr(ac, name)
    assert obj is getattr(home, name)
    namespace = {}
    exec(f'from adsc_control import {name}', namespace)
    assert namespace[name] is obj
    assert vars(ac)[name] is obj            # resolved once, then kept


def test_star_import_gives_every_public_name():
    namespace = {}
    exec('from adsc_control import *', namespace)
    for name in ac.__all__:
        assert namespace[name] is getattr(ac, name), name


@pytest.mark.parametrize('name', SUBMODULES)
def test_the_submodules_stay_attributes_of_the_package(name):
    module = importlib.import_module(f'adsc_control.{name}')
    assert getattr(ac, name) is module


def test_dir_lists_the_public_names_and_the_submodules():
    listed = dir(ac)
    assert listed == sorted(listed)
    missing = [n for n in (*ac.__all__, *SUBMODULES, 'compare')
               if n not in listed]
    assert not missing


def test_an_unknown_name_is_still_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        ac.no_such_name
    assert not hasattr(ac, 'no_such_name')
    with pytest.raises(ImportError):
        exec('from adsc_control import no_such_name', {})


def test_the_import_loads_none_of_the_optional_modules():
    code = ("import json, sys; import adsc_control as ac; "
            "listed = dir(ac); hasattr(ac, '__all__'); "
            f"print(json.dumps([m for m in {LAZY_MODULES!r} "
            "if m in sys.modules]))")
    assert fresh(code) == []


def test_a_lazy_name_imports_its_module_on_first_use():
    code = (
        "import json, sys; import adsc_control as ac; "
        "before = 'adsc_control.sweeps' in sys.modules; "
        "f = ac.sweep; "
        "from adsc_control.sweeps import sweep; "
        "print(json.dumps([before, 'adsc_control.sweeps' in sys.modules, "
        "f is sweep, vars(ac)['sweep'] is sweep, "
        "'adsc_control.explore' in sys.modules, "
        "'adsc_control.diagram' in sys.modules]))")
    assert fresh(code) == [False, True, True, True, False, False]


def test_the_functions_named_as_their_module_stay_functions():
    # importing the submodule first must not make the package's
    # attribute the module: ``ac.explore`` and ``ac.tune`` are functions
    code = (
        "import json, sys; import adsc_control as ac; "
        "from adsc_control.explore import Explorer; "
        "import adsc_control.tune; "
        "from adsc_control.tune import DEFAULT_SPACE; "
        "import adsc_control.explore.runs; "
        "print(json.dumps([callable(ac.explore), ac.explore.__name__, "
        "ac.explore is sys.modules['adsc_control.explore'].explore, "
        "callable(ac.tune), ac.tune.__name__, "
        "ac.tune is sys.modules['adsc_control.tune'].tune]))")
    assert fresh(code) == [True, 'explore', True, True, 'tune', True]
