"""Argument checks shared by the block factories.

Every check raises at build time with a lowercase message that names the
argument and the offending value, in python-control's style.
"""

import inspect
import math
import numbers
import threading
import warnings

import numpy as np

from .exceptions import ParameterWarning

__all__ = []


class _Given(threading.local):
    """How many `parameter_warning` a thread has given."""

    def __init__(self):
        self.count = 0

    def add(self):
        self.count += 1


_GIVEN = _Given()


def parameter_warning(message, stacklevel=1):
    """``warnings.warn(message, ParameterWarning)``, counted per thread.

    A block's check warns through this, so that `warnings_given` tells a
    run whose checks warned: `adsc_control.simulation` checks such
    parameters again at the next run, where it would skip the checks of
    parameters seen before.
    """
    _GIVEN.add()
    warnings.warn(message, ParameterWarning, stacklevel=stacklevel + 1)


def warnings_given():
    """How many `parameter_warning` this thread has given."""
    return _GIVEN.count


def finite_float(name, value):
    """Return `value` as a finite float or raise naming `name`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number; got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return value


def integer(name, value, minimum=1):
    """Return `value` as an int >= `minimum` or raise naming `name`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
            or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got "
                         f"{value!r}")
    return int(value)


def positive_float(name, value):
    """Return `value` as a finite float > 0 or raise naming `name`."""
    value = finite_float(name, value)
    if value <= 0:
        raise ValueError(f"{name} must be positive; got {value!r}")
    return value


def nonnegative_float(name, value):
    """Return `value` as a finite float >= 0 or raise naming `name`."""
    value = finite_float(name, value)
    if value < 0:
        raise ValueError(f"{name} must be non-negative; got {value!r}")
    return value


def sequence(name, value, length, check=None):
    """Return `value` as a tuple of `length` items, each passed to `check`.

    A scalar (or None) is broadcast to `length` copies.
    """
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a number or a sequence; got {value!r}")
    if isinstance(value, (list, tuple)) or (
            isinstance(value, np.ndarray) and value.ndim >= 1):
        items = list(value)
        if len(items) != length:
            raise ValueError(
                f"{name} must have {length} entries; got {len(items)}: "
                f"{value!r}")
    else:
        items = [value] * length
    if check is not None:
        items = [check(f"{name}[{k}]", item) for k, item in enumerate(items)]
    return tuple(items)


def spd_gain(name, value, size):
    """Return an adaptation gain as a positive float or an SPD matrix."""
    if np.ndim(value) == 0:
        return positive_float(name, value)
    matrix = np.asarray(value, dtype=float)
    if matrix.shape != (size, size):
        raise ValueError(
            f"{name} must be a positive scalar or a {size}x{size} matrix; "
            f"got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f"{name} must be finite; got a matrix with non-finite "
                         f"entries")
    if not np.allclose(matrix, matrix.T, rtol=1e-12, atol=1e-12):
        raise ValueError(f"{name} must be symmetric")
    smallest = float(np.linalg.eigvalsh(matrix)[0])
    if smallest <= 0:
        raise ValueError(f"{name} must be positive definite; its smallest "
                         f"eigenvalue is {smallest!r}")
    return matrix


def vector(name, value, size):
    """Return a finite float vector of `size` entries (a scalar broadcasts)."""
    if np.ndim(value) == 0:
        value = [finite_float(name, value)] * size
    array = np.array(value, dtype=float).reshape(-1)
    if array.size != size:
        raise ValueError(f"{name} must have {size} entries; got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return array


def time_function(name, value, trial_time=0.0):
    """Return `value` as a callable of t returning a finite float.

    A number becomes a constant function. A callable is tried once at
    `trial_time` so that a wrong signature or a non-numeric result fails
    here, when the block is built, and not inside the solver.
    """
    if callable(value):
        try:
            result = value(trial_time)
        except TypeError as exc:
            raise TypeError(
                f"{name} must be a number or a callable f(t); calling it "
                f"at t={trial_time} failed: {exc}") from exc
        except Exception as exc:
            raise ValueError(f"{name}: calling it at t={trial_time} raised "
                             f"{type(exc).__name__}: {exc}") from exc
        finite_float(f"{name}({trial_time})", _as_scalar(name, result))
        return value
    return Constant(finite_float(name, value))


class Constant:
    """A constant function of t (picklable, unlike a lambda)."""

    def __init__(self, value):
        self.value = value

    def __call__(self, t):
        return self.value

    def __repr__(self):
        return f"Constant({self.value!r})"


def _as_scalar(name, result):
    if np.ndim(result) != 0:
        raise TypeError(f"{name} must return a scalar; got {result!r}")
    return float(result) if isinstance(result, np.generic) else result


def check_callable(name, func, args):
    """Try `func(*args)` once and check that it returns a finite scalar."""
    if not callable(func):
        raise TypeError(f"{name} must be callable; got {func!r}")
    try:
        inspect.signature(func).bind(*args)
    except TypeError as exc:
        raise TypeError(
            f"{name} must accept {len(args)} positional arguments "
            f"(t, x); {exc}") from exc
    except ValueError:
        pass                    # builtins without a signature: just call
    try:
        result = func(*args)
    except Exception as exc:
        raise ValueError(f"{name}: its trial call {name}(t=0, x=0) raised "
                         f"{type(exc).__name__}: {exc}") from exc
    finite_float(f"{name}(t, x)", _as_scalar(name, result))
    return func
