"""Case 1's comparison: its faults, its contenders, their tuning.

`case1_contenders` gives the paper's law and each baseline at the
paper's own tuning *and* matched to the paper's law by a stated rule
(`adsc_control.baselines.contenders`):

==========================  ==============================================
key                         contender
==========================  ==============================================
paper                       the paper's law, τ = 0.02 s (1/τ = 50 rad/s)
paper-matched               the paper's law with 1/τ = the -3 dB bandwidth
                            of the command filters at ω = 300 rad/s
                            (224 rad/s)
backstepping                backstepping of the known model (61) with the
                            paper's c = (2.7, 1.5, 1)
backstepping-gain           the same with the paper's linearised per-step
                            gains (`matched_backstepping_gains`)
backstepping-peak           the same with `CASE1_PEAK_SCALE` times those
                            gains: the paper's peak |u|
command-filtered            command-filtered backstepping, ω = 300 rad/s
                            (`DEFAULT_OMEGA`, the first tuning)
command-filtered-matched    at the DSC filters' bandwidth (ω = 67 rad/s)
command-filtered-best       at its best bandwidth of `BANDWIDTHS`
no-compensation             δ̂ held at the healthy δ = 1
projection                  δ̂ in [δ̂(0), 25], |θ̂_i| <= 20
saturation-aware            told the limits of a `saturation` fault
==========================  ==============================================

and, on request only (`CASE1_VARIANT_KEYS`, through ``only=``: they are
not part of ``adsc-control compare --case 1`` nor of the README's
table), the method family's other variants:

==========================  ==============================================
nussbaum                    input-gain sign unknown: Nussbaum gain
                            N(ζ) = ζ² cos ζ, γ_ζ = 1, ζ(0) = 0
barrier                     barrier Lyapunov function at step 1, k_b =
                            `CASE1_OUTPUT_BOUND` (|e(0)| = 1 in Case 1)
rbf                         RBF networks on the fuzzy grid
                            (`adsc_control.rbf.rbf_approximators`)
==========================  ==============================================

`bandwidth_sweep` runs the paper's law and command-filtered backstepping
at each bandwidth of a grid (`BANDWIDTHS`): where each is at its best.
"""

import dataclasses
import math

import sympy as sp

from .._validate import positive_float
from ._common import require_design
from .backstepping import T, backstepping_law, chain_model
from .compare import compare_case
from .contenders import (DEFAULT_OMEGA, backstepping_contender,
                         command_filtered_contender, filter_bandwidth,
                         matched_backstepping_gains, matched_omega,
                         no_compensation_contender, paper_contender,
                         projection_contender, saturation_aware_contender,
                         nussbaum_contender, barrier_contender,
                         rbf_contender)

__all__ = ['case1_scenarios', 'case1_contenders', 'CASE1_KEYS',
           'CASE1_VARIANT_KEYS', 'CASE1_OUTPUT_BOUND',
           'CASE1_PEAK_SCALE', 'BANDWIDTHS', 'CASE1_BEST_BANDWIDTH',
           'peak_matched_scale', 'bandwidth_sweep', 'BandwidthSweep']

#: Short names of the controllers of `case1_contenders`, in order.
CASE1_KEYS = ('paper', 'paper-matched', 'backstepping', 'backstepping-gain',
              'backstepping-peak', 'command-filtered',
              'command-filtered-matched', 'command-filtered-best',
              'no-compensation', 'projection', 'saturation-aware')

#: Short names of the opt-in contenders of `case1_contenders` (``only=``),
#: in order, after `CASE1_KEYS`: the unknown-direction (Nussbaum), the
#: barrier and the RBF variants. Each adds about 0.1 s warm on
#: engine='numba' to a run of Case 1 (fine=False); they are kept out of
#: `CASE1_KEYS` so that ``adsc-control compare --case 1`` and the
#: README's comparison (``adsc_control/data/report.json``) stay as
#: published.
CASE1_VARIANT_KEYS = ('nussbaum', 'barrier', 'rbf')

#: k_b of the ``barrier`` contender: above Case 1's |e(0)| = |x1(0) -
#: yd(0)| = 1, which the barrier must start inside.
CASE1_OUTPUT_BOUND = 1.5

#: -3 dB bandwidths (rad/s) of `bandwidth_sweep`.
BANDWIDTHS = (25.0, 50.0, 100.0, 200.0, 300.0, 500.0, 1000.0)

