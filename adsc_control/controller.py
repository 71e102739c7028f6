"""Adaptive fuzzy DSC law (15), (29), (40)-(43) for any order n."""

import math
from functools import partial

from ._validate import finite_float, nonnegative_float, positive_float
from .blocks import (Block, Kernel, KernelFamily, Memo, aux_name, fhat_name,
                     filtered_name, param_name, surface_name, virtual_name,
                     x_name)
from .design import ADSCDesign, check_law_params

__all__ = ['adsc_controller', 'controller_signals', 'family_signals',
           'dsc_law', 'barrier_surface', 'nussbaum', 'project_interval',
           'BARRIER_SIGNAL', 'NUSSBAUM_STATE', 'GAIN_MODES']


def controller_signals(design):
    """Input, output and state names of `adsc_controller(design)`."""
    n = design.n
    inputs = ([x_name(i) for i in range(1, n + 1)] + ['yd', 'dyd']
              + [filtered_name(i) for i in range(2, n + 1)]
              + [fhat_name(i) for i in design.approximated_steps])
    outputs = ([surface_name(i) for i in range(1, n + 1)]
               + [virtual_name(i) for i in range(2, n + 1)]
               + ['alpha', 'u', 'delta_hat'])
    return inputs, outputs, ['delta_hat']


def _law_keys(n):
    """The law's parameter keys, in the order `_laws` reads them."""
    return tuple([param_name('c', i) for i in range(1, n + 1)]
                 + [param_name('eps', i) for i in range(1, n)]
                 + [param_name('tau', i) for i in range(2, n + 1)]
                 + ['mu', 'vartheta', 'pi', 'b0'])


def dsc_law(u, gains, n, fhat_at, lam=None, kb=None):
    """The surfaces, virtual laws (15), (29) and α_n (40), every option.

    The one statement of the law in Python (the kernels below restate it
    in numba's subset, operation for operation).

    Parameters
    ----------
    u : list of float
        The controller's input vector (`controller_signals`).
    gains : sequence of float
        c_1..c_n, ε_1..ε_(n-1), τ_2..τ_n, μ, ϑ, π, b0.
    n : int
        The order.
    fhat_at : tuple
        Where each f̂_i sits in `u` (None: f̂_i = 0).
    lam : sequence of float, optional
        λ_1..λ_n of the saturation-aware law's auxiliary system: the
        robust terms and the adaptation act on Z_i = S_i - λ_i.
    kb : float, optional
        The output bound k_b: S_1 is replaced by the barrier-weighted
        q_1 = S_1 / (1 - S_1²/k_b²) (`barrier_surface`) in every term of
        the law (NaN once |S_1| >= k_b).

    Returns
    -------
    (S, r, q, psi, alpha)
        Surfaces S_1..S_n; the signals r_i the robust terms and the
        adaptation see (q_i - λ_i); q_i (S_i, q_1 barrier-weighted);
        ψ_2d..ψ_nd; α_n. Without `lam` and `kb`: r = q = S and this is
        the paper's law.
    """
    c, eps, tau = gains[:n], gains[n:2 * n - 1], gains[2 * n - 1:3 * n - 2]
    mu, vt = gains[3 * n - 2], gains[3 * n - 1]
    tanh = math.tanh
    fh = [0.0 if k is None else u[k] for k in fhat_at]
    S = [u[0] - u[n]]               # S_1 = x_1 - y_d
    q = [S[0] if kb is None else barrier_surface(S[0], kb)]
    r = [q[0] - (lam[0] if lam is not None else 0.0)]
    dyref = u[n + 1]                # dy_d/dt, then dy_id/dt
    psi = []
    for i in range(1, n):           # ψ_(i+1)d, i = 1..n-1   (15), (29)
        qi = q[-1]
        p = -fh[i - 1] - eps[i - 1] * tanh(eps[i - 1] * r[-1] / vt) \
            - c[i - 1] * qi + dyref
        if i > 1:
            p -= q[-2]
        yf = u[n + 1 + i]           # y_(i+1)d
        psi.append(p)
        dyref = (p - yf) / tau[i - 1]   # dy_(i+1)d/dt from the filter (17)
        S.append(u[i] - yf)         # S_(i+1) = x_(i+1) - y_(i+1)d
        q.append(S[-1])
        r.append(S[-1] - (lam[i] if lam is not None else 0.0))
    alpha = fh[n - 1] + mu * tanh(mu * r[-1] / vt) + c[n - 1] * q[-1] \
        - dyref                     # α_n (40)
    if n > 1:
        alpha += q[-2]
    return S, r, q, psi, alpha


