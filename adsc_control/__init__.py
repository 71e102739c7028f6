"""Adaptive fuzzy dynamic surface control with actuator faults.

The controller of "Fuzzy-Based Adaptive Dynamic Surface Control for a
Type of Uncertain Nonlinear System with Unknown Actuator Faults" as
composable python-control blocks: each factory returns an
`adsc_control.Block` (a `control.NonlinearIOSystem` that declares its
feedthrough, events and parameters); `adsc_closed_loop` wires them with
`control.interconnect`; `simulate` integrates the diagram; `paper_case`
builds the paper's simulation cases. The optional parts (`sweep`,
`explore`, `block_diagram`, `tune`, `lyapunov_view`, the RBF
approximators, the figures, the baselines) load on first use.
"""

import sys as _sys
import types as _types

from .exceptions import (AdscWarning, ParameterWarning, SolverWarning,
                         EngineWarning, CacheWarning, AdscDeprecationWarning)
from .blocks import Block
from .fuzzy import FuzzyBasis, fuzzy_approximator
from .plant import strict_feedback_plant
from .faults import actuator_fault
from .filters import dsc_filter
from .reference import reference_signal
from .design import (ADSCDesign, adsc_design, default_design, PAPER_CENTERS,
                     PAPER_WIDTH, PARAMETERS)
from .controller import adsc_controller
from .closed_loop import adsc_closed_loop, state_vector
from .simulation import (simulate, SimulationError, SimulationResponse,
                         check_param_keys, param_keys)
from .cases import PaperCase, paper_case
# convergence stays eager: it is light (numpy only), and tests reach its
# module as sys.modules['adsc_control.convergence'] without importing it
from .convergence import convergence
from . import faults, plants                     # noqa: F401

__version__ = "0.2.0"

# -- lazy names (PEP 562) -------------------------------------------------------
#
# The subpackages and modules that the core (blocks, plant, faults, the
# controller, the closed loop, simulate, the cases) and the main command do
# not need load on first use, so that ``import adsc_control`` costs little
# more than ``import control`` (issue 19): the sweeps, the explorer, the
# block diagrams, the Lyapunov view, tune, the RBF approximators, the
# figures, the baselines (sympy).
#
# This table is the one home of the lazy names: name -> the module (under
# this package) whose attribute of that name it is, or None for a
# submodule that is itself the name. `__getattr__` imports it on first
# access and keeps it in the module's globals; `__dir__` lists it.
_LAZY = {
    'sweep': 'sweeps', 'grid': 'sweeps', 'random_faults': 'sweeps',
    'ClosedLoop': 'sweeps', 'SerialExecutor': 'sweeps',
    'stability_conditions': 'theory',
    'explore': 'explore',
    'block_diagram': 'diagram',
    'RBFBasis': 'rbf', 'rbf_approximator': 'rbf', 'rbf_approximators': 'rbf',
    'lyapunov_view': 'lyapunov', 'LyapunovView': 'lyapunov',
    'tune': 'tune',
    'compare': 'baselines',
    # submodules
    'baselines': None, 'diagram': None, 'figures': None, 'lyapunov': None,
    'metrics': None, 'rbf': None, 'sweeps': None, 'theory': None,
}

# where a function has the name of its module (explore, tune), the
# package's attribute is the function, as ``from .tune import tune``
# made it; `_Package.__setattr__` keeps it so when the import system binds
# the submodule on the package (``import adsc_control.tune``)
_SHADOWED = frozenset(n for n, home in _LAZY.items() if home == n)


def __getattr__(name):
    """The lazy name `name` of `_LAZY`, imported now and kept."""
    try:
        home = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute "
                             f"{name!r}") from None
    import importlib
    module = importlib.import_module(f'.{home or name}', __name__)
    value = module if home is None else getattr(module, name)
    globals()[name] = value
    return value


def __dir__():
    """The names of the package, the lazy ones included."""
    return sorted(set(globals()) | set(_LAZY))


class _Package(_types.ModuleType):
    """This package's module type: `_SHADOWED` names stay functions."""

    def __setattr__(self, name, value):
        if (name in _SHADOWED and isinstance(value, _types.ModuleType)
                and value.__name__ == f'{__name__}.{name}'):
            value = getattr(value, name)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package

__all__ = [
    'Block', 'FuzzyBasis', 'fuzzy_approximator', 'strict_feedback_plant',
    'actuator_fault', 'dsc_filter', 'reference_signal', 'ADSCDesign',
    'adsc_design', 'default_design', 'PAPER_CENTERS', 'PAPER_WIDTH',
    'PARAMETERS', 'adsc_controller', 'adsc_closed_loop', 'state_vector',
    'simulate', 'SimulationError', 'SimulationResponse', 'check_param_keys',
    'param_keys', 'PaperCase',
    'paper_case', 'stability_conditions', 'explore', 'sweep', 'grid',
    'random_faults', 'ClosedLoop', 'SerialExecutor', 'convergence',
    'AdscWarning', 'ParameterWarning', 'SolverWarning', 'EngineWarning',
    'CacheWarning', 'AdscDeprecationWarning', 'block_diagram', 'RBFBasis',
    'rbf_approximator',
    'rbf_approximators', 'lyapunov_view', 'LyapunovView', 'tune',
]
