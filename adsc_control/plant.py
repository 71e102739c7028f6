"""Strict-feedback plant (1) as a python-control block."""

import numpy as np

import control

from ._validate import check_callable, finite_float

__all__ = ['strict_feedback_plant']


def _zero(t, xbar):
    return 0.0


def strict_feedback_plant(f, delta=None, b=1.0, **kwargs):
    """Strict-feedback plant (1) of order n >= 1.

    ::

        dx_i/dt = x_(i+1) + f_i(t, x̄_i)          i = 1..n-1
        dx_n/dt = b v + f_n(t, x̄_n) + Δ_n(t, x)
        y       = x_1

    The f_i are the unknown nonlinearities the fuzzy approximators learn;
    the block also outputs their true values, so that f_i and f̂_i can be
    compared (Figures 4-6).

    ==========  =========================  ===============================
    signal      names                      meaning
    ==========  =========================  ===============================
    inputs      ``v``                      actuator output (after fault)
    outputs     ``x1 .. xn``, ``f1 .. fn``  the states, then f_i(t, x̄_i)
    states      ``x1 .. xn``               the plant state
    ==========  =========================  ===============================

    Parameters
    ----------
    f : sequence of callables
        The n functions, the i-th (counting from 1) called as
        ``f_i(t, xbar)`` with ``xbar = (x1..xi)`` a 1-D array and returning
        a float. None stands for a zero function.
    delta : callable, optional
        Uncertain dynamics ``Δ_n(t, x)`` (default 0), x the full state.
    b : float, optional
        Known input gain (default 1, the paper's model).
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem

    Examples
    --------
    >>> import math
    >>> plant = strict_feedback_plant(
    ...     [lambda t, x: 2 * x[0]**2 * math.sin(x[0]), None],
    ...     delta=lambda t, x: 0.1 * math.sin(t))
    >>> plant.output_labels
    ['x1', 'x2', 'f1', 'f2']
    """
    if not isinstance(f, (list, tuple)):
        raise TypeError(
            f"f must be a sequence of n callables f_i(t, xbar); got {f!r}")
    funcs = list(f)
    n = len(funcs)
    if n < 1:
        raise ValueError("f must hold at least one function; got []")
    for i, fi in enumerate(funcs):
        if fi is None:
            funcs[i] = _zero
        else:
            check_callable(f"f[{i}]", fi, (0.0, np.zeros(i + 1)))
    if delta is None:
        delta = _zero
    else:
        check_callable("delta", delta, (0.0, np.zeros(n)))
    b = finite_float("b", b)
    if b == 0:
        raise ValueError("b must be nonzero; got 0.0")

    last = [None, None]          # the latest ((t, x), f values)

    def f_values(t, x):
        key = (t, x.tolist())
        if key != last[0]:
            last[0] = key
            last[1] = [fi(t, x[:i + 1]) for i, fi in enumerate(funcs)]
        return last[1]

    def updfcn(t, x, u, params):
        fx = f_values(t, x)
        dx = np.empty(n)
        dx[:-1] = x[1:]
        dx[:-1] += fx[:-1]
        dx[-1] = b * u[0] + fx[-1] + delta(t, x)
        return dx

    def outfcn(t, x, u, params):
        return np.concatenate((x, f_values(t, x)))

    kwargs.setdefault('name', 'plant')
    kwargs.setdefault('inputs', ['v'])
    kwargs.setdefault('states', [f'x{i}' for i in range(1, n + 1)])
    kwargs.setdefault('outputs', [f'x{i}' for i in range(1, n + 1)]
                      + [f'f{i}' for i in range(1, n + 1)])
    sys = control.NonlinearIOSystem(updfcn, outfcn, **kwargs)
    sys.feedthrough = False
    sys.order = n
    return sys
