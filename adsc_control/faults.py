"""A library of actuator faults to swap for `actuator_fault`.

Every block has the interface of `actuator_fault` (input ``u``, output
``v``) and so drops into `adsc_closed_loop` unchanged. Each is active on the
window [t1, t2) (``t2=None``: forever) and is the identity v = u outside
it; its onset and end are breakpoints at which `simulate` restarts the
integration. Every parameter has a default, so ``lock_in_place()`` alone
builds a working block. The anchors are Note 2 of the paper (saturation,
dead zone, backlash, stuck, quantization), flight-control fault injection
(hold last, scale, position and rate limits, reversal) and Simulink's
discontinuity blocks.

=====================  ==============================================  =====
factory                v inside [t1, t2)                               state
=====================  ==============================================  =====
loss_of_effectiveness  ρ(t) u                                          —
bias                   u + b(t)                                        —
lock_in_place          u(t1), held                                     hold
float_fault            0                                               —
saturation             min(max(u, lower), upper)                       —
dead_zone              0 if |u| <= d, else u - d sign(u)               —
backlash               dv/dt = dz(u - v, w/2)/τ_b (play of width w)    v
quantization           q round(u / q)                                  —
rate_limit             dv/dt = sat((u - v)/τ_r, ±r)                    v
reversal               -u                                              —
=====================  ==============================================  =====

`fault_chain(f1, f2, ...)` puts several in series (u → f1 → f2 → ... → v).
"""

import math

import numpy as np

import control

from ._validate import (finite_float, nonnegative_float, positive_float,
                        time_function)

__all__ = ['loss_of_effectiveness', 'bias', 'lock_in_place', 'float_fault',
           'saturation', 'dead_zone', 'backlash', 'quantization',
           'rate_limit', 'reversal', 'fault_chain', 'FAULTS']


def _window(t1, t2):
    t1 = nonnegative_float("t1", t1)
    if t2 is None:
        return t1, math.inf
    t2 = finite_float("t2", t2)
    if t2 <= t1:
        raise ValueError(f"t2 must be later than t1 = {t1}; got {t2!r}")
    return t1, t2


def _block(kind, apply, t1, t2, kwargs, states=(), update=None, reset=None,
           passive=None):
    """A fault block: `apply(t, x, u)` inside [t1, t2), v = u outside.

    `update(t, x, u, active)` gives the state derivative, `passive(t, x,
    u)` the output outside the window (default u), and `reset(t, x, u)`
    the state set at t1 (simulate applies it there).
    """
    t1, t2 = _window(t1, t2)

    def outfcn(t, x, u, params):
        if t1 <= t < t2:
            return [apply(t, x, u[0])]
        return [u[0] if passive is None else passive(t, x, u[0])]

    updfcn = None
    if states:
        def updfcn(t, x, u, params):
            return update(t, x, u[0], t1 <= t < t2)
    kwargs.setdefault('name', kind)
    kwargs.setdefault('inputs', ['u'])
    kwargs.setdefault('outputs', ['v'])
    if states:
        kwargs.setdefault('states', list(states))
    sys = control.NonlinearIOSystem(updfcn, outfcn, **kwargs)
    sys.feedthrough = True
    sys.breakpoints = tuple(t for t in (t1, t2) if math.isfinite(t))
    sys.resets = ((t1, reset),) if reset is not None else ()
    sys.window = (t1, t2)
    return sys


def loss_of_effectiveness(rho=0.5, t1=5.0, t2=None, **kwargs):
    """Loss of effectiveness: v = ρ(t) u on [t1, t2).

    `rho` is a constant in (0, 1] or a function of t.

    Examples
    --------
    >>> f = loss_of_effectiveness(rho=0.3, t1=1.0)
    >>> [float(f.output(t, [], [2.0])[0]) for t in (0.5, 1.0)]
    [2.0, 0.6]
    """
    if not callable(rho):
        rho = positive_float("rho", rho)
    rho_t = time_function("rho", rho, trial_time=nonnegative_float("t1", t1))
    return _block('loss_of_effectiveness', lambda t, x, u: rho_t(t) * u,
                  t1, t2, kwargs)


