"""The explorer's runs: from the sliders' ``params`` to a converged
simulation of the current loop and its figures of merit.

Every run is at the `TOLERANCE` tolerances and keeps the solver's accepted
steps, so the figures of merit (`case_metrics`) are converged and do not
depend on the output step of the plots; it stops early rather than wait
(`MAX_EVALUATIONS`) and runs on the compiled engine where it works
(`available_engine`), on the python engine where it does not. A new fault
type is a new loop, built with `adsc_closed_loop`; a slider change is only
other ``params``.

Examples
--------
>>> TOLERANCE
'converged'
>>> available_engine('python')
'python'
"""

import importlib
import math
import numbers
import warnings

import numpy as np

from ..cases import TOLERANCES
from ..closed_loop import adsc_closed_loop
from ..metrics import case_metrics
from ..simulation import check_param_keys, param_keys, simulate
from .options import _fault_block

__all__ = ['TOLERANCE', 'MAX_EVALUATIONS', 'available_engine']

#: The solver tolerances of every run, by name in
#: `adsc_control.cases.TOLERANCES`: those `PaperCase.simulate` defaults to,
#: at which the figures of merit are converged. The runs also keep the
#: solver's accepted steps (``record_steps=True``), so that the figures do
#: not depend on the output step of the plots.
TOLERANCE = 'converged'

#: Right-hand-side evaluations a run may take, per engine: a loop that
#: chatters stops there (or earlier, when its pace shows it cannot finish)
#: and the explorer shows the message instead of waiting. At the
#: `TOLERANCE` tolerances (rtol 1e-8 when this was written) Case 1 takes
#: about 62 000 at the paper's values and up to 290 000 for the settings
#: notebook 08 tries (ϑ = 0.02; τ3 =
#: 0.05 takes 220 000 but its transient's pace projects 1.03 million): on
#: the compiled engine 1.5 million take 5 s at most. The python engine
#: takes about 1 ms per evaluation: 150 000 is two minutes, and a run that
#: needs more stops with a message.
MAX_EVALUATIONS = {'numba': 1_500_000, 'python': 150_000}

# the windows of the figures of merit, clipped to the run
_WINDOWS = ((0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, math.inf))


def available_engine(preferred='auto'):
    """The engine the explorer runs on: 'numba' where it imports, else
    'python'.

    ``preferred='python'`` forces the python engine; ``'numba'`` and
    ``'auto'`` take the compiled one when ``adsc_control.engines.numba``
    imports (numba installed, engine present).
    """
    if preferred not in ('auto', 'numba', 'python'):
        raise ValueError(f"engine must be 'auto', 'numba' or 'python'; got "
                         f"{preferred!r}")
    if preferred == 'python':
        return 'python'
    try:
        importlib.import_module('adsc_control.engines.numba')
    except Exception:                          # numba missing or broken
        return 'python'
    return 'numba'


def _start_params(loop, params):
    """`params` checked against `loop`: scalars as floats, arrays as
    given; ``{}`` for None.

    Raises
    ------
    ValueError
        For a key that no block of `loop` reads (naming the closest
        keys, `adsc_control.check_param_keys`) or a scalar that is not a
        finite number (``t2`` may be ``inf``: never).
    """
    if params is None:
        return {}
    if not isinstance(params, dict):
        raise TypeError(f"params must be a dict; got {params!r}")
    check_param_keys(loop, params)
    out = {}
    for key, value in params.items():
        if np.ndim(value) == 0:
            if isinstance(value, bool) or not isinstance(value,
                                                         numbers.Real):
                raise ValueError(f"params[{key!r}] must be a real number; "
                                 f"got {value!r}")
            value = float(value)
            if math.isnan(value) or (math.isinf(value) and key != 't2'):
                raise ValueError(f"params[{key!r}] must be finite; got "
                                 f"{value!r}")
        out[key] = value
    return out


