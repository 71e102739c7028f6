"""Actuator faults: the paper's fault (2) and a library to swap in.

Every block has input ``u`` and output ``v`` (the paper's fault also
outputs ``rho``) and so drops into `adsc_closed_loop` unchanged. Each is
active on the window [t1, t2) (``t2=None``: forever) and is the identity
v = u outside it; t1 and t2 are the parameters ``t1`` and ``t2``, read at
run time, and breakpoints of the block, where the simulator restarts the
integration. Each constant of a fault is a parameter under the name of its
factory's argument (``rho``, ``lower``, ``width``, ...). Every parameter
has a default, so ``lock_in_place()`` alone builds a working block. The
anchors are Note 2 of the paper (saturation, dead zone, backlash, stuck,
quantization), flight-control fault injection (hold last, scale, position
and rate limits, reversal) and Simulink's discontinuity blocks.

=====================  ==============================================  =====
factory                v inside [t1, t2)                               state
=====================  ==============================================  =====
actuator_fault         ρ(t) u + f0(t), the paper's (2); also ``rho``   —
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

`fault_chain(f1, f2, ...)` puts several in series (u → f1 → f2 → ... → v)
with `control.interconnect`.
"""

import math
import warnings
from functools import partial

import numpy as np

import control

from ._validate import (finite_float, nonnegative_float, parameter_warning,
                        positive_float, time_function)
from .blocks import Block, Kernel
from .exceptions import ParameterWarning

__all__ = ['actuator_fault', 'loss_of_effectiveness', 'bias',
           'lock_in_place', 'float_fault', 'saturation', 'dead_zone',
           'backlash', 'quantization', 'rate_limit', 'reversal',
           'fault_chain', 'FAULTS']


# -- the window [t1, t2) and the block that every fault is --------------------

def _window(t1, t2):
    t1 = nonnegative_float("t1", t1)
    if t2 is None:
        return t1, math.inf
    t2 = finite_float("t2", t2)
    if t2 <= t1:
        raise ValueError(f"t2 must be later than t1 = {t1}; got {t2!r}")
    return t1, t2


def _check_window(params):
    t1 = nonnegative_float("t1", params['t1'])
    t2 = params['t2']
    if isinstance(t2, bool) or not isinstance(t2, (int, float, np.floating)) \
            or t2 != t2 or t2 <= t1:
        raise ValueError(f"t2 must be later than t1 = {t1} (inf: no end); "
                         f"got {t2!r}")


def _active(t, params):
    return params['t1'] <= t < params['t2']


def _fault_output(apply, passive, t, x, u, params):
    if _active(t, params):
        return [apply(t, x, u[0], params)]
    return [u[0] if passive is None else passive(t, x, u[0], params)]


def _fault_update(update, t, x, u, params):
    return update(t, x, u[0], params, _active(t, params))


def _fault_validate(params, *, checks):
    _check_window(params)
    for key, check in checks:
        check(key, params[key])


def _window_pack(params, *, keys=()):
    """A library fault's kernel parameters: [t1, t2, constants]."""
    return [params['t1'], params['t2']] + [params[k] for k in keys]


def _fault(kind, apply, t1, t2, kwargs, constants=(), states=(),
           update=None, reset=None, passive=None, kernel=None):
    """A fault block: `apply(t, x, u, params)` inside [t1, t2), v = u
    outside it.

    `constants` are ``(key, value, check)``: parameters with their
    defaults and checks. `update(t, x, u, params, active)` gives the state
    derivative, `passive(t, x, u, params)` the output outside the window
    (default u), `reset(t, x, u, params)` the state set at t1. `kernel`
    is the block's `Kernel` (p = [t1, t2, ...] from `_window_pack`).
    """
    t1, t2 = _window(t1, t2)
    defaults = {'t1': t1, 't2': t2}
    defaults.update({k: check(k, v) for k, v, check in constants})
    kwargs.setdefault('name', kind)
    kwargs.setdefault('inputs', ['u'])
    kwargs.setdefault('outputs', ['v'])
    if states:
        kwargs.setdefault('states', list(states))
    kwargs['params'] = {**defaults, **kwargs.get('params', {})}
    return Block(
        partial(_fault_update, update) if states else None,
        partial(_fault_output, apply, passive),
        feedthrough=True, breakpoints=('t1', 't2'),
        resets=(('t1', reset),) if reset is not None else (),
        validate=partial(_fault_validate,
                         checks=tuple((k, c) for k, _, c in constants)),
        kernel=kernel, **kwargs)


# -- the paper's fault (2) ----------------------------------------------------

