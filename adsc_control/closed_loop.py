"""Wiring the blocks of Section 3 with `control.interconnect`."""

import numpy as np

import control

from .blocks import (fhat_name, f_name, filtered_name, surface_name,
                     virtual_name, x_name)
from .controller import BARRIER_SIGNAL, NUSSBAUM_STATE, adsc_controller
from .design import ADSCDesign
from .filters import dsc_filter
from .fuzzy import fuzzy_approximator

__all__ = ['adsc_closed_loop', 'adsc_approximators', 'initial_estimates',
           'state_vector']


def adsc_approximators(design):
    """The approximator blocks of a design, one per approximated step.

    The paper's `fuzzy_approximator`; where the design projects θ̂_i
    (`adsc_design`'s `theta_max`), the same law through the ball
    projection (``fuzzy_approximator(..., theta_max=r)``, with the
    parameters ``theta{i}_max`` and ``theta{i}_eps``). Needs no sympy.

    Returns
    -------
    list of Block
    """
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    blocks = []
    for i in design.approximated_steps:
        args = (design.basis(i), design.Phi[i - 1], design.eta[i - 1],
                design.theta0[i - 1])
        radius = design.theta_max[i - 1] if design.theta_max else None
        if radius is None:
            blocks.append(fuzzy_approximator(*args))
        else:
            blocks.append(fuzzy_approximator(
                *args, theta_max=radius, eps=design.proj_eps,
                eps_key=f'theta{i}_eps'))
    return blocks


def initial_estimates(design):
    """The estimates' initial values of a design, by state name.

    ``theta{i}`` = θ̂_i^0 for each approximated step, and ``delta_hat`` =
    δ̂(0) or ``zeta`` = ζ(0) (unknown direction; nothing when δ̂ is
    held). The auxiliary system λ of actuator limits starts at 0.
    """
    values = {f'theta{i}': design.theta0[i - 1]
              for i in design.approximated_steps}
    if design.estimate == 'delta_hat':
        values['delta_hat'] = design.delta0
    elif design.estimate == NUSSBAUM_STATE:
        values[NUSSBAUM_STATE] = design.zeta0
    return values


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


def _same_params(blocks):
    """Blocks that give one key different defaults: a fact with two owners."""
    owner = {}
    for b in blocks:
        for key, value in b.params.items():
            if key in owner:
                first, v0 = owner[key]
                same = np.shape(v0) == np.shape(value) and bool(
                    np.all(np.asarray(v0) == np.asarray(value)))
                if not same:
                    raise ValueError(
                        f"blocks '{first}' and '{b.name}' both have the "
                        f"parameter {key!r}, with different values "
                        f"({v0!r} and {value!r}); one key has one value in "
                        f"python-control's params: build both from the same "
                        f"design, or set it with params={{{key!r}: ...}}")
            else:
                owner[key] = (b.name, value)


