"""The proof of Theorem 1, plotted: V (46) against its bound (58).

`lyapunov_view` evaluates, along a simulated run, the Lyapunov function
of the paper's proof,

::

    V = Σ_{i<n} [S_i²/2 + z_{i+1}²/2 + θ̃_iᵀ Φ_i⁻¹ θ̃_i / 2]
        + S_n²/2 + θ̃_nᵀ Φ_n⁻¹ θ̃_n / 2 + (ρ/2) δ̃²        (22), (35), (44), (46)

with z_i = y_id - ψ_id, θ̃_i = θ̂_i - θ_i*, δ̃ = δ̂ - δ, δ = 1/ρ, and
compares it with what the theorem promises for a φ at which (51)-(55)
hold::

    V(t) <= (V(0) - P_1) e^(-2φt) + P_1,   P_1 = P_0 / (2φ)       (57), (58)
    P_0  = Σ_i η_i |θ_i* - θ̂_i^0|² / 2 + Σ_{i>=2} H_iM² / 2
           + π_n ρ δ² / 2 + 0.2785 n ϑ
    |e_1(t)| = |S_1(t)| <= sqrt(2 V(t)),  lim |e_1| <= sqrt(2 P_1)    (59), (60)

The quantities the proof leaves abstract are measured on the run (see
`lyapunov_view` for each choice): θ_i* by a least-squares fit of the true
f_i on ξ_i over the run's states, H_i = -dψ_id/dt (from (18), (32):
ż_i = -z_i/τ_i + H_i) and H_iM its largest magnitude over the run.
"""

import dataclasses
import warnings

import numpy as np

from ._validate import nonnegative_float, positive_float
from .blocks import (f_name, filtered_name, surface_name, theta_name,
                     virtual_name, x_name)
from .design import ADSCDesign
from .exceptions import ParameterWarning
from .theory import stability_conditions

__all__ = ['lyapunov_view', 'LyapunovView', 'fit_theta_star', 'TANH_BOUND']

#: The constant of Lemma 2 (8): 0 <= |b| - b tanh(b/ϑ) <= 0.2785 ϑ.
TANH_BOUND = 0.2785


# -- the optimal parameters θ_i* ---------------------------------------------

def fit_theta_star(xi, f, theta0, ridge=1e-4):
    """Least-squares θ* of f ≈ θᵀξ, regularized toward θ̂^0.

    ::

        θ* = argmin_θ  (1/N) Σ_k (f_k - θᵀ ξ_k)²  +  λ |θ - θ̂^0|²
        λ  = ridge · λmax(Ξᵀ Ξ / N)

    With ``ridge=0`` it is the plain least-squares fit, the one nearest
    θ̂^0 where the samples do not determine it (minimum-norm solution of
    the deviation from θ̂^0).

    Parameters
    ----------
    xi : array_like, shape (N, M)
        The basis ξ(x̄_k) at N sample states, one row each.
    f : array_like, shape (N,)
        The function's values at those states.
    theta0 : array_like, shape (M,)
        θ̂^0, toward which the fit is regularized.
    ridge : float, optional
        Relative Tikhonov weight λ / λmax(ΞᵀΞ/N) >= 0 (default 1e-4).

    Returns
    -------
    ndarray, shape (M,)

    Examples
    --------
    >>> from adsc_control import FuzzyBasis
    >>> basis = FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=1)
    >>> grid = np.linspace(-5, 5, 41)
    >>> xi = np.array([basis([x]) for x in grid])
    >>> theta = np.arange(5.0)
    >>> np.allclose(fit_theta_star(xi, xi @ theta, np.zeros(5), ridge=0),
    ...             theta)
    True
    """
    xi = np.asarray(xi, dtype=float)
    f = np.asarray(f, dtype=float).reshape(-1)
    theta0 = np.asarray(theta0, dtype=float).reshape(-1)
    if xi.ndim != 2 or xi.shape[0] != f.size or xi.shape[1] != theta0.size:
        raise ValueError(f"xi must have shape (len(f), len(theta0)) = "
                         f"({f.size}, {theta0.size}); got {xi.shape}")
    if not (np.all(np.isfinite(xi)) and np.all(np.isfinite(f))):
        raise ValueError("xi and f must be finite")
    ridge = nonnegative_float("ridge", ridge)
    residual = f - xi @ theta0
    if ridge == 0:
        step = np.linalg.lstsq(xi, residual, rcond=None)[0]
    else:
        gram = xi.T @ xi / f.size
        lam = ridge * max(float(np.linalg.eigvalsh(gram)[-1]), 1e-300)
        step = np.linalg.solve(gram + lam * np.eye(theta0.size),
                               xi.T @ residual / f.size)
    return theta0 + step


