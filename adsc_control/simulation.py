"""Simulating a block diagram: events, resets, guards and engines.

`simulate` integrates a closed loop (a system without inputs) over
`timepts`. It collects the blocks' breakpoints and resets through nested
interconnections, restarts the integration at each breakpoint and applies
the resets there, keeps the right-hand-side count and the evaluation
budget around the right-hand side it integrates, and turns every way a run
can go wrong into a `SimulationError` that says what and when.
"""

import copy
import difflib
import math
import numbers
import os
import warnings
import numpy as np
import scipy

import control

from .blocks import Block
from .exceptions import ParameterWarning
from .engines.diagram import flatten, leaves
from .engines.options import check_solver_options
from .engines.python import BudgetExceeded, Counter, one_pass_system
from .engines.segment import (STALL_WINDOW as _STALL_WINDOW, BlockFailure,
                              Segment, exhausting, needed, stalled)

__all__ = ['simulate', 'event_times', 'check_param_keys', 'param_keys',
           'MAX_RESULT_BYTES', 'SimulationError',
           'SimulationResponse', 'ENGINES']

#: The engines `simulate` knows.
ENGINES = ('python', 'numba')

class SimulationError(RuntimeError):
    """A simulation that diverged, failed or ran out of its budget.

    Attributes
    ----------
    t : float
        Time reached when it stopped.
    response : control.TimeResponseData or None
        What was computed up to then.
    """

    def __init__(self, message, t=None, response=None):
        super().__init__(message)
        self.t, self.response = t, response


class SimulationResponse(control.TimeResponseData):
    """A `control.TimeResponseData` of `simulate`, with its cost.

    Its `plot` shows, by default, the closed loop's main signals (those of
    ``y``, ``yd``, ``e``, ``u``, ``delta_hat`` that it has; all outputs if
    it has none of them) instead of every output; ``signals=[...]``
    chooses others. Signals are read by name: ``resp.outputs['e']``.

    Attributes
    ----------
    rhs_evaluations : int
        Right-hand-side evaluations the run took.
    steps : control.TimeResponseData or None
        With ``simulate(..., record_steps=True)``: the outputs at every
        step the solver accepted (up to the last time point kept), which
        `adsc_control.metrics` uses so that extrema and integrals do not
        depend on the output times.
    """

    #: The outputs `plot` shows by default, where present.
    MAIN_SIGNALS = ('y', 'yd', 'e', 'u', 'delta_hat')

    def __init__(self, *args, rhs_evaluations=0, steps=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.rhs_evaluations = rhs_evaluations
        self.steps = steps

    def plot(self, *args, signals=None, **kwargs):
        """Plot some outputs against time with `control.time_response_plot`.

        Parameters
        ----------
        signals : sequence of str, optional
            Output names (default `MAIN_SIGNALS` where present).
        *args, **kwargs
            Passed to `control.time_response_plot`.
        """
        labels = list(self.output_labels)
        if signals is None:
            signals = [s for s in self.MAIN_SIGNALS if s in labels] or labels
        unknown = [s for s in signals if s not in labels]
        if unknown:
            raise ValueError(f"signals {unknown} are not outputs of "
                             f"'{self.sysname}'; its outputs are {labels}")
        rows = [labels.index(s) for s in signals]
        part = control.TimeResponseData(
            self.time, self.outputs[rows], output_labels=list(signals),
            issiso=False, sysname=self.sysname, title=self.title,
            plot_inputs=False)
        kwargs.setdefault('plot_inputs', False)
        return control.time_response_plot(part, *args, **kwargs)


# -- argument checks ----------------------------------------------------------

def _real_array(name, value):
    array = np.asarray(value)
    if np.iscomplexobj(array):
        raise TypeError(f"{name} must be real; got complex values")
    try:
        array = np.array(array, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers; got "
                        f"{value!r}") from exc
    return array


def _check_system(sys):
    if not isinstance(sys, control.NonlinearIOSystem):
        raise TypeError(f"sys must be a control.NonlinearIOSystem (e.g. "
                        f"from adsc_closed_loop); got {type(sys).__name__}")
    if sys.isdtime(strict=True):
        raise ValueError(f"sys '{sys.name}' is a discrete-time system "
                         f"(dt = {sys.dt}); simulate integrates "
                         f"continuous-time systems only, and the blocks "
                         f"of adsc_control are continuous-time: build "
                         f"every block with dt=0")
    if sys.ninputs:
        raise ValueError(f"sys must have no inputs; '{sys.name}' has "
                         f"{sys.ninputs} ({sys.input_labels}): close the "
                         f"loop or feed them from a source block")


def _check_options(state_bound, max_evaluations, engine):
    if isinstance(state_bound, bool) or not isinstance(
            state_bound, numbers.Real) or not state_bound > 0:
        raise ValueError(f"state_bound must be a positive number (inf to "
                         f"turn the guard off); got {state_bound!r}")
    if isinstance(max_evaluations, bool) or not isinstance(
            max_evaluations, numbers.Integral) or max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer; got "
                         f"{max_evaluations!r}")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}; got "
                         f"{engine!r}")