def _laws(u, gains, n, fhat_at):
    """Return (S_1..S_n, ψ_2d..ψ_nd, α_n) from the input vector.

    `gains` holds c_1..c_n, ε_1..ε_(n-1), τ_2..τ_n, μ, ϑ, π, b0.
    """
    S, r, q, psi, alpha = dsc_law(u, gains, n, fhat_at)
    return S, psi, alpha


class _Law:
    """The law's structure and its callbacks (picklable methods).

    `n` is the order, `fhat_at` where each f̂_i sits in the input vector
    (None: no approximator), `keys` the parameters `_laws` reads. Output
    and update see the same input in turn: the laws are computed once per
    (parameters, input), in a per-thread memo.
    """

    def __init__(self, n, fhat_at, keys):
        self.n, self.fhat_at, self.keys = n, fhat_at, keys
        self.memo = Memo()

    def evaluate(self, u, params):
        """The laws and the gains at input `u`."""
        gains = tuple(map(params.__getitem__, self.keys))
        u = u.tolist()
        key = (u, gains)            # the input first: a miss fails fast
        value = self.memo.get(key)
        if value is None:
            value = self.memo.put(
                key, (_laws(u, gains, self.n, self.fhat_at), gains))
        return value

    def update(self, t, x, u, params):
        """dδ̂/dt = S_n α_n - π_n δ̂   (43)."""
        (S, psi, alpha), gains = self.evaluate(u, params)
        return [S[-1] * alpha - gains[-2] * x[0]]

    def output(self, t, x, u, params):
        """S_1..S_n, ψ_2d..ψ_nd, α_n, u = -δ̂ α_n / b0 (41), δ̂."""
        (S, psi, alpha), gains = self.evaluate(u, params)
        dh = float(x[0])
        return S + psi + [alpha, -dh * alpha / gains[-1], dh]


# -- kernel (engine='numba') --------------------------------------------------
#
# p = [n, where f̂_1..f̂_n sit in u (-1: none), c_1..c_n, ε_1..ε_(n-1),
#      τ_2..τ_n, μ, ϑ, π, b0];  w = [S_1..S_n, ψ_2d..ψ_nd, α_n]

def _controller_output(n, x, u, p, w, y):
    """S_1..S_n, ψ_2d..ψ_nd, α_n, u = -δ̂ α_n / b0 (41), δ̂, for order n."""
    at, gain = p[1:1 + n], p[1 + n:1 + 2 * n]
    eps, tau = p[1 + 2 * n:3 * n], p[3 * n:4 * n - 1]
    mu, vt, b0 = p[4 * n - 1], p[4 * n], p[4 * n + 2]
    S, psi = w[:n], w[n:2 * n - 1]
    S[0] = u[0] - u[n]              # S_1 = x_1 - y_d
    dyref = u[n + 1]                # dy_d/dt, then dy_id/dt
    for i in range(1, n):           # ψ_(i+1)d, i = 1..n-1   (15), (29)
        Si = S[i - 1]
        fh = 0.0 if at[i - 1] < 0 else u[int(at[i - 1])]
        e = eps[i - 1]
        q = -fh - e * math.tanh(e * Si / vt) - gain[i - 1] * Si + dyref
        if i > 1:
            q -= S[i - 2]
        yf = u[n + 1 + i]           # y_(i+1)d
        psi[i - 1] = q
        dyref = (q - yf) / tau[i - 1]   # dy_(i+1)d/dt from the filter (17)
        S[i] = u[i] - yf            # S_(i+1) = x_(i+1) - y_(i+1)d
    Sn = S[n - 1]                   # α_n (40)
    fh = 0.0 if at[n - 1] < 0 else u[int(at[n - 1])]
    alpha = fh + mu * math.tanh(mu * Sn / vt) + gain[n - 1] * Sn - dyref
    if n > 1:
        alpha += S[n - 2]
    w[2 * n - 1] = alpha
    for k in range(2 * n - 1):
        y[k] = w[k]
    dh = x[0]
    y[2 * n - 1] = alpha
    y[2 * n] = -dh * alpha / b0
    y[2 * n + 1] = dh


