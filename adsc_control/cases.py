"""Presets for the simulation cases of the paper's Section 5."""

import dataclasses
import importlib.util
import math

import numpy as np

from ._validate import positive_float, sequence, finite_float
from .blocks import x_name
from .closed_loop import adsc_closed_loop, initial_estimates, state_vector
from .design import ADSCDesign, adsc_design
from .faults import actuator_fault
from .plants import (SHIP_GAIN, case1_plant, manipulator_plant,
                     ship_plant)
from .reference import reference_signal
from .simulation import simulate

__all__ = ['PaperCase', 'paper_case', 'OVERRIDES', 'TOLERANCES']

#: Names `paper_case` accepts as overrides (the paper's symbols).
#: The method family's options (see `adsc_design`) are among them.
OVERRIDES = ('c', 'eps', 'mu', 'vartheta', 'eta', 'Phi', 'tau', 'pi',
             'theta0', 'delta0', 'b0', 'x0', 'fault', 't1', 'rho', 'f0',
             't_final', 'delta_bounds', 'theta_max', 'proj_eps', 'u_limits',
             't_limits', 'adaptation', 'direction', 'gamma_zeta', 'zeta0',
             'output_bound')


_DESIGN_NAMES = ('c', 'eps', 'mu', 'vartheta', 'eta', 'Phi', 'tau', 'pi',
                 'theta0', 'delta0', 'b0', 'delta_bounds', 'theta_max',
                 'proj_eps', 'u_limits', 't_limits', 'adaptation',
                 'direction', 'gamma_zeta', 'zeta0', 'output_bound')


@dataclasses.dataclass(eq=False)
class PaperCase:
    """One simulation case: its blocks, closed loop and initial state.

    Attributes
    ----------
    number : int
        Case number in Section 5.
    title : str
        What the plant is.
    plant, fault, reference : control.NonlinearIOSystem
        The blocks the closed loop was built from (swap one and rebuild
        with `adsc_closed_loop`).
    design : ADSCDesign
        The design parameters.
    closed_loop : control.InterconnectedSystem
        The whole diagram, from `adsc_closed_loop`.
    initial_state : ndarray
        Full initial state of `closed_loop`.
    t_final : float
        Horizon in seconds.
    """

    number: int
    title: str
    plant: object
    fault: object
    reference: object
    design: ADSCDesign
    closed_loop: object
    initial_state: np.ndarray
    t_final: float

    def timepts(self, step=0.01):
        """Output times 0..t_final every `step` seconds."""
        step = positive_float("step", step)
        count = int(round(self.t_final / step))
        if count < 1:
            raise ValueError(f"step must be at most t_final = "
                             f"{self.t_final:g} s; got {step!r}")
        if count > _MAX_POINTS:
            raise ValueError(f"step = {step!r} s gives {count + 1} time "
                             f"points over {self.t_final:g} s, more than "
                             f"{_MAX_POINTS + 1} can be kept; take a larger "
                             f"step")
        return np.linspace(0.0, self.t_final, count + 1)

    def simulate(self, timepts=None, *, tolerance='converged', engine=None,
                 **kwargs):
        """Simulate the case; see `adsc_control.simulate`.

        Parameters
        ----------
        timepts : array_like, optional
            Output times (default every 0.01 s up to `t_final`).
        tolerance : {'converged', 'scipy'}, optional
            ``'converged'`` (the default): rtol 1e-8, atol 1e-11
            (`TOLERANCES`), at which every figure of merit of the three
            cases, taken with the solver's accepted steps, is within 1 %
            (or 1e-4) of its value at rtol 1e-10 whatever the output
            times (see `adsc_control.convergence`; at rtol 1e-6 the
            narrow dip of Case 2's δ̂ at t = 4 ms is missed by 6 %). ``'scipy'``: solve_ivp's own
            defaults (rtol 1e-3, atol 1e-6), the look of a default run,
            whose figures are *not* converged (Case 1's δ̂ dips to -0.19
            there, to -0.026 converged). ``rtol``/``atol`` given in
            ``solve_ivp_kwargs`` take precedence.
        engine : {'numba', 'python'}, optional
            Which engine integrates the run. Default: the compiled engine
            (``'numba'``), which makes the converged tolerance cheap (Case 1
            in about 0.1 s once compiled; its first run compiles for 10-20
            s, cached on disk), or ``'python'`` when numba is missing,
            ``fast=False`` asks for python-control's own loop,
            ``solve_ivp_method`` is not RK45 or ``solve_ivp_kwargs`` has
            ``events``.
        **kwargs
            Passed to `adsc_control.simulate`: ``params`` (a run with
            other parameter values, e.g. ``{'tau3': 0.05, 't1': 8.0}``),
            ``engine``, ``solve_ivp_kwargs``, ``ignore_errors``, ...
            ``record_steps`` defaults to True here, so that
            `adsc_control.metrics.case_metrics` does not depend on the
            output times.

        Returns
        -------
        SimulationResponse
        """
        if tolerance not in TOLERANCES:
            raise ValueError(f"tolerance must be one of {list(TOLERANCES)}; "
                             f"got {tolerance!r}")
        if timepts is None:
            timepts = self.timepts()
        ivp = dict(TOLERANCES[tolerance])
        ivp.update(kwargs.pop('solve_ivp_kwargs', None) or {})
        kwargs.setdefault('record_steps', True)
        if engine is None:
            compiled = (_HAVE_NUMBA and kwargs.get('fast', True)
                        and kwargs.get('solve_ivp_method', 'RK45') == 'RK45'
                        and ivp.get('events') is None)
            engine = 'numba' if compiled else 'python'
        return simulate(self.closed_loop, timepts, self.initial_state,
                        solve_ivp_kwargs=ivp, engine=engine, **kwargs)


