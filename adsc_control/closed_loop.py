"""Wiring the blocks with `control.interconnect`, and simulating them."""

import weakref

import numpy as np

import control

from .controller import BudgetExceeded, adsc_controller
from .design import ADSCDesign
from .fast import one_pass_system
from .filters import dsc_filter
from .fuzzy import fuzzy_approximator

__all__ = ['adsc_closed_loop', 'state_vector', 'simulate']


def _require(sys, what, inputs=(), outputs=()):
    if not isinstance(sys, control.NonlinearIOSystem):
        raise TypeError(f"{what} must be a control.NonlinearIOSystem; "
                        f"got {sys!r}")
    for kind, names, have in (("input", inputs, sys.input_labels),
                              ("output", outputs, sys.output_labels)):
        missing = [s for s in names if s not in have]
        if missing:
            raise ValueError(
                f"{what} '{sys.name}' lacks the {kind} signal(s) {missing}; "
                f"its {kind}s are {have}")


def adsc_closed_loop(plant, fault, reference, design, *, approximators=None,
                     filters=None, controller=None, name='adsc'):
    """Wire the blocks of Section 3 into one closed loop.

    Every input is fed by the output of the same name::

        reference      yd, dyd        -> controller
        plant          x1..xn         -> approximators, controller
        approximators  fi_hat         -> controller
        controller     Si             -> approximator i
                       psiid          -> filter i
                       u              -> fault
        filters        yid            -> controller
        fault          v              -> plant

    The longest chain of direct feedthrough is approximator → controller
    → fault, so python-control's static-I/O loop settles in 5 passes.

    Parameters
    ----------
    plant : control.NonlinearIOSystem
        Input ``v``, outputs ``x1..xn`` (and ``f1..fn`` if known), e.g.
        from `strict_feedback_plant`.
    fault : control.NonlinearIOSystem
        Input ``u``, output ``v``, e.g. from `actuator_fault`.
    reference : control.NonlinearIOSystem
        Outputs ``yd``, ``dyd``, e.g. from `reference_signal`.
    design : ADSCDesign
        From `adsc_design`; sets the order n.
    approximators, filters, controller : optional
        Blocks to use instead of the ones built from `design` (one
        approximator per approximated step, filters for steps 2..n).
    name : str, optional
        Name of the interconnected system.

    Returns
    -------
    control.InterconnectedSystem
        No inputs. Outputs ``y``, ``yd``, ``e``, ``u``, ``v``,
        ``delta_hat``, ``alpha``, ``x1..xn``, ``S1..Sn``, ``y2d..ynd``,
        ``psi2d..psind``, ``fi`` (where the plant gives them),
        ``fi_hat`` and ``rho`` (where the fault gives it). States are the
        blocks' own names (``x1``, ``theta1[0]``, ``y2d``, ``delta_hat``);
        see `state_vector`. ``sys.breakpoints`` lists the blocks'
        discontinuity times (the fault onset), used by `simulate`.
    """
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    n = design.n
    xs = [f'x{i}' for i in range(1, n + 1)]
    _require(plant, "plant")
    if plant.nstates != n:
        raise ValueError(
            f"plant '{plant.name}' has order {plant.nstates} but the design "
            f"has order {n}")
    _require(plant, "plant", inputs=['v'], outputs=xs)
    _require(fault, "fault", inputs=['u'], outputs=['v'])
    _require(reference, "reference", outputs=['yd', 'dyd'])

    steps = design.approximated_steps
    for what, given, want in (("approximators", approximators, len(steps)),
                              ("filters", filters, n - 1)):
        if given is not None and len(given) != want:
            raise ValueError(f"{what} must hold {want} blocks for this "
                             f"design (order {n}); got {len(given)}")
    if approximators is None:
        approximators = [
            fuzzy_approximator(design.basis(i), design.Phi[i - 1],
                               design.eta[i - 1], design.theta0[i - 1])
            for i in design.approximated_steps]
    if filters is None:
        filters = [dsc_filter(design.tau[i - 2], index=i)
                   for i in range(2, n + 1)]
    if controller is None:
        controller = adsc_controller(design)
    for k, i in enumerate(steps):
        _require(approximators[k], f"approximators[{k}]",
                 inputs=[f'x{j}' for j in range(1, i + 1)] + [f'S{i}'],
                 outputs=[f'f{i}_hat'])
    for k, filt in enumerate(filters):
        _require(filt, f"filters[{k}]", inputs=[f'psi{k + 2}d'],
                 outputs=[f'y{k + 2}d'])
    _require(controller, "controller", outputs=['u', 'delta_hat', 'alpha']
             + [f'S{i}' for i in range(1, n + 1)]
             + [f'psi{i}d' for i in range(2, n + 1)])
    syslist = [reference, plant, fault, *approximators, *filters, controller]

    outlist, outputs = [], []

    def out(label, block, signal):
        outlist.append(f'{block.name}.{signal}')
        outputs.append(label)

    out('y', plant, 'x1')
    out('yd', reference, 'yd')
    out('e', controller, 'S1')
    for label in ('u', 'delta_hat', 'alpha'):
        out(label, controller, label)
    out('v', fault, 'v')
    if 'rho' in fault.output_labels:
        out('rho', fault, 'rho')
    for x in xs:
        out(x, plant, x)
    for i in range(1, n + 1):
        out(f'S{i}', controller, f'S{i}')
    for i in range(2, n + 1):
        out(f"y{i}d", filters[i - 2], f"y{i}d")
        out(f'psi{i}d', controller, f'psi{i}d')
    for i in range(1, n + 1):
        if f'f{i}' in plant.output_labels:
            out(f'f{i}', plant, f'f{i}')
    for k, i in enumerate(design.approximated_steps):
        out(f'f{i}_hat', approximators[k], f'f{i}_hat')

    states = [s for block in syslist for s in block.state_labels]
    if len(set(states)) != len(states):
        states = None           # fall back on python-control's names
    sys = control.interconnect(
        syslist, inplist=[], outlist=outlist, outputs=outputs,
        states=states, name=name)
    sys.breakpoints = tuple(sorted(
        {float(t) for block in syslist
         for t in getattr(block, 'breakpoints', ())}))
    sys.design = design
    sys.evaluations = getattr(controller, 'evaluations', None)
    return sys