def _controller_update(n, x, p, w, dx):
    """dδ̂/dt = S_n α_n - π_n δ̂   (43); S_n, α_n from the output."""
    dx[0] = w[n - 1] * w[2 * n - 1] - p[4 * n + 1] * x[0]


def _make_order(n):
    def output(t, x, u, p, c, w, y):
        _controller_output(n, x, u, p, w, y)

    def update(t, x, u, p, c, w, dx):
        _controller_update(n, x, p, w, dx)

    return {'output': output, 'update': update}


#: ``_order_kernels(n) -> (output, update)``: the controller's kernel for
#: order n, with n a constant of the compiled code (numba unrolls the
#: steps' loop; see `adsc_control.fuzzy._shaped_kernels`), named
#: ``_controller_kernel_output_<n>`` and ``_controller_kernel_update_<n>``.
_order_kernels = KernelFamily(__name__, '_controller_kernel', _make_order)
__getattr__ = _order_kernels.lookup


def _controller_pack(params, *, n, fhat_at, keys):
    # keys: c_1..c_n, ε_1..ε_(n-1), τ_2..τ_n, μ, ϑ, π, b0 (`_law_keys`)
    return ([n] + [-1 if k is None else k for k in fhat_at]
            + [params[k] for k in keys])


def _controller_scratch(params, *, n):
    return 2 * n


def adsc_controller(design, **kwargs):
    """Adaptive fuzzy dynamic surface controller of order n.

    With S_1 = x_1 - y_d, S_i = x_i - y_id and the filter derivatives
    dy_id/dt = (ψ_id - y_id)/τ_i (17)/(31)::

        ψ_2d     = -f̂_1 - ε_1 tanh(ε_1 S_1/ϑ) - c_1 S_1 + dy_d/dt
        ψ_(i+1)d = -f̂_i - ε_i tanh(ε_i S_i/ϑ) - c_i S_i - S_(i-1) + dy_id/dt
        α_n      =  f̂_n + μ_n tanh(μ_n S_n/ϑ) + c_n S_n + S_(n-1) - dy_nd/dt
        u        = -δ̂ α_n / b0
        dδ̂/dt    =  S_n α_n - π_n δ̂

    f̂_i = θ̂_iᵀξ_i comes from the approximator blocks (0 for a step
    without one). For n = 1 there is no virtual law and no S_0 term.
    b0 is the design's known nominal input gain (1 in the paper's law).

    ==========  ==========================================  ===============
    signal      names                                       meaning
    ==========  ==========================================  ===============
    inputs      ``x1..xn``, ``yd``, ``dyd``, ``y2d..ynd``,  plant, reference,
                ``fi_hat`` (each approximated step i)        filters, f̂_i
    outputs     ``S1..Sn``, ``psi2d..psind``, ``alpha``,    surfaces, virtual
                ``u``, ``delta_hat``                        laws, α_n, u, δ̂
    states      ``delta_hat``                               δ̂, estimate of 1/ρ
    ==========  ==========================================  ===============

    A design with options of the method family (`adsc_design`'s
    `delta_bounds`, `u_limits`, `adaptation`, `direction`,
    `output_bound`; see ``docs/method_family.md``) gets the law with
    those options, on its own callbacks and kernel (`family_signals`
    names its signals): δ̂ projected onto [δ_min, δ_max] or held at
    ``delta0``; the command clipped to [u_min, u_max] from ``t_limits``
    on, with the auxiliary system λ; u = -N(ζ) α_n / b0 with
    dζ/dt = γ_ζ S_n α_n in place of δ̂ (output ``delta_hat`` is then
    N(ζ)); S_1 replaced by q_1 = S_1/(1 - S_1²/k_b²) in the law (output
    ``q1``, which approximator 1 adapts on).

    Every gain is a parameter read at call time under the paper's name
    (``c1..cn``, ``eps1..``, ``mu``, ``vartheta``, ``tau2..taun``, ``pi``,
    ``b0``; defaults from `design`), so ``params={'c1': 3.0}`` given to a
    simulation changes the law without rebuilding it. The τ_i used for
    dy_id/dt are the keys ``tau{i}`` that the `dsc_filter` blocks read.

    Parameters
    ----------
    design : ADSCDesign
        Parameters from `adsc_design`.
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        A `control.NonlinearIOSystem` with direct feedthrough.

    Examples
    --------
    >>> from adsc_control import adsc_design
    >>> d = adsc_design(c=[2.0], eps=[], mu=1.0, vartheta=0.1, eta=0.1,
    ...                 Phi=1.0, tau=[], pi=1.0, theta0=0.0, delta0=1.0)
    >>> ctrl = adsc_controller(d)
    >>> ctrl.input_labels
    ['x1', 'yd', 'dyd', 'f1_hat']
    """
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    if not design.is_paper:
        return _family_controller(design, **kwargs)
    n = design.n
    # where each step's f̂_i sits in the input vector (None: f̂_i = 0)
    fhat_at = [None] * n
    for k, i in enumerate(design.approximated_steps):
        fhat_at[i - 1] = 2 * n + 1 + k
    keys = _law_keys(n)
    own = {k: v for k, v in design.params.items() if k in keys}
    static = dict(n=n, fhat_at=tuple(fhat_at), keys=keys)
    law = _Law(**static)
    inputs, outputs, states = controller_signals(design)
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', inputs)
    kwargs.setdefault('outputs', outputs)
    kwargs.setdefault('states', states)
    kwargs['params'] = {**own, **kwargs.get('params', {})}
    return Block(law.update, law.output, feedthrough=True,
                 validate=partial(check_law_params, n=n),
                 kernel=Kernel(*_order_kernels(n),
                               partial(_controller_pack, **static),
                               scratch=partial(_controller_scratch, n=n)),
                 **kwargs)