#: Whether numba is installed (looked up, not imported: importing it is
#: slow, and only a numba run needs it).
def _have_numba():
    try:
        return importlib.util.find_spec('numba') is not None
    except (ImportError, ValueError):        # blocked: sys.modules entry None
        return False


_HAVE_NUMBA = _have_numba()


#: Solver tolerances of `PaperCase.simulate` by name: ``'converged'``
#: (figures of merit within 1 % of rtol 1e-10) and ``'scipy'``
#: (solve_ivp's defaults, not converged).
TOLERANCES = {'converged': {'rtol': 1e-8, 'atol': 1e-11}, 'scipy': {}}


#: Most time points a case produces (`simulate` also refuses a run whose
#: arrays would not fit: see `adsc_control.simulation.MAX_RESULT_BYTES`).
_MAX_POINTS = 10_000_000


# -- Case 1: the third-order system (61) -------------------------------------

def _paper_rho(t):
    return 0.5 + 0.45 * math.sin(t)


def _paper_f0(t):
    return 0.01 * math.sin(t)


_CASE1 = dict(
    title="third-order strict-feedback system (61)",
    design=dict(c=(2.7, 1.5, 1.0), eps=(1.2, 5.5), mu=4.0, vartheta=0.09,
                eta=1e-3, Phi=(85.0, 1.0, 40.0), tau=0.02, pi=5.0,
                theta0=0.025, delta0=0.01),
    x0=(1.0, 0.5, 0.0), fault=True, t1=5.0, rho=_paper_rho, f0=_paper_f0,
    t_final=20.0)


def _case1_blocks():
    plant = case1_plant()
    reference = reference_signal(math.sin, math.cos)
    return plant, reference


# -- Case 2: one-link manipulator with a brush DC motor (64) -----------------

def _case2_yd(t):
    return math.sin(t) * (1.0 - math.exp(-0.1 * t * t))


def _case2_dyd(t):
    g = math.exp(-0.1 * t * t)
    return math.cos(t) * (1.0 - g) + math.sin(t) * 0.2 * t * g


_CASE2 = dict(
    title="one-link manipulator with a brush DC motor (64)",
    design=dict(_CASE1['design'], vartheta=0.15, eta=(None, 0.05, 0.05),
                Phi=(None, 1.0, 40.0), tau=(0.01, 0.15),
                theta0=(None, 0.025, 0.025),
                approximate=(False, True, True)),
    x0=(0.5, 0.5, 0.5), fault=True, t1=5.0, rho=_paper_rho, f0=_paper_f0,
    t_final=20.0)


def _case2_blocks():
    plant = manipulator_plant()
    reference = reference_signal(_case2_yd, _case2_dyd)
    return plant, reference


# -- Case 3: ship autopilot (65) ---------------------------------------------

def _case3_yd(t):
    return 10.0 * math.sin(t)


def _case3_dyd(t):
    return 10.0 * math.cos(t)


_CASE3 = dict(
    title="ship autopilot (65)",
    design=dict(c=(2.7, 1.5), eps=(1.2,), mu=4.0, vartheta=0.09,
                eta=(None, 1e-3), Phi=(None, 40.0), tau=(0.02,), pi=5.0,
                theta0=(None, 0.025), delta0=0.01,
                approximate=(False, True), b0=SHIP_GAIN),
    x0=(35.0, 0.0), fault=False, t1=5.0, rho=_paper_rho, f0=_paper_f0,
    t_final=30.0)


def _case3_blocks():
    plant = ship_plant()
    reference = reference_signal(_case3_yd, _case3_dyd)
    return plant, reference


_CASES = {1: (_CASE1, _case1_blocks), 2: (_CASE2, _case2_blocks),
          3: (_CASE3, _case3_blocks)}