#: Where each law of Case 1 is at its best (least max|e| on [2, 20] s
#: under the paper's fault) on `BANDWIDTHS`, in rad/s, as
#: `bandwidth_sweep` measures it: the paper's law at its own τ (its max|e|
#: grows slowly with the bandwidth), command-filtered backstepping at the
#: fastest (its max|e| falls with the bandwidth, to about 0.040).
CASE1_BEST_BANDWIDTH = {'paper': 50.0, 'command-filtered': 1000.0}

#: s of the `backstepping-peak` contender: backstepping with s times
#: `matched_backstepping_gains` has the paper's peak |u| in Case 1 (to
#: 0.1 %), as `peak_matched_scale` finds it.
CASE1_PEAK_SCALE = 0.2058


def case1_scenarios(saturation_limit=8.0):
    """The faults of Case 1's comparison, by name.

    ``'paper fault'`` (ρ = 0.5 + 0.45 sin t, f0 = 0.01 sin t from 5 s),
    ``'rate limit'`` (`faults.rate_limit` defaults: 100 /s, lag 5 ms,
    from 5 s) and ``'saturation'`` (`faults.saturation` at
    ±`saturation_limit` from 5 s).
    """
    from .. import faults
    from ..cases import paper_case
    limit = positive_float("saturation_limit", saturation_limit)
    return {'paper fault': paper_case(1).fault,
            'rate limit': faults.rate_limit(),
            'saturation': faults.saturation(-limit, limit)}


def _bandwidth_label(value):
    return f"{value:.0f}"


def case1_contenders(design, fault=None, omega=DEFAULT_OMEGA, only=None):
    """The controllers of Case 1's comparison (see the module docstring).

    Backstepping knows the model (61) but neither Δ_3 nor the fault;
    the no-compensation law holds δ̂ at the healthy actuator's δ = 1; the
    projected law keeps δ̂ in [δ̂(0), 25] (covering δ = 1/ρ <= 20) and
    |θ̂_i| <= 20; the saturation-aware law, given only when `fault` is a
    `saturation` block, is told its limits from its onset.

    Parameters
    ----------
    design : ADSCDesign
        Case 1's design.
    fault : control.NonlinearIOSystem, optional
        The scenario's fault block.
    omega : float, optional
        Frequency of the ``command-filtered`` contender's filters (rad/s);
        ``paper-matched`` gets their bandwidth.
    only : sequence of str, optional
        A subset of `CASE1_KEYS` and `CASE1_VARIANT_KEYS` (listed in that
        order; default `CASE1_KEYS`).

    Returns
    -------
    list of Contender
    """
    from ..faults import saturation
    design = require_design(design)
    keys = CASE1_KEYS if only is None else tuple(only)
    valid = CASE1_KEYS + CASE1_VARIANT_KEYS
    unknown = sorted(set(keys) - set(valid))
    if unknown or isinstance(only, str):
        raise ValueError(f"only must name controllers among "
                         f"{list(valid)}; got {only!r}")
    omega = positive_float("omega", omega)
    zeta = 0.9
    tau = design.tau[0]
    law = []

    def bs(c, name):
        if not law:
            law.append(backstepping_law(chain_model(design.n)))
        return backstepping_contender(law[0], c, sp.sin(T), name=name)

    gains = matched_backstepping_gains(design)
    fast = filter_bandwidth(omega, zeta)
    best = CASE1_BEST_BANDWIDTH['command-filtered']
    best_omega = best / filter_bandwidth(1.0, zeta)
    make = {
        'paper': lambda: paper_contender(design),
        'paper-matched': lambda: paper_contender(
            design.replace(tau=1.0 / fast),
            name=f"paper, 1/τ = {_bandwidth_label(fast)} (= CF ω "
                 f"{omega:g})"),
        'backstepping': lambda: bs(design.c, 'backstepping (known model)'),
        'backstepping-gain': lambda: bs(gains, 'backstepping, matched gains'),
        'backstepping-peak': lambda: bs(
            [CASE1_PEAK_SCALE * g for g in gains],
            'backstepping, matched peak |u|'),
        'command-filtered': lambda: command_filtered_contender(
            design, omega, zeta, name=f"command-filtered, ω = {omega:g}"),
        'command-filtered-matched': lambda: command_filtered_contender(
            design, matched_omega(tau, zeta), zeta,
            name=f"command-filtered, ω = "
                 f"{_bandwidth_label(matched_omega(tau, zeta))} "
                 f"(= DSC 1/τ {1 / tau:g})"),
        'command-filtered-best': lambda: command_filtered_contender(
            design, best_omega, zeta,
            name=f"command-filtered, ω = {_bandwidth_label(best_omega)} "
                 f"(its best)"),
        'no-compensation': lambda: no_compensation_contender(design,
                                                             delta=1.0),
        'projection': lambda: projection_contender(
            design, delta_min=design.delta0, delta_max=25.0,
            theta_max=20.0),
    }
    out = [make[k]() for k in CASE1_KEYS if k in keys and k in make]
    if 'saturation-aware' in keys and fault is not None \
            and fault.name == saturation.__name__:
        p = fault.params
        out.append(saturation_aware_contender(design, p['lower'],
                                              p['upper'], p['t1']))
    variants = {
        'nussbaum': lambda: nussbaum_contender(design),
        'barrier': lambda: barrier_contender(design, CASE1_OUTPUT_BOUND),
        'rbf': lambda: rbf_contender(design),
    }
    out += [variants[k]() for k in CASE1_VARIANT_KEYS if k in keys]
    return out


