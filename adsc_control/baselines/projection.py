"""Opt-in projection of δ̂ onto an interval, θ̂_i onto a ball.

Beyond the paper: its estimates are kept bounded only by the leaks
(σ-modification, π δ̂), and δ̂, which estimates δ = 1/ρ > 0, goes
negative in Cases 1 and 3 and winds up under a rate limit. Here each
adaptive law goes through a projection operator:

    dδ̂/dt   = Proj_[δ_min, δ_max](δ̂, S_n α_n - π_n δ̂)
    dθ̂_i/dt = Proj_ball(θ̂_i, Φ_i (ξ_i S_i - η_i (θ̂_i - θ̂_i^0)))

The operator is the smooth projection of J.-B. Pomet and L. Praly,
"Adaptive nonlinear regulation: estimation from the Lyapunov equation",
IEEE Trans. Automatic Control 37(6):729-740, 1992, in the form given by
E. Lavretsky and T. E. Gibson, "Projection operator in adaptive
systems", arXiv:1112.4232, 2011. With the convex function

    f(θ) = ((1 + ε) |θ - m|² - r²) / (ε r²)

(m the centre, r the radius: for δ̂ the midpoint and half-width of the
interval, for θ̂_i the origin and ``theta{i}_max``) and Γ the gain::

    Proj(θ, Γy) = Γy - Γ ∇f ∇fᵀ Γ y f / (∇fᵀ Γ ∇f)   if f > 0, yᵀΓ∇f > 0
                = Γy                                   otherwise

It is Lipschitz, leaves the law unchanged inside the inner set
{f <= 0} (radius r/sqrt(1 + ε)), scales the outward part to 0 on the
boundary {f = 1}, so that the estimate never leaves the set, and
satisfies (θ - θ*)ᵀ Γ⁻¹ (Proj(θ, Γy) - Γy) <= 0 for every θ* of the
inner set: each term of the paper's Lyapunov derivative can only
decrease, so its argument (Theorem 1) holds unchanged provided the true
δ = 1/ρ and the optimal θ_i* lie in the inner sets.

Measured on Case 1 (δ̂ in [0.01, 25], |θ̂_i| <= 20; converged: rtol
1e-6, atol 1e-9, `adsc_control.baselines.compare`): under the paper's
fault the error is unchanged (max|e| 0.037 on [5, 20] s) and δ̂ stays
positive (the paper's dips to -0.026; to -0.19 at solve_ivp's default
tolerances); under every fault of `adsc_control.faults` δ̂ stays in its
bounds. Under `faults.rate_limit` it does *not* keep the loop bounded:
the estimates stay bounded, yet the error grows and the run stops at
6.7 s (the paper's law diverges at 7.5 s): the windup is a symptom of a
loop that the 5 ms lag of the rate limiter destabilizes (with rate 1e6
and the same lag the paper's law diverges too, at 8.0 s; with rate 1e6
and a 2 ms lag it tracks).

Both are options of the design now (``adsc_design(...,
delta_bounds=(lo, hi), theta_max=r)``, see ``docs/method_family.md``),
which `adsc_controller` and `adsc_closed_loop` read;
`projection_controller` and `projection_approximators` are deprecated
aliases for one release. Both blocks live outside the baselines and need
no sympy: the controller in `adsc_control.controller`, the projected
approximator in `adsc_control.fuzzy` (``fuzzy_approximator(...,
theta_max=r)``; `projected_approximator` and `project_ball` here are the
same objects by their former names). Both have numba kernels.
"""

import dataclasses

from .._validate import finite_float, positive_float
from ..fuzzy import FuzzyBasis, fuzzy_approximator, project_ball  # noqa: F401
from ..closed_loop import adsc_approximators
from ..design import ball_radii
from ..controller import adsc_controller, project_interval
from ._common import require_design
from ._variants import deprecated

__all__ = ['ProjectionOptions', 'projection_options', 'project_interval',
           'project_ball', 'projected_approximator', 'projection_controller',
           'projection_approximators']


def projected_approximator(basis, Phi, eta, theta0, theta_max, eps=0.1, *,
                           step=None, eps_key='proj_eps', **kwargs):
    """``fuzzy_approximator(..., theta_max=, eps=, eps_key=)``, by its
    former name.

    The law of `fuzzy_approximator` through `project_ball`; the same
    signals and parameters (``Phi{i}``, ``eta{i}``, ``theta{i}_0``) plus
    ``theta{i}_max`` (the radius) and `eps_key` (ε). Both now live in
    `adsc_control.fuzzy`, which needs no sympy.

    Parameters
    ----------
    basis : FuzzyBasis
    Phi, eta, theta0
        As `fuzzy_approximator`.
    theta_max : float
        Radius of the ball about the origin, > |θ̂_i^0|.
    eps : float, optional
        Width ε > 0 of the boundary layer (default 0.1).
    step : int, optional
        Step index i (default `basis.n_inputs`).
    eps_key : str, optional
        The key of ε in ``params`` (default ``'proj_eps'``).
    **kwargs
        As `fuzzy_approximator`.

    Returns
    -------
    Block
        With a numba kernel.

    Examples
    --------
    >>> basis = FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=1)
    >>> a = projected_approximator(basis, 85, 1e-3, 0.025, theta_max=5.0)
    >>> a.input_labels, sorted(a.params)
    (['x1', 'S1'], ['Phi1', 'eta1', 'proj_eps', 'theta1_0', 'theta1_max'])
    """
    if theta_max is None:
        raise TypeError("theta_max must be a radius > |theta0| (a float); "
                        "got None (for the unprojected law call "
                        "fuzzy_approximator)")
    return fuzzy_approximator(basis, Phi, eta, theta0, step=step,
                              theta_max=theta_max, eps=eps, eps_key=eps_key,
                              **kwargs)


