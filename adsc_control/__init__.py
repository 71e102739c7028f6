"""Adaptive fuzzy dynamic surface control with actuator faults.

The controller of "Fuzzy-Based Adaptive Dynamic Surface Control for a
Type of Uncertain Nonlinear System with Unknown Actuator Faults" as
composable python-control blocks: each factory returns a
`control.NonlinearIOSystem`; `adsc_closed_loop` wires them with
`control.interconnect`; `paper_case` builds the paper's simulation cases.
"""

from .fuzzy import FuzzyBasis, fuzzy_approximator
from .plant import strict_feedback_plant
from .fault import actuator_fault
from .filters import dsc_filter
from .reference import reference_signal
from .design import ADSCDesign, adsc_design, PAPER_CENTERS, PAPER_WIDTH
from .controller import adsc_controller
from .closed_loop import (adsc_closed_loop, state_vector, simulate,
                          SimulationError)
from .cases import PaperCase, paper_case
from .theory import stability_conditions
from . import faults, figures, metrics, plants

__version__ = "0.1.0"

__all__ = [
    'FuzzyBasis', 'fuzzy_approximator', 'strict_feedback_plant',
    'actuator_fault', 'dsc_filter', 'reference_signal', 'ADSCDesign',
    'adsc_design', 'PAPER_CENTERS', 'PAPER_WIDTH', 'adsc_controller',
    'adsc_closed_loop', 'state_vector', 'simulate', 'SimulationError', 'PaperCase',
    'paper_case', 'stability_conditions',
]