# -- the method family: the options of `adsc_design` ----------------------------
#
# One block for every option (δ̂ projected or held, actuator limits with the
# auxiliary system, unknown direction, output bound). The paper's design
# runs on the paper's callbacks and kernel above; any option on these.

#: Output of the barrier-weighted surface q_1, which approximator 1 adapts
#: on under an output bound (``output_bound``).
BARRIER_SIGNAL = 'q1'
#: State and output of the Nussbaum argument ζ (``direction='unknown'``).
NUSSBAUM_STATE = 'zeta'
#: How the gain estimate is formed, by name (index in the kernel's p).
GAIN_MODES = ('adaptive', 'held', 'projected', 'nussbaum')


def barrier_surface(s, kb):
    """q_1 = S_1 / (1 - S_1²/k_b²), the gradient of the barrier V_1.

    V_1 = (k_b²/2) log(k_b²/(k_b² - S_1²)) has dV_1/dS_1 = q_1; it tends
    to S_1²/2 (and q_1 to S_1) as k_b grows. Returns NaN once |S_1| >= k_b:
    the barrier is crossed and nothing the law computes means anything (the
    solver rejects such a trial step, and a run whose solution reaches the
    bound fails with a SimulationError).

    Examples
    --------
    >>> barrier_surface(0.25, 0.5), barrier_surface(0.5, 0.5)
    (0.3333333333333333, nan)
    """
    rest = 1.0 - (s / kb) * (s / kb)
    if not rest > 0.0:
        return math.nan
    return s / rest