def param_keys(sys):
    """Every parameter key the blocks of `sys` read (a sorted tuple)."""
    keys = set(sys.params)
    for leaf, _ in leaves(sys):
        keys.update(leaf.params)
    return tuple(sorted(keys))


def check_param_keys(sys, params, what="params"):
    """Raise ValueError if `params` has a key no block of `sys` reads.

    python-control passes unknown keys through silently, so a misspelt
    ``'tau_3'`` would run the default loop; here it is an error naming
    the key, the closest valid keys and where the full list is.

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> try:
    ...     check_param_keys(paper_case(1).closed_loop, {'tau_3': 0.05})
    ... except ValueError as exc:
    ...     print(str(exc)[:47])
    params has unknown key 'tau_3' (closest: 'tau3'
    """
    if not params:
        return
    if not isinstance(params, dict):
        raise TypeError(f"{what} must be a dict; got {params!r}")
    valid = param_keys(sys)
    unknown = [k for k in params if k not in valid]
    if not unknown:
        return
    parts = []
    for key in unknown:
        lower = {v.lower(): v for v in valid}
        close = [lower[c] for c in difflib.get_close_matches(
            str(key).lower(), list(lower), n=3, cutoff=0.5)]
        hint = (" (closest: " + ", ".join(repr(c) for c in close) + ")"
                if close else "")
        parts.append(f"{key!r}{hint}")
    plural = "s" if len(unknown) > 1 else ""
    raise ValueError(
        f"{what} has unknown key{plural} {'; '.join(parts)}; no block of "
        f"'{sys.name}' reads {'them' if plural else 'it'}. The keys of this "
        f"system are listed by adsc_control.param_keys(sys), "
        f"the paper's names in adsc_control.PARAMETERS")


def _normalised(params):
    """`params` with lists and tuples of numbers as float arrays, as the
    blocks' callbacks expect (a user may write ``[0.0] * 5``)."""
    if not params:
        return params
    out = dict(params)
    for key, value in params.items():
        if isinstance(value, (list, tuple)):
            try:
                out[key] = np.array(value, dtype=float)
            except (TypeError, ValueError):
                pass                    # the block's own check names it
    return out


#: Largest result `simulate` allocates, in bytes (outputs and states at
#: every output time, and the response's copy of them).
MAX_RESULT_BYTES = 4 * 2 ** 30


def _check_memory(sys, points):
    need = 2 * 8 * points * (sys.noutputs + sys.nstates)
    if need > MAX_RESULT_BYTES:
        raise ValueError(
            f"timepts has {points} points: the outputs and states of "
            f"'{sys.name}' ({sys.noutputs} + {sys.nstates} signals) at "
            f"every one of them need about {need / 2 ** 30:.3g} GiB, more "
            f"than the {MAX_RESULT_BYTES / 2 ** 30:g} GiB simulate "
            f"allocates; pass fewer output points (a coarser grid, or "
            f"split the horizon into runs)")


# -- events and resets, collected through nested interconnections -----------

