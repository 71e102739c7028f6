"""Presets for the simulation cases of the paper's Section 5."""

import dataclasses
import math

import numpy as np

from ._validate import positive_float, sequence, finite_float
from .closed_loop import adsc_closed_loop, simulate, state_vector
from .design import ADSCDesign, adsc_design
from .fault import actuator_fault
from .plant import strict_feedback_plant
from .reference import reference_signal

__all__ = ['PaperCase', 'paper_case', 'OVERRIDES']

#: Names `paper_case` accepts as overrides (the paper's symbols).
OVERRIDES = ('c', 'eps', 'mu', 'vartheta', 'eta', 'Phi', 'tau', 'pi',
             'theta0', 'delta0', 'x0', 't1', 'rho', 'f0', 't_final')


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
        return np.linspace(0.0, self.t_final,
                           int(round(self.t_final / step)) + 1)

    def simulate(self, timepts=None, **kwargs):
        """Simulate the case; see `adsc_control.simulate`.

        Parameters
        ----------
        timepts : array_like, optional
            Output times (default every 0.01 s up to `t_final`).
        **kwargs
            Forwarded to `control.input_output_response`
            (`solve_ivp_kwargs`, `solve_ivp_method`, ...).

        Returns
        -------
        control.TimeResponseData
        """
        if timepts is None:
            timepts = self.timepts()
        return simulate(self.closed_loop, timepts, self.initial_state,
                        **kwargs)


# -- Case 1: the third-order system (61) -------------------------------------

def _case1_f1(t, x):
    return 2.0 * x[0] ** 2 * math.sin(x[0])


def _case1_f2(t, x):
    x1, x2 = x
    return x1 ** 2 + x1 * x2 + x2 * math.cos(x1)


def _case1_f3(t, x):
    x1, x2, x3 = x
    return x1 * x3 + x2 ** 2 + x3 * math.sin(x2)


def _case1_delta(t, x):
    return 0.1 * math.sin(t)


def _paper_rho(t):
    return 0.5 + 0.45 * math.sin(t)


def _paper_f0(t):
    return 0.01 * math.sin(t)


_CASE1 = dict(
    title="third-order strict-feedback system (61)",
    design=dict(c=(2.7, 1.5, 1.0), eps=(1.2, 5.5), mu=4.0, vartheta=0.09,
                eta=1e-3, Phi=(85.0, 1.0, 40.0), tau=0.02, pi=5.0,
                theta0=0.025, delta0=0.01),
    x0=(1.0, 0.5, 0.0), t1=5.0, rho=_paper_rho, f0=_paper_f0, t_final=20.0)


def _case1_blocks(x0):
    plant = strict_feedback_plant([_case1_f1, _case1_f2, _case1_f3],
                                  delta=_case1_delta)
    reference = reference_signal(math.sin, math.cos)
    return plant, reference


_CASES = {1: (_CASE1, _case1_blocks)}


def paper_case(number, **overrides):
    """Build a simulation case of Section 5 with the paper's parameters.

    Parameters
    ----------
    number : int
        The case: 1 (third-order system (61)).
    **overrides
        Any of ``c, eps, mu, vartheta, eta, Phi, tau, pi, theta0, delta0``
        (design, see `adsc_design`), ``x0`` (plant initial state), ``t1``,
        ``rho``, ``f0`` (fault, see `actuator_fault`) and ``t_final``.

    Returns
    -------
    PaperCase

    Examples
    --------
    >>> case = paper_case(1, tau=0.05)      # a Note 6 experiment
    >>> case.design.tau, case.t_final
    ((0.05, 0.05), 20.0)
    """
    if number not in _CASES:
        raise ValueError(f"number must be one of {sorted(_CASES)}; "
                         f"got {number!r}")
    unknown = sorted(set(overrides) - set(OVERRIDES))
    if unknown:
        raise ValueError(f"unknown override(s) {unknown}; valid names are "
                         f"{list(OVERRIDES)}")
    preset, blocks = _CASES[number]
    design_args = dict(preset['design'])
    design_args.update({k: v for k, v in overrides.items()
                        if k in design_args})
    design = adsc_design(**design_args)
    n = design.n
    x0 = sequence("x0", overrides.get('x0', preset['x0']), n, finite_float)
    t_final = positive_float("t_final", overrides.get('t_final',
                                                      preset['t_final']))
    fault = actuator_fault(rho=overrides.get('rho', preset['rho']),
                           f0=overrides.get('f0', preset['f0']),
                           t1=overrides.get('t1', preset['t1']))
    plant, reference = blocks(x0)
    closed_loop = adsc_closed_loop(plant, fault, reference, design)
    initial = {f'x{i}': x0[i - 1] for i in range(1, n + 1)}
    initial.update({f'theta{i}': design.theta0[i - 1]
                    for i in design.approximated_steps})
    initial['delta_hat'] = design.delta0
    return PaperCase(number=number, title=preset['title'], plant=plant,
                     fault=fault, reference=reference, design=design,
                     closed_loop=closed_loop,
                     initial_state=state_vector(closed_loop, **initial),
                     t_final=t_final)