def _paper_output(rho, f0, t, x, u, params):
    """v = u before t1; v = ρ(t) u + f0(t) from t1 (2); and ρ."""
    if t < params['t1']:
        return [u[0], 1.0]
    r = params['rho'] if rho is None else rho(t)
    bias = params['f0'] if f0 is None else f0(t)
    return [r * u[0] + bias, r]


def _paper_kernel_output(t, x, u, p, c, w, y):
    """v = u before t1, ρ(t) u + f0(t) from t1 (2); and ρ."""
    if t < p[0]:
        y[0] = u[0]
        y[1] = 1.0
        return
    r = p[1] if p[3] < 0 else c[int(p[3])]
    bias = p[2] if p[4] < 0 else c[int(p[4])]
    y[0] = r * u[0] + bias
    y[1] = r


def _paper_pack(params, *, at_rho, at_f0):
    # p = [t1, ρ, f0, where ρ(t) is in c (-1: constant), where f0(t) is]
    return [params['t1'], params['rho'] if at_rho < 0 else 0.0,
            params['f0'] if at_f0 < 0 else 0.0, at_rho, at_f0]


def _check_rho(rho, stacklevel):
    """ρ as a positive float; a warning when it exceeds 1."""
    rho = positive_float("rho", rho)
    if rho > 1:
        parameter_warning(f"rho = {rho} > 1: the paper assumes 0 < rho <= 1",
                          stacklevel=stacklevel + 1)
    return rho


def _paper_validate(params, *, constant_rho, constant_f0):
    nonnegative_float("t1", params['t1'])
    if constant_rho:
        _check_rho(params['rho'], stacklevel=4)
    if constant_f0:
        finite_float("f0", params['f0'])


def actuator_fault(rho=1.0, f0=0.0, t1=0.0, **kwargs):
    """Actuator with loss of effectiveness ρ(t) and bias f0(t) from t1.

    ::

        v = u                      t <  t1
        v = ρ(t) u + f0(t)         t >= t1

    The paper assumes 0 < ρ0 <= ρ <= 1 and |f0| <= f0*; the controller
    knows neither. The onset t1 (the parameter ``t1``) is a discontinuity
    of the closed loop's right-hand side and a breakpoint of the block:
    `adsc_control.simulate` splits the integration there. A constant ρ or
    f0 is a parameter too (``rho``, ``f0``); a function of t is not.

    ==========  ================  ====================================
    signal      names             meaning
    ==========  ================  ====================================
    inputs      ``u``             commanded control
    outputs     ``v``, ``rho``    applied control, health ρ (1 before t1)
    states      (none)
    ==========  ================  ====================================

    Parameters
    ----------
    rho : float or callable, optional
        Actuator effectiveness ρ or a function ρ(t) (default 1).
    f0 : float or callable, optional
        Bias f0 or a function f0(t) (default 0).
    t1 : float, optional
        Fault onset time t1 >= 0 in seconds (default 0).
    **kwargs
        `name`, `inputs`, `outputs` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    Block

    Examples
    --------
    >>> import math
    >>> fault = actuator_fault(rho=lambda t: 0.5 + 0.45 * math.sin(t),
    ...                        f0=lambda t: 0.01 * math.sin(t), t1=5.0)
    >>> float(fault.output(1.0, [], [2.0])[0])   # before t1: v = u
    2.0
    >>> round(float(fault.output(1.0, [], [2.0], params={'t1': 0.5})[0]), 4)
    1.7657
    """
    t1 = nonnegative_float("t1", t1)
    defaults = {'t1': t1}
    if not callable(rho):
        defaults['rho'] = rho = _check_rho(rho, stacklevel=2)
    if not callable(f0):
        defaults['f0'] = finite_float("f0", f0)
    rho_t = time_function("rho", rho, trial_time=t1) if callable(rho) \
        else None
    f0_t = time_function("f0", f0, trial_time=t1) if callable(f0) else None
    kwargs.setdefault('name', 'fault')
    kwargs.setdefault('inputs', ['u'])
    kwargs.setdefault('outputs', ['v', 'rho'])
    kwargs['params'] = {**defaults, **kwargs.get('params', {})}
    calls = tuple((fn, 't') for fn in (rho_t, f0_t) if fn is not None)
    at_rho = -1 if rho_t is None else 0
    at_f0 = -1 if f0_t is None else len(calls) - 1
    return Block(None, partial(_paper_output, rho_t, f0_t),
                 feedthrough=True, breakpoints=('t1',),
                 validate=partial(_paper_validate,
                                  constant_rho=rho_t is None,
                                  constant_f0=f0_t is None),
                 kernel=Kernel(_paper_kernel_output,
                               pack=partial(_paper_pack, at_rho=at_rho,
                                            at_f0=at_f0),
                               calls=calls),
                 **kwargs)