def _events(diagram, leaf_params, T0, T1, extra):
    """Sorted breakpoints inside (T0, T1] and the resets per time."""
    times, resets = set(), {}
    for k, (leaf, p) in enumerate(zip(diagram.leaves, leaf_params)):
        if not isinstance(leaf, Block):
            continue
        local = leaf.local_params(p)
        times.update(leaf.event_times(local))
        for when, fn in leaf.reset_list(local):
            if when < T0:
                warnings.warn(
                    f"block '{leaf.name}' resets its state at t = {when:g} "
                    f"s, before the run starts at {T0:g} s: its state in "
                    f"initial_state is used as given", ParameterWarning,
                    stacklevel=3)
            elif when <= T1:
                resets.setdefault(when, []).append((k, fn))
    times.update(float(b) for b in extra)
    cuts = sorted(t for t in times if T0 < t < T1 and math.isfinite(t))
    return cuts, resets


def event_times(sys, params=None):
    """The breakpoints of every block of `sys`, nested ones included.

    Parameter names (``'t1'``) are resolved with `params` over the
    blocks' defaults; times at infinity (a fault without end) are left
    out.

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> loop = paper_case(1).closed_loop
    >>> event_times(loop), event_times(loop, {'t1': 8.0})
    ((5.0,), (8.0,))
    """
    times = {t for leaf, p in leaves(sys, params) if isinstance(leaf, Block)
             for t in leaf.event_times(leaf.local_params(p))}
    return tuple(sorted(t for t in times if math.isfinite(t)))


def _apply_resets(t, x, entries, diagram, leaf_inputs, leaf_params):
    """The state after the resets due at time t."""
    if not entries:
        return x
    inputs = leaf_inputs(t, x)
    x = np.array(x, dtype=float)
    for k, fn in entries:
        s = diagram.states[k]
        x[s] = fn(t, x[s], inputs[k], leaf_params[k])
    return x


# -- the python engine ----------------------------------------------------------

class _PythonEngine:
    """Segments integrated by `control.input_output_response`."""

    def __init__(self, sys, diagram, params, counter, method, ivp, fast,
                 record_steps=False):
        self.sys, self.counter = sys, counter
        self.method, self.ivp = method, ivp
        self.params = params
        #: (t, x) at every accepted step, when recorded (see `steps`)
        self.steps = [] if record_steps else None
        one = None
        if fast and isinstance(sys, control.InterconnectedSystem):
            one = one_pass_system(sys, params, counter, diagram)
        if one is None:
            # python-control keeps the current params on the system and
            # its blocks while it runs them: a private copy keeps threads
            # that share `sys` apart
            sys = copy.deepcopy(sys)
            diagram = flatten(sys)
            self.run_sys = _counted(sys, counter)
            self.leaf_inputs = _stock_leaf_inputs(sys, diagram, params)
            self.leaf_params = diagram.leaf_params(params)
        else:
            self.run_sys, self.leaf_inputs, self.leaf_params = one

    def output(self, t, x):
        """The system's outputs at (t, x)."""
        return self.run_sys.output(t, x, [], self.params)

    def step_outputs(self):
        """(times, outputs by row) at the accepted steps recorded."""
        steps = self.steps
        times = np.array([t for t, _ in steps])
        outputs = np.array([self.output(t, x) for t, x in steps]).reshape(
            len(steps), self.sys.noutputs)
        return times, outputs

    def run(self, t0, t1, tout, x0, Y, X, state_bound, budget, horizon):
        """Integrate from `t0` to `t1`, writing the outputs and states at
        the times `tout` into the rows of `Y` and `X`; return a
        `Segment`. `horizon` is the end of the whole run."""
        fired = {}
        counter = self.counter
        pts = np.unique(np.concatenate(([t0], tout, [t1])))

        def blowup(t, x):
            value = state_bound - np.max(np.abs(x))
            if value <= 0 and 'bound' not in fired:
                fired.update(bound=t, bound_x=np.array(x))
            return value
        blowup.terminal = True

        window = {'count': counter.count, 't': t0}
        accepted = [t0]                 # the last accepted step's time
        record = self.steps

        def spent(t, x):
            # the budget, and the pace of progress (see `stalled`). Once
            # tripped at t_stop the value is t_stop - t, which the solver's
            # event location finds at the step it was tripped on
            accepted[0] = t
            if record is not None and (not record or t > record[-1][0]):
                record.append((t, np.array(x)))
            if 'budget' in fired or 'stall' in fired:
                return fired['t_stop'] - t
            if counter.count > budget:
                fired.update(budget=t, t_stop=t)
                return 0.0
            done = counter.count - window['count']
            if done >= _STALL_WINDOW:
                rate = (t - window['t']) / done     # time per evaluation
                if stalled(rate, t, counter, horizon,
                           budget - counter.count):
                    fired.update(stall=(t, rate), t_stop=t)
                    return 0.0
                if exhausting(t, counter, horizon, budget):
                    fired.update(budget=t, t_stop=t)
                    return 0.0
                window.update(count=counter.count, t=t)
            return 1.0
        spent.terminal = True

        user = self.ivp.get('events')
        user = [] if user is None else list(np.atleast_1d(user))
        ivp = dict(self.ivp, events=user + [blowup, spent])
        try:
            response = control.input_output_response(
                self.run_sys, pts, 0, x0, params=self.params,
                solve_ivp_method=self.method, solve_ivp_kwargs=ivp,
                ignore_errors=True)
        except BudgetExceeded:
            raise
        except Exception as exc:
            raise _block_failure(self, exc, t0, accepted[0], tout, x0, Y,
                                 X) from exc
        time = response.time
        stop = None
        for what in ('bound', 'budget', 'stall'):
            if what in fired:
                stop = (what, fired[what])
                break
        if stop is None and response.success and time.size \
                and time[-1] < t1:
            stop = ('event', float(time[-1]))
        take = np.isin(time, tout)
        k = int(take.sum())
        Y[:k] = response.outputs[:, take].T
        X[:k] = response.states[:, take].T
        if time.size:
            x_end, t_end = np.array(response.states[:, -1]), float(time[-1])
        else:
            x_end, t_end = np.array(x0, dtype=float), float(t0)
        if 'bound' in fired:                # the state that passed it
            x_end = fired['bound_x']
        return Segment(k, x_end, t_end, bool(response.success),
                       response.message, stop)


