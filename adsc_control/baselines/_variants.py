"""One block for the paper's law and its variants.

`variant_controller` is the paper's `adsc_controller` law with one
ingredient changed at a time:

- ``delta='held'``: δ̂ is the parameter ``delta0``, never adapted (no
  fault compensation);
- ``delta='projected'``: the δ̂ law (43) goes through the projection
  operator of `adsc_control.baselines.projection`;
- ``saturation=True``: from the time ``t_limits`` on, the command is
  clipped to the known limits ``u_min``, ``u_max`` and an auxiliary
  system λ removes the effect of the clipping from the surfaces the
  adaptation sees (see `adsc_control.baselines.saturation`).

With ``delta='adaptive'`` and no saturation it is the paper's law.

The law (15), (29), (40)-(43) is restated here, not imported from
`adsc_control.controller`: in Python by `_common.dsc_law`, and in the
numba kernel `_variant_kernel_output` (the same operations in the same
order as `adsc_control.controller`'s kernel).
"""

import math
from functools import partial

from .._validate import finite_float, nonnegative_float, positive_float
from ..blocks import Block, Kernel, Memo
from ._common import (aux_name, check_law_params, dsc_inputs, dsc_law,
                      dsc_outputs, fhat_positions, law_keys, own_params,
                      read_gains, require_design, split_inputs)

__all__ = ['variant_controller', 'DELTA_MODES']

#: How a variant treats δ̂.
DELTA_MODES = ('adaptive', 'held', 'projected')


def project_interval(value, rate, lower, upper, eps):
    """Projection of dθ/dt = `rate` keeping θ in [lower, upper].

    The operator of Pomet and Praly (1992), in the form of Lavretsky and
    Gibson (2011), for the convex function
    f(θ) = ((1 + ε) (θ - m)² - r²) / (ε r²), m the midpoint and r the
    half-width: where f > 0 (the outer ε-layer of the interval) and the
    rate points outward, the rate is scaled by 1 - f, which is 0 on the
    bounds. So θ never leaves [lower, upper], the rate is unchanged
    inside the inner interval f <= 0, and (θ - θ*)(Proj - rate) <= 0
    for every θ* of the inner interval: the Lyapunov argument holds.
    """
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    d = value - mid
    f = ((1.0 + eps) * d * d - half * half) / (eps * half * half)
    if f > 0.0 and rate * d > 0.0:
        return rate * (1.0 - f)
    return rate


def _evaluate(t, x, u, params, *, memo, n, fhat_at, keys, delta, saturation,
              lam_at, dh_at):
    gains = read_gains(params, keys)
    key = (t, x.tobytes(), u.tobytes(), gains)
    value = memo.get(key)
    if value is not None:
        return value
    xs, yd, dyd, yf, fh = split_inputs(u, n, fhat_at)
    lam = [float(v) for v in x[lam_at:lam_at + n]] if saturation else None
    S, Z, psi, alpha = dsc_law(xs, yd, dyd, yf, fh, gains, lam)
    if delta == 'held':
        dh = float(params['delta0'])
    elif delta == 'projected':
        # the projection keeps the state in the bounds; clipping the value
        # used removes what the solver's error adds (of its tolerance)
        dh = min(max(float(x[dh_at]), params['delta_min']),
                 params['delta_max'])
    else:
        dh = float(x[dh_at])
    uc = -dh * alpha / gains[6]
    if saturation and t >= params['t_limits']:
        cmd = min(max(uc, params['u_min']), params['u_max'])
    else:
        cmd = uc
    return memo.put(key, (S, Z, psi, alpha, dh, uc, cmd, gains, lam))


def _variant_output(t, x, u, params, **static):
    """Z_1..Z_n (S_i without saturation), ψ_2d..ψ_nd, α_n, u, δ̂."""
    S, Z, psi, alpha, dh, uc, cmd, gains, lam = _evaluate(
        t, x, u, params, **static)
    return Z + psi + [alpha, cmd, dh]


def _variant_update(t, x, u, params, **static):
    """dλ/dt (saturation-aware), then dδ̂/dt (43), projected or not."""
    S, Z, psi, alpha, dh, uc, cmd, gains, lam = _evaluate(
        t, x, u, params, **static)
    n, delta = static['n'], static['delta']
    c, b0 = gains[0], gains[6]
    dx = []
    if static['saturation']:
        for i in range(n):
            d = -c[i] * lam[i]
            if i > 0:
                d -= lam[i - 1]
            if i < n - 1:
                d += lam[i + 1]
            dx.append(d)
        dx[-1] += b0 * (cmd - uc)
    if delta != 'held':
        rate = Z[-1] * alpha - gains[5] * dh
        if delta == 'projected':
            rate = project_interval(float(x[static['dh_at']]), rate,
                                    params['delta_min'], params['delta_max'],
                                    params['proj_eps'])
        dx.append(rate)
    return dx