# -- the library --------------------------------------------------------------

def _scale(rho, t, x, u, params):
    return (params['rho'] if rho is None else rho(t)) * u


def _scale_kernel(t, x, u, p, c, w, y):
    """v = ρ u on [t1, t2); p = [t1, t2, ρ] or c = [ρ(t)]."""
    r = c[0] if c.size else p[2]
    y[0] = r * u[0] if p[0] <= t < p[1] else u[0]


def loss_of_effectiveness(rho=0.5, t1=5.0, t2=None, **kwargs):
    """Loss of effectiveness: v = ρ(t) u on [t1, t2).

    `rho` is a constant in (0, 1] (the parameter ``rho``) or a function
    of t.

    Examples
    --------
    >>> f = loss_of_effectiveness(rho=0.3, t1=1.0)
    >>> [float(f.output(t, [], [2.0])[0]) for t in (0.5, 1.0)]
    [2.0, 0.6]
    """
    nonnegative_float("t1", t1)
    if callable(rho):
        rho_t = time_function("rho", rho, trial_time=t1)
        constants = ()
    else:
        rho_t, constants = None, (('rho', rho, positive_float),)
        if positive_float("rho", rho) > 1:
            warnings.warn(f"rho = {rho} > 1: a loss of effectiveness has "
                          f"0 < rho <= 1", ParameterWarning, stacklevel=2)
    kernel = Kernel(_scale_kernel, pack=partial(
        _window_pack, keys=tuple(k for k, _, _ in constants)),
        calls=((rho_t, 't'),) if rho_t is not None else ())
    return _fault('loss_of_effectiveness', partial(_scale, rho_t),
                  t1, t2, kwargs, constants, kernel=kernel)


def _add_bias(b, t, x, u, params):
    return u + (params['b'] if b is None else b(t))


def _bias_kernel(t, x, u, p, c, w, y):
    """v = u + b on [t1, t2); p = [t1, t2, b] or c = [b(t)]."""
    b = c[0] if c.size else p[2]
    y[0] = u[0] + b if p[0] <= t < p[1] else u[0]


def bias(b=0.1, t1=5.0, t2=None, **kwargs):
    """Additive bias: v = u + b(t) on [t1, t2); `b` constant (the
    parameter ``b``) or f(t).

    Examples
    --------
    >>> float(bias(b=0.2, t1=0.0).output(1.0, [], [1.0])[0])
    1.2
    """
    nonnegative_float("t1", t1)
    if callable(b):
        b_t = time_function("b", b, trial_time=t1)
        return _fault('bias', partial(_add_bias, b_t), t1, t2, kwargs,
                      kernel=Kernel(_bias_kernel, pack=_window_pack,
                                    calls=((b_t, 't'),)))
    return _fault('bias', partial(_add_bias, None), t1, t2, kwargs,
                  (('b', b, finite_float),),
                  kernel=Kernel(_bias_kernel,
                                pack=partial(_window_pack, keys=('b',))))


def _held(t, x, u, params):
    return x[0]


def _still(t, x, u, params, active):
    return [0.0]


def _take_input(t, x, u, params):
    return [u[0]]


def _held_kernel(t, x, u, p, c, w, y):
    """v = the state on [t1, t2) (held, or played), else u."""
    y[0] = x[0] if p[0] <= t < p[1] else u[0]


def _still_kernel(t, x, u, p, c, w, dx):
    """d hold/dt = 0: the held value stays."""
    dx[0] = 0.0


def lock_in_place(t1=5.0, t2=None, **kwargs):
    """Lock-in-place (stuck, hold last): v = u(t1) on [t1, t2).

    The held value is the block's state ``hold``: the simulator sets it
    to the input the block sees at t1 (a reset at the breakpoint), and it
    stays constant (d hold/dt = 0). A stuck actuator removes the
    controller's authority: the loop cannot track while it lasts.

    Examples
    --------
    >>> f = lock_in_place(t1=2.0)
    >>> float(f.output(3.0, [0.7], [5.0])[0])    # the held 0.7, not 5
    0.7
    """
    return _fault('lock_in_place', _held, t1, t2, kwargs, states=('hold',),
                  update=_still, reset=_take_input,
                  kernel=Kernel(_held_kernel, _still_kernel, _window_pack))


def _zero(t, x, u, params):
    return 0.0