def adsc_closed_loop(plant, fault, reference, design, *, approximators=None,
                     filters=None, controller=None, extra=(),
                     connections=(), name='adsc'):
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

    `extra` blocks join the diagram by the same rule, and `connections`
    (python-control's ``[input, output]`` pairs, by ``'block.signal'``)
    can reroute any input: for first-order actuator dynamics between the
    controller and the fault, give a block with input ``u_cmd`` and output
    ``u_act`` and the fault block with input ``u_act`` (or the connection
    ``['fault.u', 'actuator.u_act']``); for a sensor on ``x1``, a block
    with input ``x1`` and output ``x1_meas`` and
    ``connections=[['controller.x1', 'sensor.x1_meas'], ...]``.

    Parameters
    ----------
    plant : control.NonlinearIOSystem
        Input ``v``, outputs ``x1..xn`` (and ``f1..fn`` if known), e.g.
        from `strict_feedback_plant`.
    fault : control.NonlinearIOSystem
        Output ``v``, e.g. from `actuator_fault`; its input is fed by the
        signal of its name (``u`` from the controller).
    reference : control.NonlinearIOSystem
        Outputs ``yd``, ``dyd``, e.g. from `reference_signal`.
    design : ADSCDesign
        From `adsc_design`; sets the order n.
    approximators, filters, controller : optional
        Blocks to use instead of the ones built from `design` (one
        approximator per approximated step, filters for steps 2..n).
    extra : sequence of control.NonlinearIOSystem, optional
        More blocks (actuator dynamics, sensors, a `control.tf2io`
        linear block, ...), wired by signal name.
    connections : sequence of list, optional
        Connections that replace the by-name ones of the inputs they
        name, in `control.interconnect`'s form.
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
        see `state_vector`. Its ``params`` are all the blocks' parameters
        under the paper's names (``c1``, ``tau3``, ``t1``, ...).

    Examples
    --------
    >>> import control
    >>> from adsc_control import paper_case, adsc_closed_loop
    >>> case = paper_case(1)
    >>> lag = control.nlsys(lambda t, x, u, p: [(u[0] - x[0]) / 0.01],
    ...                     lambda t, x, u, p: x, inputs=['u'],
    ...                     outputs=['u_act'], states=['u_act'],
    ...                     name='actuator')
    >>> loop = adsc_closed_loop(case.plant, case.fault, case.reference,
    ...                         case.design, extra=[lag],
    ...                         connections=[['fault.u', 'actuator.u_act']])
    >>> loop.nstates - case.closed_loop.nstates
    1
    """
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    n = design.n
    xs = [x_name(i) for i in range(1, n + 1)]
    _require(plant, "plant")
    if plant.nstates != n:
        raise ValueError(
            f"plant '{plant.name}' has order {plant.nstates} but the design "
            f"has order {n}")
    _require(plant, "plant", outputs=xs)
    _require(fault, "fault", outputs=['v'])
    _require(reference, "reference", outputs=['yd', 'dyd'])

    steps = design.approximated_steps
    for what, given, want in (("approximators", approximators, len(steps)),
                              ("filters", filters, n - 1)):
        if given is not None and len(given) != want:
            raise ValueError(f"{what} must hold {want} blocks for this "
                             f"design (order {n}); got {len(given)}")
    if approximators is None:
        approximators = adsc_approximators(design)
    if filters is None:
        filters = [dsc_filter(design.tau[i - 2], index=i)
                   for i in range(2, n + 1)]
    if controller is None:
        controller = adsc_controller(design)
    for k, i in enumerate(steps):
        _require(approximators[k], f"approximators[{k}]",
                 inputs=xs[:i] + [surface_name(i)], outputs=[fhat_name(i)])
    for k, filt in enumerate(filters):
        _require(filt, f"filters[{k}]", inputs=[virtual_name(k + 2)],
                 outputs=[filtered_name(k + 2)])
    _require(controller, "controller", outputs=['u', 'delta_hat', 'alpha']
             + [surface_name(i) for i in range(1, n + 1)]
             + [virtual_name(i) for i in range(2, n + 1)])
    extra = list(extra)
    for k, block in enumerate(extra):
        _require(block, f"extra[{k}]")
    syslist = [reference, plant, fault, *approximators, *filters, controller,
               *extra]
    names = [b.name for b in syslist]
    dupes = sorted({x for x in names if names.count(x) > 1})
    if dupes:
        raise ValueError(f"block names must be distinct; {dupes} appear "
                         f"more than once")
    _same_params(syslist)

    outlist, outputs = [], []

    def out(label, block, signal):
        outlist.append(f'{block.name}.{signal}')
        outputs.append(label)

    out('y', plant, x_name(1))
    out('yd', reference, 'yd')
    out('e', controller, surface_name(1))
    for label in ('u', 'delta_hat', 'alpha'):
        out(label, controller, label)
    for label in (NUSSBAUM_STATE, BARRIER_SIGNAL):
        if label in controller.output_labels:
            out(label, controller, label)
    out('v', fault, 'v')
    if 'rho' in fault.output_labels:
        out('rho', fault, 'rho')
    for x in xs:
        out(x, plant, x)
    for i in range(1, n + 1):
        out(surface_name(i), controller, surface_name(i))
    for i in range(2, n + 1):
        out(filtered_name(i), filters[i - 2], filtered_name(i))
        out(virtual_name(i), controller, virtual_name(i))
    for i in range(1, n + 1):
        if f_name(i) in plant.output_labels:
            out(f_name(i), plant, f_name(i))
    for k, i in enumerate(steps):
        out(fhat_name(i), approximators[k], fhat_name(i))
    for block in extra:
        for signal in block.output_labels:
            if signal not in outputs:
                out(signal, block, signal)

    states = [s for block in syslist for s in block.state_labels]
    if len(set(states)) != len(states):
        states = None           # fall back on python-control's names
    connections = list(connections)
    if BARRIER_SIGNAL in controller.output_labels and 1 in steps:
        # under an output bound approximator 1 adapts on q_1, not S_1
        target = f'{approximators[0].name}.{surface_name(1)}'
        if target not in {c[0] for c in connections}:
            connections.append([target,
                                f'{controller.name}.{BARRIER_SIGNAL}'])
    if connections:
        # every other input by name, as interconnect would do
        rerouted = {c[0] for c in connections}
        signals = {}
        for block in syslist:
            for s in block.output_labels:
                signals.setdefault(s, f'{block.name}.{s}')
        for block in syslist:
            for s in block.input_labels:
                target = f'{block.name}.{s}'
                if target not in rerouted and s in signals:
                    connections.append([target, signals[s]])
    return control.interconnect(
        syslist, connections=connections or None, inplist=[],
        outlist=outlist, outputs=outputs, states=states, name=name)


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