# -- the tuning rules, measured -----------------------------------------------

def peak_matched_scale(case=None, lo=0.05, hi=1.0, rel=1e-3, **kwargs):
    """s at which backstepping with s times the matched gains has the
    paper's peak |u| (bisection on log s; peak |u| grows with s).

    Parameters
    ----------
    case : PaperCase, optional
        Default `paper_case(1)`.
    lo, hi : float, optional
        A bracket of s.
    rel : float, optional
        Relative width of the final bracket.
    **kwargs
        For `compare_case` (e.g. ``engine``).

    Returns
    -------
    (s, paper_peak, backstepping_peak)
    """
    from ..cases import paper_case
    case = paper_case(1) if case is None else case
    design = case.design
    target = compare_case(case, [paper_contender(design)],
                          **kwargs).rows[0]['peak_abs_u']
    law = backstepping_law(chain_model(design.n))
    gains = matched_backstepping_gains(design)

    def peak(s):
        c = backstepping_contender(law, [s * g for g in gains], sp.sin(T))
        return compare_case(case, [c], **kwargs).rows[0]['peak_abs_u']

    lo, hi = positive_float("lo", lo), positive_float("hi", hi)
    if not peak(lo) < target < peak(hi):
        raise ValueError(f"lo and hi must bracket the paper's peak |u| "
                         f"{target:.6g}; got lo={lo!r}, hi={hi!r}")
    while hi / lo > 1.0 + rel:
        mid = math.sqrt(lo * hi)
        if peak(mid) < target:
            lo = mid
        else:
            hi = mid
    s = math.sqrt(lo * hi)
    return s, target, peak(s)