def _zero_kernel(t, x, u, p, c, w, y):
    """v = 0 on [t1, t2), else u."""
    y[0] = 0.0 if p[0] <= t < p[1] else u[0]


def float_fault(t1=5.0, t2=None, **kwargs):
    """Float (the actuator goes limp): v = 0 on [t1, t2).

    No control authority while it lasts: the plant runs open loop.
    """
    return _fault('float_fault', _zero, t1, t2, kwargs,
                  kernel=Kernel(_zero_kernel, pack=_window_pack))


def _clip(t, x, u, params):
    return min(max(u, params['lower']), params['upper'])


def _clip_kernel(t, x, u, p, c, w, y):
    """v = min(max(u, lower), upper) on [t1, t2)."""
    v = u[0]
    if p[0] <= t < p[1]:            # p = [t1, t2, lower, upper]
        v = p[2] if p[2] > v else v
        v = p[3] if p[3] < v else v
    y[0] = v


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
    return _fault('saturation', _clip, t1, t2, kwargs,
                  (('lower', lower, finite_float),
                   ('upper', upper, finite_float)),
                  kernel=Kernel(_clip_kernel, pack=partial(
                      _window_pack, keys=('lower', 'upper'))))


def _dead(t, x, u, params):
    d = params['width']
    return 0.0 if abs(u) <= d else u - math.copysign(d, u)


def _dead_kernel(t, x, u, p, c, w, y):
    """v = 0 for |u| <= d, else u - d sign(u), on [t1, t2)."""
    v, d = u[0], p[2]               # p = [t1, t2, d]
    if p[0] <= t < p[1]:
        v = 0.0 if abs(v) <= d else v - math.copysign(d, v)
    y[0] = v


def dead_zone(width=0.5, t1=5.0, t2=None, **kwargs):
    """Dead zone: v = 0 for |u| <= d, else u - d sign(u), on [t1, t2).

    Examples
    --------
    >>> f = dead_zone(width=0.5, t1=0)
    >>> [float(f.output(0.0, [], [u])[0]) for u in (0.3, 2.0, -2.0)]
    [0.0, 1.5, -1.5]
    """
    return _fault('dead_zone', _dead, t1, t2, kwargs,
                  (('width', width, nonnegative_float),),
                  kernel=Kernel(_dead_kernel, pack=partial(
                      _window_pack, keys=('width',))))


def _play(t, x, u, params, active):
    half, gap = params['width'] / 2, u - x[0]
    if not active or abs(gap) <= half:
        return [0.0]
    return [(gap - math.copysign(half, gap)) / params['tau']]


def _play_kernel(t, x, u, p, c, w, dx):
    """dv/dt = dz(u - v, w/2) / τ_b on [t1, t2), else 0."""
    half, gap = p[2] / 2, u[0] - x[0]   # p = [t1, t2, width, τ_b]
    if not p[0] <= t < p[1] or abs(gap) <= half:
        dx[0] = 0.0
    else:
        dx[0] = (gap - math.copysign(half, gap)) / p[3]


def backlash(width=0.2, tau=0.002, t1=5.0, t2=None, **kwargs):
    """Backlash (play) of width w on [t1, t2), as a state of the block.

    The output ``v`` is a state that follows the input only once the
    play is taken up: dv/dt = dz(u - v, w/2) / τ_b, with dz the dead zone
    of half-width w/2 and τ_b a short engagement time (the ideal play
    operator as τ_b -> 0). Outside the window v = u; at t1 the simulator
    sets the state to the input then, so that v starts where u is.

    Examples
    --------
    >>> f = backlash(width=0.2, t1=0.0)
    >>> float(f.dynamics(0.0, [0.0], [0.05])[0])   # inside the play
    0.0
    """
    return _fault('backlash', _held, t1, t2, kwargs,
                  (('width', width, nonnegative_float),
                   ('tau', tau, positive_float)),
                  states=('v_play',), update=_play, reset=_take_input,
                  kernel=Kernel(_held_kernel, _play_kernel, partial(
                      _window_pack, keys=('width', 'tau'))))


def _round(t, x, u, params):
    q = params['step']
    return q * round(u / q)


def _round_kernel(t, x, u, p, c, w, y):
    """v = q round(u / q) on [t1, t2) (ties to even, as round)."""
    v, q = u[0], p[2]               # p = [t1, t2, q]
    y[0] = q * np.rint(v / q) if p[0] <= t < p[1] else v


