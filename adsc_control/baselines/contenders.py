"""Contenders for `compare`, and the rules that make them fair.

A `Contender` is a controller with the blocks it brings (its filters,
approximators, extra sources) and its initial estimates; the factories
below make one per baseline. Two rules match a baseline to the paper's
law, so that a comparison changes the method and not the tuning:

- **gain matching** (`matched_backstepping_gains`): backstepping gets,
  at each step, the slope at S_i = 0 of the paper's whole stabilizing
  term, c_i S_i + ε_i* tanh(ε_i* S_i/ϑ) (i < n) and c_n S_n + μ*
  tanh(μ* S_n/ϑ): c_i + ε_i*²/ϑ and c_n + μ*²/ϑ. The two laws then have
  the same linearised per-step gains (with δ̂ ρ = 1, i.e. once δ̂ has
  adapted to 1/ρ), where backstepping with the paper's c_i alone lacks
  the tanh terms' share (in Case 1, 16.0, 336.1 and 177.8 of the gains
  18.7, 337.6 and 178.8);
- **bandwidth matching** (`filter_bandwidth`, `matched_omega`): the
  command filter d²x/dt² = -2ζω dx/dt - ω²(x - x⁰) and the DSC filter
  τ dy/dt + y = ψ have the same half-power (-3 dB) bandwidth, 1/τ = ω k(ζ) with
  k(ζ) = (1 - 2ζ² + ((1 - 2ζ²)² + 1)^½)^½ (k(0.9) = 0.746).

`peak_matched_scale` finds the factor s for which backstepping with s
times the matched gains has the paper's peak |u| (a third rule: the same
control effort at its peak).
"""

import dataclasses
import math

import sympy as sp

from .._validate import finite_float, positive_float, sequence
from ..blocks import theta_name, x_name
from ..closed_loop import (adsc_approximators, adsc_closed_loop,
                           initial_estimates, state_vector)
from ..controller import adsc_controller
from ..design import ADSCDesign, default_design
from ._common import require_design
from .backstepping import (BacksteppingLaw, backstepping_controller,
                           backstepping_law, reference_derivatives)
from .command_filtered import command_filtered_controller, command_filters
from .projection import ProjectionOptions, projection_options

__all__ = ['Contender', 'paper_contender', 'backstepping_contender',
           'command_filtered_contender', 'no_compensation_contender',
           'projection_contender', 'saturation_aware_contender',
           'nussbaum_contender', 'barrier_contender', 'rbf_contender',
           'matched_backstepping_gains', 'filter_bandwidth', 'matched_omega',
           'DEFAULT_OMEGA']

#: Command-filter frequency of `command_filtered_contender` (rad/s): the
#: lowest of 50, 100, 200, 300 at which Case 1 had max|e| <= 0.05 on
#: [2, 20] s at solve_ivp's default tolerances (its -3 dB bandwidth is
#: 224 rad/s, 4.5 times the DSC filters' 1/τ = 50 rad/s).
DEFAULT_OMEGA = 300.0


@dataclasses.dataclass(frozen=True, eq=False)
class Contender:
    """A controller for `compare`, with the blocks it needs.

    Attributes
    ----------
    name : str
        Its label in tables and figures.
    design : ADSCDesign
        The design `adsc_closed_loop` is given (order, approximated steps,
        default filters).
    controller : control.NonlinearIOSystem
        The controller block.
    approximators, filters : list or None
        Blocks for `adsc_closed_loop` (None: built from `design`).
    extra : tuple
        More blocks (e.g. `reference_derivatives`).
    initial : dict
        Initial values by state name or family (``theta1``,
        ``delta_hat``); states not named start at 0.
    """

    name: str
    design: ADSCDesign
    controller: object
    approximators: object = None
    filters: object = None
    extra: tuple = ()
    initial: dict = dataclasses.field(default_factory=dict)

    def closed_loop(self, plant, fault, reference, name='adsc'):
        """The contender's closed loop with `plant`, `fault`, `reference`."""
        return adsc_closed_loop(plant, fault, reference, self.design,
                                approximators=self.approximators,
                                filters=self.filters,
                                controller=self.controller,
                                extra=list(self.extra), name=name)

    def initial_state(self, loop, x0):
        """Full initial state of `loop`: plant state `x0`, then `initial`."""
        labels = set(loop.state_labels)
        families = {s.split('[')[0] for s in labels}
        values = {x_name(i): v for i, v in enumerate(x0, start=1)}
        values.update({k: v for k, v in self.initial.items()
                       if k in labels or k in families})
        return state_vector(loop, **values)


def _estimates(design):
    """θ̂_i(0) = θ̂_i^0 and δ̂(0): the paper's initial estimates."""
    init = {theta_name(i): design.theta0[i - 1]
            for i in design.approximated_steps}
    init['delta_hat'] = design.delta0
    return init