# -- kernel (engine='numba') --------------------------------------------------
#
# p = [n, mode (0 adaptive, 1 held, 2 projected), saturation (0, 1),
#      where f̂_1..f̂_n sit in u (-1: none), c_1..c_n, ε_1..ε_(n-1),
#      τ_2..τ_n, μ, ϑ, π, b0, δ0, δ_min, δ_max, ε_proj, u_min, u_max,
#      t_limits]
# w = [S_1..S_n, Z_1..Z_n, ψ_2d..ψ_nd, α_n, δ̂, u_c, u]
# x = [λ_1..λ_n (saturation-aware), δ̂ (unless held)]

_HEAD = 3


def _kernel_project(value, rate, lower, upper, eps):
    """`project_interval`, in numba's subset."""
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    d = value - mid
    f = ((1.0 + eps) * d * d - half * half) / (eps * half * half)
    if f > 0.0 and rate * d > 0.0:
        return rate * (1.0 - f)
    return rate


def _variant_kernel_output(t, x, u, p, c, w, y):
    """Z_1..Z_n, ψ_2d..ψ_nd, α_n, u, δ̂ (as `_variant_output`)."""
    n, mode, sat = int(p[0]), p[1], p[2] > 0.0
    at = p[_HEAD:_HEAD + n]
    g = _HEAD + n
    gain, eps = p[g:g + n], p[g + n:g + 2 * n - 1]
    tau = p[g + 2 * n - 1:g + 3 * n - 2]
    mu, vt, b0 = p[g + 3 * n - 2], p[g + 3 * n - 1], p[g + 3 * n + 1]
    r = g + 3 * n + 2           # δ0, δ_min, δ_max, ε, u_min, u_max, t_lim
    S, Z, psi = w[:n], w[n:2 * n], w[2 * n:3 * n - 1]
    S[0] = u[0] - u[n]
    Z[0] = S[0] - (x[0] if sat else 0.0)
    dyref = u[n + 1]
    for i in range(1, n):
        Si, Zi = S[i - 1], Z[i - 1]
        fh = 0.0 if at[i - 1] < 0 else u[int(at[i - 1])]
        e = eps[i - 1]
        q = -fh - e * math.tanh(e * Zi / vt) - gain[i - 1] * Si + dyref
        if i > 1:
            q -= S[i - 2]
        yf = u[n + 1 + i]
        psi[i - 1] = q
        dyref = (q - yf) / tau[i - 1]
        S[i] = u[i] - yf
        Z[i] = S[i] - (x[i] if sat else 0.0)
    Sn, Zn = S[n - 1], Z[n - 1]
    fh = 0.0 if at[n - 1] < 0 else u[int(at[n - 1])]
    alpha = fh + mu * math.tanh(mu * Zn / vt) + gain[n - 1] * Sn - dyref
    if n > 1:
        alpha += S[n - 2]
    k = n if sat else 0             # where δ̂ sits in x
    if mode == 1.0:
        dh = p[r]
    elif mode == 2.0:
        dh = min(max(x[k], p[r + 1]), p[r + 2])
    else:
        dh = x[k]
    uc = -dh * alpha / b0
    cmd = uc
    if sat and t >= p[r + 6]:
        cmd = min(max(uc, p[r + 4]), p[r + 5])
    w[3 * n - 1] = alpha
    w[3 * n] = dh
    w[3 * n + 1] = uc
    w[3 * n + 2] = cmd
    for j in range(n):
        y[j] = Z[j]
    for j in range(n - 1):
        y[n + j] = psi[j]
    y[2 * n - 1] = alpha
    y[2 * n] = cmd
    y[2 * n + 1] = dh


def _variant_kernel_update(t, x, u, p, c, w, dx):
    """dλ/dt (saturation-aware), then dδ̂/dt (43), projected or not."""
    n, mode, sat = int(p[0]), p[1], p[2] > 0.0
    g = _HEAD + n
    gain = p[g:g + n]
    pi, b0 = p[g + 3 * n], p[g + 3 * n + 1]
    r = g + 3 * n + 2
    alpha, dh, uc, cmd = w[3 * n - 1], w[3 * n], w[3 * n + 1], w[3 * n + 2]
    k = 0
    if sat:
        for i in range(n):
            d = -gain[i] * x[i]
            if i > 0:
                d -= x[i - 1]
            if i < n - 1:
                d += x[i + 1]
            dx[i] = d
        dx[n - 1] += b0 * (cmd - uc)
        k = n
    if mode != 1.0:
        rate = w[2 * n - 1] * alpha - pi * dh
        if mode == 2.0:
            rate = _kernel_project(x[k], rate, p[r + 1], p[r + 2], p[r + 3])
        dx[k] = rate