# -- the options and the blocks they make -------------------------------------

@dataclasses.dataclass(frozen=True)
class ProjectionOptions:
    """Which estimates to project, and onto what.

    Build it with `projection_options`, which checks it against a design.

    Attributes
    ----------
    delta_min, delta_max : float or None
        Interval of δ̂ (None: δ̂ not projected).
    theta_max : tuple of n (float or None)
        Radius of the ball of θ̂_i (None: θ̂_i not projected).
    eps : float
        Boundary-layer width ε of the operator.
    """

    delta_min: object
    delta_max: object
    theta_max: tuple
    eps: float

    @property
    def projects_delta(self):
        """Whether δ̂ is projected."""
        return self.delta_min is not None

    @property
    def params(self):
        """The options under their keys in ``params``."""
        p = {'proj_eps': self.eps}
        if self.projects_delta:
            p.update(delta_min=self.delta_min, delta_max=self.delta_max)
        for i, r in enumerate(self.theta_max, start=1):
            if r is not None:
                p[f'theta{i}_max'] = r
        return p


def projection_options(design, delta_min=None, delta_max=None,
                       theta_max=None, eps=0.1):
    """Check projection options against a design.

    Parameters
    ----------
    design : ADSCDesign
    delta_min, delta_max : float, optional
        Bounds of δ̂, both or neither; δ̂(0) = `design.delta0` must lie in
        [delta_min, delta_max], and so should δ = 1/ρ for the proof (in
        the inner interval).
    theta_max : float or sequence of n (float or None), optional
        Radius of the ball of θ̂_i per step (a number: every approximated
        step); each must exceed |θ̂_i^0|.
    eps : float, optional
        Boundary-layer width ε > 0 (default 0.1).

    Returns
    -------
    ProjectionOptions

    Examples
    --------
    >>> from adsc_control import default_design
    >>> o = projection_options(default_design(3), 0.01, 25.0, theta_max=20)
    >>> o.theta_max, o.projects_delta
    ((20.0, 20.0, 20.0), True)
    """
    design = require_design(design)
    if (delta_min is None) != (delta_max is None):
        raise ValueError(f"delta_min and delta_max go together; got "
                         f"delta_min={delta_min!r}, delta_max={delta_max!r}")
    eps = positive_float("eps", eps)
    if delta_min is not None:
        delta_min = finite_float("delta_min", delta_min)
        delta_max = finite_float("delta_max", delta_max)
        if not delta_min < delta_max:
            raise ValueError(f"delta_min must be below delta_max; got "
                             f"delta_min={delta_min!r}, "
                             f"delta_max={delta_max!r}")
        if not delta_min <= design.delta0 <= delta_max:
            raise ValueError(f"delta_min and delta_max must hold the "
                             f"design's delta0 = {design.delta0!r} (the "
                             f"initial estimate); got [{delta_min!r}, "
                             f"{delta_max!r}]")
    radii = ball_radii(theta_max, design.theta0, design.approximate)
    return ProjectionOptions(delta_min=delta_min, delta_max=delta_max,
                             theta_max=radii, eps=eps)


def _require_options(options):
    if not isinstance(options, ProjectionOptions):
        raise TypeError(f"options must be ProjectionOptions (see "
                        f"projection_options); got {options!r}")
    return options


def projection_controller(design, options, **kwargs):
    """Deprecated: ``adsc_controller(design.replace(delta_bounds=...))``.

    The paper's law with δ̂ projected onto [δ_min, δ_max]: the controller
    of the design with ``delta_bounds=(delta_min, delta_max)`` and
    ``proj_eps=options.eps`` (its parameters are ``delta_min``,
    ``delta_max`` and ``delta_eps``). Without δ bounds in `options` this
    is the paper's law (43).

    Returns
    -------
    Block
        With a numba kernel.
    """
    deprecated("projection_controller(design, options)",
               "adsc_controller(design.replace(delta_bounds=(lo, hi)))")
    design = require_design(design)
    options = _require_options(options)
    if options.projects_delta:
        design = design.replace(
            delta_bounds=(options.delta_min, options.delta_max),
            proj_eps=options.eps)
    return adsc_controller(design, **kwargs)


def projection_approximators(design, options):
    """Deprecated: ``adsc_approximators(design.replace(theta_max=...))``.

    The approximators of a design, θ̂_i projected where `options` gives
    a radius (`projected_approximator`, parameters ``theta{i}_max`` and
    ``theta{i}_eps``), the paper's `fuzzy_approximator` elsewhere.
    """
    deprecated("projection_approximators(design, options)",
               "adsc_approximators(design.replace(theta_max=...)), which "
               "adsc_closed_loop builds from the design")
    design = require_design(design)
    options = _require_options(options)
    return adsc_approximators(design.replace(theta_max=options.theta_max,
                                             proj_eps=options.eps))
