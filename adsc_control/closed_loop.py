"""Wiring the blocks with `control.interconnect`, and simulating them."""

import weakref

import numpy as np

import control

from .controller import adsc_controller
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

    The blocks are connected by signal name (``x1``, ``S1``, ``y2d``,
    ``f1_hat``, ``u``, ``v``, ...)::

        reference ─ yd, dyd ─────────────────────────┐
        plant ─ x1..xn ─┬─ approximators ─ fi_hat ─ controller ─ u ─ fault ─ v ─ plant
                        │        ▲ Si                │  ▲ y2d..ynd
                        └────────┴───────────────────┤  filters ◄ psi2d..psind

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
    for k, i in enumerate(design.approximated_steps):
        _require(approximators[k], f"approximators[{k}]",
                 outputs=[f'f{i}_hat'])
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


def simulate(sys, timepts, initial_state, breakpoints=None, fast=True,
             **kwargs):
    """Simulate `sys` with `control.input_output_response`, split at jumps.

    The right-hand side jumps at each breakpoint (the fault onset t1);
    the integration is restarted there, so the result does not depend on
    whether the solver happens to step across it.

    With `fast` (the default), an interconnected system without inputs
    is simulated through `one_pass_system`, which evaluates the same
    blocks once each per call instead of in python-control's fixed-point
    loop: the same numbers (bit for bit in the tests), about 3 times
    sooner. Where the blocks' feedthrough loops, the stock loop is used.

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
    **kwargs
        Forwarded to `control.input_output_response` (for instance
        `solve_ivp_kwargs`, `solve_ivp_method`, `params`).

    Returns
    -------
    control.TimeResponseData

    Raises
    ------
    RuntimeError
        If the solver fails or the state becomes non-finite.
    """
    if fast and isinstance(sys, control.InterconnectedSystem) \
            and not sys.ninputs:
        sys = _one_pass(sys) or sys
    T = np.asarray(timepts, dtype=float).reshape(-1)
    if T.size < 2 or np.any(np.diff(T) <= 0):
        raise ValueError("timepts must be increasing with at least 2 points")
    if breakpoints is None:
        breakpoints = getattr(sys, 'breakpoints', ())
    cuts = [float(b) for b in breakpoints if T[0] < b < T[-1]]
    edges = [T[0], *sorted(cuts), T[-1]]
    x0 = np.asarray(initial_state, dtype=float)
    counter = getattr(sys, 'evaluations', None)
    start = counter.count if counter is not None else 0
    pieces, successes, messages = [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        keep = (T >= a) & (T < b) if b < T[-1] else (T >= a)
        pts = np.unique(np.concatenate(([a], T[keep], [b])))
        resp = control.input_output_response(sys, pts, 0, x0, **kwargs)
        states = resp.states
        bad = ~np.all(np.isfinite(states), axis=0)
        if bad.any():
            raise RuntimeError(
                f"simulation of '{sys.name}' diverged: the state is not "
                f"finite from t = {resp.time[bad.argmax()]:.6g} s")
        x0 = np.array(states[:, -1])
        successes.append(resp.success)
        messages.append(resp.message)
        take = np.isin(resp.time, T[keep])
        pieces.append((resp.time[take], resp.outputs[:, take],
                       states[:, take]))
        last = resp
    if len(pieces) > 1:
        last = control.TimeResponseData(
            np.concatenate([p[0] for p in pieces]),
            np.concatenate([p[1] for p in pieces], axis=1),
            np.concatenate([p[2] for p in pieces], axis=1),
            np.zeros((0, T.size)), issiso=sys.issiso(),
            output_labels=sys.output_labels, state_labels=sys.state_labels,
            input_labels=sys.input_labels, sysname=sys.name,
            title=f"Input/output response for {sys.name}",
            params=kwargs.get('params'), success=all(successes),
            message="; ".join(m for m in messages if m) or None)
    if counter is not None:
        last.rhs_evaluations = counter.count - start
    return last
