"""The controller's design parameters, validated once."""

import dataclasses

import numpy as np

from ._validate import (finite_float, nonnegative_float, positive_float,
                        sequence, spd_gain, vector)
from .blocks import param_name
from .fuzzy import FuzzyBasis

__all__ = ['ADSCDesign', 'adsc_design', 'default_design', 'PAPER_CENTERS',
           'PAPER_WIDTH', 'PARAMETERS', 'check_law_params', 'ADAPTATIONS',
           'DIRECTIONS']

#: Membership centres of every case of Section 5.
PAPER_CENTERS = (-4.0, -2.0, 0.0, 2.0, 4.0)
#: Membership width of every case of Section 5.
PAPER_WIDTH = 1.5


@dataclasses.dataclass(frozen=True, eq=False)
class ADSCDesign:
    """Design parameters of the adaptive fuzzy DSC law, order n.

    Build it with `adsc_design`, which checks every entry. Indexing
    follows the paper: ``c[i-1]`` is c_i, ``tau[i-2]`` is τ_i.

    Attributes
    ----------
    c : tuple of n floats
        Gains c_1..c_n of (15), (29), (40).
    eps : tuple of n-1 floats
        Robust gains ε_1*..ε_(n-1)* of the virtual laws.
    mu : float
        Robust gain μ_n* of the actual law (40).
    vartheta : float
        Smoothing constant ϑ of the tanh terms.
    eta : tuple of n floats or None
        σ-modification gains η_i (None where step i has no approximator).
    Phi : tuple of n floats, arrays or None
        Adaptation gains Φ_i (scalar or SPD matrix).
    tau : tuple of n-1 floats
        Filter time constants τ_2..τ_n.
    pi : float
        Leak π_n of the δ̂ law (43).
    theta0 : tuple of n arrays or None
        θ̂_i^0, the σ-modification target and the default θ̂_i(0).
    delta0 : float
        Initial estimate δ̂(0) of δ = 1/ρ.
    centers, width : tuple of floats, float
        Gaussian memberships shared by every input variable.
    approximate : tuple of n bools
        Whether step i has a fuzzy approximator (False where f_i = 0).
    b0 : float
        Known nominal input gain: the command is u = -δ̂ α_n / b0. The
        paper's law is b0 = 1; a plant whose input gain is far from 1
        (Case 3) needs its nominal value here, while ρ stays unknown.
    delta_bounds : (float, float) or None
        Projection interval [δ_min, δ_max] of δ̂ (None: the paper's (43)).
    theta_max : tuple of n (float or None)
        Radius of the ball θ̂_i is projected onto (None: not projected).
    proj_eps : float
        Boundary-layer width ε of both projection operators.
    u_limits : (float, float) or None
        Known actuator limits [u_min, u_max] of the saturation-aware law
        (None: no clipping, no auxiliary system).
    t_limits : float
        Time from which `u_limits` hold, s.
    adaptation : {'paper', 'held'}
        The δ̂ law (43), or δ̂ held at `delta0` (no fault compensation).
    direction : {'known', 'unknown'}
        Sign of the input gain known (the paper), or unknown: the
        command is multiplied by a Nussbaum gain N(ζ) of an adapted ζ.
    gamma_zeta : float
        Adaptation gain γ_ζ of ζ (``direction='unknown'``).
    zeta0 : float
        ζ(0) (``direction='unknown'``).
    output_bound : float or None
        k_b of the barrier Lyapunov function of step 1 (None: the
        paper's quadratic V_1).

    See ``docs/method_family.md`` for the equations of every option.
    """

    c: tuple
    eps: tuple
    mu: float
    vartheta: float
    eta: tuple
    Phi: tuple
    tau: tuple
    pi: float
    theta0: tuple
    delta0: float
    centers: tuple = PAPER_CENTERS
    width: float = PAPER_WIDTH
    approximate: tuple = ()
    b0: float = 1.0
    delta_bounds: object = None
    theta_max: tuple = ()
    proj_eps: float = 0.1
    u_limits: object = None
    t_limits: float = 0.0
    adaptation: str = 'paper'
    direction: str = 'known'
    gamma_zeta: float = 1.0
    zeta0: float = 0.0
    output_bound: object = None

    @property
    def n(self):
        """Order n of the plant the design is for."""
        return len(self.c)

    @property
    def approximated_steps(self):
        """Steps i (counting from 1) that have an approximator."""
        return tuple(i + 1 for i, a in enumerate(self.approximate) if a)

    @property
    def is_paper(self):
        """Whether no option of the method family is set (the paper's
        law, exactly)."""
        return (self.delta_bounds is None and self.u_limits is None
                and self.adaptation == 'paper' and self.direction == 'known'
                and self.output_bound is None
                and all(r is None for r in self.theta_max))

    @property
    def estimate(self):
        """The controller's gain estimate state: ``'delta_hat'``,
        ``'zeta'`` (unknown direction) or None (δ̂ held)."""
        if self.direction == 'unknown':
            return 'zeta'
        return None if self.adaptation == 'held' else 'delta_hat'

    @property
    def option_params(self):
        """The options' entries of ``params``, under their keys.

        ``delta_min``, ``delta_max``, ``delta_eps`` (δ̂ projected);
        ``theta{i}_max``, ``theta{i}_eps`` (θ̂_i projected); ``u_min``,
        ``u_max``, ``t_limits`` (actuator limits); ``delta0`` (δ̂ held);
        ``gamma_zeta`` (unknown direction); ``k_b`` (output bound).
        """
        p = {}
        if self.delta_bounds is not None:
            p.update(delta_min=self.delta_bounds[0],
                     delta_max=self.delta_bounds[1], delta_eps=self.proj_eps)
        for i, r in enumerate(self.theta_max, start=1):
            if r is not None:
                p[f'theta{i}_max'] = r
                p[f'theta{i}_eps'] = self.proj_eps
        if self.u_limits is not None:
            p.update(u_min=self.u_limits[0], u_max=self.u_limits[1],
                     t_limits=self.t_limits)
        if self.adaptation == 'held':
            p['delta0'] = self.delta0
        if self.direction == 'unknown':
            p['gamma_zeta'] = self.gamma_zeta
        if self.output_bound is not None:
            p['k_b'] = self.output_bound
        return p

    def basis(self, i):
        """The fuzzy basis ξ_i of step i (i inputs x1..xi)."""
        return FuzzyBasis(self.centers, self.width, i)

    @property
    def params(self):
        """The design as python-control ``params``, under the paper's names.

        ``c1..cn``, ``eps1..eps(n-1)``, ``mu``, ``vartheta``, ``tau2..taun``,
        ``pi``, ``b0`` and, for each approximated step i, ``eta{i}``,
        ``Phi{i}`` and ``theta{i}_0`` (see `PARAMETERS`). The blocks built
        from the design carry these as their default ``params``.
        """
        p = {param_name('c', i): self.c[i - 1] for i in range(1, self.n + 1)}
        p.update({param_name('eps', i): self.eps[i - 1]
                  for i in range(1, self.n)})
        p.update(mu=self.mu, vartheta=self.vartheta, pi=self.pi, b0=self.b0)
        p.update({param_name('tau', i): self.tau[i - 2]
                  for i in range(2, self.n + 1)})
        for i in self.approximated_steps:
            p[param_name('eta', i)] = self.eta[i - 1]
            p[param_name('Phi', i)] = self.Phi[i - 1]
            p[param_name('theta0', i)] = self.theta0[i - 1]
        p.update(self.option_params)
        return p

    def replace(self, **changes):
        """Return a validated copy with some parameters changed."""
        values = {f.name: getattr(self, f.name)
                  for f in dataclasses.fields(self)}
        values.update(changes)
        return adsc_design(**values)


