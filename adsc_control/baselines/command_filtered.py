"""Command-filtered backstepping with the paper's δ̂ law.

J. A. Farrell, M. Polycarpou, M. Sharma and W. Dong, "Command filtered
backstepping", IEEE Trans. Automatic Control 54(6):1391-1395, 2009.
Like DSC it never differentiates a virtual control: each α_i goes
through a second-order command filter that outputs x_(i+1)^c and its
rate. Unlike DSC, the filtering error is not left to the gains: a stable
compensating system ξ removes it from the tracking errors, and the
adaptation and the Lyapunov argument use the compensated errors
v_i = x̃_i - ξ_i. For the model (1) (g_i = 1), with x_1^c = y_d::

    x̃_i  = x_i - x_i^c,   v_i = x̃_i - ξ_i,   v_0 = 0,  ξ_n = 0
    α_i  = -c_i x̃_i - f̂_i - ε_i tanh(ε_i v_i/ϑ) - v_(i-1) + dx_i^c/dt
    dξ_i/dt = -c_i ξ_i + (x_(i+1)^c - α_i) + ξ_(i+1)        i = 1..n-1
    α_n  = f̂_n + μ tanh(μ v_n/ϑ) + c_n x̃_n + v_(n-1) - dx_n^c/dt
    u    = -δ̂ α_n / b0,   dδ̂/dt = v_n α_n - π δ̂          (the paper's (43))

so that dv_i/dt = -c_i v_i - v_(i-1) + v_(i+1) + f_i - f̂_i - ε_i tanh(.)
exactly, whatever the filters do. The fuzzy approximators f̂_i are the
paper's blocks, adapted with S_i := v_i (Farrell et al. adapt on the
compensated errors). The tanh robust terms and the δ̂ law are the
paper's, so that the comparison changes only the way virtual controls
are differentiated. Farrell's filter also limits magnitude and rate;
the virtual controls are unconstrained here, so the limits are left out.

Both blocks have numba kernels (``engine='numba'``), written beside their
Python callbacks, the same equations in the same order.
"""

import math
from functools import partial

from .._validate import positive_float
from ..blocks import (Block, Kernel, Memo, filtered_name, param_name,
                      virtual_name)
from ._common import (check_law_params, compensator_name, dsc_inputs,
                      dsc_outputs, fhat_positions, filtered_rate_name,
                      law_keys, own_params, read_gains, require_design,
                      split_inputs)

__all__ = ['command_filter', 'command_filtered_controller',
           'command_filters']


# -- the command filter -------------------------------------------------------

def _filter_update(t, x, u, params, *, omega, zeta):
    """d²x^c/dt² = -2 ζ ω dx^c/dt - ω² (x^c - x^0)."""
    w, z = params[omega], params[zeta]
    return [x[1], -2.0 * z * w * x[1] - w * w * (x[0] - u[0])]


def _filter_output(t, x, u, params):
    return [x[0], x[1]]


def _filter_kernel_update(t, x, u, p, c, w, dx):
    """d²x^c/dt² = -2 ζ ω dx^c/dt - ω² (x^c - x^0); p = [ω, ζ]."""
    wn, z = p[0], p[1]
    dx[0] = x[1]
    dx[1] = -2.0 * z * wn * x[1] - wn * wn * (x[0] - u[0])


def _filter_kernel_output(t, x, u, p, c, w, y):
    """x^c and dx^c/dt."""
    y[0] = x[0]
    y[1] = x[1]


def _filter_pack(params, *, omega, zeta):
    return [params[omega], params[zeta]]


def _filter_validate(params, *, omega, zeta):
    positive_float(omega, params[omega])
    positive_float(zeta, params[zeta])


