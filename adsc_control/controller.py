"""Adaptive fuzzy DSC law (15), (29), (40)-(43) for any order n."""

import math

import control

from .design import ADSCDesign

__all__ = ['adsc_controller', 'controller_signals', 'EvaluationCounter']


class BudgetExceeded(Exception):
    """Raised by the controller when `EvaluationCounter.limit` is passed."""


class EvaluationCounter:
    """Counts calls of a block's update function.

    python-control evaluates each subsystem's update function once per
    right-hand-side evaluation of an interconnected system, so the
    controller's count is the closed loop's RHS count.
    """

    def __init__(self):
        self.count = 0
        self.t = None           # time of the latest call (for progress)
        self.limit = None       # a count past which the call raises

    def __repr__(self):
        return f"EvaluationCounter(count={self.count}, t={self.t})"


def controller_signals(design):
    """Input, output and state names of `adsc_controller(design)`."""
    n = design.n
    inputs = ([f'x{i}' for i in range(1, n + 1)] + ['yd', 'dyd']
              + [f'y{i}d' for i in range(2, n + 1)]
              + [f'f{i}_hat' for i in design.approximated_steps])
    outputs = ([f'S{i}' for i in range(1, n + 1)]
               + [f'psi{i}d' for i in range(2, n + 1)]
               + ['alpha', 'u', 'delta_hat'])
    return inputs, outputs, ['delta_hat']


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

    ``sys.evaluations.count`` counts the update-function calls (the
    closed loop's right-hand-side evaluations). The τ_i used for dy_id/dt
    are the design's; `adsc_closed_loop` builds
    the `dsc_filter` blocks from the same design.

    Parameters
    ----------
    design : ADSCDesign
        Parameters from `adsc_design`.
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem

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
    n = design.n
    c, eps, mu = design.c, design.eps, design.mu
    tau, pi, vt = design.tau, design.pi, design.vartheta
    inv_b0 = 1.0 / design.b0
    # where each step's f̂_i sits in the input vector (None: f̂_i = 0)
    first_fhat = 2 * n + 1
    fhat_at = [None] * n
    for k, i in enumerate(design.approximated_steps):
        fhat_at[i - 1] = first_fhat + k
    tanh = math.tanh

    last = [None, None]          # the latest (input, laws): the output and
                                 # update functions see the same input

    def laws(u):
        """Return (S_1..S_n, ψ_2d..ψ_nd, α_n) from the input vector."""
        u = u.tolist()
        if u == last[0]:
            return last[1]
        last[0] = u
        last[1] = _laws(u)
        return last[1]

    def _laws(u):
        fh = [0.0 if k is None else u[k] for k in fhat_at]
        S = [u[0] - u[n]]               # S_1 = x_1 - y_d
        dyref = u[n + 1]                # dy_d/dt, then dy_id/dt
        psi = []
        for i in range(1, n):           # ψ_(i+1)d, i = 1..n-1
            Si = S[-1]
            p = -fh[i - 1] - eps[i - 1] * tanh(eps[i - 1] * Si / vt) \
                - c[i - 1] * Si + dyref
            if i > 1:
                p -= S[-2]
            yf = u[n + 1 + i]           # y_(i+1)d
            psi.append(p)
            dyref = (p - yf) / tau[i - 1]
            S.append(u[i] - yf)         # S_(i+1) = x_(i+1) - y_(i+1)d
        Sn = S[-1]
        alpha = fh[n - 1] + mu * tanh(mu * Sn / vt) + c[n - 1] * Sn - dyref
        if n > 1:
            alpha += S[-2]
        return S, psi, alpha

    counter = EvaluationCounter()

    def updfcn(t, x, u, params):
        counter.count += 1
        counter.t = t
        if counter.limit is not None and counter.count > counter.limit:
            raise BudgetExceeded(t)
        S, psi, alpha = laws(u)
        return [S[-1] * alpha - pi * x[0]]

    def outfcn(t, x, u, params):
        dh = float(x[0])
        S, psi, alpha = laws(u)
        return S + psi + [alpha, -dh * alpha * inv_b0, dh]

    inputs, outputs, states = controller_signals(design)
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', inputs)
    kwargs.setdefault('outputs', outputs)
    kwargs.setdefault('states', states)
    sys = control.NonlinearIOSystem(updfcn, outfcn, **kwargs)
    sys.feedthrough = True
    sys.evaluations = counter
    return sys