def paper_case(number, **overrides):
    """Build a simulation case of Section 5 with the paper's parameters.

    Parameters
    ----------
    number : int
        The case: 1 (third-order system (61)), 2 (one-link manipulator with
        a brush DC motor (64)), 3 (ship autopilot (65)).
    **overrides
        Any of ``c, eps, mu, vartheta, eta, Phi, tau, pi, theta0, delta0,
        b0`` (design, see `adsc_design`), the method family's options
        ``delta_bounds, theta_max, proj_eps, u_limits, t_limits,
        adaptation, direction, gamma_zeta, zeta0, output_bound`` (see
        `adsc_design` and ``docs/method_family.md``), ``x0`` (plant
        initial state),
        ``fault`` (bool), ``t1``, ``rho``, ``f0`` (fault, see
        `actuator_fault`) and ``t_final``.

    Notes
    -----
    Cases 1 and 2 are the paper's, parameters and fault model included
    (ρ = 0.5 + 0.45 sin t, f0 = 0.01 sin t from t1 = 5 s).

    Case 3 leaves its settings to the paper's reference [44]. Its input
    gain b = K ω_n² ≈ 1.48e-6 breaks the literal law u = -δ̂ α_2: δ̂ would
    have to reach about 1/b ≈ 7e5 while the leak π δ̂ drains it, and the
    heading never tracks (``paper_case(3, b0=1.0)`` shows this: max|e| is
    about 10 deg). The preset therefore gives the controller the known
    nominal gain b0 = K ω_n², so that the rudder command is
    u_s = -δ̂ α_2 / b0 and δ̂ estimates 1/ρ as in Cases 1 and 2; ρ and f0
    stay unknown to it. The design is Case 1's with step 1 unapproximated
    (f_1 = 0). The paper shows no δ figure for Case 3 and describes no
    fault there, so the default is fault-free; ``paper_case(3,
    fault=True)`` applies the paper's fault model to the rudder.

    Returns
    -------
    PaperCase

    Examples
    --------
    >>> case = paper_case(1, tau=0.03)      # a Note 6 experiment
    >>> case.design.tau, case.t_final
    ((0.03, 0.03), 20.0)
    """
    if isinstance(number, bool) or not isinstance(number, int) \
            or number not in _CASES:
        raise ValueError(f"number must be one of {sorted(_CASES)}; "
                         f"got {number!r}")
    unknown = sorted(set(overrides) - set(OVERRIDES))
    if unknown:
        raise ValueError(f"unknown override(s) {unknown}; valid names are "
                         f"{list(OVERRIDES)}")
    preset, blocks = _CASES[number]
    design_args = dict(preset['design'])
    design_args.update({k: v for k, v in overrides.items()
                        if k in _DESIGN_NAMES})
    plant, reference = blocks()
    n = plant.nstates
    if 'c' in overrides and np.ndim(overrides['c']) == 1 \
            and len(overrides['c']) != n:
        raise ValueError(f"c must have {n} entries for the order-{n} plant "
                         f"of case {number}; got {len(overrides['c'])}: "
                         f"{overrides['c']!r}")
    design = adsc_design(**design_args)
    x0 = sequence("x0", overrides.get('x0', preset['x0']), n, finite_float)
    t_final = positive_float("t_final", overrides.get('t_final',
                                                      preset['t_final']))
    if round(t_final / 0.01) < 1:
        raise ValueError(f"t_final = {t_final:g} s is too short for one "
                         f"0.01 s step of the default time points")
    if round(t_final / 0.01) > _MAX_POINTS:
        raise ValueError(f"t_final = {t_final:g} s at the default 0.01 s "
                         f"step gives more than {_MAX_POINTS + 1} time "
                         f"points, more than {_MAX_POINTS + 1} can be kept")
    fault_on = overrides.get('fault', preset['fault'])
    if not isinstance(fault_on, bool):
        raise TypeError(f"fault must be True or False; got {fault_on!r}")
    if fault_on:
        fault = actuator_fault(rho=overrides.get('rho', preset['rho']),
                               f0=overrides.get('f0', preset['f0']),
                               t1=overrides.get('t1', preset['t1']))
    else:
        given = sorted({'rho', 'f0', 't1'} & set(overrides))
        if given:
            raise ValueError(f"fault=False takes no {given}; pass fault=True "
                             f"to set them")
        fault = actuator_fault()
    if design.output_bound is not None:
        e0 = x0[0] - float(reference.output(0.0, [], [])[0])
        if not abs(e0) < design.output_bound:
            raise ValueError(f"output_bound must exceed |e(0)| = "
                             f"|x1(0) - yd(0)| = {abs(e0):.6g} (the barrier "
                             f"holds the error inside the bound it starts "
                             f"in); got output_bound="
                             f"{design.output_bound!r}")
    closed_loop = adsc_closed_loop(plant, fault, reference, design)
    initial = {x_name(i): x0[i - 1] for i in range(1, n + 1)}
    initial.update(initial_estimates(design))
    return PaperCase(number=number, title=preset['title'], plant=plant,
                     fault=fault, reference=reference, design=design,
                     closed_loop=closed_loop,
                     initial_state=state_vector(closed_loop, **initial),
                     t_final=t_final)