# -- the result ---------------------------------------------------------------

@dataclasses.dataclass(eq=False)
class LyapunovView:
    """V(t) of Theorem 1's proof and its bound (`lyapunov_view`).

    Attributes
    ----------
    time : ndarray
        Output times (s).
    V : ndarray
        The Lyapunov function (46) along the run.
    terms : dict of str to ndarray
        Its terms: ``'S1'`` (S_1²/2), ..., ``'z2'`` (z_2²/2), ...,
        ``'theta1'`` (θ̃_1ᵀΦ_1⁻¹θ̃_1/2), ..., ``'delta'`` ((ρ/2)δ̃²).
    bound : ndarray
        The right-hand side of (58) (NaN where the theorem gives none).
    bound_pointwise : ndarray
        The same comparison argument with H_i(t)² in place of H_iM² in
        P_0 (the tightest bound the proof's inequalities give; NaN where
        the theorem gives none).
    radius : ndarray
        sqrt(2 · bound): the radius that (59) with (58) gives for |S_1|,
        |e_1| and |S| = (Σ S_i²)^(1/2).
    radius_limit : ndarray
        sqrt(2 P_1), the ultimate radius (60), per covered segment.
    e, S : ndarray
        Measured tracking error e_1 and the surfaces, shape (n, N).
    phi : float
        The φ of (51)-(57).
    conditions : StabilityReport
        (51)-(55) at `phi` (`adsc_control.stability_conditions`).
    covered : ndarray of bool
        Where the theorem gives a bound: (51)-(55) hold and ρ is constant.
    segments : list of dict
        Each stretch of constant ρ: ``start``, ``stop`` (s), ``rho``,
        ``P0``, ``P1``, ``H_max`` (H_iM, i = 2..n).
    theta_star : dict of int to ndarray
        θ_i* for each approximated step.
    approximation : list of dict
        The proof's assumption |ε_i| <= ε_i* (i < n) and
        |ε_n| + |f0| + |Δ_n| <= μ_n* (39) on the run, with θ_i*:
        ``step``, ``measured`` (largest left side), ``allowed``, ``holds``.
    notes : list of str
        Plain statements of what the theorem does and does not cover here.
    bound_ratio : float
        min of bound / V over the covered times after each stretch's start
        (where the two are equal by construction): >= 1 where the bound
        holds, by how much the theory overestimates V at its tightest;
        NaN if no bound.
    final_ratio : float
        bound / V at the last covered time.
    radius_ratio : float
        min over covered t of radius / |e_1| (by how much the radius
        overestimates the error at its tightest); NaN if no bound.
    limit_ratio : float
        sqrt(2 P_1) of the last covered segment over the largest |e_1| in
        the last quarter of that segment; NaN if no bound.
    """

    time: np.ndarray
    V: np.ndarray
    terms: dict
    bound: np.ndarray
    bound_pointwise: np.ndarray
    radius: np.ndarray
    radius_limit: np.ndarray
    e: np.ndarray
    S: np.ndarray
    phi: float
    conditions: object
    covered: np.ndarray
    segments: list
    theta_star: dict
    approximation: list
    notes: list
    bound_ratio: float
    final_ratio: float
    radius_ratio: float
    limit_ratio: float
    _figure: object = dataclasses.field(default=None, repr=False)

    @property
    def has_bound(self):
        """Whether the theorem gives a bound anywhere on the run."""
        return bool(self.covered.any())

    def to_pandas(self):
        """The arrays as a `pandas.DataFrame` indexed by time (s).

        Columns: ``V``, ``V_<term>`` for each of `terms`, ``bound``,
        ``bound_pointwise``, ``radius``, ``radius_limit``, ``abs_e``,
        ``abs_S1``, ``norm_S``, ``covered``.
        """
        import pandas as pd
        data = {'V': self.V}
        data.update({f'V_{k}': v for k, v in self.terms.items()})
        data.update(bound=self.bound, bound_pointwise=self.bound_pointwise,
                    radius=self.radius, radius_limit=self.radius_limit,
                    abs_e=np.abs(self.e), abs_S1=np.abs(self.S[0]),
                    norm_S=np.sqrt((self.S ** 2).sum(axis=0)),
                    covered=self.covered)
        return pd.DataFrame(data, index=pd.Index(self.time, name='time'))

    @property
    def figure(self):
        """The plot: V and its terms, V against (58), radius against |e|."""
        if self._figure is None:
            self._figure = _draw(self)
        return self._figure

    def summary(self):
        """A few lines: φ, P_0, P_1 and the measured conservativeness."""
        lines = [f"Theorem 1 along the run, phi = {self.phi:.4g}: "
                 f"(51)-(55) {'hold' if self.conditions.all_hold else 'FAIL'}"]
        for s in self.segments:
            lines.append(f"  t in [{s['start']:.4g}, {s['stop']:.4g}] s, "
                         f"rho = {s['rho']:.4g}: P0 = {s['P0']:.4g}, "
                         f"P1 = P0/(2 phi) = {s['P1']:.4g}, "
                         f"sqrt(2 P1) = {np.sqrt(2 * s['P1']):.4g}")
        for a in self.approximation:
            lines.append(f"  step {a['step']}: {a['text']} measured "
                         f"{a['measured']:.4g} vs {a['allowed']:.4g}: "
                         f"{'holds' if a['holds'] else 'FAILS'}")
        if self.has_bound:
            lines.append(f"  min bound/V = {self.bound_ratio:.4g}, "
                         f"bound/V at the end = {self.final_ratio:.4g}, "
                         f"min radius/|e1| = {self.radius_ratio:.4g}, "
                         f"sqrt(2 P1)/max|e1| (last quarter) = "
                         f"{self.limit_ratio:.4g}")
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)

    def __str__(self):
        return self.summary()


