"""The sufficient conditions (51)-(55) of Theorem 1, as a checklist."""

import dataclasses

import numpy as np

from ._validate import positive_float
from .design import ADSCDesign

__all__ = ['stability_conditions', 'StabilityReport', 'Condition',
           'option_notes']


@dataclasses.dataclass(frozen=True)
class Condition:
    """One inequality of (51)-(55) evaluated for a design and a φ."""

    equation: str       #: the paper's equation number, e.g. '(51)'
    text: str           #: the inequality, e.g. 'c_1 >= 1/2 + phi'
    lhs: float
    rhs: float
    phi_bound: float    #: the largest φ for which this one holds

    @property
    def holds(self):
        return self.lhs >= self.rhs


@dataclasses.dataclass(frozen=True)
class StabilityReport:
    """Result of `stability_conditions`.

    Attributes
    ----------
    phi : float
        The φ the conditions were evaluated for.
    conditions : tuple of Condition
        Each inequality with both sides and whether it holds.
    phi_max : float or None
        The largest φ > 0 for which all hold (None if there is none).
    """

    phi: float
    conditions: tuple
    phi_max: object
    notes: tuple = ()   #: what the options of the design change

    @property
    def all_hold(self):
        return all(c.holds for c in self.conditions)

    def __str__(self):
        lines = [f"conditions (51)-(55) at phi = {self.phi:g} "
                 f"(sufficient, not necessary, for Theorem 1)"]
        for c in self.conditions:
            mark = "holds" if c.holds else "FAILS"
            lines.append(f"  {c.equation} {c.text:32s} {c.lhs:10.4g} >= "
                         f"{c.rhs:<10.4g} {mark}  (phi <= {c.phi_bound:.4g})")
        best = "none" if self.phi_max is None else f"{self.phi_max:.4g}"
        lines.append(f"  largest phi for which all hold: {best}")
        lines.extend(f"  note: {note}" for note in self.notes)
        return "\n".join(lines)


def option_notes(design):
    """What each option of the design does to Theorem 1, in words."""
    notes = []
    if design.delta_bounds is not None or any(
            r is not None for r in design.theta_max):
        notes.append("projection: (51)-(55) unchanged; the projected "
                     "estimates' terms of dV/dt only decrease, provided "
                     "delta = 1/rho and each theta_i* lie in the inner "
                     "sets (Lavretsky and Gibson 2011)")
    if design.adaptation == 'held':
        notes.append("adaptation='held': not covered; without the delta_hat "
                     "law (43) the proof does not apply (rho u keeps the "
                     "unknown rho)")
    if design.u_limits is not None:
        notes.append("u_limits: the conditions hold for Z_i = S_i - "
                     "lambda_i when rho = 1; under a fault the residual "
                     "b0 (rho - 1)(sat(u) - u) is not covered")
    if design.direction == 'unknown':
        notes.append("direction='unknown': (55) does not apply (no leak on "
                     "zeta); (51)-(54) with the Nussbaum lemma of Ge and "
                     "Wang (2002) give bounded signals for a constant "
                     "gain of unknown sign; a gain that changes sign in "
                     "time (a reversal) is not covered by that lemma")
    if design.output_bound is not None:
        notes.append(f"output_bound = {design.output_bound:g}: (51) is "
                     f"unchanged for the barrier V_1 = (k_b^2/2) log(k_b^2/"
                     f"(k_b^2 - S_1^2)) (since log(1/(1-s)) <= s/(1-s)); "
                     f"bounded V gives |e(t)| < k_b whenever |e(0)| < k_b "
                     f"(Tee, Ge and Tay 2009)")
    return tuple(notes)


def stability_conditions(design, phi):
    """Check the paper's conditions (51)-(55) for a design and a φ > 0.

    ::

        (51) c_i >= 1/2 + φ                 i = 1..n-1
        (52) c_n >= φ
        (53) 1/τ_i >= 1 + φ                 i = 2..n
        (54) η_i >= 2 φ λmax(Φ_i^-1)        each approximated step
        (55) π_n >= 2 φ

    These are the *sufficient* conditions under which the paper's proof
    gives dV/dt <= -2φV + P_0 and the bound (60); they do not decide
    stability itself (a design may violate them and still track, or
    satisfy them for a tiny φ whose bound sqrt(P_0/φ) is useless, and
    P_0 holds constants H_iM nobody knows).

    A design with options of the method family (see `adsc_design`) gets
    the same rows, with (55) left out where there is no δ̂ law
    (``adaptation='held'``, ``direction='unknown'``), and `notes` saying
    what each option changes, or that it is not covered.

    Parameters
    ----------
    design : ADSCDesign
    phi : float
        The designer's φ > 0.

    Returns
    -------
    StabilityReport

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> report = stability_conditions(paper_case(1).design, phi=1e-4)
    >>> report.all_hold, round(report.phi_max, 6)
    (True, 0.0005)
    """
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    phi = positive_float("phi", phi)
    n, rows = design.n, []
    for i in range(1, n):
        c = design.c[i - 1]
        rows.append(Condition('(51)', f'c_{i} >= 1/2 + phi', c, 0.5 + phi,
                              c - 0.5))
    rows.append(Condition('(52)', f'c_{n} >= phi', design.c[-1], phi,
                          design.c[-1]))
    for i in range(2, n + 1):
        inv = 1.0 / design.tau[i - 2]
        rows.append(Condition('(53)', f'1/tau_{i} >= 1 + phi', inv, 1 + phi,
                              inv - 1.0))
    for i in design.approximated_steps:
        gain = design.Phi[i - 1]
        lam = 1.0 / gain if np.ndim(gain) == 0 else float(
            np.linalg.eigvalsh(np.linalg.inv(gain))[-1])
        eta = design.eta[i - 1]
        rows.append(Condition('(54)', f'eta_{i} >= 2 phi lmax(Phi_{i}^-1)',
                              eta, 2 * phi * lam, eta / (2 * lam)))
    if design.estimate == 'delta_hat':
        rows.append(Condition('(55)', f'pi_{n} >= 2 phi', design.pi,
                              2 * phi, design.pi / 2))
    best = min(r.phi_bound for r in rows)
    return StabilityReport(phi=phi, conditions=tuple(rows),
                           phi_max=best if best > 0 else None,
                           notes=option_notes(design))