def _variant_pack(params, *, n, fhat_at, keys, delta, saturation):
    c, eps, tau, (mu, vt, pi, b0) = keys
    law = [params[k] for k in list(c) + list(eps) + list(tau) + [mu, vt]]
    law += [params[pi] if pi is not None else 0.0, params[b0]]
    get = params.get
    extra = [get('delta0', 0.0), get('delta_min', 0.0),
             get('delta_max', 0.0), get('proj_eps', 1.0),
             get('u_min', 0.0), get('u_max', 0.0), get('t_limits', 0.0)]
    return ([n, float(DELTA_MODES.index(delta)), float(saturation)]
            + [-1 if k is None else k for k in fhat_at] + law + extra)


def _variant_scratch(params, *, n):
    return 3 * n + 3


def _variant_validate(params, *, keys, delta, saturation):
    check_law_params(params, keys)
    if delta == 'held':
        finite_float('delta0', params['delta0'])
    if delta == 'projected':
        lo = finite_float('delta_min', params['delta_min'])
        hi = finite_float('delta_max', params['delta_max'])
        if not lo < hi:
            raise ValueError(f"delta_min must be below delta_max; got "
                             f"delta_min={lo!r}, delta_max={hi!r}")
        positive_float('proj_eps', params['proj_eps'])
    if saturation:
        lo = finite_float('u_min', params['u_min'])
        hi = finite_float('u_max', params['u_max'])
        if not lo < hi:
            raise ValueError(f"u_min must be below u_max; got u_min={lo!r}, "
                             f"u_max={hi!r}")
        nonnegative_float('t_limits', params['t_limits'])


def variant_controller(design, *, delta='adaptive', saturation=False,
                       params=None, **kwargs):
    """The paper's law with δ̂ held or projected, or saturation-aware.

    Parameters
    ----------
    design : ADSCDesign
    delta : {'adaptive', 'held', 'projected'}
        The δ̂ law: (43), none (δ̂ = ``delta0``) or (43) projected onto
        [``delta_min``, ``delta_max``].
    saturation : bool
        Clip u to [``u_min``, ``u_max``] and add the auxiliary system.
    params : dict
        The variant's own parameters (``delta0``; ``delta_min``,
        ``delta_max``, ``proj_eps``; ``u_min``, ``u_max``, ``t_limits``),
        checked by the caller.
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.
    """
    design = require_design(design)
    if delta not in DELTA_MODES:
        raise ValueError(f"delta must be one of {list(DELTA_MODES)}; got "
                         f"{delta!r}")
    n = design.n
    keys = law_keys(n)
    if delta == 'held':         # no δ̂ law: π is not a parameter
        keys = keys[:3] + ((*keys[3][:2], None, 'b0'),)
    states = [aux_name(i) for i in range(1, n + 1)] if saturation else []
    lam_at = 0
    dh_at = len(states)
    if delta != 'held':
        states.append('delta_hat')
    own = own_params(design, keys)
    static = dict(memo=Memo(), n=n, fhat_at=fhat_positions(design, 2 * n + 1),
                  keys=keys, delta=delta, saturation=bool(saturation),
                  lam_at=lam_at, dh_at=dh_at)
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', dsc_inputs(design))
    kwargs.setdefault('outputs', dsc_outputs(n))
    if states:
        kwargs.setdefault('states', states)
    kwargs['params'] = {**own, **(params or {}), **kwargs.get('params', {})}
    validate = partial(_variant_validate, keys=keys, delta=delta,
                       saturation=bool(saturation))
    shape = dict(n=n, fhat_at=static['fhat_at'], keys=keys, delta=delta,
                 saturation=bool(saturation))
    kernel = Kernel(_variant_kernel_output,
                    _variant_kernel_update if states else None,
                    partial(_variant_pack, **shape),
                    scratch=partial(_variant_scratch, n=n))
    return Block(partial(_variant_update, **static) if states else None,
                 partial(_variant_output, **static), feedthrough=True,
                 validate=validate,
                 breakpoints=('t_limits',) if saturation else (),
                 kernel=kernel, **kwargs)