def nussbaum(zeta):
    """The Nussbaum function N(ζ) = ζ² cos ζ.

    Its running averages (1/k)∫_0^k N swing to +∞ and -∞ as k → ±∞
    (Nussbaum 1983), which is what lets an adapted ζ find the sign of an
    unknown input gain (the lemma of Ge and Wang 2002).

    Examples
    --------
    >>> nussbaum(0.0), round(nussbaum(math.pi), 12)
    (0.0, -9.869604401089)
    """
    return zeta * zeta * math.cos(zeta)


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
    Plain math: the kernels call it too.
    """
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    d = value - mid
    f = ((1.0 + eps) * d * d - half * half) / (eps * half * half)
    if f > 0.0 and rate * d > 0.0:
        return rate * (1.0 - f)
    return rate


def family_signals(design):
    """Input, output and state names of the controller of a design with
    options: the paper's, then ``q1`` (output bound) and ``zeta``
    (unknown direction) as outputs; states ``lambda1..lambdan`` (actuator
    limits), then ``delta_hat`` or ``zeta`` (none if δ̂ is held)."""
    inputs, outputs, _ = controller_signals(design)
    states = ([aux_name(i) for i in range(1, design.n + 1)]
              if design.u_limits is not None else [])
    if design.output_bound is not None:
        outputs = outputs + [BARRIER_SIGNAL]
    if design.estimate is not None:
        states.append(design.estimate)
    if design.estimate == NUSSBAUM_STATE:
        outputs = outputs + [NUSSBAUM_STATE]
    return inputs, outputs, states


def _gain_mode(design):
    if design.direction == 'unknown':
        return 'nussbaum'
    if design.adaptation == 'held':
        return 'held'
    return 'projected' if design.delta_bounds is not None else 'adaptive'


#: The options' keys in the kernel's p, in order (0.0 where not used).
_EXTRA_KEYS = ('delta0', 'delta_min', 'delta_max', 'delta_eps', 'u_min',
               'u_max', 't_limits', 'gamma_zeta', 'k_b')


class _Family:
    """The law with the options' callbacks (picklable methods).

    `mode` is one of `GAIN_MODES`, `sat` whether the actuator limits and
    the auxiliary system are on, `blf` whether step 1 has the barrier.
    """

    def __init__(self, n, fhat_at, keys, mode, sat, blf):
        self.n, self.fhat_at, self.keys = n, fhat_at, keys
        self.mode, self.sat, self.blf = mode, sat, blf
        self.memo = Memo()

    def evaluate(self, t, x, u, params):
        """(S, r, ψ, α_n, gain estimate, u_c, u, gains) at (t, x, u)."""
        gains = tuple(0.0 if k is None else params[k] for k in self.keys)
        extra = tuple(params.get(k, 0.0) for k in _EXTRA_KEYS)
        x = [float(v) for v in x]
        u = [float(v) for v in u]
        key = (t, tuple(x), tuple(u), gains, extra)
        value = self.memo.get(key)
        if value is not None:
            return value
        n = self.n
        lam = x[:n] if self.sat else None
        S, r, q, psi, alpha = dsc_law(u, gains, n, self.fhat_at, lam,
                                      extra[8] if self.blf else None)
        k = n if self.sat else 0            # where δ̂ or ζ sits in x
        if self.mode == 'held':
            dh = extra[0]
        elif self.mode == 'projected':
            # the projection keeps the state in the bounds; clipping the
            # value used removes what the solver's error adds
            dh = min(max(x[k], extra[1]), extra[2])
        elif self.mode == 'nussbaum':
            dh = nussbaum(x[k])
        else:
            dh = x[k]
        uc = -dh * alpha / gains[-1]
        cmd = uc
        if self.sat and t >= extra[6]:
            cmd = min(max(uc, extra[4]), extra[5])
        return self.memo.put(key, (S, r, psi, alpha, dh, uc, cmd, gains,
                                   extra, x))

    def output(self, t, x, u, params):
        """S_1..S_n (Z_i with actuator limits), ψ_2d..ψ_nd, α_n, u, the
        gain estimate (δ̂, or N(ζ)), then q_1 and ζ where present."""
        S, r, psi, alpha, dh, uc, cmd, gains, extra, x = self.evaluate(
            t, x, u, params)
        out = (r if self.sat else S) + psi + [alpha, cmd, dh]
        if self.blf:
            out.append(r[0])
        if self.mode == 'nussbaum':
            out.append(x[self.n if self.sat else 0])
        return out

    def update(self, t, x, u, params):
        """dλ/dt; then dδ̂/dt (43), projected or not, or dζ/dt."""
        S, r, psi, alpha, dh, uc, cmd, gains, extra, x = self.evaluate(
            t, x, u, params)
        n, c, b0 = self.n, gains[:self.n], gains[-1]
        dx = []
        if self.sat:
            lam = x[:n]
            for i in range(n):
                d = -c[i] * lam[i]
                if i > 0:
                    d -= lam[i - 1]
                if i < n - 1:
                    d += lam[i + 1]
                dx.append(d)
            dx[-1] += b0 * (cmd - uc)
        if self.mode == 'nussbaum':
            dx.append(extra[7] * r[-1] * alpha)
        elif self.mode != 'held':
            rate = r[-1] * alpha - gains[-2] * dh
            if self.mode == 'projected':
                rate = project_interval(x[n if self.sat else 0], rate,
                                        extra[1], extra[2], extra[3])
            dx.append(rate)
        return dx


# p = [n, mode (index of GAIN_MODES), sat (0, 1), blf (0, 1), where
#      f̂_1..f̂_n sit in u (-1: none), c_1..c_n, ε_1..ε_(n-1), τ_2..τ_n,
#      μ, ϑ, π, b0, then _EXTRA_KEYS]
# w = [S_1..S_n, r_1..r_n, q_1..q_n, ψ_2d..ψ_nd, α_n, gain estimate, u_c, u]
# x = [λ_1..λ_n (actuator limits), δ̂ or ζ (unless held)]

_HEAD = 4


def _family_kernel_output(t, x, u, p, c, w, y):
    """The outputs of `_Family.output`, in numba's subset."""
    n, mode, sat, blf = int(p[0]), p[1], p[2] > 0.0, p[3] > 0.0
    at = p[_HEAD:_HEAD + n]
    g = _HEAD + n
    gain, eps = p[g:g + n], p[g + n:g + 2 * n - 1]
    tau = p[g + 2 * n - 1:g + 3 * n - 2]
    mu, vt, b0 = p[g + 3 * n - 2], p[g + 3 * n - 1], p[g + 3 * n + 1]
    e = g + 3 * n + 2                   # the options' entries
    S, r, q = w[:n], w[n:2 * n], w[2 * n:3 * n]
    psi = w[3 * n:4 * n - 1]
    S[0] = u[0] - u[n]                  # S_1 = x_1 - y_d
    q[0] = barrier_surface(S[0], p[e + 8]) if blf else S[0]
    r[0] = q[0] - (x[0] if sat else 0.0)
    dyref = u[n + 1]
    for i in range(1, n):               # ψ_(i+1)d   (15), (29)
        qi = q[i - 1]
        fh = 0.0 if at[i - 1] < 0 else u[int(at[i - 1])]
        ep = eps[i - 1]
        v = -fh - ep * math.tanh(ep * r[i - 1] / vt) - gain[i - 1] * qi \
            + dyref
        if i > 1:
            v -= q[i - 2]
        yf = u[n + 1 + i]
        psi[i - 1] = v
        dyref = (v - yf) / tau[i - 1]
        S[i] = u[i] - yf
        q[i] = S[i]
        r[i] = S[i] - (x[i] if sat else 0.0)
    fh = 0.0 if at[n - 1] < 0 else u[int(at[n - 1])]
    alpha = fh + mu * math.tanh(mu * r[n - 1] / vt) + gain[n - 1] * q[n - 1] \
        - dyref                         # α_n (40)
    if n > 1:
        alpha += q[n - 2]
    k = n if sat else 0                 # where δ̂ or ζ sits in x
    if mode == 1.0:
        dh = p[e]
    elif mode == 2.0:
        dh = min(max(x[k], p[e + 1]), p[e + 2])
    elif mode == 3.0:
        dh = nussbaum(x[k])
    else:
        dh = x[k]
    uc = -dh * alpha / b0
    cmd = uc
    if sat and t >= p[e + 6]:
        cmd = min(max(uc, p[e + 4]), p[e + 5])
    w[4 * n - 1] = alpha
    w[4 * n] = dh
    w[4 * n + 1] = uc
    w[4 * n + 2] = cmd
    for j in range(n):
        y[j] = r[j] if sat else S[j]
    for j in range(n - 1):
        y[n + j] = psi[j]
    y[2 * n - 1] = alpha
    y[2 * n] = cmd
    y[2 * n + 1] = dh
    m = 2 * n + 2
    if blf:
        y[m] = r[0]
        m += 1
    if mode == 3.0:
        y[m] = x[k]


