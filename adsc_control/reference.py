"""Reference trajectory y_d(t) as a source block."""

import control

from ._validate import time_function

__all__ = ['reference_signal']


def reference_signal(yd, dyd, **kwargs):
    """Source block for the reference y_d(t) and its derivative.

    The controller needs y_d and dy_d/dt (15); no higher derivative is ever
    used (that is what the DSC filters are for).

    ==========  ==================  ============================
    signal      names               meaning
    ==========  ==================  ============================
    inputs      (none)
    outputs     ``yd``, ``dyd``     y_d(t) and dy_d/dt(t)
    states      (none)
    ==========  ==================  ============================

    Parameters
    ----------
    yd, dyd : callable or float
        y_d(t) and its time derivative; a number is a constant.
    **kwargs
        `name`, `outputs` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem

    Examples
    --------
    >>> import math
    >>> ref = reference_signal(math.sin, math.cos)
    >>> [float(v) for v in ref.output(0.0, [], [])]
    [0.0, 1.0]
    """
    yd = time_function("yd", yd)
    dyd = time_function("dyd", dyd)

    def outfcn(t, x, u, params):
        return [yd(t), dyd(t)]

    kwargs.setdefault('name', 'reference')
    kwargs.setdefault('inputs', 0)
    kwargs.setdefault('outputs', ['yd', 'dyd'])
    sys = control.NonlinearIOSystem(None, outfcn, **kwargs)
    sys.feedthrough = False
    return sys
