"""What the baselines share: signal names, checks and the DSC law.

The DSC law is `adsc_control.controller.dsc_law`, imported, never
restated: the variants (projection, saturation-aware, no compensation)
are options of the design that `adsc_control.adsc_controller` builds.
"""

from .._validate import finite_float, integer, positive_float
from ..blocks import (aux_name, compensator_name, fhat_name,
                      filtered_name, filtered_rate_name, param_name,
                      reference_derivative_name, surface_name, virtual_name,
                      x_name)
from ..controller import dsc_law
from ..design import ADSCDesign

__all__ = ['reference_derivative_name', 'filtered_rate_name',
           'compensator_name', 'aux_name', 'law_keys', 'read_gains',
           'dsc_law', 'dsc_inputs', 'dsc_outputs', 'require_design',
           'check_law_params', 'positive_int']


# -- checks -------------------------------------------------------------------

def require_design(design):
    """Raise TypeError unless `design` is an `ADSCDesign`."""
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    return design


positive_int = integer


def law_keys(n, tau=True):
    """The parameter keys of the DSC law of order n (the design's):
    (c keys, eps keys, tau keys (none without `tau`), (mu, vartheta,
    pi, b0))."""
    return ([param_name('c', i) for i in range(1, n + 1)],
            [param_name('eps', i) for i in range(1, n)],
            [param_name('tau', i) for i in range(2, n + 1)] if tau else [],
            ('mu', 'vartheta', 'pi', 'b0'))


def own_params(design, keys):
    """The design's entries of `params` that the keys name."""
    wanted = set(keys[0]) | set(keys[1]) | set(keys[2]) | set(keys[3])
    wanted.discard(None)
    return {k: v for k, v in design.params.items() if k in wanted}


def read_gains(params, keys):
    """(c, eps, tau, mu, vartheta, pi, b0) read from `params`.

    π is 0 where the law has none (its key is None).
    """
    c, eps, tau, (mu, vt, pi, b0) = keys
    return (tuple(params[k] for k in c), tuple(params[k] for k in eps),
            tuple(params[k] for k in tau), params[mu], params[vt],
            params[pi] if pi is not None else 0.0, params[b0])


def _entry(params, key, check):
    if key not in params:
        raise ValueError(f"params lacks {key!r}, a parameter of the law")
    return check(key, params[key])


def check_law_params(params, keys):
    """Check the law's entries (keys of `law_keys`) of `params`."""
    c, eps, tau, (mu, vt, pi, b0) = keys
    for k in list(c) + list(eps) + list(tau) + [mu, vt, pi]:
        if k is not None:
            _entry(params, k, positive_float)
    if _entry(params, b0, finite_float) == 0:
        raise ValueError("b0 must be nonzero; got 0.0")


def check_interval(lo_name, lo, hi_name, hi):
    """Return (lo, hi) as finite floats with lo < hi, or raise."""
    lo, hi = finite_float(lo_name, lo), finite_float(hi_name, hi)
    if not lo < hi:
        raise ValueError(f"{lo_name} must be below {hi_name}; got "
                         f"{lo_name}={lo!r}, {hi_name}={hi!r}")
    return lo, hi


# -- the paper's law ----------------------------------------------------------

def dsc_inputs(design, rates=False):
    """Input names of a DSC-type controller.

    The paper's, and with `rates` the filter rates ``dy2d..dynd``
    after ``y2d..ynd``.
    """
    n = design.n
    names = ([x_name(i) for i in range(1, n + 1)] + ['yd', 'dyd']
             + [filtered_name(i) for i in range(2, n + 1)])
    if rates:
        names += [filtered_rate_name(i) for i in range(2, n + 1)]
    return names + [fhat_name(i) for i in design.approximated_steps]


def dsc_outputs(n):
    """Output names every controller of the diagram must have."""
    return ([surface_name(i) for i in range(1, n + 1)]
            + [virtual_name(i) for i in range(2, n + 1)]
            + ['alpha', 'u', 'delta_hat'])


def fhat_positions(design, offset):
    """Where f̂_1..f̂_n sit in the input vector (None: f̂_i = 0)."""
    at = [None] * design.n
    for k, i in enumerate(design.approximated_steps):
        at[i - 1] = offset + k
    return tuple(at)


def split_inputs(u, n, fhat_at, rates=False):
    """(x, yd, dyd, yf, [dyf,] fh) from a controller's inputs."""
    u = [float(v) for v in u]
    x, yd, dyd = u[:n], u[n], u[n + 1]
    yf = u[n + 2:2 * n + 1]
    fh = [0.0 if k is None else u[k] for k in fhat_at]
    if rates:
        return x, yd, dyd, yf, u[2 * n + 1:3 * n], fh
    return x, yd, dyd, yf, fh


__all__ += ['own_params', 'check_interval', 'fhat_positions', 'split_inputs',
            'positive_float']
