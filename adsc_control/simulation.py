"""Simulating a block diagram: events, resets, guards and engines.

`simulate` integrates a closed loop (a system without inputs) over
`timepts`. It collects the blocks' breakpoints and resets through nested
interconnections, restarts the integration at each breakpoint and applies
the resets there, keeps the right-hand-side count and the evaluation
budget around the right-hand side it integrates, and turns every way a run
can go wrong into a `SimulationError` that says what and when.
"""

import difflib
import math
import numbers
import warnings

import numpy as np

import control

from ._validate import warnings_given
from .blocks import Block
from .exceptions import ParameterWarning
from .engines import ENGINES, runner as engine_runner
from .engines.diagram import flatten, leaves
from .engines.options import check_solver_options
from .engines.outcome import CONFIRM_BUDGET, CONFIRMED, run_segment
from .engines.segment import Counter

__all__ = ['simulate', 'event_times', 'check_param_keys', 'param_keys',
           'MAX_RESULT_BYTES', 'SimulationError',
           'SimulationResponse', 'ENGINES']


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

    @classmethod
    def of_rows(cls, time, Y, X, labels, **kwargs):
        """The response of a run's rows `Y`, `X` (by time), not copied.

        `control.TimeResponseData` copies the arrays it is given and checks
        the labels one by one (a cost that grows with the signals). It is
        built here on no time points (the counts of signals, which it
        derives from the arrays' first dimension, are those of the full
        arrays) and without labels; then its documented ``t``, ``y``, ``x``
        become the run's arrays (``y`` is ``Y.T``) and its labels
        `labels` = (outputs, states), lists python-control checked when
        it named the signals. The result is the response the constructor
        builds from copies (tests/test_simulation_fixed_cost.py compares
        them attribute by attribute, so a python-control that derives
        more from its data fails there).
        """
        out = cls(time[:0], Y[:0].T, X[:0].T, None, issiso=False,
                  input_labels=[], **kwargs)
        out._hold(np.atleast_1d(time), Y.T, X.T, labels)
        return out

    def _hold(self, time, outputs, states, labels):
        self.t, self.y, self.x = time, outputs, states
        # the labels python-control would keep (None for no signals)
        self.output_labels = list(labels[0]) or None
        self.state_labels = list(labels[1]) or None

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
    if type(value) is np.ndarray and value.dtype == np.float64:
        # as below, without the tests
        return value.copy() if value.ndim == 1 else value.reshape(-1).copy()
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
    return tuple(sorted(_param_keys(sys)))


def _param_keys(sys):
    """The keys of `param_keys`, as a set: those of `sys` and of its leaf
    blocks (found as `leaves` finds them, their params not merged)."""
    keys = set(sys.params)
    stack = [sys]
    while stack:
        s = stack.pop()
        if isinstance(s, control.InterconnectedSystem):
            stack.extend(s.syslist)
        else:
            keys.update(s.params)
    return keys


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
    known = _param_keys(sys)
    unknown = [k for k in params if k not in known]
    if not unknown:
        return
    valid = tuple(sorted(known))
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


#: Largest result `simulate` allocates, in bytes: the outputs and states
#: at every output time, counted twice (room for one copy of them; the
#: response itself keeps the engine's arrays, uncopied).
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

def _block_events(diagram, leaf_params):
    """The Block leaves' event times (a tuple, without repeats) and
    resets ((time, leaf index, fn), in leaf order), times resolved from
    their parameters."""
    times, resets = {}, []
    for k, (leaf, p) in enumerate(zip(diagram.leaves, leaf_params)):
        if isinstance(leaf, Block):
            local = leaf.local_params(p)
            times.update(dict.fromkeys(leaf.event_times(local)))
            resets.extend((when, k, fn)
                          for when, fn in leaf.reset_list(local))
    return tuple(times), tuple(resets)


def _events(diagram, leaf_params, T0, T1, extra, token=None):
    """Sorted breakpoints inside (T0, T1] and the resets per time.

    The blocks' own times depend on their parameters only: under the
    parameters' `Diagram.params_token` they are kept on the diagram.
    """
    block_times, block_resets = diagram.remember(
        'events', token, lambda: _block_events(diagram, leaf_params))
    resets = {}
    for when, k, fn in block_resets:
        if when < T0:
            warnings.warn(
                f"block '{diagram.leaves[k].name}' resets its state at t = "
                f"{when:g} s, before the run starts at {T0:g} s: its state "
                f"in initial_state is used as given", ParameterWarning,
                stacklevel=3)
        elif when <= T1:
            resets.setdefault(when, []).append((k, fn))
    times = set(block_times)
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