def quantization(step=0.1, t1=5.0, t2=None, **kwargs):
    """Quantization: v = q round(u / q) on [t1, t2).

    Examples
    --------
    >>> float(quantization(step=0.5, t1=0).output(0.0, [], [1.3])[0])
    1.5
    """
    return _fault('quantization', _round, t1, t2, kwargs,
                  (('step', step, positive_float),),
                  kernel=Kernel(_round_kernel, pack=partial(
                      _window_pack, keys=('step',))))


def _slew(t, x, u, params, active):
    if not active:
        return [0.0]
    r = params['rate']
    return [min(max((u - x[0]) / params['tau'], -r), r)]


def _slew_kernel(t, x, u, p, c, w, dx):
    """dv/dt = sat((u - v)/τ_r, ±r) on [t1, t2), else 0."""
    if not p[0] <= t < p[1]:        # p = [t1, t2, r, τ_r]
        dx[0] = 0.0
        return
    r, v = p[2], (u[0] - x[0]) / p[3]
    v = -r if -r > v else v
    dx[0] = r if r < v else v


def rate_limit(rate=100.0, tau=0.005, t1=5.0, t2=None, **kwargs):
    """Rate limit |dv/dt| <= r on [t1, t2), as a state of the block.

    The output ``v`` is a state following u through a fast first-order
    lag whose rate is clipped: dv/dt = sat((u - v)/τ_r, ±r). Outside the
    window v = u; at t1 the simulator sets the state to the input then.

    Examples
    --------
    >>> f = rate_limit(rate=10.0, t1=0.0)
    >>> float(f.dynamics(0.0, [0.0], [5.0])[0])
    10.0
    """
    return _fault('rate_limit', _held, t1, t2, kwargs,
                  (('rate', rate, positive_float),
                   ('tau', tau, positive_float)),
                  states=('v_rate',), update=_slew, reset=_take_input,
                  kernel=Kernel(_held_kernel, _slew_kernel, partial(
                      _window_pack, keys=('rate', 'tau'))))


def _negate(t, x, u, params):
    return -u


def _negate_kernel(t, x, u, p, c, w, y):
    """v = -u on [t1, t2), else u."""
    y[0] = -u[0] if p[0] <= t < p[1] else u[0]


def reversal(t1=5.0, t2=None, **kwargs):
    """Control reversal: v = -u on [t1, t2).

    The law assumes the sign of the input gain is known; reversed, its
    corrections push the wrong way and the loop diverges.
    """
    return _fault('reversal', _negate, t1, t2, kwargs,
                  kernel=Kernel(_negate_kernel, pack=_window_pack))


# -- faults in series ---------------------------------------------------------

def fault_chain(*faults, **kwargs):
    """Several fault blocks in series: u → faults[0] → ... → v.

    The chain is a `control.interconnect` of the blocks. Blocks of one
    kind get distinct names (``lock_in_place_1``, ``lock_in_place_2``) and,
    where their parameters would share a key in python-control's flat
    namespace, keys prefixed with that name (``lock_in_place_2_t1``).

    Parameters
    ----------
    *faults : control.NonlinearIOSystem
        Blocks with one input and the applied control as first output
        (e.g. from this module).
    **kwargs
        `name` and other keywords of `control.interconnect`.

    Returns
    -------
    control.InterconnectedSystem
        Input ``u``, output ``v``; states ``<block>_<state>``; the blocks'
        breakpoints and resets are found by the simulator inside it.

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
    names = [f.name for f in faults]
    blocks, seen = [], set()
    for k, f in enumerate(faults):
        name = f.name if names.count(f.name) == 1 else f'{f.name}_{k + 1}'
        clash = sorted(set(f.params) & seen)
        seen |= set(f.params)
        if clash:
            if not isinstance(f, Block):
                raise ValueError(f"faults[{k}] '{f.name}' shares the "
                                 f"parameters {clash} with an earlier "
                                 f"block; give it other keys")
            f = f.rename_params({p: f'{name}_{p}' for p in clash}, name=name)
            seen |= set(f.params)
        elif name != f.name:
            f = f.copy(name=name)
        blocks.append(f)
    connections = [[(k + 1, 0), (k, 0)] for k in range(len(blocks) - 1)]
    kwargs.setdefault('name', 'fault_chain')
    return control.interconnect(
        blocks, connections=connections, inplist=[(0, 0)],
        outlist=[(len(blocks) - 1, 0)], inputs=['u'], outputs=['v'],
        states=[f'{b.name}_{s}' for b in blocks for s in b.state_labels],
        **kwargs)


#: Each fault factory of the library, by name.
FAULTS = {f.__name__: f for f in (
    loss_of_effectiveness, bias, lock_in_place, float_fault, saturation,
    dead_zone, backlash, quantization, rate_limit, reversal)}
