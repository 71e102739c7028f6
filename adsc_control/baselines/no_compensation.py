"""The paper's law without fault compensation: δ̂ held constant.

The control is u = -δ̂ α_n / b0 with δ̂ fixed at the parameter
``delta0`` instead of adapted by (43); everything else (surfaces, DSC
filters, fuzzy approximators) is the paper's. Run beside the paper's law
under each fault of `adsc_control.faults`, it shows what the adaptation
(43) buys.

By default δ̂ is held at the design's initial value δ̂(0), as the
comparison asks. In Case 1 that is 0.01: a hundredth of the healthy
actuator's δ = 1/ρ = 1, so the held law is weak even before the fault;
``delta=1.0`` holds the healthy value instead, the fairer "no
compensation" baseline. It is the design option ``adsc_design(...,
adaptation='held')`` now (δ̂ ≡ ``delta0``; see
``docs/method_family.md``); `no_compensation_controller` is a
deprecated alias for one release. It runs on engine='numba' too (the
kernel of `adsc_control.controller`).

Measured on Case 1 (max|e| on [10, 20] s, the paper's law against δ̂
held at 1, converged: rtol 1e-6, atol 1e-9): the paper's fault 0.037
against 3.54 (on [5, 20] s); a constant loss_of_effectiveness(0.5),
bias, saturation(±50), dead zone, backlash and quantization leave both
at 0.037-0.038 (the robust tanh terms cope without (43)); lock-in-place
(4.05), float, rate limit and reversal defeat both. With δ̂ held at
δ̂(0) = 0.01 the loop is lost in 1.3 s,
without a fault.
"""

from .._validate import finite_float
from ..controller import adsc_controller
from ._common import require_design
from ._variants import deprecated

__all__ = ['no_compensation_controller']


def no_compensation_controller(design, delta=None, **kwargs):
    """Deprecated: ``adsc_controller(design.replace(adaptation='held'))``.

    The paper's law with δ̂ held at a constant (no δ̂ law (43)): the
    controller of the design with ``adaptation='held'`` and
    ``delta0=delta``.

    ==========  ==============================================  =========
    signal      names                                           meaning
    ==========  ==============================================  =========
    inputs      as `adsc_controller`
    outputs     ``S1..Sn``, ``psi2d..psind``, ``alpha``, ``u``,  the
                ``delta_hat`` (the held value)                   paper's
    states      (none)
    ==========  ==============================================  =========

    Parameters
    ----------
    design : ADSCDesign
        The paper's parameters (π is not used).
    delta : float, optional
        The held δ̂, the parameter ``delta0`` (default the design's
        δ̂(0), `design.delta0`).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        With a numba kernel.

    Examples
    --------
    >>> from adsc_control import default_design
    >>> ctrl = no_compensation_controller(default_design(2), delta=1.0)
    >>> ctrl.nstates, ctrl.params['delta0']
    (0, 1.0)
    """
    deprecated("no_compensation_controller(design, delta)",
               "adsc_controller(design.replace(adaptation='held', "
               "delta0=delta))")
    design = require_design(design)
    delta = design.delta0 if delta is None else finite_float("delta", delta)
    return adsc_controller(design.replace(adaptation='held', delta0=delta),
                           **kwargs)