def _name(name, default):
    if name is None:
        return default
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty str; got {name!r}")
    return name


# -- the matching rules -------------------------------------------------------

def matched_backstepping_gains(design):
    """Backstepping gains with the paper's linearised per-step gains.

    The paper's step i stabilizes S_i with c_i S_i + ε_i* tanh(ε_i*
    S_i/ϑ) (i < n) and step n with c_n S_n + μ* tanh(μ* S_n/ϑ); their
    slopes at S = 0 are the gains backstepping gets::

        c_i' = c_i + ε_i*² / ϑ      (i < n),     c_n' = c_n + μ*² / ϑ

    Parameters
    ----------
    design : ADSCDesign

    Returns
    -------
    tuple of n floats

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> [round(c, 2) for c in matched_backstepping_gains(
    ...     paper_case(1).design)]
    [18.7, 337.61, 178.78]
    """
    d = require_design(design)
    n = d.n
    gains = [d.c[i] + d.eps[i] ** 2 / d.vartheta for i in range(n - 1)]
    return tuple(gains + [d.c[n - 1] + d.mu ** 2 / d.vartheta])


def _bandwidth_factor(zeta):
    a = 1.0 - 2.0 * zeta * zeta
    return math.sqrt(a + math.sqrt(a * a + 1.0))


def filter_bandwidth(omega, zeta=0.9):
    """-3 dB bandwidth (rad/s) of the command filter ω²/(s² + 2ζωs + ω²).

    Examples
    --------
    >>> round(filter_bandwidth(300.0), 1)
    223.8
    """
    return positive_float("omega", omega) * _bandwidth_factor(
        positive_float("zeta", zeta))


def matched_omega(tau, zeta=0.9):
    """The command filter's ω whose -3 dB bandwidth is the DSC filter's.

    The DSC filter 1/(τ s + 1) has its -3 dB bandwidth at 1/τ.

    Examples
    --------
    >>> round(matched_omega(0.02), 2)
    67.02
    """
    return 1.0 / positive_float("tau", tau) / _bandwidth_factor(
        positive_float("zeta", zeta))


# -- the factories ------------------------------------------------------------

def paper_contender(design, name=None):
    """The paper's law (`adsc_controller`) as a `Contender`."""
    from ..controller import adsc_controller
    design = require_design(design)
    return Contender(_name(name, 'paper (DSC)'), design,
                     adsc_controller(design), initial=_estimates(design))


def backstepping_contender(model, c, yd, tau=0.02, name=None):
    """Backstepping of a known model as a `Contender`.

    Parameters
    ----------
    model : StrictFeedbackModel or BacksteppingLaw
    c : sequence of n floats
        Gains c_i > 0 (e.g. `matched_backstepping_gains`).
    yd : sympy.Expr
        The reference as an expression in `T` (``t``): its derivatives
        up to order n feed the law. It must be the reference block's.
    tau : float, optional
        Time constant of the DSC filters that the diagram keeps as
        observers of α_i (the law does not read them).
    """
    law = model if isinstance(model, BacksteppingLaw) else \
        backstepping_law(model)
    n = law.n
    if not isinstance(yd, sp.Basic):
        raise TypeError(f"yd must be a sympy expression in t; got {yd!r}")
    c = sequence("c", c, n, positive_float)
    design = default_design(n, b0=law.model.b, approximate=[False] * n,
                            c=list(c), tau=positive_float("tau", tau))
    extra = (reference_derivatives(yd, n),) if n >= 2 else ()
    return Contender(_name(name, 'backstepping (known model)'), design,
                     backstepping_controller(law, c), approximators=[],
                     extra=extra)


def command_filtered_contender(design, omega=DEFAULT_OMEGA, zeta=0.9,
                               name=None):
    """Command-filtered backstepping as a `Contender`.

    Farrell, Polycarpou, Sharma and Dong (2009).

    `omega` and `zeta` set the `command_filter` blocks (a number, or one
    per step 2..n); `matched_omega` gives the DSC filters' bandwidth.
    """
    design = require_design(design)
    return Contender(_name(name, 'command-filtered'), design,
                     command_filtered_controller(design),
                     filters=command_filters(design, omega, zeta),
                     initial=_estimates(design))


def no_compensation_contender(design, delta=None, name=None):
    """The paper's law with δ̂ held (default at δ̂(0)), a `Contender`."""
    design = require_design(design)
    ctrl = adsc_controller(design.replace(
        adaptation='held', delta0=design.delta0 if delta is None
        else finite_float('delta', delta)))
    init = _estimates(design)
    init.pop('delta_hat')
    return Contender(_name(name, f"no compensation (δ̂ ≡ "
                           f"{ctrl.params['delta0']:g})"), design, ctrl,
                     initial=init)