@dataclasses.dataclass(frozen=True)
class BandwidthSweep:
    """The paper's law and command-filtered backstepping per bandwidth.

    Attributes
    ----------
    bandwidths : tuple of float
        -3 dB bandwidths (rad/s): 1/τ for the paper's law, ω k(ζ) for
        the command filters.
    window : (float, float)
        The window of max|e|.
    rows : tuple of dict
        Per (law, bandwidth): ``law`` ('paper' or 'command-filtered'),
        ``bandwidth``, ``parameter`` (τ in s, or ω in rad/s),
        ``max_abs_e``, ``rhs_evaluations``, ``success``.
    """

    bandwidths: tuple
    window: tuple
    rows: tuple

    def column(self, law, key):
        """One column of one law, in order of `bandwidths`."""
        return [r[key] for r in self.rows if r['law'] == law]

    def best(self, law):
        """The bandwidth of least max|e| of one law."""
        values = self.column(law, 'max_abs_e')
        finite = [(v, b) for v, b in zip(values, self.bandwidths)
                  if math.isfinite(v)]
        return min(finite)[1]

    def format(self):
        """The sweep as text, one line per bandwidth."""
        a, b = self.window
        head = (f"{'bandwidth rad/s':>16}  {'DSC τ s':>9} "
                f"{f'max|e| [{a:g},{b:g}]':>15} {'evals':>8}   "
                f"{'CF ω rad/s':>10} {f'max|e| [{a:g},{b:g}]':>15} "
                f"{'evals':>8}")
        lines = [head]
        for w, p, c in zip(self.bandwidths,
                           [r for r in self.rows if r['law'] == 'paper'],
                           [r for r in self.rows
                            if r['law'] == 'command-filtered']):
            lines.append(f"{w:>16g}  {p['parameter']:>9.5f} "
                         f"{p['max_abs_e']:>15.4g} {p['rhs_evaluations']:>8}"
                         f"   {c['parameter']:>10.1f} {c['max_abs_e']:>15.4g}"
                         f" {c['rhs_evaluations']:>8}")
        lines.append(f"best: DSC at {self.best('paper'):g} rad/s, "
                     f"command-filtered at "
                     f"{self.best('command-filtered'):g} rad/s")
        return "\n".join(lines)

    def as_dict(self):
        """JSON-ready data."""
        return dict(bandwidths=list(self.bandwidths),
                    window=list(self.window),
                    rows=[dict(r) for r in self.rows])

    def figure(self):
        """max|e| and evaluations against the bandwidth (a Figure)."""
        import matplotlib.figure
        fig = matplotlib.figure.Figure(figsize=(9, 3.6),
                                       layout='constrained')
        ax_e, ax_n = fig.subplots(1, 2)
        a, b = self.window
        for law, style, label in (('paper', 'o-', 'paper (DSC), τ = 1/ω_b'),
                                  ('command-filtered', 's--',
                                   'command-filtered, ω = ω_b / k(ζ)')):
            ax_e.semilogx(self.bandwidths, self.column(law, 'max_abs_e'),
                          style, label=label)
            ax_n.loglog(self.bandwidths, self.column(law, 'rhs_evaluations'),
                        style, label=label)
        # two lines each: one would spill past its axes
        ax_e.set_ylabel(f'max|e| on [{a:g}, {b:g}] s\n(dimensionless)')
        ax_n.set_ylabel('right-hand-side evaluations\n(count)')
        for ax in (ax_e, ax_n):
            ax.set_xlabel('filter bandwidth ω_b (rad/s, -3 dB)')
            ax.grid(True, which='both', alpha=0.3)
        # one legend under both axes: it hides no point, and the title
        # stays centred over the two axes
        fig.legend(handles=ax_e.get_legend_handles_labels()[0],
                   loc='outside lower center', ncols=2, fontsize='small')
        fig.suptitle('The paper\'s law and command-filtered backstepping at '
                     'the same filter bandwidth')
        return fig

    def to_pandas(self):
        """A DataFrame, one row per bandwidth, units in the names."""
        import pandas as pd
        a, b = self.window
        e = f'max|e| [{a:g},{b:g}] s (dimensionless)'
        return pd.DataFrame({
            'bandwidth (rad/s)': list(self.bandwidths),
            'DSC τ (s)': self.column('paper', 'parameter'),
            f'DSC {e}': self.column('paper', 'max_abs_e'),
            'DSC RHS evaluations (count)': self.column('paper',
                                                       'rhs_evaluations'),
            'CF ω (rad/s)': self.column('command-filtered', 'parameter'),
            f'CF {e}': self.column('command-filtered', 'max_abs_e'),
            'CF RHS evaluations (count)': self.column('command-filtered',
                                                      'rhs_evaluations')})


def bandwidth_sweep(case=None, bandwidths=BANDWIDTHS, fault=None,
                    window=(2.0, 20.0), zeta=0.9, **kwargs):
    """The paper's law and command-filtered backstepping per bandwidth.

    At each -3 dB bandwidth ω_b: the paper's law with τ = 1/ω_b and
    command-filtered backstepping with ω = ω_b / k(ζ)
    (`matched_omega`), on `case` (default `paper_case(1)`) under `fault`
    (default the case's); max|e| on `window`.

    Returns
    -------
    BandwidthSweep
    """
    from ..cases import paper_case
    case = paper_case(1) if case is None else case
    design = case.design
    bandwidths = tuple(positive_float("bandwidths", b) for b in bandwidths)
    kwargs.setdefault('t_final', max(case.t_final, window[1]))
    rows = []
    for law in ('paper', 'command-filtered'):
        contenders = []
        for w in bandwidths:
            if law == 'paper':
                contenders.append(paper_contender(
                    design.replace(tau=1.0 / w), name=f"paper {w:g}"))
            else:
                contenders.append(command_filtered_contender(
                    design, matched_omega(1.0 / w, zeta), zeta,
                    name=f"cf {w:g}"))
        result = compare_case(case, contenders, fault=fault,
                              windows=[tuple(window)], **kwargs)
        for w, r in zip(bandwidths, result.rows):
            rows.append(dict(
                law=law, bandwidth=w,
                parameter=1.0 / w if law == 'paper'
                else matched_omega(1.0 / w, zeta),
                max_abs_e=r['windows'][0]['max_abs_e'],
                rhs_evaluations=r['rhs_evaluations'],
                success=r['success']))
    return BandwidthSweep(bandwidths=bandwidths, window=tuple(window),
                          rows=tuple(rows))