def _block_failure(engine, exc, t0, t_ok, tout, x0, Y, X):
    """A `BlockFailure` for `exc`, which the python `engine` met after
    the last accepted step `t_ok`, with the rows up to `t_ok` recomputed.

    solve_ivp keeps nothing of a run whose right-hand side raised, but
    its steps up to `t_ok` do not depend on where the run would have
    ended, so integrating again to `t_ok` gives those rows exactly.
    """
    counter = engine.counter
    t_fail = counter.t if counter.t is not None else t_ok
    block, where, cause = None, None, exc
    if isinstance(exc, BlockFailure):       # one leaf's, rows unknown
        block, where, cause = exc.block, exc.where, exc.cause
    where = _user_frame(cause) or where
    filled = 0
    keep = tout[tout <= t_ok]
    if t_ok > t0 and keep.size:
        count, t_seen = counter.count, counter.t
        pts = np.unique(np.concatenate(([t0], keep, [t_ok])))
        ivp = {k: v for k, v in engine.ivp.items() if k != 'events'}
        try:
            again = control.input_output_response(
                engine.run_sys, pts, 0, x0, params=engine.params,
                solve_ivp_method=engine.method, solve_ivp_kwargs=ivp,
                ignore_errors=True)
        except Exception:                   # pragma: no cover - not pure
            again = None
        counter.rewind(count, t_seen)
        if again is not None:
            take = np.isin(again.time, keep)
            filled = int(take.sum())
            Y[:filled] = again.outputs[:, take].T
            X[:filled] = again.states[:, take].T
    return BlockFailure(cause, t_fail, filled, block, where)



def _user_frame(exc):
    """The innermost function of `exc`'s traceback outside this package,
    numpy, scipy and python-control (a user's callable), or None."""
    skip = tuple(os.path.dirname(m.__file__) for m in (np, scipy, control))
    here = os.path.dirname(os.path.abspath(__file__))
    name = None
    tb = exc.__traceback__
    while tb is not None:
        path = os.path.abspath(tb.tb_frame.f_code.co_filename)
        if not path.startswith(skip + (here,)):
            name = tb.tb_frame.f_code.co_name
        tb = tb.tb_next
    return name


