"""Opt-in saturation-aware variant of the paper's law.

Beyond the paper. Under actuator limits the paper's law winds up: the
clipped part Δu = sat(u) - u of the command acts on S_n as a disturbance
that the δ̂ law (43) and the approximators take for a model error, δ̂
grows without bound and tracking is lost. The variant clips its own
command to the known limits [u_min, u_max] and feeds Δu to a stable
auxiliary system λ that has the linear part of the surface dynamics::

    dλ_1/dt = -c_1 λ_1 + λ_2
    dλ_i/dt = -c_i λ_i - λ_(i-1) + λ_(i+1)              i = 2..n-1
    dλ_n/dt = -c_n λ_n - λ_(n-1) + b0 Δu,   Δu = sat(u_c) - u_c

The compensated surfaces Z_i = S_i - λ_i replace S_i in the robust
terms tanh(ε_i Z_i/ϑ), tanh(μ Z_n/ϑ), in the approximators' adaptation
(the block's outputs ``S1..Sn`` are Z_i) and in the δ̂ law
dδ̂/dt = Z_n α_n - π δ̂. Then Z obeys the paper's error dynamics without
Δu (for ρ = 1; a fault ρ ≠ 1 leaves b0 (ρ - 1) Δu), so the proof of
Theorem 1 holds for Z, the adaptation does not wind up, and the tracking
error S_1 = Z_1 + λ_1 returns as λ decays once the limits release.

This is the compensating-signal construction of command-filtered
backstepping (J. A. Farrell, M. Polycarpou, M. Sharma and W. Dong,
"Command filtered backstepping", IEEE Trans. Automatic Control
54(6):1391-1395, 2009, the ξ system, here driven by the magnitude limit
of the actual control), proposed against adaptation windup under input
saturation by M. Polycarpou, J. Farrell and M. Sharma, "On-line
approximation control of uncertain nonlinear systems: issues with
control input saturation", Proc. American Control Conference 2003,
pp. 543-548. Limits the plant needs beyond [u_min, u_max] to follow y_d
cannot be met by any law. It is the design option ``adsc_design(...,
u_limits=(lower, upper), t_limits=...)`` now (see
``docs/method_family.md``); `saturation_aware_controller` is a
deprecated alias for one release. It runs on engine='numba' too (the
kernel of `adsc_control.controller`).

Measured on Case 1 (`faults.saturation` from t1 = 5 s, the variant told
the limits from then on, ``t_limits=5``; max|e| on [5, 20] s; converged:
rtol 1e-6, atol 1e-9):

=========  =====================================  ==============
limits     paper's law                            this variant
=========  =====================================  ==============
±10        0.037                                  0.037 (the same)
±8         3.94, δ̂ winds up to 3.4e7              0.33, δ̂ <= 2.0
±7         diverges at 13.3 s                     stops at 13.2 s
±6         diverges at 7.5 s                      stops at 12.6 s
±50, t=0   diverges at 2.3 s                      stops at 1.2 s
=========  =====================================  ==============

It helps in a narrow band only. With limits from t = 0 it fails in the
first second: the paper's law peaks at |u| ≈ 14 750 (at 0.4 ms) while
its filters start from 0, the auxiliary system integrates that clipped
peak into λ, which decays at the slow rates c_i, and meanwhile the tracking
error S_1 = Z_1 + λ_1 grows until the plant's quadratic terms escape.
"""

from .._validate import nonnegative_float
from ..controller import adsc_controller
from ._common import check_interval, require_design
from ._variants import deprecated

__all__ = ['saturation_aware_controller']


def saturation_aware_controller(design, lower, upper, t_limits=0.0,
                                **kwargs):
    """Deprecated: ``adsc_controller(design.replace(u_limits=...))``.

    The paper's law with anti-windup for known actuator limits: the
    controller of the design with ``u_limits=(lower, upper)`` and
    `t_limits`.

    ==========  ==============================================  =========
    signal      names                                           meaning
    ==========  ==============================================  =========
    inputs      as `adsc_controller`
    outputs     ``S1..Sn`` (Z_i = S_i - λ_i), ``psi2d..psind``,  see the
                ``alpha``, ``u`` (= sat(-δ̂ α_n / b0)),          module
                ``delta_hat``
    states      ``lambda1..lambdan``, ``delta_hat``             λ, δ̂
    ==========  ==============================================  =========

    The closed loop's ``e`` (the controller's S1) is then Z_1; the
    tracking error is y - yd.

    Parameters
    ----------
    design : ADSCDesign
        The paper's parameters.
    lower, upper : float
        The limits the controller assumes, u_min < u_max (the parameters
        ``u_min``, ``u_max``; the `saturation` fault block has its own
        ``lower``, ``upper``, the actuator's real limits).
    t_limits : float, optional
        Time from which the limits hold, >= 0 s (the parameter
        ``t_limits``, a breakpoint; default 0: always). Give the onset
        of a `saturation` fault when the limits are a fault known to the
        controller from then on (see the notes).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        With a numba kernel.

    Examples
    --------
    >>> from adsc_control import default_design
    >>> ctrl = saturation_aware_controller(default_design(2), -50, 50)
    >>> ctrl.state_labels
    ['lambda1', 'lambda2', 'delta_hat']
    """
    deprecated("saturation_aware_controller(design, lower, upper, "
               "t_limits)", "adsc_controller(design.replace(u_limits="
               "(lower, upper), t_limits=t_limits))")
    design = require_design(design)
    lower, upper = check_interval("lower", lower, "upper", upper)
    t_limits = nonnegative_float("t_limits", t_limits)
    return adsc_controller(design.replace(u_limits=(lower, upper),
                                          t_limits=t_limits), **kwargs)