def _family_kernel_update(t, x, u, p, c, w, dx):
    """dλ/dt; then dδ̂/dt (43), projected or not, or dζ/dt."""
    n, mode, sat = int(p[0]), p[1], p[2] > 0.0
    g = _HEAD + n
    gain = p[g:g + n]
    pi, b0 = p[g + 3 * n], p[g + 3 * n + 1]
    e = g + 3 * n + 2
    rn = w[2 * n - 1]
    alpha, dh, uc, cmd = w[4 * n - 1], w[4 * n], w[4 * n + 1], w[4 * n + 2]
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
    if mode == 3.0:
        dx[k] = p[e + 7] * rn * alpha
    elif mode != 1.0:
        rate = rn * alpha - pi * dh
        if mode == 2.0:
            rate = project_interval(x[k], rate, p[e + 1], p[e + 2],
                                    p[e + 3])
        dx[k] = rate


def _family_pack(params, *, n, fhat_at, keys, mode, sat, blf):
    law = [0.0 if k is None else params[k] for k in keys]
    extra = [params.get(k, 0.0) for k in _EXTRA_KEYS]
    return ([n, float(GAIN_MODES.index(mode)), float(sat), float(blf)]
            + [-1 if k is None else k for k in fhat_at] + law + extra)


def _family_scratch(params, *, n):
    return 4 * n + 3