def _counted(sys, counter):
    """`sys` with its right-hand side counted (a new system, same names)."""
    def updfcn(t, x, u, params):
        counter.tick(t)
        return sys.dynamics(t, x, u, params)

    def outfcn(t, x, u, params):
        return sys.output(t, x, u, params)

    return control.NonlinearIOSystem(
        updfcn, outfcn, inputs=0, outputs=list(sys.output_labels),
        states=list(sys.state_labels), name=sys.name,
        params=dict(sys.params))


def _stock_leaf_inputs(sys, diagram, params):
    """Leaf inputs by the stock loop: settle the outputs, then map them."""
    def leaf_inputs(t, x):
        x = np.asarray(x, dtype=float)
        y = np.zeros(diagram.inputs.shape[1])
        merged = diagram.leaf_params(params)
        for _ in range(len(diagram.leaves) + 1):
            u_all = diagram.inputs @ y
            for k, leaf in enumerate(diagram.leaves):
                y[diagram.outputs[k]] = leaf.output(
                    t, x[diagram.states[k]], u_all[diagram.input_slices[k]],
                    merged[k])
        u_all = diagram.inputs @ y
        return [u_all[s] for s in diagram.input_slices]
    return leaf_inputs


# -- simulate -------------------------------------------------------------------

def simulate(sys, timepts, initial_state, *, params=None, engine='python',
             breakpoints=(), state_bound=1e12, max_evaluations=1_000_000,
             ignore_errors=False, solve_ivp_method='RK45',
             solve_ivp_kwargs=None, progress=None, fast=True,
             record_steps=False):
    """Simulate a closed loop over `timepts`, split at its breakpoints.

    The right-hand side jumps at each block's breakpoints (the fault onset
    t1): the integration is restarted there and the blocks' state resets
    due then are applied, so the result does not depend on whether the
    solver happens to step across a jump. Breakpoints and resets are found
    in every block of the diagram, nested interconnections included, with
    parameter-dependent times (``'t1'``) read from `params`.

    With ``engine='python'`` (the default and the reference) each segment
    is integrated by `control.input_output_response`; where the blocks
    declare their feedthrough, the diagram is evaluated in one pass per
    call (see `adsc_control.engines.python`), else by python-control's own
    loop. ``engine='numba'`` integrates the same blocks compiled.

    A run that blows up (a state beyond `state_bound`, a non-finite state
    or output, a solver failure, an exception in a block), that needs more
    than `max_evaluations` right-hand-side evaluations, or whose step size
    has collapsed (a mean step over the last 10 000 evaluations below 1e-5
    of the run) at a pace that would need more than twice the evaluations
    left (a loop chattering at a tiny step) raises `SimulationError` saying what happened and
    when; with ``ignore_errors=True`` the response computed up to then is
    returned instead, with ``success`` False and that message. A response
    never has ``success`` True and non-finite values.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A continuous-time system without inputs (a closed loop).
    timepts : array_like
        Increasing output times; the first is the start time.
    initial_state : array_like
        State at ``timepts[0]``.
    params : dict, optional
        Parameter values for this run (``{'tau3': 0.05, 't1': 8.0}``),
        over the blocks' defaults; checked by the blocks before the solver
        starts.
    engine : {'python', 'numba'}, optional
        Which engine integrates the run.
    breakpoints : sequence of float, optional
        More times of discontinuity, besides the blocks' own.
    state_bound : float, optional
        Largest |state| taken as bounded (default 1e12).
    max_evaluations : int, optional
        Budget of right-hand-side evaluations (default one million).
    ignore_errors : bool, optional
        Return a failed run's partial response instead of raising.
    solve_ivp_method : str, optional
        `scipy.integrate.solve_ivp` method (python engine; default RK45).
    solve_ivp_kwargs : dict, optional
        Options for `solve_ivp` (``rtol``, ``atol``, ``max_step``,
        ``first_step``, ``events``).
    progress : callable, optional
        ``progress(t)``, called now and then with the time reached.
    fast : bool, optional
        Evaluate the diagram in one pass where possible (default True;
        False: python-control's fixed-point loop, the stock reference).
    record_steps : bool, optional
        Also keep the outputs at every step the solver accepts
        (``response.steps``), for figures of merit that do not depend on
        `timepts`.

    Returns
    -------
    control.TimeResponseData
        With ``rhs_evaluations``, the right-hand-side evaluations made.

    Raises
    ------
    SimulationError
        If the run diverges, fails or runs out of its budget.
    """
    _check_system(sys)
    _check_options(state_bound, max_evaluations, engine)
    T = _real_array("timepts", timepts)
    if T.size < 2 or not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError("timepts must be finite and increasing with at "
                         "least 2 points")
    x0 = _real_array("initial_state", initial_state)
    if x0.size != sys.nstates:
        raise ValueError(f"initial_state must have {sys.nstates} entries; "
                         f"got {x0.size}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("initial_state must be finite")
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params must be a dict; got {params!r}")
    check_param_keys(sys, params)
    params = _normalised(params)
    if np.abs(x0).max(initial=0.0) >= state_bound:
        k = int(np.abs(x0).argmax())
        raise ValueError(f"initial_state has {sys.state_labels[k]} = "
                         f"{x0[k]:g}, beyond state_bound = {state_bound:g}")
    _check_memory(sys, T.size)
    extra = _real_array("breakpoints", breakpoints)
    if not np.all(np.isfinite(extra)):
        raise ValueError(f"breakpoints must be finite; got {extra.tolist()}")
    if solve_ivp_kwargs is not None and not isinstance(solve_ivp_kwargs,
                                                       dict):
        raise TypeError(f"solve_ivp_kwargs must be a dict; got "
                        f"{solve_ivp_kwargs!r}")
    ivp = dict(solve_ivp_kwargs or {})
    check_solver_options(ivp, solve_ivp_method, sys.nstates)

    diagram = flatten(sys)              # a single block is one leaf
    merged = diagram.leaf_params(params)
    for leaf, p in zip(diagram.leaves, merged):
        if isinstance(leaf, Block):
            leaf.check_params(leaf.local_params(p))
    cuts, resets = _events(diagram, merged, T[0], T[-1], extra)

    # the budget is enforced by an event at the end of a step, which keeps
    # what was computed; the counter's own limit is only a safety net
    counter = Counter(limit=max_evaluations + 1000, progress=progress,
                      t_start=float(T[0]))
    if engine == 'numba':
        from .engines.numba import NumbaEngine
        runner = NumbaEngine(sys, diagram, params, counter, ivp,
                             method=solve_ivp_method,
                             record_steps=record_steps)
    else:
        runner = _PythonEngine(sys, diagram, params, counter,
                               solve_ivp_method, ivp, fast, record_steps)

    # outputs and states by row (time), written in place by the engines;
    # the response copies them once
    Y = np.empty((T.size, sys.noutputs))
    X = np.empty((T.size, sys.nstates))
    edges = [T[0], *cuts, T[-1]]
    rows, messages, failure = 0, [], None
    x = x0
    limits = (state_bound, max_evaluations, T[-1])
    for a, b in zip(edges[:-1], edges[1:]):
        last = b == T[-1]
        i0, i1 = np.searchsorted(T, [a, b], side='left')
        if last:
            i1 = T.size
        x = _apply_resets(a, x, resets.get(a), diagram, runner.leaf_inputs,
                          runner.leaf_params)
        rows, failure, seg = _segment(sys, runner, counter, T, i0, i1, a, b,
                                      x, Y, X, limits)
        if failure is not None and engine == 'numba' \
                and failure[2] in _CONFIRMED and rows > i0:
            # the same run on the python engine from the last sound row,
            # so that both engines name the same cause the same way
            # (a budget of its own: a python run that does not fail within
            # it says nothing, and numba's failure stands)
            python = _PythonEngine(sys, diagram, params, counter,
                                   solve_ivp_method, ivp, True)
            k = rows - 1
            spare = (state_bound, min(max_evaluations,
                                      counter.count + _CONFIRM_BUDGET), T[-1])
            rows_py, failure_py, _ = _segment(
                sys, python, counter, T, k, i1, T[k], b, X[k].copy(), Y, X,
                spare)
            if failure_py is not None and failure_py[2] in _CONFIRMED \
                    + ('block',):
                rows, failure = rows_py, failure_py
        if seg is not None:
            messages.append(seg.message)
        if failure is not None or (seg.stop is not None
                                   and seg.stop[0] == 'event'):
            break
        x = seg.x_end
        if last and b in resets:
            # a reset at the last time point: its sample shows the reset
            x = _apply_resets(b, x, resets[b], diagram, runner.leaf_inputs,
                              runner.leaf_params)
            X[rows - 1] = x
            Y[rows - 1] = runner.output(b, x)

    failure = failure[:2] if failure is not None else None
    out = _response(sys, T[:rows], Y[:rows], X[:rows], failure, messages,
                    params, counter.count,
                    _steps(sys, runner, T[rows - 1] if rows else -math.inf)
                    if record_steps else None)
    del X, Y
    if failure is not None and not ignore_errors:
        raise SimulationError(failure[0], failure[1], out)
    return out


#: Failures that the python engine confirms for the numba engine:
#: non-finite values (numba's NaN where Python raises, e.g. a domain
#: error). A block's error is the numba engine's own, at its exact time.
_CONFIRMED = ('diverged', 'nonfinite')
#: Evaluations the python engine may spend confirming such a failure.
_CONFIRM_BUDGET = 50_000


def _segment(sys, runner, counter, T, i0, i1, a, b, x, Y, X, limits):
    """Integrate one segment into rows i0..i1 of Y and X.

    Returns (rows sound, None or (message, t, kind), `Segment` or None).
    """
    state_bound, budget, T_end = limits
    try:
        seg = runner.run(a, b, T[i0:i1], x, Y[i0:i1], X[i0:i1],
                         state_bound, budget, T_end)
    except BudgetExceeded as exc:
        return i0, (_budget_message(sys, exc.t, T_end, budget, counter),
                    exc.t, 'budget'), None
    except BlockFailure as exc:             # a block's own error
        good, failure = _check_rows(sys, T[i0:i0 + exc.filled],
                                    Y[i0:i0 + exc.filled],
                                    X[i0:i0 + exc.filled])
        return i0 + good, failure or (_block_message(sys, exc), exc.t,
                                      'block'), None
    except Exception as exc:                # an engine that kept nothing
        t = counter.t if counter.t is not None else a
        return i0, (_block_message(sys, BlockFailure(exc, t, 0)), t,
                    'block'), None
    good, failure = _check(sys, T[i0:i0 + seg.filled],
                           Y[i0:i0 + seg.filled], X[i0:i0 + seg.filled],
                           seg, b, state_bound, budget, T_end, counter)
    if failure is not None and failure[2] == 'diverged':
        failure = (_name_nonfinite(sys, runner, failure, seg),) + failure[1:]
    return i0 + good, failure, seg


def _name_nonfinite(sys, runner, failure, seg):
    """The failure's message, naming the first output of the loop that
    is not finite at the failure's time (a reference that turned NaN)."""
    message, t = failure[0], failure[1]
    try:
        y = np.asarray(runner.output(t, seg.x_end), dtype=float)
    except Exception:                       # the failure says enough
        return message
    bad = ~np.isfinite(y)
    if not bad.any():
        return message
    k = int(bad.argmax())
    head, _, tail = message.partition(" s: ")
    return (f"{head} s: output {sys.output_labels[k]} = {y[k]} at "
            f"t = {t:.6g} s; {tail}")


def _block_message(sys, exc):
    cause = exc.cause
    who = f"block '{exc.block}'" if exc.block else "a block"
    where = f" in {exc.where}" if exc.where else ""
    return (f"simulation of '{sys.name}' failed at t = {exc.t:.6g} s: "
            f"{who} raised {type(cause).__name__}{where}: {cause}")


def _budget_message(sys, t, T_end, budget, counter=None):
    need = needed(t, counter, T_end) if counter is not None else None
    hint = (f"; at its mean pace so far the whole run needs about "
            f"{need:.3g}: pass max_evaluations={_round_up(need)} (or "
            f"fewer output points or a shorter horizon), or look for a "
            f"loop chattering at a tiny step" if need else
            " (the loop is probably chattering at a tiny step)")
    spent = counter is None or counter.count >= budget
    verb = "needed" if spent else "would need"
    after = "" if spent else f" (it stopped after {counter.count})"
    return (f"simulation of '{sys.name}' stopped at t = {t:.6g} s of "
            f"{T_end:g} s: it {verb} more than {budget} right-hand-side "
            f"evaluations (max_evaluations){after}{hint}")


def _round_up(n):
    """`n` rounded up to two significant digits."""
    scale = 10 ** max(int(math.floor(math.log10(n))) - 1, 0)
    return int(math.ceil(n / scale) * scale)


def _largest(sys, x):
    x = np.asarray(x, dtype=float)
    bad = ~np.isfinite(x)
    k = int(bad.argmax()) if bad.any() else int(np.abs(x).argmax())
    return sys.state_labels[k], x[k]


def _check_rows(sys, times, Y, X):
    """(rows that are finite, None or (message, t, kind))."""
    for what, values, labels in (('state', X, sys.state_labels),
                                 ('output', Y, sys.output_labels)):
        bad = ~np.isfinite(values).all(axis=1)
        if bad.any():
            k = int(bad.argmax())
            col = int((~np.isfinite(values[k])).argmax())
            return k, (f"simulation of '{sys.name}' diverged at t = "
                       f"{times[k]:.6g} s: {what} {labels[col]} = "
                       f"{values[k, col]}", float(times[k]), 'nonfinite')
    return len(times), None


def _check(sys, times, Y, X, seg, t_end, bound, budget, T_end, counter):
    """(rows that are sound, None or (message, t, kind)) for one
    segment."""
    name = sys.name
    rows, failure = _check_rows(sys, times, Y, X)
    if failure is not None:
        return rows, failure
    rows = len(times)
    if seg.stop is not None:
        what, when = seg.stop
        if what == 'bound':
            label, value = _largest(sys, seg.x_end)
            return rows, (f"simulation of '{name}' diverged near t = "
                          f"{when:.6g} s: |{label}| passed {bound:g}", when,
                          'bound')
        if what == 'budget':
            return rows, (_budget_message(sys, when, T_end, budget,
                                          counter), when, 'budget')
        if what == 'stall':
            t, rate = when
            return rows, (
                f"simulation of '{name}' stalled at t = {t:.6g} s of "
                f"{T_end:g} s: the step size collapsed to about "
                f"{6 * rate:.2g} s against "
                f"{6 * counter.best_rate:.2g} s at its fastest so far "
                f"(the last {_STALL_WINDOW} "
                f"right-hand-side evaluations advanced t by "
                f"{rate * _STALL_WINDOW:.3g} s), so finishing would need "
                f"more than max_evaluations = {budget}; the loop is "
                f"probably chattering", t, 'stall')
        return rows, None                   # a user's terminal event
    if not seg.success or seg.t_end < t_end:
        t = float(counter.t) if counter.t is not None else seg.t_end
        label, value = _largest(sys, seg.x_end) if seg.x_end.size \
            else ('?', math.nan)
        return rows, (f"simulation of '{name}' diverged near t = {t:.6g} s: "
                      f"{seg.message}; largest state {label} = {value:.4g}",
                      t, 'diverged')
    return rows, None


def _steps(sys, runner, t_last):
    """The outputs at the accepted steps up to `t_last`, as a response."""
    times, outputs = runner.step_outputs()
    keep = times <= t_last
    times, outputs = times[keep], outputs[keep]
    good = np.isfinite(outputs).all(axis=1)
    if not good.all():
        times, outputs = times[:good.argmin()], outputs[:good.argmin()]
    return control.TimeResponseData(
        times, outputs.T, None, None, issiso=False,
        output_labels=list(sys.output_labels), sysname=sys.name,
        title=f"Accepted steps of {sys.name}", plot_inputs=False)


def _response(sys, time, Y, X, failure, messages, params, evaluations,
              steps=None):
    return SimulationResponse(
        time, Y.T, X.T, None,
        issiso=False, output_labels=list(sys.output_labels),
        state_labels=list(sys.state_labels), input_labels=[],
        sysname=sys.name, title=f"Simulation of {sys.name}",
        params=params, success=failure is None,
        message=failure[0] if failure else
        ("; ".join(m for m in messages if m) or None),
        plot_inputs=False, rhs_evaluations=evaluations, steps=steps)