def _apply_resets(t, x, entries, diagram, runner):
    """The state after the resets due at time t (`runner`'s
    ``leaf_inputs`` and ``leaf_params``, read only if there are any)."""
    if not entries:
        return x
    inputs, leaf_params = runner.leaf_inputs(t, x), runner.leaf_params
    x = np.array(x, dtype=float)
    for k, fn in entries:
        s = diagram.states[k]
        x[s] = fn(t, x[s], inputs[k], leaf_params[k])
    return x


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
    T, x0, params, extra, ivp = _arguments(
        sys, timepts, initial_state, params, engine, breakpoints,
        state_bound, max_evaluations, solve_ivp_method, solve_ivp_kwargs)
    diagram, token, cuts, resets = _prepare(sys, params, T, extra)
    # the budget is enforced by an event at the end of a step, which keeps
    # what was computed; the counter's own limit is only a safety net
    counter = Counter(limit=max_evaluations + 1000, progress=progress,
                      t_start=float(T[0]))
    run = _Run(sys, diagram, params, ivp, solve_ivp_method, counter, T,
               (state_bound, max_evaluations, T[-1]), token)
    runner = run.runner(engine, fast, record_steps)
    rows, failure, messages = _run_segments(run, runner, engine, cuts,
                                            resets, x0)
    out = _assemble(run, runner, rows, failure, messages, record_steps)
    if failure is not None and not ignore_errors:
        raise SimulationError(failure[0], failure[1], out)
    return out


# -- the parts of simulate ------------------------------------------------------

def _arguments(sys, timepts, initial_state, params, engine, breakpoints,
               state_bound, max_evaluations, method, solve_ivp_kwargs):
    """Every argument checked: (T, x0, params, breakpoints, ivp)."""
    _check_system(sys)
    _check_options(state_bound, max_evaluations, engine)
    T = _real_array("timepts", timepts)
    # increasing (NaN compares False) from a finite first time to a
    # finite last one: finite throughout
    if T.size < 2 or not (math.isfinite(T[0]) and math.isfinite(T[-1])
                          and (T[1:] > T[:-1]).all()):
        raise ValueError("timepts must be finite and increasing with at "
                         "least 2 points")
    x0 = _real_array("initial_state", initial_state)
    if x0.size != sys.nstates:
        raise ValueError(f"initial_state must have {sys.nstates} entries; "
                         f"got {x0.size}")
    largest = np.abs(x0).max(initial=0.0)  # NaN if one is NaN
    if not math.isfinite(largest):
        raise ValueError("initial_state must be finite")
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params must be a dict; got {params!r}")
    check_param_keys(sys, params)
    params = _normalised(params)
    if largest >= state_bound:
        k = int(np.abs(x0).argmax())
        raise ValueError(f"initial_state has {sys.state_labels[k]} = "
                         f"{x0[k]:g}, beyond state_bound = {state_bound:g}")
    _check_memory(sys, T.size)
    extra = np.zeros(0) if isinstance(breakpoints, tuple) \
        and not breakpoints else _real_array("breakpoints", breakpoints)
    if extra.size and not np.isfinite(extra).all():
        raise ValueError(f"breakpoints must be finite; got {extra.tolist()}")
    if solve_ivp_kwargs is not None and not isinstance(solve_ivp_kwargs,
                                                       dict):
        raise TypeError(f"solve_ivp_kwargs must be a dict; got "
                        f"{solve_ivp_kwargs!r}")
    ivp = dict(solve_ivp_kwargs or {})
    check_solver_options(ivp, method, sys.nstates)
    return T, x0, params, extra, ivp


def _prepare(sys, params, T, extra):
    """The diagram, its blocks' parameters checked, and the events:
    (diagram, the parameters' `Diagram.params_token`, breakpoints inside
    the run, resets by time)."""
    diagram = flatten(sys)              # a single block is one leaf
    merged = diagram.leaf_params(params)
    token = diagram.params_token(params)

    def check():
        given = warnings_given()
        for leaf, p in zip(diagram.leaves, merged):
            if isinstance(leaf, Block):
                leaf.check_params(leaf.local_params(p))
        if warnings_given() != given:
            raise _Warned               # not kept: checked again next run

    try:                                # once per parameter snapshot
        diagram.remember('checked', token, check)
    except _Warned:
        pass
    cuts, resets = _events(diagram, merged, T[0], T[-1], extra, token)
    return diagram, token, cuts, resets