def _family_keys(n, mode):
    keys = list(_law_keys(n))
    if mode in ('held', 'nussbaum'):    # no δ̂ law: π is not a parameter
        keys[-2] = None
    return tuple(keys)


def _family_validate(params, *, n, mode, sat, blf):
    """Check the law's and the options' entries of `params`."""
    keys = [k for k in _law_keys(n)
            if not (k == 'pi' and mode in ('held', 'nussbaum'))]
    for key in keys:
        if key not in params:
            raise ValueError(f"params lacks {key!r}, a parameter of the "
                             f"design")
        if key == 'b0':
            if finite_float(key, params[key]) == 0:
                raise ValueError("b0 must be nonzero; got 0.0")
        else:
            positive_float(key, params[key])
    if mode == 'held':
        finite_float('delta0', params['delta0'])
    if mode == 'projected':
        lo = finite_float('delta_min', params['delta_min'])
        hi = finite_float('delta_max', params['delta_max'])
        if not lo < hi:
            raise ValueError(f"delta_min must be below delta_max; got "
                             f"delta_min={lo!r}, delta_max={hi!r}")
        positive_float('delta_eps', params['delta_eps'])
    if mode == 'nussbaum':
        positive_float('gamma_zeta', params['gamma_zeta'])
    if sat:
        lo = finite_float('u_min', params['u_min'])
        hi = finite_float('u_max', params['u_max'])
        if not lo < hi:
            raise ValueError(f"u_min must be below u_max; got u_min={lo!r}, "
                             f"u_max={hi!r}")
        nonnegative_float('t_limits', params['t_limits'])
    if blf:
        positive_float('k_b', params['k_b'])


def _family_controller(design, **kwargs):
    """`adsc_controller` of a design with options (see `adsc_design`)."""
    n = design.n
    fhat_at = [None] * n
    for k, i in enumerate(design.approximated_steps):
        fhat_at[i - 1] = 2 * n + 1 + k
    mode = _gain_mode(design)
    sat = design.u_limits is not None
    blf = design.output_bound is not None
    keys = _family_keys(n, mode)
    shape = dict(n=n, fhat_at=tuple(fhat_at), keys=keys, mode=mode,
                 sat=sat, blf=blf)
    law = _Family(**shape)
    inputs, outputs, states = family_signals(design)
    wanted = set(keys) | set(_EXTRA_KEYS)
    own = {k: v for k, v in design.params.items() if k in wanted}
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', inputs)
    kwargs.setdefault('outputs', outputs)
    if states:
        kwargs.setdefault('states', states)
    kwargs['params'] = {**own, **kwargs.get('params', {})}
    kernel = Kernel(_family_kernel_output,
                    _family_kernel_update if states else None,
                    partial(_family_pack, **shape),
                    scratch=partial(_family_scratch, n=n))
    return Block(law.update if states else None, law.output,
                 feedthrough=True,
                 validate=partial(_family_validate, n=n, mode=mode, sat=sat,
                                  blf=blf),
                 breakpoints=('t_limits',) if sat else (),
                 kernel=kernel, **kwargs)