def command_filter(omega, zeta=0.9, index=2, **kwargs):
    """Second-order command filter of Farrell et al. (2009).

    ::

        d²x^c/dt² = -2 ζ ω dx^c/dt - ω² (x^c - x^0)

    with input x^0 = ψ_id (the virtual control α_(i-1)) and outputs
    x^c = y_id and its rate dx^c/dt, both states (no feedthrough): the
    rate is the filter's, never a derivative of α.

    ==========  ======================  =============================
    signal      names                   meaning
    ==========  ======================  =============================
    inputs      ``psiid``               command x^0 (e.g. ``psi2d``)
    outputs     ``yid``, ``dyid``       x^c and dx^c/dt
    states      ``yid``, ``dyid``       the same
    ==========  ======================  =============================

    Parameters
    ----------
    omega : float
        Natural frequency ω > 0 (rad/s), parameter ``omega{i}``.
    zeta : float, optional
        Damping ζ > 0 (default 0.9), parameter ``zeta{i}``.
    index : int, optional
        Step index i >= 2 (default 2).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    Block

    Examples
    --------
    >>> f = command_filter(50.0, index=3)
    >>> f.input_labels, f.output_labels
    (['psi3d'], ['y3d', 'dy3d'])
    >>> [float(v) for v in f.dynamics(0.0, [0.0, 0.0], [1.0])]
    [0.0, 2500.0]
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 2:
        raise ValueError(f"index must be an integer >= 2 (filters serve "
                         f"steps 2..n); got {index!r}")
    keys = dict(omega=param_name('omega', index),
                zeta=param_name('zeta', index))
    kwargs.setdefault('name', f'command_filter{index}')
    kwargs.setdefault('inputs', [virtual_name(index)])
    kwargs.setdefault('outputs', [filtered_name(index),
                                  filtered_rate_name(index)])
    kwargs.setdefault('states', [filtered_name(index),
                                 filtered_rate_name(index)])
    kwargs['params'] = {keys['omega']: positive_float("omega", omega),
                        keys['zeta']: positive_float("zeta", zeta),
                        **kwargs.get('params', {})}
    return Block(partial(_filter_update, **keys), _filter_output,
                 feedthrough=False, validate=partial(_filter_validate, **keys),
                 kernel=Kernel(_filter_kernel_output, _filter_kernel_update,
                               partial(_filter_pack, **keys)),
                 **kwargs)


def command_filters(design, omega, zeta=0.9):
    """The n-1 command filters of a design, steps 2..n.

    `omega` and `zeta` are a number (every step) or n-1 values.
    """
    from .._validate import sequence
    design = require_design(design)
    n = design.n
    omega = sequence("omega", omega, n - 1, positive_float)
    zeta = sequence("zeta", zeta, n - 1, positive_float)
    return [command_filter(omega[i - 2], zeta[i - 2], index=i)
            for i in range(2, n + 1)]


# -- the controller -----------------------------------------------------------

def _cfb_law(u, xi, gains, *, n, fhat_at):
    """(v, α_1..α_(n-1), α_n, dξ/dt) of command-filtered backstepping."""
    c, eps, _tau, mu, vt = gains[:5]
    x, yd, dyd, yc, dyc, fh = split_inputs(u, n, fhat_at, rates=True)
    xc = [yd] + yc                  # x_1^c .. x_n^c
    dxc = [dyd] + dyc
    xt = [x[i] - xc[i] for i in range(n)]
    xi = [float(v) for v in xi] + [0.0]
    v = [xt[i] - xi[i] for i in range(n)]
    alphas = []
    for i in range(n - 1):
        a = -c[i] * xt[i] - fh[i] - eps[i] * math.tanh(eps[i] * v[i] / vt) \
            + dxc[i]
        if i > 0:
            a -= v[i - 1]
        alphas.append(a)
    an = fh[n - 1] + mu * math.tanh(mu * v[n - 1] / vt) \
        + c[n - 1] * xt[n - 1] - dxc[n - 1]
    if n > 1:
        an += v[n - 2]
    dxi = [-c[i] * xi[i] + (xc[i + 1] - alphas[i]) + xi[i + 1]
           for i in range(n - 1)]
    return v, alphas, an, dxi


def _cfb_eval(t, x, u, params, *, memo, keys, **static):
    gains = read_gains(params, keys)
    key = (t, x.tobytes(), u.tobytes(), gains)
    value = memo.get(key)
    if value is None:
        value = memo.put(key, (_cfb_law(u, x[:-1], gains, **static), gains))
    return value


def _cfb_update(t, x, u, params, **static):
    """dξ_i/dt, then dδ̂/dt = v_n α_n - π δ̂ (43)."""
    (v, alphas, an, dxi), gains = _cfb_eval(t, x, u, params, **static)
    return dxi + [v[-1] * an - gains[5] * x[-1]]


def _cfb_output(t, x, u, params, **static):
    """v_1..v_n, α_1..α_(n-1), α_n, u = -δ̂ α_n / b0, δ̂."""
    (v, alphas, an, dxi), gains = _cfb_eval(t, x, u, params, **static)
    b0 = gains[6]
    dh = float(x[-1])
    return v + alphas + [an, -dh * an / b0, dh]


# -- kernel (engine='numba') --------------------------------------------------
#
# p = [n, where f̂_1..f̂_n sit in u (-1: none), c_1..c_n, ε_1..ε_(n-1), μ, ϑ,
#      π, b0];  w = [v_1..v_n, α_1..α_(n-1), α_n]
# u = [x_1..x_n, y_d, dy_d, x_2^c..x_n^c, dx_2^c..dx_n^c, f̂...]

def _cfb_kernel_output(t, x, u, p, c, w, y):
    """v_1..v_n, α_1..α_(n-1), α_n, u = -δ̂ α_n / b0, δ̂ (as `_cfb_law`)."""
    n = int(p[0])
    at, gain = p[1:1 + n], p[1 + n:1 + 2 * n]
    eps = p[1 + 2 * n:3 * n]
    mu, vt, b0 = p[3 * n], p[3 * n + 1], p[3 * n + 3]
    v, alphas = w[:n], w[n:2 * n - 1]
    for i in range(n):      # x̃_i = x_i - x_i^c, v_i = x̃_i - ξ_i (ξ_n = 0)
        xc = u[n] if i == 0 else u[n + 1 + i]
        xi = x[i] if i < n - 1 else 0.0
        v[i] = (u[i] - xc) - xi
    for i in range(n - 1):
        xc = u[n] if i == 0 else u[n + 1 + i]
        dxc = u[n + 1] if i == 0 else u[2 * n + i]
        fh = 0.0 if at[i] < 0 else u[int(at[i])]
        e = eps[i]
        a = -gain[i] * (u[i] - xc) - fh - e * math.tanh(e * v[i] / vt) \
            + dxc
        if i > 0:
            a -= v[i - 1]
        alphas[i] = a
    xc = u[n] if n == 1 else u[2 * n]
    dxc = u[n + 1] if n == 1 else u[3 * n - 1]
    fh = 0.0 if at[n - 1] < 0 else u[int(at[n - 1])]
    an = fh + mu * math.tanh(mu * v[n - 1] / vt) \
        + gain[n - 1] * (u[n - 1] - xc) - dxc
    if n > 1:
        an += v[n - 2]
    w[2 * n - 1] = an
    for k in range(2 * n):
        y[k] = w[k]
    dh = x[n - 1]
    y[2 * n] = -dh * an / b0
    y[2 * n + 1] = dh


def _cfb_kernel_update(t, x, u, p, c, w, dx):
    """dξ_i/dt, then dδ̂/dt = v_n α_n - π δ̂ (43); v, α from the output."""
    n = int(p[0])
    gain = p[1 + n:1 + 2 * n]
    for i in range(n - 1):
        xc_next = u[n + 2 + i]                  # x_(i+2)^c
        d = -gain[i] * x[i] + (xc_next - w[n + i])
        if i + 1 < n - 1:
            d += x[i + 1]
        dx[i] = d
    dx[n - 1] = w[n - 1] * w[2 * n - 1] - p[3 * n + 2] * x[n - 1]


def _cfb_pack(params, *, n, fhat_at, keys):
    c, eps, _tau, rest = keys
    return ([n] + [-1 if k is None else k for k in fhat_at]
            + [params[k] for k in list(c) + list(eps) + list(rest)])


def _cfb_scratch(params, *, n):
    return 2 * n


def command_filtered_controller(design, **kwargs):
    """Command-filtered backstepping (Farrell et al. 2009) as a block.

    Drops into `adsc_closed_loop` in place of `adsc_controller`, with the
    `command_filter` blocks in `filters` (`command_filters(design,
    omega)`) and the paper's approximators. The signals mean::

        S_i        v_i = x̃_i - ξ_i, the compensated tracking errors
                   (what the approximators and δ̂ adapt on); so the
                   closed loop's ``e`` is v_1: the tracking error is
                   y - yd = x̃_1
        psi(i+1)d  α_i, the command x^0 of filter i+1
        alpha      α_n;  u = -δ̂ α_n / b0;  delta_hat  δ̂

    ==========  ==============================================  =========
    signal      names                                           meaning
    ==========  ==============================================  =========
    inputs      ``x1..xn``, ``yd``, ``dyd``, ``y2d..ynd``,      see above
                ``dy2d..dynd``, ``fi_hat``
    outputs     ``S1..Sn``, ``psi2d..psind``, ``alpha``, ``u``,
                ``delta_hat``
    states      ``xi1..xi(n-1)``, ``delta_hat``                  ξ_i, δ̂
    ==========  ==============================================  =========

    Parameters
    ----------
    design : ADSCDesign
        The paper's parameters: c_i, ε_i*, μ*, ϑ, π, b0 and the
        approximated steps (τ_i is not used: the filters are
        `command_filter` blocks).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        With a numba kernel.

    Examples
    --------
    >>> from adsc_control import default_design
    >>> ctrl = command_filtered_controller(default_design(2))
    >>> ctrl.input_labels
    ['x1', 'x2', 'yd', 'dyd', 'y2d', 'dy2d', 'f1_hat', 'f2_hat']
    >>> ctrl.state_labels
    ['xi1', 'delta_hat']
    """
    design = require_design(design)
    n = design.n
    keys = law_keys(n, tau=False)
    inputs = dsc_inputs(design, rates=True)
    static = dict(n=n, fhat_at=fhat_positions(design, 3 * n), keys=keys,
                  memo=Memo())
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', inputs)
    kwargs.setdefault('outputs', dsc_outputs(n))
    kwargs.setdefault('states', [compensator_name(i) for i in range(1, n)]
                      + ['delta_hat'])
    kwargs['params'] = {**own_params(design, keys),
                        **kwargs.get('params', {})}
    shape = dict(n=n, fhat_at=static['fhat_at'], keys=keys)
    return Block(partial(_cfb_update, **static),
                 partial(_cfb_output, **static), feedthrough=True,
                 validate=partial(check_law_params, keys=keys),
                 kernel=Kernel(_cfb_kernel_output, _cfb_kernel_update,
                               partial(_cfb_pack, **shape),
                               scratch=partial(_cfb_scratch, n=n)),
                 **kwargs)