class _Warned(Exception):
    """A block's check gave a `ParameterWarning` (`_prepare`)."""


class _Run:
    """What the parts of one run share: the system and its diagram, the
    run's parameters (and their `Diagram.params_token`) and solver
    options, the counter, the output times, the limits, and the rows of
    outputs Y and states X (by time), written in place by the engines
    and handed to the response as they are (no copy)."""

    def __init__(self, sys, diagram, params, ivp, method, counter, T,
                 limits, token=None):
        self.sys, self.diagram, self.params = sys, diagram, params
        self.ivp, self.method, self.counter = ivp, method, counter
        self.T, self.limits, self.token = T, limits, token
        self.Y = np.empty((T.size, sys.noutputs))
        self.X = np.empty((T.size, sys.nstates))

    def runner(self, engine, fast=True, record_steps=False):
        """A runner of `engine` for this run (`adsc_control.engines`)."""
        # what the numba engine would compute again
        extra = dict(token=self.token) if engine == 'numba' else {}
        return engine_runner(engine)(
            self.sys, self.diagram, self.params, self.counter, self.ivp,
            method=self.method, record_steps=record_steps, fast=fast,
            **extra)

    def segment(self, runner, i0, i1, a, b, x, limits=None):
        """One segment into rows i0..i1 (`outcome.run_segment`)."""
        return run_segment(self.sys, runner, self.counter, self.T, i0, i1,
                           a, b, x, self.Y, self.X, limits or self.limits)


def _run_segments(run, runner, engine, cuts, resets, x):
    """Integrate from breakpoint to breakpoint, applying the resets.

    Returns (rows sound, None or (message, t, kind), the solver's
    messages).
    """
    T, X, Y, counter = run.T, run.X, run.Y, run.counter
    state_bound, max_evaluations, T_end = run.limits
    edges = [T[0], *cuts, T[-1]]
    rows, messages, failure = 0, [], None
    for a, b in zip(edges[:-1], edges[1:]):
        last = b == T[-1]
        i0 = int(T.searchsorted(a))
        i1 = T.size if last else int(T.searchsorted(b))
        x = _apply_resets(a, x, resets.get(a), run.diagram, runner)
        rows, failure, seg = run.segment(runner, i0, i1, a, b, x)
        if failure is not None and engine == 'numba' \
                and failure[2] in CONFIRMED and rows > i0:
            # the same run on the python engine from the last sound row,
            # so that both engines name the same cause the same way
            # (a budget of its own: a python run that does not fail within
            # it says nothing, and numba's failure stands)
            k = rows - 1
            spare = (state_bound, min(max_evaluations,
                                      counter.count + CONFIRM_BUDGET), T_end)
            rows_py, failure_py, _ = run.segment(
                run.runner('python'), k, i1, T[k], b, X[k].copy(), spare)
            if failure_py is not None and failure_py[2] in CONFIRMED \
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
            x = _apply_resets(b, x, resets[b], run.diagram, runner)
            X[rows - 1] = x
            Y[rows - 1] = runner.output(b, x)
    return rows, failure, messages


def _assemble(run, runner, rows, failure, messages, record_steps):
    """The response: the sound rows, the failure's message or the
    solver's, the evaluations, and the accepted steps if recorded."""
    sys, T = run.sys, run.T
    failure = failure[:2] if failure is not None else None
    steps = (_steps(sys, runner, T[rows - 1] if rows else -math.inf)
             if record_steps else None)
    out = _response(sys, T[:rows], run.Y[:rows], run.X[:rows], failure,
                    messages, run.params, run.counter.count, steps)
    run.X = run.Y = None
    return out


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
    """The response of the rows `Y`, `X` (by time) at `time`, without a
    copy (`SimulationResponse.of_rows`)."""
    return SimulationResponse.of_rows(
        time, Y, X, (sys.output_labels, sys.state_labels),
        sysname=sys.name, title=f"Simulation of {sys.name}",
        params=params, success=failure is None,
        message=failure[0] if failure else
        ("; ".join(m for m in messages if m) or None),
        plot_inputs=False, rhs_evaluations=evaluations, steps=steps)
