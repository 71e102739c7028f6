"""Actuator fault (2): loss of effectiveness and bias from t1 on."""

import warnings

import control

from ._validate import finite_float, nonnegative_float, time_function

__all__ = ['actuator_fault']


def actuator_fault(rho=1.0, f0=0.0, t1=0.0, **kwargs):
    """Actuator with loss of effectiveness ρ(t) and bias f0(t) from t1.

    ::

        v = u                      t <  t1
        v = ρ(t) u + f0(t)         t >= t1

    The paper assumes 0 < ρ0 <= ρ <= 1 and |f0| <= f0*; the controller
    knows neither. The onset t1 is a discontinuity of the closed loop's
    right-hand side: it is stored as ``sys.breakpoints = (t1,)`` so that
    `adsc_control.simulate` splits the integration there.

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
    control.NonlinearIOSystem

    Examples
    --------
    >>> import math
    >>> fault = actuator_fault(rho=lambda t: 0.5 + 0.45 * math.sin(t),
    ...                        f0=lambda t: 0.01 * math.sin(t), t1=5.0)
    >>> float(fault.output(1.0, [], [2.0])[0])   # before t1: v = u
    2.0
    """
    t1 = nonnegative_float("t1", t1)
    if not callable(rho):
        rho = finite_float("rho", rho)
        if rho <= 0:
            raise ValueError(f"rho must be positive; got {rho!r}")
        if rho > 1:
            warnings.warn(f"rho = {rho} > 1: the paper assumes 0 < rho <= 1",
                          stacklevel=2)
    rho_t = time_function("rho", rho, trial_time=t1)
    f0_t = time_function("f0", f0, trial_time=t1)

    def outfcn(t, x, u, params):
        if t < t1:
            return [u[0], 1.0]
        r = rho_t(t)
        return [r * u[0] + f0_t(t), r]

    kwargs.setdefault('name', 'fault')
    kwargs.setdefault('inputs', ['u'])
    kwargs.setdefault('outputs', ['v', 'rho'])
    sys = control.NonlinearIOSystem(None, outfcn, **kwargs)
    sys.feedthrough = True
    sys.breakpoints = (t1,)
    return sys