# -- reading the response -----------------------------------------------------

def _reader(response):
    outs = list(getattr(response, 'output_labels', None) or [])
    states = list(getattr(response, 'state_labels', None) or [])
    if not outs and not states:
        raise ValueError(f"response must be a TimeResponseData with named "
                         f"outputs and states (adsc_control.simulate); got "
                         f"{type(response).__name__}")
    y = np.atleast_2d(np.asarray(response.outputs, dtype=float)) \
        if outs else None
    x = np.atleast_2d(np.asarray(response.states, dtype=float)) \
        if states else None

    def read(name):
        if name in outs:
            return y[outs.index(name)]
        if name in states:
            return x[states.index(name)]
        return None
    return read


def _steps_psi(response, n):
    """(times, {i: ψ_id}) at the solver's accepted steps, if recorded."""
    steps = getattr(response, 'steps', None)
    if steps is None or not getattr(steps, 'output_labels', None):
        return None
    labels = list(steps.output_labels)
    if any(virtual_name(i) not in labels for i in range(2, n + 1)):
        return None
    y = np.atleast_2d(np.asarray(steps.outputs, dtype=float))
    t = np.asarray(steps.time, dtype=float)
    keep = np.concatenate(([True], np.diff(t) > 0))
    return t[keep], {i: y[labels.index(virtual_name(i))][keep]
                     for i in range(2, n + 1)}


def _constant_runs(rho, tol=1e-12):
    """Index ranges [a, b] (inclusive) on which ρ is constant."""
    same = np.abs(np.diff(rho)) <= tol * np.maximum(1.0, np.abs(rho[1:]))
    runs, start = [], 0
    for k, s in enumerate(same):
        if not s:
            if k > start:
                runs.append((start, k))
            start = k + 1
    if len(rho) - 1 > start:
        runs.append((start, len(rho) - 1))
    return runs