def state_vector(sys, default=0.0, **values):
    """Form a state vector of `sys` from named values.

    Each keyword is a state name (``x1=1.0``, ``delta_hat=0.01``) or the
    base of an indexed family (``theta1=0.025`` sets every
    ``theta1[k]``; a sequence sets them in order). States not named get
    `default`.

    Examples
    --------
    >>> from adsc_control import paper_case, state_vector
    >>> case = paper_case(1)
    >>> x0 = state_vector(case.closed_loop, x1=1.0, x2=0.5, theta1=0.025,
    ...                   theta2=0.025, theta3=0.025, delta_hat=0.01)
    >>> bool((x0 == case.initial_state).all())
    True
    """
    labels = list(sys.state_labels)
    index = {label: k for k, label in enumerate(labels)}
    x0 = np.full(len(labels), float(default))
    for key, value in values.items():
        if key in index:
            slots = [index[key]]
        else:
            slots = [k for k, label in enumerate(labels)
                     if label.startswith(key + '[')]
        if not slots:
            bases = sorted({label.split('[')[0] for label in labels})
            raise ValueError(
                f"{key!r} is not a state of '{sys.name}'; states and "
                f"families are {bases}")
        value = np.asarray(value, dtype=float)
        if value.ndim and value.size != len(slots):
            raise ValueError(
                f"{key} needs {len(slots)} values; got {value.size}")
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{key} must be finite; got {value!r}")
        x0[slots] = value.reshape(-1) if value.ndim else value
    return x0


_ONE_PASS = weakref.WeakKeyDictionary()


def _one_pass(sys):
    """The one-pass evaluator of `sys` (cached), or None."""
    if sys not in _ONE_PASS:
        _ONE_PASS[sys] = one_pass_system(sys)
    return _ONE_PASS[sys]


