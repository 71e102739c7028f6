"""First-order DSC filter (17)/(31)."""

import control

from ._validate import positive_float

__all__ = ['dsc_filter']


def dsc_filter(tau, index=2, **kwargs):
    """First-order DSC filter τ_i dy_id/dt + y_id = ψ_id.

    ::

        dy_id/dt = (ψ_id - y_id) / τ_i
        output     y_id

    The output is the filter state only (no direct feedthrough), which
    keeps python-control's chain of static evaluations short. The
    controller forms dy_id/dt = (ψ_id - y_id)/τ_i itself from the same τ_i
    (`adsc_closed_loop` builds both from one design), so no virtual law is
    ever differentiated.

    ==========  ===========  ==================================
    signal      names        meaning
    ==========  ===========  ==================================
    inputs      ``psiid``    virtual law ψ_id (e.g. ``psi2d``)
    outputs     ``yid``      filtered law y_id (e.g. ``y2d``)
    states      ``yid``      the same
    ==========  ===========  ==================================

    Parameters
    ----------
    tau : float
        Time constant τ_i > 0 in seconds.
    index : int, optional
        Step index i >= 2 used in the signal names (default 2).
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem

    Examples
    --------
    >>> filt = dsc_filter(0.02, index=3)
    >>> filt.input_labels, filt.output_labels
    (['psi3d'], ['y3d'])
    >>> float(filt.dynamics(0, [0.0], [1.0])[0])
    50.0
    """
    tau = positive_float("tau", tau)

    def updfcn(t, x, u, params):
        return [(u[0] - x[0]) / tau]

    def outfcn(t, x, u, params):
        return x

    kwargs.setdefault('name', f'filter{index}')
    kwargs.setdefault('inputs', [f'psi{index}d'])
    kwargs.setdefault('outputs', [f'y{index}d'])
    kwargs.setdefault('states', [f'y{index}d'])
    sys = control.NonlinearIOSystem(updfcn, outfcn, **kwargs)
    sys.feedthrough = False
    sys.tau = tau
    return sys