def _lambda_max_inv(gain):
    if np.ndim(gain) == 0:
        return 1.0 / float(gain)
    return float(np.linalg.eigvalsh(np.linalg.inv(gain))[-1])


def _weighted(gain, v):
    """vᵀ Φ⁻¹ v for each column of v (shape (M, N))."""
    if np.ndim(gain) == 0:
        return (v * v).sum(axis=0) / float(gain)
    return (v * np.linalg.solve(gain, v)).sum(axis=0)


# -- the function -------------------------------------------------------------

def lyapunov_view(response, design, phi=None, *, plant=None, theta_star=None,
                  ridge=1e-4):
    """V(t) of the proof of Theorem 1 against the bound (58).

    Evaluates along `response` the Lyapunov function (46),

    ::

        V = Σ_{i=1}^{n} S_i²/2 + Σ_{i=2}^{n} z_i²/2
            + Σ_i θ̃_iᵀ Φ_i⁻¹ θ̃_i / 2 + (ρ/2) δ̃²              (46)

    (z_i = y_id - ψ_id, θ̃_i = θ̂_i - θ_i*, δ̃ = δ̂ - δ, δ = 1/ρ; the
    terms of (22), (35), (44)), and, where (51)-(55) hold at `phi` and ρ
    is constant (the theorem's hypothesis), the bound of (57)-(58)
    restarted at the start t_s of each stretch of constant ρ::

        V(t) <= (V(t_s) - P_1) e^(-2φ(t - t_s)) + P_1,   P_1 = P_0/(2φ)
        P_0  = Σ_i η_i |θ_i* - θ̂_i^0|²/2 + Σ_{i=2}^{n} H_iM²/2
               + π_n ρ δ²/2 + 0.2785 n ϑ                       (57)
        |e_1| = |S_1| <= radius = sqrt(2 · bound),
        lim |e_1| <= sqrt(2 P_1)                                (59), (60)

    What the proof leaves abstract is measured on the run:

    * θ_i* (7) is not identifiable from one run; here it is the
      least-squares fit of the true f_i on ξ_i over the run's states at
      the output times (time-weighted), regularized toward θ̂_i^0 by
      `ridge` (`fit_theta_star`), unless `theta_star` gives it. V's θ̃
      terms and P_0 depend on this choice.
    * H_i = -dψ_id/dt, since (18), (32) define it by
      ż_i = -z_i/τ_i + H_i; dψ_id/dt by finite differences at the
      solver's accepted steps (``response.steps``, else the output
      times). H_iM is its largest magnitude over each stretch: the max
      over the compact set (56) is at least that, so the bound drawn is
      the *smallest* (58) can be.
    * δ = 1/ρ with ρ read from the fault's output ``rho`` (times b/b0
      when the plant's input gain b differs from the design's b0).

    The theorem takes ρ constant; where it varies (the paper's own
    ρ = 0.5 + 0.45 sin t) V has the extra derivative (ρ'/2)δ̃² - ρδ̃δ'
    that (47) omits, and no bound is drawn there. The proof also assumes
    |ε_i| <= ε_i* and |ε_n| + f0* + Δ_n* <= μ_n* (14), (28), (39); the
    result reports whether they hold on the run with this θ_i*.

    Parameters
    ----------
    response : control.TimeResponseData
        A run of the closed loop (`adsc_control.simulate`,
        `PaperCase.simulate`) with outputs or states ``S1..Sn``,
        ``y2d..ynd``, ``psi2d..psind``, ``x1..xn``, ``delta_hat``,
        ``rho``, ``theta{i}[k]`` of each approximated step i, and the true
        ``f1..fn`` (the plant's outputs) unless `plant` is given.
    design : ADSCDesign or PaperCase
        The design the run used (a `PaperCase` also supplies its plant).
    phi : float, optional
        φ > 0 of (51)-(57). Default: the largest φ at which (51)-(55)
        hold (`StabilityReport.phi_max`), which gives the tightest bound.
    plant : control.NonlinearIOSystem, optional
        The plant (a `strict_feedback_plant`), for f_i where the response
        lacks them, Δ_n and the input gain b.
    theta_star : dict of int to array_like, optional
        θ_i* by step, instead of the fit.
    ridge : float, optional
        Relative regularization of the fit of θ_i* (default 1e-4; 0 is
        plain least squares).

    Returns
    -------
    LyapunovView
        Arrays (``.to_pandas()``), the bound's constants, the
        conservativeness ratios and ``.figure``.

    Raises
    ------
    ValueError
        If `response` lacks a needed signal, or `phi` is not positive.

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> case = paper_case(1, t_final=0.5)
    >>> view = lyapunov_view(case.simulate(), case)
    >>> bool(view.has_bound), bool((view.V <= view.bound).all())
    (True, True)
    """
    from .cases import PaperCase
    if isinstance(design, PaperCase):
        plant = design.plant if plant is None else plant
        design = design.design
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign or a PaperCase; got "
                        f"{design!r}")
    report = stability_conditions(design, 1.0 if phi is None else phi)
    if phi is None:
        if report.phi_max is None:
            phi = float('nan')
        else:
            phi = report.phi_max
            report = stability_conditions(design, phi)
    else:
        phi = positive_float("phi", phi)
    ridge = nonnegative_float("ridge", ridge)

    n = design.n
    read = _reader(response)
    time = np.asarray(response.time, dtype=float).reshape(-1)
    names = ([surface_name(i) for i in range(1, n + 1)]
             + [x_name(i) for i in range(1, n + 1)]
             + [filtered_name(i) for i in range(2, n + 1)]
             + [virtual_name(i) for i in range(2, n + 1)]
             + ['delta_hat', 'rho'])
    for i in design.approximated_steps:
        names += [theta_name(i, k) for k in range(design.basis(i).size)]
        if plant is None:
            names.append(f_name(i))
    missing = [s for s in names if read(s) is None]
    if missing:
        shown = missing if len(missing) <= 8 else missing[:8] + ['...']
        raise ValueError(f"response lacks the signal(s) {shown} that "
                         f"lyapunov_view needs (outputs or states of the "
                         f"closed loop of adsc_closed_loop)")
    if time.size < 2:
        raise ValueError(f"response must hold at least 2 time points; got "
                         f"{time.size}")

    S = np.array([read(surface_name(i)) for i in range(1, n + 1)])
    X = np.array([read(x_name(i)) for i in range(1, n + 1)])
    z = {i: read(filtered_name(i)) - read(virtual_name(i))
         for i in range(2, n + 1)}
    e = read('e') if read('e') is not None else S[0]
    rho = np.asarray(read('rho'), dtype=float)
    gain = 1.0
    if plant is not None:
        x_probe = X[:, 0]
        gain = float(plant.dynamics(time[0], x_probe, [1.0])[-1]
                     - plant.dynamics(time[0], x_probe, [0.0])[-1])
    rho_eff = rho * gain / design.b0
    if np.any(rho_eff <= 0):
        raise ValueError("response's rho (times b/b0) must be positive for "
                         "delta = 1/rho to exist")
    delta = 1.0 / rho_eff
    delta_tilde = read('delta_hat') - delta

    # true f_i: the response's plant outputs, else the plant's own output
    def true_f(i):
        if read(f_name(i)) is not None:
            return np.asarray(read(f_name(i)), dtype=float)
        return np.array([plant.output(t, X[:, k], [0.0])[n + i - 1]
                         for k, t in enumerate(time)])

    # θ_i*: fit on the run's states, or given
    terms, theta_stars, residuals = {}, {}, {}
    for i in range(1, n + 1):
        terms[f'S{i}'] = S[i - 1] ** 2 / 2
    for i in range(2, n + 1):
        terms[f'z{i}'] = z[i] ** 2 / 2
    given = {} if theta_star is None else dict(theta_star)
    for i in design.approximated_steps:
        basis = design.basis(i)
        xi = np.array([basis(X[:i, k]) for k in range(time.size)])
        f = true_f(i)
        if i in given:
            th = np.asarray(given[i], dtype=float).reshape(-1)
            if th.size != basis.size:
                raise ValueError(f"theta_star[{i}] must have {basis.size} "
                                 f"entries; got {th.size}")
        else:
            th = fit_theta_star(xi, f, design.theta0[i - 1], ridge)
        theta_stars[i] = th
        residuals[i] = f - xi @ th
        theta_hat = np.array([read(theta_name(i, k))
                              for k in range(basis.size)])
        terms[f'theta{i}'] = _weighted(design.Phi[i - 1],
                                       theta_hat - th[:, None]) / 2
    terms['delta'] = rho_eff * delta_tilde ** 2 / 2
    V = sum(terms.values())

    # the proof's approximation assumptions (14), (28), (39)
    approximation = []
    for i in range(1, n + 1):
        if i in residuals:
            eps_i = residuals[i]
        elif plant is not None or read(f_name(i)) is not None:
            eps_i = true_f(i)           # no approximator: f_i itself
        else:
            eps_i = np.zeros_like(time)
        if i < n:
            approximation.append(dict(
                step=i, text=f'max|eps_{i}| <= eps_{i}*',
                measured=float(np.abs(eps_i).max()),
                allowed=design.eps[i - 1]))
        else:
            extra = np.zeros_like(time)
            u, v = read('u'), read('v')
            if u is not None and v is not None:
                extra = extra + np.abs(v - rho * u)          # |f0(t)|
            if plant is not None:
                extra = extra + np.abs(np.array([
                    plant.dynamics(t, X[:, k], [0.0])[-1]
                    for k, t in enumerate(time)]) - true_f(n))  # |Δ_n|
            approximation.append(dict(
                step=n, text=f'max|eps_{n}| + |f0| + |Delta_{n}| <= mu*',
                measured=float((np.abs(eps_i) + extra).max()),
                allowed=design.mu))
    for a in approximation:
        a['holds'] = a['measured'] <= a['allowed']

    # H_i = -dψ_id/dt, on the accepted steps where recorded
    fine = _steps_psi(response, n)
    if fine is None or fine[0].size < 3:
        fine = (time, {i: read(virtual_name(i)) for i in range(2, n + 1)})
    t_fine, psi_fine = fine
    H2 = np.zeros_like(t_fine)
    H_abs = {}
    for i in range(2, n + 1):
        H_abs[i] = np.abs(np.gradient(psi_fine[i], t_fine))
        H2 = H2 + H_abs[i] ** 2

    # the bound, per stretch of constant ρ
    notes = []
    bound = np.full_like(time, np.nan)
    pointwise = np.full_like(time, np.nan)
    radius_limit = np.full_like(time, np.nan)
    covered = np.zeros(time.size, dtype=bool)
    segments = []
    fixed = sum(design.eta[i - 1] / 2 * float(
        np.sum((theta_stars[i] - design.theta0[i - 1]) ** 2))
        for i in design.approximated_steps) + TANH_BOUND * n * design.vartheta
    runs = _constant_runs(rho_eff)
    if not report.all_hold:
        failing = ", ".join(f"{c.equation} {c.text}" for c in
                            report.conditions if not c.holds)
        notes.append(
            f"conditions (51)-(55) do not hold at phi = {phi:.4g} "
            f"({failing}): Theorem 1's proof gives no bound, none is drawn"
            if np.isfinite(phi) else
            "conditions (51)-(55) hold for no phi > 0: Theorem 1's proof "
            "gives no bound, none is drawn")
    else:
        for a, b in runs:
            t0, t1 = time[a], time[b]
            inside = (t_fine >= t0) & (t_fine <= t1)
            h_max = [float(H_abs[i][inside].max()) if inside.any() else 0.0
                     for i in range(2, n + 1)]
            r = float(rho_eff[a])
            p0 = fixed + sum(h * h / 2 for h in h_max) \
                + design.pi * r * (1.0 / r) ** 2 / 2
            p1 = p0 / (2 * phi)
            seg = slice(a, b + 1)
            # (V(t_s) - P_1) e^(-2φ(t-t_s)) + P_1, exact at t = t_s
            rate = -2 * phi * (time[seg] - t0)
            bound[seg] = V[a] * np.exp(rate) - p1 * np.expm1(rate)
            radius_limit[seg] = np.sqrt(2 * p1)
            covered[seg] = True
            pointwise[seg] = _pointwise(
                time[seg], V[a], phi, t_fine[inside], fixed
                + H2[inside] / 2 + design.pi / (2 * r))
            segments.append(dict(start=float(t0), stop=float(t1), rho=r,
                                 P0=float(p0), P1=float(p1),
                                 H_max=tuple(h_max)))
        varying = ~covered
        if varying.any():
            notes.append(
                f"rho varies on {varying.sum()} of {time.size} time points "
                f"(from t = {time[varying][0]:.4g} s): the theorem takes rho "
                f"constant ((46)-(58) omit the (rho'/2) dtilde^2 - rho "
                f"dtilde delta' terms), so no bound is drawn there")
    failing = [a for a in approximation if not a['holds']]
    if failing:
        notes.append(
            "the proof's assumption " + "; ".join(
                f"{a['text']} (measured {a['measured']:.3g} > "
                f"{a['allowed']:.3g})" for a in failing)
            + " fails on this run with this theta*: "
            + ("the bound is drawn as the theorem states it, but its "
               "hypotheses are not met" if covered.any() else
               "the theorem's hypotheses are not met"))

    radius = np.sqrt(2 * bound)
    starts = np.zeros(time.size, dtype=bool)
    starts[[a for a, _ in runs]] = True
    if covered.any():
        with np.errstate(divide='ignore', invalid='ignore'):
            inner = covered & ~starts & (V > 0)
            bound_ratio = float(np.min(bound[inner] / V[inner])) \
                if inner.any() else float('nan')
            abs_e = np.abs(e)
            radius_ratio = float(np.min(np.where(
                covered & (abs_e > 0), radius / abs_e, np.inf)))
        last = segments[-1]
        tail = covered & (time >= last['stop']
                          - (last['stop'] - last['start']) / 4) \
            & (time >= last['start'])
        limit_ratio = float(np.sqrt(2 * last['P1'])
                            / max(np.abs(e[tail]).max(), 1e-300))
        if np.any(covered & (V > bound * (1 + 1e-9))):
            warnings.warn(
                "V(t) exceeds the bound (58) of Theorem 1 on this run",
                ParameterWarning, stacklevel=2)
    else:
        bound_ratio = radius_ratio = limit_ratio = float('nan')
    final_ratio = float(bound[covered][-1] / V[covered][-1]) \
        if covered.any() else float('nan')
    return LyapunovView(
        time=time, V=V, terms=terms, bound=bound, bound_pointwise=pointwise,
        radius=radius, radius_limit=radius_limit, e=np.asarray(e), S=S,
        phi=phi, conditions=report, covered=covered, segments=segments,
        theta_star=theta_stars, approximation=approximation, notes=notes,
        bound_ratio=bound_ratio, final_ratio=final_ratio,
        radius_ratio=radius_ratio,
        limit_ratio=limit_ratio)