def _initial_state(case, loop):
    """The case's initial state by name; states it lacks start at 0."""
    known = dict(zip(case.closed_loop.state_labels, case.initial_state))
    return np.array([known.get(s, 0.0) for s in loop.state_labels])


def _fault_loop(case, key, own):
    """(fault block, closed loop, initial state) of the fault `key`: the
    case's own loop for its own fault (`own`), else a fresh fault block
    with its default constants in a loop built by `adsc_closed_loop`."""
    if own:
        return case.fault, case.closed_loop, case.initial_state
    fault = _fault_block(key)
    loop = adsc_closed_loop(case.plant, fault, case.reference, case.design,
                            name=case.closed_loop.name)
    return fault, loop, _initial_state(case, loop)


def _figures(resp):
    """`case_metrics` of `resp`, windows clipped to it, with its
    right-hand-side evaluations and the name of its tolerances
    (`TOLERANCE`); None for no run."""
    if resp is None or resp.time.size < 2:
        return None
    T = float(resp.time[-1])
    windows = [(a, min(b, T)) for a, b in _WINDOWS if a < T]
    metrics = case_metrics(resp, windows=windows)
    metrics['rhs_evaluations'] = resp.rhs_evaluations
    metrics['tolerance'] = TOLERANCE
    return metrics


class _Runner:
    """Runs the current loop and takes the figures of merit of a run.

    Every run is at the `TOLERANCE` tolerances and keeps the solver's
    accepted steps (as `PaperCase.simulate` runs by default), stops early
    rather than wait (``ignore_errors=True``, `MAX_EVALUATIONS`), and runs
    on the compiled engine where it works, on the python engine for a loop
    the compiled one cannot run.

    Parameters
    ----------
    preferred : {'numba', 'python'}
        The engine to try first (`available_engine`).
    loop : control.InterconnectedSystem
        The closed loop to run.
    x0 : ndarray
        Its initial state.
    """

    figures = staticmethod(_figures)

    def __init__(self, preferred, loop, x0):
        self.preferred = self.engine = preferred
        #: how many loops `use` was given (a new loop: a new run)
        self.generation = 0
        self.use(loop, x0)

    def use(self, loop, x0):
        """Run `loop` from `x0` from now on (the compiled engine first)."""
        self.loop, self.x0 = loop, x0
        self.generation += 1
        self.keys = frozenset(param_keys(loop))
        self._engine_for_loop = self.preferred
        self.engine_note = None

    def run(self, params, times):
        """(response or None, message or None) of one run at `times`: on
        the loop's engine, and on the python engine if the compiled one
        raises."""
        engines = [self._engine_for_loop]
        if engines[0] != 'python':
            engines.append('python')
        first = None
        for engine in engines:
            try:
                resp = self._simulate(params, times, engine)
            except Exception as exc:
                if engine != 'python':
                    first = exc
                    continue
                self.engine = engine
                return None, (f"these parameters are rejected: "
                              f"{type(exc).__name__}: {exc}")
            if first is not None:
                self._fall_back(first)
            self.engine = engine
            return resp, (None if resp.success else resp.message)

    def _simulate(self, params, times, engine):
        """One `simulate` call on `engine`, stopping early on trouble."""
        with warnings.catch_warnings():
            # a diverging run overflows on its way out; its message says so
            warnings.simplefilter('ignore', RuntimeWarning)
            return simulate(
                self.loop, times, self.x0, params=params, engine=engine,
                ignore_errors=True, max_evaluations=MAX_EVALUATIONS[engine],
                solve_ivp_kwargs=dict(TOLERANCES[TOLERANCE]),
                record_steps=True)

    def _fall_back(self, exc):
        """The compiled engine raised `exc` where python did not: keep
        python for this loop, and say why."""
        self._engine_for_loop = 'python'
        self.engine_note = (f"the compiled engine cannot run this loop "
                            f"({type(exc).__name__}: {exc}); using the "
                            f"python engine")