def _flag(name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def adsc_design(c, eps, mu, vartheta, eta, Phi, tau, pi, theta0, delta0,
                centers=PAPER_CENTERS, width=PAPER_WIDTH, approximate=None,
                b0=1.0, *, delta_bounds=None, theta_max=None, proj_eps=0.1,
                u_limits=None, t_limits=0.0, adaptation='paper',
                direction='known', gamma_zeta=1.0, zeta0=0.0,
                output_bound=None):
    """Validate the paper's design parameters and return an `ADSCDesign`.

    The order n is ``len(c)``. Per-step parameters (`eta`, `Phi`,
    `theta0`: n entries; `eps`, `tau`: n-1 entries) accept a scalar that
    fills every entry.

    Parameters
    ----------
    c : sequence of n floats
        c_i > 0.
    eps : float or sequence of n-1 floats
        ε_i* > 0 (i = 1..n-1).
    mu : float
        μ_n* > 0.
    vartheta : float
        ϑ > 0.
    eta : float or sequence of n floats
        η_i > 0.
    Phi : float or sequence of n (float or SPD matrix)
        Φ_i: positive scalar or symmetric positive definite m**i square.
    tau : float or sequence of n-1 floats
        τ_i > 0 (i = 2..n), seconds.
    pi : float
        π_n > 0.
    theta0 : float or sequence of n (float or vector)
        θ̂_i^0 (a scalar fills all m**i entries).
    delta0 : float
        δ̂(0).
    centers : sequence of floats, optional
        Membership centres (default the paper's -4, -2, 0, 2, 4).
    width : float, optional
        Membership width (default 1.5).
    approximate : sequence of n bools, optional
        Steps with an approximator (default all). Entries of `eta`, `Phi`
        and `theta0` of a step without one are ignored and may be None.
    b0 : float, optional
        Known nominal input gain, nonzero (default 1, the paper's law
        u = -δ̂ α_n). The command becomes u = -δ̂ α_n / b0.

    Other Parameters
    ----------------
    delta_bounds : (float, float), optional
        Project δ̂ onto [δ_min, δ_max] (Pomet and Praly 1992): δ_min <
        δ_max, holding `delta0`. Not with ``adaptation='held'`` or
        ``direction='unknown'``.
    theta_max : float or sequence of n (float or None), optional
        Project θ̂_i onto the ball |θ̂_i| <= θ_max,i (a number: every
        approximated step); each must exceed |θ̂_i^0|.
    proj_eps : float, optional
        Boundary-layer width ε > 0 of the projections (default 0.1).
    u_limits : (float, float), optional
        Known actuator limits u_min < u_max: the command is clipped to
        them from `t_limits` on and an auxiliary system keeps the clipped
        part out of the adaptation (Farrell et al. 2009). Not with
        `output_bound` or ``direction='unknown'``.
    t_limits : float, optional
        When the limits start to hold, >= 0 s (default 0).
    adaptation : {'paper', 'held'}, optional
        ``'held'``: δ̂ ≡ `delta0`, no δ̂ law (no fault compensation).
    direction : {'known', 'unknown'}, optional
        ``'unknown'``: u = -N(ζ) α_n / b0 with the Nussbaum function
        N(ζ) = ζ² cos ζ and dζ/dt = γ_ζ S_n α_n, in place of δ̂
        (Ge and Wang 2002); the loop copes with a gain of either sign.
    gamma_zeta : float, optional
        γ_ζ > 0 (default 1).
    zeta0 : float, optional
        ζ(0) (default 0).
    output_bound : float, optional
        k_b > 0: step 1 uses the barrier Lyapunov function
        V_1 = (k_b²/2) log(k_b²/(k_b² - S_1²)) (Tee, Ge and Tay 2009),
        so that |e(t)| < k_b whenever |e(0)| < k_b.

    Returns
    -------
    ADSCDesign

    Examples
    --------
    >>> d = adsc_design(c=[2.7, 1.5, 1.0], eps=[1.2, 5.5], mu=4,
    ...                 vartheta=0.09, eta=1e-3, Phi=[85, 1, 40],
    ...                 tau=0.02, pi=5, theta0=0.025, delta0=0.01)
    >>> d.n, d.approximated_steps
    (3, (1, 2, 3))
    """
    if not (isinstance(c, (list, tuple)) or (
            isinstance(c, np.ndarray) and c.ndim == 1)) or len(c) < 1:
        raise ValueError(
            f"c must be a sequence of n >= 1 gains c_i; got {c!r}")
    n = len(c)
    c = sequence("c", c, n, positive_float)
    eps = sequence("eps", eps, n - 1, positive_float)
    tau = sequence("tau", tau, n - 1, positive_float)
    mu = positive_float("mu", mu)
    vartheta = positive_float("vartheta", vartheta)
    pi = positive_float("pi", pi)
    delta0 = finite_float("delta0", delta0)
    b0 = finite_float("b0", b0)
    if b0 == 0:
        raise ValueError("b0 must be nonzero; got 0.0")
    width = positive_float("width", width)
    centers = tuple(FuzzyBasis(centers, width, 1).centers.tolist())
    if approximate is None:
        approximate = (True,) * n
    approximate = sequence("approximate", approximate, n, _flag)

    m = len(centers)
    eta = sequence("eta", eta, n)
    Phi = sequence("Phi", Phi, n)
    theta0 = sequence("theta0", theta0, n)
    eta = tuple(positive_float(f"eta[{i}]", e) if a else None
                for i, (e, a) in enumerate(zip(eta, approximate)))
    Phi = tuple(spd_gain(f"Phi[{i}]", p, m ** (i + 1)) if a else None
                for i, (p, a) in enumerate(zip(Phi, approximate)))
    theta0 = tuple(vector(f"theta0[{i}]", th, m ** (i + 1)) if a else None
                   for i, (th, a) in enumerate(zip(theta0, approximate)))
    options = _options(n, delta0, theta0, approximate, delta_bounds,
                       theta_max, proj_eps, u_limits, t_limits, adaptation,
                       direction, gamma_zeta, zeta0, output_bound)
    return ADSCDesign(c=c, eps=eps, mu=mu, vartheta=vartheta, eta=eta,
                      Phi=Phi, tau=tau, pi=pi, theta0=theta0, delta0=delta0,
                      centers=centers, width=width, approximate=approximate,
                      b0=b0, **options)


#: Values of the design's choice options.
ADAPTATIONS = ('paper', 'held')
DIRECTIONS = ('known', 'unknown')


def _interval(name, value):
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or np.ndim(value) != 1 \
            or len(value) != 2:
        raise TypeError(f"{name} must be a pair (lo, hi) of numbers; got "
                        f"{value!r}")
    lo = finite_float(f"{name}[0]", value[0])
    hi = finite_float(f"{name}[1]", value[1])
    if not lo < hi:
        raise ValueError(f"{name} must satisfy lo < hi; got {value!r}")
    return (lo, hi)


def _choice(name, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}; got "
                         f"{value!r}")
    return value