def bias(b=0.1, t1=5.0, t2=None, **kwargs):
    """Additive bias: v = u + b(t) on [t1, t2); `b` constant or f(t).

    Examples
    --------
    >>> float(bias(b=0.2, t1=0.0).output(1.0, [], [1.0])[0])
    1.2
    """
    b_t = time_function("b", b, trial_time=nonnegative_float("t1", t1))
    return _block('bias', lambda t, x, u: u + b_t(t), t1, t2, kwargs)


def lock_in_place(t1=5.0, t2=None, **kwargs):
    """Lock-in-place (stuck, hold last): v = u(t1) on [t1, t2).

    The held value is the block's state ``hold``: `simulate` sets it to
    the input the block sees at t1 (a reset at the breakpoint), and it
    stays constant (d hold/dt = 0). A stuck actuator removes the
    controller's authority: the loop cannot track while it lasts.

    Examples
    --------
    >>> f = lock_in_place(t1=2.0)
    >>> float(f.output(3.0, [0.7], [5.0])[0])    # the held 0.7, not 5
    0.7
    """
    return _block('lock_in_place', lambda t, x, u: x[0], t1, t2, kwargs,
                  states=('hold',), update=lambda t, x, u, on: [0.0],
                  reset=lambda t, x, u: [u[0]])


def float_fault(t1=5.0, t2=None, **kwargs):
    """Float (the actuator goes limp): v = 0 on [t1, t2).

    No control authority while it lasts: the plant runs open loop.
    """
    return _block('float_fault', lambda t, x, u: 0.0, t1, t2, kwargs)


def saturation(lower=-50.0, upper=50.0, t1=5.0, t2=None, **kwargs):
    """Position limits: v = min(max(u, lower), upper) on [t1, t2).

    Examples
    --------
    >>> float(saturation(-1, 1, t1=0).output(0.0, [], [3.0])[0])
    1.0
    """
    lower, upper = finite_float("lower", lower), finite_float("upper", upper)
    if not lower < upper:
        raise ValueError(f"lower must be below upper; got lower={lower}, "
                         f"upper={upper}")
    return _block('saturation', lambda t, x, u: min(max(u, lower), upper),
                  t1, t2, kwargs)


def dead_zone(width=0.5, t1=5.0, t2=None, **kwargs):
    """Dead zone: v = 0 for |u| <= d, else u - d sign(u), on [t1, t2).

    Examples
    --------
    >>> f = dead_zone(width=0.5, t1=0)
    >>> [float(f.output(0.0, [], [u])[0]) for u in (0.3, 2.0, -2.0)]
    [0.0, 1.5, -1.5]
    """
    d = nonnegative_float("width", width)
    return _block('dead_zone',
                  lambda t, x, u: 0.0 if abs(u) <= d else u - math.copysign(
                      d, u), t1, t2, kwargs)


def backlash(width=0.2, tau=0.002, t1=5.0, t2=None, **kwargs):
    """Backlash (play) of width w on [t1, t2), as a state of the block.

    The output ``v`` is a state that follows the input only once the
    play is taken up: dv/dt = dz(u - v, w/2) / τ_b, with dz the dead zone
    of half-width w/2 and τ_b a short engagement time (the ideal play
    operator as τ_b -> 0). Outside the window v = u; at t1 `simulate`
    sets the state to the input then, so that v starts where u is.

    Examples
    --------
    >>> f = backlash(width=0.2, t1=0.0)
    >>> float(f.dynamics(0.0, [0.0], [0.05])[0])   # inside the play
    0.0
    """
    w = nonnegative_float("width", width)
    tau = positive_float("tau", tau)
    half = w / 2

    def update(t, x, u, on):
        gap = u - x[0]
        if not on or abs(gap) <= half:
            return [0.0]
        return [(gap - math.copysign(half, gap)) / tau]

    return _block('backlash', lambda t, x, u: x[0], t1, t2, kwargs,
                  states=('v_play',), update=update,
                  reset=lambda t, x, u: [u[0]])


def quantization(step=0.1, t1=5.0, t2=None, **kwargs):
    """Quantization: v = q round(u / q) on [t1, t2).

    Examples
    --------
    >>> float(quantization(step=0.5, t1=0).output(0.0, [], [1.3])[0])
    1.5
    """
    q = positive_float("step", step)
    return _block('quantization', lambda t, x, u: q * round(u / q),
                  t1, t2, kwargs)