def projection_contender(design, options=None, name=None, **kwargs):
    """The paper's law with projected estimates, a `Contender`.

    `options` from `projection_options`, or its keywords (``delta_min``,
    ``delta_max``, ``theta_max``, ``eps``) here.
    """
    design = require_design(design)
    if options is None:
        options = projection_options(design, **kwargs)
    elif kwargs:
        raise TypeError(f"give options or its keywords, not both; got "
                        f"{sorted(kwargs)}")
    if not isinstance(options, ProjectionOptions):
        raise TypeError(f"options must be ProjectionOptions; got "
                        f"{options!r}")
    projected = design.replace(
        delta_bounds=((options.delta_min, options.delta_max)
                      if options.projects_delta else None),
        theta_max=options.theta_max, proj_eps=options.eps)
    return Contender(_name(name, 'projection'), design,
                     adsc_controller(projected),
                     approximators=adsc_approximators(projected),
                     initial=_estimates(design))


def saturation_aware_contender(design, lower, upper, t_limits=0.0,
                               name=None):
    """The saturation-aware variant, a `Contender`."""
    design = require_design(design)
    return Contender(_name(name, 'saturation-aware'), design,
                     adsc_controller(design.replace(
                         u_limits=(lower, upper), t_limits=t_limits)),
                     initial=_estimates(design))


def nussbaum_contender(design, gamma_zeta=None, zeta0=None, name=None):
    """The paper's law for an input gain of unknown sign, a `Contender`.

    The design with ``direction='unknown'`` (`adsc_design`): u = -N(ζ)
    α_n / b0 with the Nussbaum gain N(ζ) = ζ² cos ζ and dζ/dt = γ_ζ S_n
    α_n in place of δ̂ (Ge and Wang 2002).

    Parameters
    ----------
    design : ADSCDesign
    gamma_zeta, zeta0 : float, optional
        γ_ζ > 0 and ζ(0) (default: the design's, 1 and 0 unless set).
    name : str, optional
        Its label (default ``'Nussbaum (unknown direction)'``).

    Returns
    -------
    Contender
        Its initial estimates: θ̂_i^0 and ζ(0).
    """
    design = require_design(design)
    changes = dict(direction='unknown')
    if gamma_zeta is not None:
        changes['gamma_zeta'] = positive_float("gamma_zeta", gamma_zeta)
    if zeta0 is not None:
        changes['zeta0'] = finite_float("zeta0", zeta0)
    unknown = design.replace(**changes)
    init = _estimates(design)
    init.pop('delta_hat')
    init.update(initial_estimates(unknown))
    return Contender(_name(name, 'Nussbaum (unknown direction)'), design,
                     adsc_controller(unknown), initial=init)


def barrier_contender(design, output_bound, name=None):
    """The paper's law with a barrier Lyapunov function at step 1.

    The design with ``output_bound=k_b`` (`adsc_design`): |e(t)| < k_b
    whenever |e(0)| < k_b (Tee, Ge and Tay 2009). The start must lie
    inside the bound (`adsc_control.paper_case` refuses one that does
    not; `compare` does not check it).

    Parameters
    ----------
    design : ADSCDesign
    output_bound : float
        k_b > 0.
    name : str, optional
        Its label (default ``'barrier, k_b = <k_b>'``).

    Returns
    -------
    Contender
    """
    design = require_design(design)
    k_b = positive_float("output_bound", output_bound)
    return Contender(_name(name, f'barrier, k_b = {k_b:g}'), design,
                     adsc_controller(design.replace(output_bound=k_b)),
                     initial=_estimates(design))


def rbf_contender(design, name=None, **kwargs):
    """The paper's law with RBF networks for the fuzzy systems.

    `adsc_control.rbf.rbf_approximators` of the design (by default on
    the fuzzy rule grid's centres and width: as many weights, the same
    Φ_i, η_i, θ̂_i^0) in place of `fuzzy_approximator`.

    Parameters
    ----------
    design : ADSCDesign
    name : str, optional
        Its label (default ``'RBF networks'``).
    **kwargs
        ``centers``, ``width``, ``normalize`` of `rbf_approximators`.

    Returns
    -------
    Contender
    """
    from ..rbf import rbf_approximators
    design = require_design(design)
    return Contender(_name(name, 'RBF networks'), design,
                     adsc_controller(design),
                     approximators=rbf_approximators(design, **kwargs),
                     initial=_estimates(design))


def has_kernels(loop):
    """Whether every leaf block of `loop` has a compiled kernel.

    A `Block` with a `Kernel`, or a linear block (which the numba engine
    runs on its generic kernel).
    """
    import control
    from ..blocks import Block
    from ..engines.diagram import flatten
    for leaf in flatten(loop).leaves:
        if isinstance(leaf, Block):
            if leaf.kernel is None:
                return False
        elif not isinstance(leaf, (control.StateSpace,
                                   control.TransferFunction)):
            return False
    return True


__all__ += ['has_kernels']
