"""Adaptive fuzzy dynamic surface control with actuator faults.

The controller of "Fuzzy-Based Adaptive Dynamic Surface Control for a
Type of Uncertain Nonlinear System with Unknown Actuator Faults" as
composable python-control blocks: each factory returns an
`adsc_control.Block` (a `control.NonlinearIOSystem` that declares its
feedthrough, events and parameters); `adsc_closed_loop` wires them with
`control.interconnect`; `simulate` integrates the diagram; `paper_case`
builds the paper's simulation cases.
"""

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
from .sweeps import sweep, grid, random_faults, ClosedLoop, SerialExecutor
from .theory import stability_conditions
from .explore import explore
from .convergence import convergence
from .diagram import block_diagram
from .rbf import RBFBasis, rbf_approximator, rbf_approximators
from .lyapunov import lyapunov_view, LyapunovView
from .tune import tune
from . import faults, figures, lyapunov, metrics, plants, rbf, sweeps

__version__ = "0.2.0"


def __getattr__(name):
    # subpackages with optional dependencies load on first use: the core
    # (and the main command) needs neither sympy nor pandas
    import importlib
    if name == 'baselines':
        return importlib.import_module(f'.{name}', __name__)
    if name == 'compare':
        return importlib.import_module('.baselines', __name__).compare
    raise AttributeError(f"module 'adsc_control' has no attribute {name!r}")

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