def rate_limit(rate=100.0, tau=0.005, t1=5.0, t2=None, **kwargs):
    """Rate limit |dv/dt| <= r on [t1, t2), as a state of the block.

    The output ``v`` is a state following u through a fast first-order
    lag whose rate is clipped: dv/dt = sat((u - v)/τ_r, ±r). Outside the
    window v = u; at t1 `simulate` sets the state to the input then.

    Examples
    --------
    >>> f = rate_limit(rate=10.0, t1=0.0)
    >>> float(f.dynamics(0.0, [0.0], [5.0])[0])
    10.0
    """
    r = positive_float("rate", rate)
    tau = positive_float("tau", tau)

    def update(t, x, u, on):
        return [min(max((u - x[0]) / tau, -r), r) if on else 0.0]

    return _block('rate_limit', lambda t, x, u: x[0], t1, t2, kwargs,
                  states=('v_rate',), update=update,
                  reset=lambda t, x, u: [u[0]])


def reversal(t1=5.0, t2=None, **kwargs):
    """Control reversal: v = -u on [t1, t2).

    The law assumes the sign of the input gain is known; reversed, its
    corrections push the wrong way and the loop diverges.
    """
    return _block('reversal', lambda t, x, u: -u, t1, t2, kwargs)


def fault_chain(*faults, **kwargs):
    """Several fault blocks in series: u → faults[0] → ... → v.

    Parameters
    ----------
    *faults : control.NonlinearIOSystem
        Blocks with one input and ``v`` as first output (e.g. from this
        module or `actuator_fault`).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``u``, output ``v``; states are the blocks' states, in
        order; breakpoints and resets are the blocks'.

    Examples
    --------
    >>> f = fault_chain(saturation(-1, 1, t1=0), bias(0.5, t1=0))
    >>> float(f.output(0.0, [], [3.0])[0])
    1.5
    """
    if not faults:
        raise ValueError("fault_chain needs at least one fault block")
    for k, f in enumerate(faults):
        if not isinstance(f, control.NonlinearIOSystem) or f.ninputs != 1:
            raise TypeError(f"faults[{k}] must be a NonlinearIOSystem with "
                            f"one input; got {f!r}")
    sizes = [f.nstates for f in faults]
    cuts = np.cumsum([0] + sizes)
    parts = [slice(int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:])]

    def signals(t, x, u, params):
        """The input of each block, and the chain's output."""
        inputs, value = [], u[0]
        for f, s in zip(faults, parts):
            inputs.append(value)
            value = float(np.ravel(f.outfcn(t, x[s], [value], params))[0])
        return inputs, value

    def outfcn(t, x, u, params):
        return [signals(t, x, u, params)[1]]

    def updfcn(t, x, u, params):
        inputs = signals(t, x, u, params)[0]
        dx = np.empty(len(x))
        for f, s, ui in zip(faults, parts, inputs):
            if f.nstates:
                dx[s] = f.updfcn(t, x[s], [ui], params)
        return dx

    states = [f'{f.name}_{s}' for f in faults for s in f.state_labels]
    kwargs.setdefault('name', 'fault_chain')
    kwargs.setdefault('inputs', ['u'])
    kwargs.setdefault('outputs', ['v'])
    sys = control.NonlinearIOSystem(updfcn if sum(sizes) else None, outfcn,
                                    states=states if states else None,
                                    **kwargs)
    sys.feedthrough = True
    sys.breakpoints = tuple(sorted({t for f in faults
                                    for t in getattr(f, 'breakpoints', ())}))

    def chained_reset(k, reset):
        def apply(t, x, u):
            x = np.array(x, dtype=float)
            ui = signals(t, x, u, {})[0][k]
            x[parts[k]] = reset(t, x[parts[k]], [ui])
            return x
        return apply

    sys.resets = tuple((t, chained_reset(k, r)) for k, f in enumerate(faults)
                       for t, r in getattr(f, 'resets', ()))
    return sys


#: Each fault factory of this module, by name.
FAULTS = {f.__name__: f for f in (
    loss_of_effectiveness, bias, lock_in_place, float_fault, saturation,
    dead_zone, backlash, quantization, rate_limit, reversal)}
