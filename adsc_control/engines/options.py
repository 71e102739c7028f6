"""The solver options, checked before any solver starts (both engines).

A bad tolerance or step size does not fail at once in
`scipy.integrate.solve_ivp`: ``atol=0`` at a state of 0 makes the error
scale 0 and the step size collapse (a run of minutes that ends in
failure), a NaN tolerance makes every step fail, a step size of 0 loops.
`check_solver_options` refuses them with a message naming the option and
its value, in python-control's style.
"""

import math

import numpy as np
from scipy.integrate import OdeSolver

__all__ = ['check_solver_options', 'METHODS']

#: The methods of `scipy.integrate.solve_ivp` given by name.
METHODS = ('RK45', 'RK23', 'DOP853', 'Radau', 'BDF', 'LSODA')


def _show(value):
    """A value as the user would write it (no ``np.float64(...)``)."""
    if isinstance(value, np.ndarray):
        return repr(value.tolist())
    if isinstance(value, np.generic):
        return repr(value.item())
    return repr(value)


def _numbers(key, value):
    """`value` as a float array, or TypeError naming the option."""
    try:
        raw = None if isinstance(value, (str, bytes)) else np.asarray(value)
    except (TypeError, ValueError):         # a ragged sequence
        raw = None
    if raw is None or raw.dtype.kind not in 'iuf':
        raise TypeError(f"solve_ivp_kwargs[{key!r}] must be a real number "
                        f"or an array of them; got {_show(value)}")
    return raw.astype(float)


def _tolerance(key, value, nstates):
    """rtol or atol: positive, finite, a scalar or one per state."""
    if type(value) is float and 0.0 < value < math.inf:
        return                              # the common case, at once
    tol = _numbers(key, value)
    if tol.ndim > 1 or (tol.ndim == 1 and tol.shape != (nstates,)):
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be a number or "
                         f"an array of one per state ({nstates}); got shape "
                         f"{tol.shape}")
    if not np.all(tol > 0):                 # NaN fails this too
        hint = ''
        if key == 'atol' and np.all(tol >= 0):
            hint = (" (an absolute tolerance of 0 makes the error scale 0 "
                    "where a state is 0, and the step size collapse)")
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be positive; got "
                         f"{_show(value)}{hint}")
    if not np.all(np.isfinite(tol)):
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be finite; got "
                         f"{_show(value)}")


def _step(key, value, infinite_ok):
    """max_step or first_step: a positive number."""
    if type(value) is float and 0.0 < value < math.inf:
        return                              # the common case, at once
    step = _numbers(key, value)
    if step.ndim:
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be a number; got "
                         f"{_show(value)}")
    if not step > 0:
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be positive; got "
                         f"{_show(value)}")
    if not infinite_ok and not np.isfinite(step):
        raise ValueError(f"solve_ivp_kwargs[{key!r}] must be finite; got "
                         f"{_show(value)}")


def check_solver_options(ivp, method, nstates):
    """Refuse bad solver options, naming the option and its value.

    Checks ``rtol`` and ``atol`` (positive, finite, a scalar or one per
    state; an ``atol`` of 0 is refused), ``max_step`` (positive, inf for
    no limit), ``first_step`` (None, or positive and finite) and the
    method (a `solve_ivp` method name or an `OdeSolver` subclass); other
    keys are left to the engine.

    Parameters
    ----------
    ivp : dict or None
        The ``solve_ivp_kwargs`` of a run.
    method : str or type
        The ``solve_ivp_method``.
    nstates : int
        The number of states (the length of a tolerance per state).

    Raises
    ------
    ValueError
        If a value is out of its range, or the method unknown.
    TypeError
        If `ivp` is not a dict, or an option is not a number.

    Examples
    --------
    >>> check_solver_options({'rtol': 1e-6, 'max_step': 0.01}, 'RK45', 3)
    >>> check_solver_options({'max_step': 0}, 'RK45', 3)
    Traceback (most recent call last):
    ...
    ValueError: solve_ivp_kwargs['max_step'] must be positive; got 0
    """
    if not (isinstance(method, str) and method in METHODS) and not (
            isinstance(method, type) and issubclass(method, OdeSolver)):
        raise ValueError(f"solve_ivp_method must be one of {list(METHODS)} "
                         f"or a scipy.integrate.OdeSolver subclass; got "
                         f"{method!r}")
    if ivp is None:
        return
    if not isinstance(ivp, dict):
        raise TypeError(f"solve_ivp_kwargs must be a dict; got {ivp!r}")
    for key in ('rtol', 'atol'):
        if key in ivp:
            _tolerance(key, ivp[key], nstates)
    if 'max_step' in ivp:
        _step('max_step', ivp['max_step'], infinite_ok=True)
    if ivp.get('first_step') is not None:
        _step('first_step', ivp['first_step'], infinite_ok=False)