def ball_radii(theta_max, theta0, approximate):
    """The radii of the θ̂_i balls, one per step (None: no ball), checked:
    positive and beyond |θ̂_i(0)| (the estimate starts inside)."""
    n = len(approximate)
    if theta_max is None:
        return (None,) * n
    radii = []
    for i, r in enumerate(sequence("theta_max", theta_max, n)):
        if r is None or not approximate[i]:
            radii.append(None)
            continue
        r = positive_float(f"theta_max[{i}]", r)
        norm = float(np.linalg.norm(theta0[i]))
        if norm >= r:
            raise ValueError(f"theta_max[{i}] must exceed |theta0[{i}]| = "
                             f"{norm:.6g} (the estimate starts inside the "
                             f"ball); got {r!r}")
        radii.append(r)
    return tuple(radii)

def _options(n, delta0, theta0, approximate, delta_bounds, theta_max,
             proj_eps, u_limits, t_limits, adaptation, direction,
             gamma_zeta, zeta0, output_bound):
    """Check the method family's options of `adsc_design`."""
    adaptation = _choice("adaptation", adaptation, ADAPTATIONS)
    direction = _choice("direction", direction, DIRECTIONS)
    proj_eps = positive_float("proj_eps", proj_eps)
    t_limits = nonnegative_float("t_limits", t_limits)
    gamma_zeta = positive_float("gamma_zeta", gamma_zeta)
    zeta0 = finite_float("zeta0", zeta0)
    delta_bounds = _interval("delta_bounds", delta_bounds)
    u_limits = _interval("u_limits", u_limits)
    if output_bound is not None:
        output_bound = positive_float("output_bound", output_bound)
    if delta_bounds is not None:
        if adaptation == 'held':
            raise ValueError(f"delta_bounds={delta_bounds!r} projects the "
                             f"delta_hat law, which adaptation='held' "
                             f"removes")
        if direction == 'unknown':
            raise ValueError(f"delta_bounds={delta_bounds!r} projects "
                             f"delta_hat, which direction='unknown' "
                             f"replaces by the nussbaum gain")
        if not delta_bounds[0] <= delta0 <= delta_bounds[1]:
            raise ValueError(f"delta_bounds must hold delta0 = {delta0!r} "
                             f"(the initial estimate); got "
                             f"{delta_bounds!r}")
    if direction == 'unknown' and adaptation == 'held':
        raise ValueError("direction='unknown' adapts the nussbaum "
                         "argument zeta; it does not combine with "
                         "adaptation='held'")
    if u_limits is not None and (output_bound is not None
                                 or direction == 'unknown'):
        what = ('output_bound' if output_bound is not None
                else "direction='unknown'")
        raise ValueError(f"u_limits={u_limits!r} does not combine with "
                         f"{what}: the auxiliary system is not part of "
                         f"that design (not covered)")
    radii = ball_radii(theta_max, theta0, approximate)
    return dict(delta_bounds=delta_bounds, theta_max=radii,
                proj_eps=proj_eps, u_limits=u_limits, t_limits=t_limits,
                adaptation=adaptation, direction=direction,
                gamma_zeta=gamma_zeta, zeta0=zeta0,
                output_bound=output_bound)