class SimulationError(RuntimeError):
    """A simulation that diverged, failed or ran out of its budget.

    Attributes
    ----------
    t : float
        Time reached when it stopped.
    response : control.TimeResponseData or None
        What was computed up to then (the segment that failed).
    """

    def __init__(self, message, t=None, response=None):
        super().__init__(message)
        self.t, self.response = t, response


def _largest_state(sys, x):
    x = np.asarray(x, dtype=float)
    bad = ~np.isfinite(x)
    k = int(bad.argmax()) if bad.any() else int(np.abs(x).argmax())
    return sys.state_labels[k], x[k]


def simulate(sys, timepts, initial_state, breakpoints=None, fast=True,
             state_bound=1e12, max_evaluations=1_000_000, **kwargs):
    """Simulate `sys` with `control.input_output_response`, split at jumps.

    The right-hand side jumps at each breakpoint (the fault onset t1);
    the integration is restarted there, so the result does not depend on
    whether the solver happens to step across it.

    With `fast` (the default), an interconnected system without inputs
    is simulated through `one_pass_system`, which evaluates the same
    blocks once each per call instead of in python-control's fixed-point
    loop: the same numbers (bit for bit in the tests), about 3 times
    sooner. Where the blocks' feedthrough loops, the stock loop is used.

    A run that blows up (a state beyond `state_bound`, a non-finite
    state, a solver failure) or that needs more than `max_evaluations`
    right-hand-side evaluations (a loop chattering at a tiny step) stops
    with a `SimulationError` that says what happened and when; with
    ``ignore_errors=True`` the partial response is returned instead, with
    ``success`` False and that message. A response never has ``success``
    True and non-finite values.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A system without inputs (a closed loop).
    timepts : array_like
        Increasing output times; the first is the start time.
    initial_state : array_like
        State at ``timepts[0]``.
    breakpoints : sequence of float, optional
        Times of discontinuity (default ``sys.breakpoints`` if present).
    fast : bool, optional
        Use the one-pass evaluation where possible (default True).
    state_bound : float, optional
        Largest |state| taken as bounded (default 1e12).
    max_evaluations : int, optional
        Budget of right-hand-side evaluations, counted by the controller
        block (default one million, about two minutes).
    **kwargs
        Forwarded to `control.input_output_response` (for instance
        `solve_ivp_kwargs`, `solve_ivp_method`, `params`,
        `ignore_errors`).

    Returns
    -------
    control.TimeResponseData
        With ``rhs_evaluations`` where the controller counts them.

    Raises
    ------
    SimulationError
        If the run diverges, the solver fails or the budget is spent.
    """
    source = sys
    if fast and isinstance(sys, control.InterconnectedSystem) \
            and not sys.ninputs:
        sys = _one_pass(sys) or sys
    T = np.asarray(timepts, dtype=float).reshape(-1)
    if T.size < 2 or not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError("timepts must be finite and increasing with at "
                         "least 2 points")
    x0 = np.array(initial_state, dtype=float).reshape(-1)
    if x0.size != sys.nstates:
        raise ValueError(f"initial_state must have {sys.nstates} entries; "
                         f"got {x0.size}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("initial_state must be finite")
    if breakpoints is None:
        breakpoints = getattr(sys, 'breakpoints', ())
    cuts = [float(b) for b in breakpoints if T[0] < b < T[-1]]
    edges = [T[0], *sorted(cuts), T[-1]]
    ignore_errors = kwargs.pop('ignore_errors', False)
    ivp = dict(kwargs.pop('solve_ivp_kwargs', None) or {})

    def blowup(t, x):
        return state_bound - np.max(np.abs(x))
    blowup.terminal = True
    events = ivp.pop('events', None)
    events = [] if events is None else list(np.atleast_1d(events))
    ivp['events'] = events + [blowup]

    counter = getattr(sys, 'evaluations', None)
    start = counter.count if counter is not None else 0
    pieces, messages, failure = [], [], None
    try:
        if counter is not None:
            counter.limit = start + max_evaluations
        for a, b in zip(edges[:-1], edges[1:]):
            keep = (T >= a) & (T < b) if b < T[-1] else (T >= a)
            pts = np.unique(np.concatenate(([a], T[keep], [b])))
            x0 = _apply_resets(source, a, x0, kwargs.get('params'))
            try:
                resp = control.input_output_response(
                    sys, pts, 0, x0, ignore_errors=True,
                    solve_ivp_kwargs=ivp, **kwargs)
            except BudgetExceeded:
                failure = (f"simulation of '{sys.name}' stopped at t = "
                           f"{counter.t:.6g} s of {T[-1]:g} s: it needed more "
                           f"than {max_evaluations} right-hand-side "
                           f"evaluations (the loop is probably chattering at "
                           f"a tiny step)", counter.t, None)
                break
            failure = _check(sys, resp, b, state_bound, counter)
            take = np.isin(resp.time, T[keep])
            pieces.append((resp.time[take], resp.outputs[:, take],
                           resp.states[:, take]))
            messages.append(resp.message)
            if failure is not None:
                break
            x0 = np.array(resp.states[:, -1])
    finally:
        if counter is not None:
            counter.limit = None
    if failure is not None and not ignore_errors:
        raise SimulationError(*failure)
    if not pieces:
        pieces.append((T[:0], np.zeros((sys.noutputs, 0)),
                       np.zeros((sys.nstates, 0))))
    out = control.TimeResponseData(
        np.concatenate([p[0] for p in pieces]),
        np.concatenate([p[1] for p in pieces], axis=1),
        np.concatenate([p[2] for p in pieces], axis=1),
        np.zeros((0, sum(p[0].size for p in pieces))), issiso=sys.issiso(),
        output_labels=sys.output_labels, state_labels=sys.state_labels,
        input_labels=sys.input_labels, sysname=sys.name,
        title=f"Input/output response for {sys.name}",
        params=kwargs.get('params'), success=failure is None,
        message=failure[0] if failure else
        ("; ".join(m for m in messages if m) or None))
    if counter is not None:
        out.rhs_evaluations = counter.count - start
    return out


def _apply_resets(sys, t, x0, params):
    """Set the states that blocks reset at time t (e.g. a lock's hold).

    A block lists ``resets = ((t_k, fn), ...)``; at t_k its state becomes
    ``fn(t_k, x_block, u_block)``, u_block being its input there.
    """
    blocks = getattr(sys, 'syslist', None)
    if not blocks or not any(r_t == t for b in blocks
                             for r_t, _ in getattr(b, 'resets', ())):
        return x0
    evaluator = _one_pass(sys)
    if evaluator is None:
        raise ValueError(f"'{sys.name}' has a block that resets its state "
                         f"at t = {t:g}, which needs the one-pass "
                         f"evaluation, but its blocks' feedthrough loops")
    inputs = evaluator.subsystem_inputs(t, x0, params)
    x0 = np.array(x0, dtype=float)
    for k, block in enumerate(blocks):
        for r_t, fn in getattr(block, 'resets', ()):
            if r_t == t:
                s = slice(sys.state_offset[k],
                          sys.state_offset[k] + block.nstates)
                x0[s] = fn(t, x0[s], inputs[k])
    return x0


def _check(sys, resp, t_end, bound, counter):
    """None if the segment reached `t_end` finite, else (message, t, resp).

    The response holds the output times reached; the controller's counter,
    where there is one, knows the last time the solver evaluated.
    """
    states = resp.states
    bad = ~np.all(np.isfinite(states), axis=0)
    if bad.any():
        k = int(bad.argmax())
        label, value = _largest_state(sys, states[:, k])
        return (f"simulation of '{sys.name}' diverged at t = "
                f"{resp.time[k]:.6g} s: {label} = {value}", resp.time[k], resp)
    if not resp.success or resp.time[-1] < t_end:
        t = float(resp.time[-1]) if resp.time.size else float('nan')
        if counter is not None and counter.t is not None:
            t = float(counter.t)
        label, value = _largest_state(sys, states[:, -1]) if states.size \
            else ('?', float('nan'))
        if resp.success:                     # stopped by the bound event
            what = f"|{label}| passed {bound:g}"
        else:
            what = f"{resp.message}; largest state {label} = {value:.4g}"
        return (f"simulation of '{sys.name}' diverged near t = {t:.6g} s: "
                f"{what}", t, resp)
    return None