def _pointwise(t_out, v0, phi, t_fine, p):
    """W(t) = V0 e^(-2φ(t-t0)) + ∫ e^(-2φ(t-s)) p(s) ds at `t_out`.

    The comparison solution of W' = -2φW + p(t) from t_out[0]; `p` is
    given on `t_fine` (trapezoids), interpolated onto `t_out`.
    """
    t0 = t_out[0]
    grid = np.union1d(t_out, t_fine[(t_fine >= t0) & (t_fine <= t_out[-1])])
    pg = np.interp(grid, t_fine, p) if t_fine.size else np.zeros_like(grid)
    w = np.empty_like(grid)
    w[0] = v0
    dt = np.diff(grid)
    a = np.exp(-2 * phi * dt)
    for k in range(1, grid.size):
        w[k] = a[k - 1] * w[k - 1] + dt[k - 1] / 2 * (
            a[k - 1] * pg[k - 1] + pg[k])
    return np.interp(t_out, grid, w)


# -- the figure ---------------------------------------------------------------

def _draw(view):
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 9),
                             layout='constrained')
    t = view.time
    tiny = np.finfo(float).tiny
    groups = {r'$\sum S_i^2/2$': [k for k in view.terms if k[0] == 'S'],
              r'$\sum z_i^2/2$': [k for k in view.terms if k[0] == 'z'],
              r'$\sum \tilde\theta_i^T\Phi_i^{-1}\tilde\theta_i/2$':
                  [k for k in view.terms if k.startswith('theta')],
              r'$(\rho/2)\tilde\delta^2$': ['delta']}
    ax = axes[0]
    ax.semilogy(t, np.maximum(view.V, tiny), 'k', lw=2, label='V (46)')
    for label, keys in groups.items():
        if keys:
            ax.semilogy(t, np.maximum(sum(view.terms[k] for k in keys), tiny),
                        lw=1, label=label)
    ax.set_ylabel('V and its terms\n(squared state units)')
    ax.legend(fontsize='small', ncol=2)
    ax.set_title('Lyapunov function (46) and its terms (22), (35), (44)')

    ax = axes[1]
    ax.semilogy(t, np.maximum(view.V, tiny), 'k', lw=2, label='V (46)')
    if view.has_bound:
        ax.semilogy(t, view.bound, 'r', label=f'bound (58), $\\phi$ = '
                    f'{view.phi:.3g}; bound/V from {view.bound_ratio:.3g} '
                    f'to {view.final_ratio:.3g}')
        ax.semilogy(t, view.bound_pointwise, 'r--',
                    label=r'(57) with $H_i(t)$ for $H_{iM}$')
    _shade(ax, view)
    ax.set_ylabel('V (squared state units)')
    ax.legend(fontsize='small')
    ax.set_title('V(t) against the bound (57)-(58) of Theorem 1')

    ax = axes[2]
    ax.semilogy(t, np.maximum(np.abs(view.e), tiny), lw=1, label=r'$|e_1|$')
    ax.semilogy(t, np.maximum(np.abs(view.S[0]), tiny), ':', lw=1,
                label=r'$|S_1|$')
    ax.semilogy(t, np.maximum(np.sqrt((view.S ** 2).sum(axis=0)), tiny),
                lw=1, label=r'$|S| = (\sum S_i^2)^{1/2}$')
    if view.has_bound:
        ax.semilogy(t, view.radius, 'r',
                    label=r'$\sqrt{2\,\mathrm{bound}}$ (58)-(59); '
                    r'radius/$|e_1|$ $\geq$ ' f'{view.radius_ratio:.3g}')
        ax.semilogy(t, view.radius_limit, 'r:', label=r'$\sqrt{2P_1}$ (60)')
    _shade(ax, view)
    ax.set_ylabel('error (units of y)')
    ax.set_xlabel('t (s)')
    ax.legend(fontsize='small', ncol=2)
    ax.set_title('tracking error against the radius (59)-(60)')
    fig.suptitle('Proof of Theorem 1: V (46), bound (57)-(58), radius '
                 '(59)-(60)')
    if view.notes:
        fig.text(0.01, 0.0, "\n".join(_wrap(n) for n in view.notes),
                 fontsize='x-small', va='bottom', color='darkred')
        fig.get_layout_engine().set(rect=(0, 0.04 * len(view.notes) + 0.02,
                                          1, 1 - 0.04 * len(view.notes)
                                          - 0.02))
    plt.close(fig)
    return fig


def _shade(ax, view):
    """Grey the times where the theorem gives no bound."""
    t, off = view.time, ~view.covered
    if not off.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate(([0], off.view(np.int8),
                                                   [0]))))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(t[a], t[b - 1], color='0.9', zorder=0,
                   label='no bound (see notes)' if k == 0 else None)


def _wrap(text, width=130):
    import textwrap
    return "\n".join(textwrap.wrap(text, width))