#: The parameter table: key in ``params``, symbol and where it acts.
PARAMETERS = (
    ('c1 .. cn', 'c_i', 'gains of (15), (29), (40); c_i > 0'),
    ('eps1 .. eps(n-1)', 'ε_i*', 'robust gains of the virtual laws; > 0'),
    ('mu', 'μ_n*', 'robust gain of the actual law (40); > 0'),
    ('vartheta', 'ϑ', 'smoothing constant of every tanh; > 0'),
    ('eta1 .. etan', 'η_i', 'σ-modification gains (16), (30), (42); > 0'),
    ('Phi1 .. Phin', 'Φ_i', 'adaptation gains: > 0 or an SPD m^i matrix'),
    ('theta1_0 .. thetan_0', 'θ̂_i^0', 'σ-modification target, m^i entries'),
    ('tau2 .. taun', 'τ_i', 'DSC filter time constants (17), (31); > 0 s'),
    ('pi', 'π_n', 'leak of the δ̂ law (43); > 0'),
    ('b0', 'b0', 'known nominal input gain, u = -δ̂ α_n / b0; nonzero'),
    ('delta_min, delta_max', 'δ_min, δ_max',
     'projection interval of δ̂ (delta_bounds); δ_min < δ_max'),
    ('delta_eps', 'ε_δ', 'boundary layer of the δ̂ projection; > 0'),
    ('theta1_max .. thetan_max', 'θ_max,i',
     'radius of the ball of θ̂_i (theta_max); > |θ̂_i^0|'),
    ('theta1_eps .. thetan_eps', 'ε_θ,i',
     'boundary layer of the θ̂_i projection; > 0'),
    ('u_min, u_max', 'u_min, u_max',
     'known actuator limits of the saturation-aware law (u_limits)'),
    ('t_limits', 't_lim', 'time the limits start to hold, s; >= 0'),
    ('delta0', 'δ̂_0', "the held δ̂ (adaptation='held'); finite"),
    ('gamma_zeta', 'γ_ζ',
     "Nussbaum adaptation gain, dζ/dt = γ_ζ S_n α_n (direction='unknown'); "
     "> 0"),
    ('k_b', 'k_b', 'output bound of the barrier V_1 (output_bound); > 0'),
    ('t1', 't1', 'fault onset (2), s; >= 0'),
    ('t2', 't2', 'end of a fault-library fault, s; > t1'),
)


def _entry(params, key, check):
    if key not in params:
        raise ValueError(f"params lacks {key!r}, a parameter of the design")
    return check(key, params[key])


def check_law_params(params, *, n):
    """Check the law's entries of a run's `params` as `adsc_design` does.

    The keys of the order-n law: ``c1..cn``, ``eps1..``, ``tau2..``,
    ``mu``, ``vartheta``, ``pi``, ``b0`` (each approximator checks its own
    ``Phi{i}``, ``eta{i}``, ``theta{i}_0``). Raises ValueError or
    TypeError naming the key and its value.
    """
    for i in range(1, n + 1):
        _entry(params, param_name('c', i), positive_float)
    for i in range(1, n):
        _entry(params, param_name('eps', i), positive_float)
    for i in range(2, n + 1):
        _entry(params, param_name('tau', i), positive_float)
    for key in ('mu', 'vartheta', 'pi'):
        _entry(params, key, positive_float)
    b0 = _entry(params, 'b0', finite_float)
    if b0 == 0:
        raise ValueError("b0 must be nonzero; got 0.0")


def default_design(n, b0=1.0, approximate=None, **changes):
    """A reasonable starting design for an order-n plant.

    Case 1's parameters, extended to any order: c = (2.7, 1.5, 1, 1, ...),
    ε_i* = 1.2 for step 1 and 5.5 after, μ* = 4, ϑ = 0.09, η_i = 1e-3,
    Φ_i = 85 (step 1), 1 (step 2), 40 (later steps), τ_i = 0.02 s,
    π = 5, θ̂^0 = 0.025, δ̂(0) = 0.01, and the paper's memberships. They
    satisfy the paper's conditions (51)-(55) for a small φ (see
    `stability_conditions`); tune c_i and τ_i from there (Notes 6-7).

    Parameters
    ----------
    n : int
        Order of the plant (``plant.nstates``).
    b0 : float, optional
        Known nominal input gain of the plant (its ``b``).
    approximate : sequence of n bools, optional
        Steps with an approximator (default all): False where f_i = 0.
    **changes
        Any other argument of `adsc_design`, to override.

    Returns
    -------
    ADSCDesign

    Examples
    --------
    >>> from adsc_control import plants
    >>> robot = plants.flexible_joint_robot()
    >>> d = default_design(robot.nstates, b0=40.0,
    ...                    approximate=[False, True, False, True])
    >>> d.n, d.approximated_steps, d.tau
    (4, (2, 4), (0.02, 0.02, 0.02))
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer; got {n!r}")
    n = int(n)
    args = dict(c=[2.7, 1.5] + [1.0] * (n - 2) if n > 1 else [2.7],
                eps=([1.2] + [5.5] * n)[:n - 1], mu=4.0, vartheta=0.09,
                eta=1e-3, Phi=([85.0, 1.0] + [40.0] * (n - 2))[:n],
                tau=0.02, pi=5.0, theta0=0.025, delta0=0.01, b0=b0,
                approximate=approximate)
    args.update(changes)
    return adsc_design(**args)
