"""Run several controllers on one case and tabulate what they do.

`compare` wires each `Contender` into the same diagram
(`adsc_closed_loop`) with the same plant, fault and reference, simulates
them over the same time grid and returns a `Comparison`: a table (max|e|
and RMS e per window, peak |u|, control energy ∫u² dt, the range of δ̂,
right-hand-side evaluations, cost per evaluation) and an overlay figure
of e and u. The tracking error is always e = y - y_d (the controllers'
own ``S1`` may be a compensated error).

Every figure is converged by default:

- the solver runs at rtol 1e-6, atol 1e-9 (``tolerance='converged'``),
  where the figures of Case 1's comparison are within 1 % of their
  values at rtol 1e-10; ``tolerance='scipy'`` is solve_ivp's own
  defaults (rtol 1e-3, atol 1e-6), the look of the first version of
  this table, whose figures are not converged;
- the figures are taken on a fine grid (``fine=True``): every
  `FINE_STEP` = 1 ms, and from 0.1 µs to 50 ms on points 1 % apart,
  where the laws peak (the paper's |u| peaks at 0.4 ms, at 14 750: the
  0.01 s output grid sees 2 400 of it); the responses kept for the
  figure are on the output grid. ``fine=False`` takes them on the
  output grid, as the first version did.

The runs use ``engine='numba'`` where every block of every contender has
a kernel (all the baselines do), else ``engine='python'``.

The contenders and the rules that match them to the paper's law are in
`adsc_control.baselines.contenders`, Case 1's comparison in
`adsc_control.baselines.case1`.
"""

import dataclasses
import math
import time

import numpy as np

from .._validate import finite_float, positive_float, sequence
from ..blocks import x_name
from ..simulation import SimulationResponse, simulate
from .contenders import (DEFAULT_OMEGA, Contender, backstepping_contender,
                         command_filtered_contender, filter_bandwidth,
                         has_kernels, matched_backstepping_gains,
                         matched_omega, no_compensation_contender,
                         paper_contender, projection_contender,
                         saturation_aware_contender, nussbaum_contender,
                         barrier_contender, rbf_contender)

__all__ = ['Contender', 'Comparison', 'compare', 'compare_case',
           'paper_contender', 'backstepping_contender',
           'command_filtered_contender', 'no_compensation_contender',
           'projection_contender', 'saturation_aware_contender',
           'nussbaum_contender', 'barrier_contender', 'rbf_contender',
           'matched_backstepping_gains', 'filter_bandwidth', 'matched_omega',
           'DEFAULT_OMEGA', 'TOLERANCES', 'FINE_STEP', 'has_kernels',
           'case1_contenders', 'case1_scenarios', 'CASE1_KEYS',
           'CASE1_VARIANT_KEYS']

#: Solver tolerances of `compare` by name: ``'converged'`` (the default;
#: figures within 1 % of rtol 1e-10) and ``'scipy'`` (solve_ivp's own
#: defaults, rtol 1e-3, atol 1e-6: not converged).
TOLERANCES = {'converged': {'rtol': 1e-6, 'atol': 1e-9}, 'scipy': {}}

#: Step of the fine grid the figures are taken on (s).
FINE_STEP = 1e-3

#: The start of the fine grid: points 1 % apart from 0.1 µs to 50 ms.
START_GRID = (1e-7, 0.05, 1.01)


def __getattr__(name):
    # Case 1's comparison lives in `case1`, which imports this module
    if name in ('case1_contenders', 'case1_scenarios', 'CASE1_KEYS',
                'CASE1_VARIANT_KEYS'):
        from . import case1
        return getattr(case1, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# -- the comparison -----------------------------------------------------------

#: Columns of `Comparison.to_pandas` after the windows: (key, name).
_PANDAS = (('peak_abs_u', 'peak |u| (dimensionless)'),
           ('energy', '∫u² dt (s)'),
           ('delta_hat_min', 'δ̂ min (dimensionless)'),
           ('delta_hat_max', 'δ̂ max (dimensionless)'),
           ('rhs_evaluations', 'RHS evaluations (count)'),
           ('us_per_evaluation', 'cost per evaluation (µs)'),
           ('wall_time_s', 'wall time (s)'),
           ('t_end', 't_end (s)'),
           ('success', 'success (bool)'))


@dataclasses.dataclass(frozen=True, eq=False)
class Comparison:
    """What `compare` measured, controller by controller.

    Attributes
    ----------
    rows : tuple of dict
        Per controller: ``name``, ``windows`` (``window``, ``max_abs_e``,
        ``rms_e`` (the root of the time average of e²); NaN where the run
        stopped before), ``peak_abs_u``, ``energy`` (∫u² dt over the
        run), ``rhs_evaluations``, ``us_per_evaluation``,
        ``wall_time_s``, ``success``, ``t_end`` (time reached),
        ``delta_hat_range``, ``message``, ``engine``. For a run that
        stopped (diverged, stalled), ``peak_abs_u``, ``energy`` and
        ``delta_hat_range`` are NaN, and their values at the stop, which
        measure the blow-up and not the loop, are under ``at_stop``.
    responses : dict
        The `SimulationResponse` of each, by name, on the output grid.
    title : str
    settings : dict
        How the runs were made: ``engine`` (per run, in the rows),
        ``tolerance``, ``solve_ivp_kwargs``, ``fine``, ``step``.
    """

    rows: tuple
    responses: dict
    title: str = ''
    settings: dict = dataclasses.field(default_factory=dict)

    def row(self, name):
        """The row of one controller."""
        for r in self.rows:
            if r['name'] == name:
                return r
        raise KeyError(f"no controller named {name!r}; the names are "
                       f"{[r['name'] for r in self.rows]}")

    def describe(self):
        """How the figures were computed, in one line."""
        s = self.settings
        if not s:
            return ''
        ivp = s.get('solve_ivp_kwargs') or {}
        tol = ', '.join(f"{k} {v:g}" for k, v in sorted(ivp.items())) \
            or "solve_ivp's defaults"
        engines = sorted({r.get('engine', '?') for r in self.rows})
        grid = (f"figures on every {FINE_STEP * 1e3:g} ms and 1 % apart "
                f"from 0.1 µs to 50 ms" if s.get('fine') else
                f"figures on the {s.get('step', 0):g} s output grid")
        return (f"engine {'/'.join(engines)}; {s.get('tolerance')} "
                f"tolerance ({tol}); {grid}")

    def format(self):
        """The table as text: one line per controller."""
        if not self.rows:
            return self.title
        wins = [w['window'] for w in self.rows[0]['windows']]
        head = f"{'controller':<40}" + "".join(
            f" {f'max|e| [{a:g},{b:g}]':>16} {'RMS':>8}" for a, b in wins) \
            + f" {'peak |u|':>10} {'∫u²dt':>10} {'δ̂ range':>19}" \
            f" {'evals':>8} {'us/ev':>6}  status"
        lines = [line for line in (self.title, self.describe()) if line]
        lines.append(head)
        for r in self.rows:
            cells = "".join(f" {_num(w['max_abs_e']):>16} "
                            f"{_num(w['rms_e']):>8}" for w in r['windows'])
            status = 'ok' if r['success'] else f"stopped at " \
                f"{r['t_end']:.2f} s"
            lo, hi = r['delta_hat_range']
            dh = f"[{_num(lo)}, {_num(hi)}]"
            lines.append(f"{r['name']:<40}{cells} {_num(r['peak_abs_u']):>10}"
                         f" {_num(r['energy']):>10} {dh:>19}"
                         f" {r['rhs_evaluations']:>8}"
                         f" {r['us_per_evaluation']:>6.2f}  {status}")
        return "\n".join(lines)

    def as_dict(self):
        """JSON-ready: the title, settings and rows (NaN as None)."""
        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, (list, tuple)):
                return [clean(x) for x in v]
            return v
        return dict(title=self.title, settings=clean(dict(self.settings)),
                    rows=[clean(dict(r)) for r in self.rows])

    def to_pandas(self):
        """The table as a pandas DataFrame, one row per controller.

        Columns: ``controller``; per window ``'max|e| [a,b] s
        (dimensionless)'`` and ``'RMS e [a,b] s (dimensionless)'``; then
        ``'peak |u| (dimensionless)'``, ``'∫u² dt (s)'``, ``'δ̂ min
        (dimensionless)'``, ``'δ̂ max (dimensionless)'``, ``'RHS
        evaluations (count)'``, ``'cost per evaluation (µs)'``, ``'wall
        time (s)'``, ``'t_end (s)'`` and ``'success (bool)'``. NaN marks a
        window the run did not reach.
        """
        import pandas as pd
        records = []
        for r in self.rows:
            rec = {'controller': r['name']}
            for w in r['windows']:
                a, b = w['window']
                rec[f'max|e| [{a:g},{b:g}] s (dimensionless)'] = \
                    w['max_abs_e']
                rec[f'RMS e [{a:g},{b:g}] s (dimensionless)'] = w['rms_e']
            flat = dict(r, delta_hat_min=r['delta_hat_range'][0],
                        delta_hat_max=r['delta_hat_range'][1])
            for key, name in _PANDAS:
                rec[name] = flat[key]
            records.append(rec)
        return pd.DataFrame.from_records(records)

    def figure(self, title=None, t1=None):
        """Overlay of e = y - y_d and u of every controller (a Figure).

        The error axis is limited to what the runs that finished show
        after the first second, the control axis to twice the median
        run's 99th percentile of |u| then: a diverging or winding-up run
        leaves through the edge. The title sits over the axes, the legend
        under them. The fault onset `t1` (s) is marked on both axes; None
        (default) marks the earliest onset that
        `adsc_control.figures.fault_onset` reads from the runs (none if no
        run shows a fault): give the fault's ``t1`` for a fault that does
        not act at once, such as a saturation before |u| reaches its
        limit.
        """
        import matplotlib.figure
        from ..figures import fault_onset, mark_fault
        fig = matplotlib.figure.Figure(figsize=(9, 7),
                                       layout='constrained')
        ax_e, ax_u = fig.subplots(2, 1, sharex=True)
        e_lim, u_levels, onsets = 0.0, [], []
        for r in self.rows:
            resp = self.responses[r['name']]
            t = resp.time
            e = _signal(resp, 'y') - _signal(resp, 'yd')
            u = _signal(resp, 'u')
            label = r['name'] if r['success'] else \
                f"{r['name']} (stopped at {r['t_end']:.1f} s)"
            ax_e.plot(t, e, lw=1, label=label)
            ax_u.plot(t, u, lw=1, label=label)
            late = t >= min(1.0, t[-1])
            if r['success'] and late.any():
                e_lim = max(e_lim, float(np.abs(e[late]).max()))
            if late.any() and np.isfinite(u[late]).all():
                u_levels.append(float(np.percentile(np.abs(u[late]), 99)))
            if t1 is None and t.size:
                onset = fault_onset(resp)
                if onset is not None:
                    onsets.append(onset)
        e_lim = 1.3 * e_lim if e_lim > 0 else 1.0
        # the median run's level: a winding-up law leaves through the edge
        u_lim = 2.0 * float(np.median(u_levels)) if u_levels else 100.0
        u_lim = u_lim if u_lim > 0 else 1.0
        ax_e.set_ylim(-e_lim, e_lim)
        ax_u.set_ylim(-u_lim, u_lim)
        # two short lines each: a long label spills past its axes
        ax_e.set_ylabel('tracking error $e = y - y_d$\n(dimensionless)')
        ax_u.set_ylabel('control $u$\n(dimensionless)')
        ax_u.set_xlabel('time t (s)')
        onset = min(onsets) if t1 is None and onsets else t1
        for ax in (ax_e, ax_u):
            ax.grid(True, alpha=0.3)
            if onset is not None:
                mark_fault(ax, float(onset))
        # one legend for both axes, under them: no curve is hidden, the
        # axes keep the figure's width and the title stays over them
        fig.legend(handles=ax_e.get_legend_handles_labels()[0],
                   loc='outside lower center', ncols=2, fontsize='small')
        ax_e.set_title(title or self.title or 'comparison')
        return fig


def _num(v):
    return 'nan' if not math.isfinite(v) else f"{v:.4g}"


def _signal(response, name):
    return np.asarray(response.outputs[response.output_labels.index(name)])


def _integral(t, y):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) \
        if t.size > 1 else 0.0


#: Whole-run figures a stopped run reports only under ``at_stop``.
_AT_STOP = ('peak_abs_u', 'energy', 'delta_hat_range')


def _metrics(resp, windows):
    """The figures of one run, from every time point it has."""
    t = np.asarray(resp.time)
    e = _signal(resp, 'y') - _signal(resp, 'yd')
    u = _signal(resp, 'u')
    rows = []
    for a, b in windows:
        mask = (t >= a) & (t <= b)
        done = t.size and t[-1] >= b - 1e-9
        if mask.any() and done:
            tw, ew = t[mask], e[mask]
            span = tw[-1] - tw[0]
            rms = math.sqrt(_integral(tw, ew ** 2) / span) if span > 0 \
                else abs(float(ew[0]))
            rows.append(dict(window=[a, b],
                             max_abs_e=float(np.abs(ew).max()), rms_e=rms))
        else:
            rows.append(dict(window=[a, b], max_abs_e=math.nan,
                             rms_e=math.nan))
    finite = np.isfinite(u)
    energy = _integral(t[finite], u[finite] ** 2) if finite.sum() > 1 \
        else math.nan
    dh = _signal(resp, 'delta_hat')
    return dict(windows=rows,
                peak_abs_u=float(np.abs(u).max()) if u.size else math.nan,
                energy=energy,
                delta_hat_range=[float(dh.min()), float(dh.max())]
                if dh.size else [math.nan, math.nan],
                t_end=float(t[-1]) if t.size else math.nan)


def _windows(windows, t_final):
    if windows is None:
        cuts = [0.0, 1.0, 5.0, 10.0, t_final]
        cuts = [c for c in cuts if c < t_final] + [t_final]
        return [(a, b) for a, b in zip(cuts[:-1], cuts[1:])]
    out = []
    for k, w in enumerate(windows):
        try:
            a, b = w
        except (TypeError, ValueError) as exc:
            raise TypeError(f"windows[{k}] must be a pair (a, b); got "
                            f"{w!r}") from exc
        a, b = finite_float(f"windows[{k}][0]", a), \
            finite_float(f"windows[{k}][1]", b)
        if not 0 <= a < b <= t_final:
            raise ValueError(f"windows[{k}] must satisfy 0 <= a < b <= "
                             f"t_final = {t_final:g}; got {w!r}")
        out.append((a, b))
    return out


def _contenders(controllers):
    if isinstance(controllers, Contender):
        controllers = [controllers]
    if isinstance(controllers, dict):
        items = []
        for key, c in controllers.items():
            if not isinstance(c, Contender):
                raise TypeError(f"controllers[{key!r}] must be a Contender "
                                f"(see paper_contender, ...); got {c!r}")
            items.append(dataclasses.replace(c, name=str(key)))
        controllers = items
    if isinstance(controllers, (str, bytes)) or not hasattr(
            controllers, '__iter__'):
        raise TypeError(f"controllers must be a sequence or dict of "
                        f"Contenders; got {controllers!r}")
    controllers = list(controllers)
    if not controllers:
        raise ValueError("controllers must hold at least one Contender; "
                         "got none")
    for k, c in enumerate(controllers):
        if not isinstance(c, Contender):
            raise TypeError(f"controllers[{k}] must be a Contender (see "
                            f"paper_contender, ...); got {c!r}")
    names = [c.name for c in controllers]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"controller names must be distinct; {dupes} "
                         f"appear more than once")
    return controllers


def fine_grid(t_final, step):
    """The output grid (every `step`) within the fine grid of the
    figures; returns (fine times, indices of the output grid in them)."""
    count = int(round(t_final / step))
    grid = np.linspace(0.0, t_final, count + 1)
    fine = np.linspace(0.0, t_final, int(round(t_final / FINE_STEP)) + 1)
    lo, hi, ratio = START_GRID
    start = lo * ratio ** np.arange(int(math.log(hi / lo) / math.log(ratio))
                                    + 1)
    times = np.unique(np.concatenate((grid, fine, start[start < t_final])))
    return times, np.searchsorted(times, grid)


def _thin(resp, index):
    """`resp` at the rows `index` that it reached."""
    index = index[index < len(resp.time)]
    return SimulationResponse(
        resp.time[index], resp.outputs[:, index], resp.states[:, index],
        None, issiso=False, output_labels=list(resp.output_labels),
        state_labels=list(resp.state_labels), input_labels=[],
        sysname=resp.sysname, title=resp.title, params=resp.params,
        success=resp.success, message=resp.message, plot_inputs=False,
        rhs_evaluations=resp.rhs_evaluations)


def _engine(engine, loops):
    if engine is None:
        try:
            import numba                                # noqa: F401
        except ImportError:                             # pragma: no cover
            return 'python'
        return 'numba' if all(has_kernels(loop) for loop in loops) \
            else 'python'
    if engine not in ('python', 'numba'):
        raise ValueError(f"engine must be 'python', 'numba' or None; got "
                         f"{engine!r}")
    return engine


def compare(plant, fault, reference, controllers, x0, *, t_final=20.0,
            step=0.01, windows=None, params=None, max_evaluations=1_000_000,
            solve_ivp_kwargs=None, title='', tolerance='converged',
            engine=None, fine=True):
    """Run each controller on the same case; tabulate and overlay.

    Parameters
    ----------
    plant, fault, reference : control.NonlinearIOSystem
        The case's blocks, shared by every run.
    controllers : sequence or dict of Contender
        From the ``*_contender`` factories (a dict renames them).
    x0 : sequence of n floats
        Initial plant state; every estimate starts where its contender
        says (the paper's θ̂_i^0, δ̂(0)), every other state at 0.
    t_final : float, optional
        Horizon in seconds (default 20).
    step : float, optional
        Output step of the responses kept, in seconds (default 0.01).
    windows : sequence of (float, float), optional
        Windows of max|e| and RMS e (default [0,1], [1,5], [5,10],
        [10,T]).
    params : dict, optional
        Parameter values for every run.
    max_evaluations : int, optional
        Budget per run (default 1 000 000): a run that diverges or
        chatters stops, its row says when (``success`` False, ``t_end``).
    solve_ivp_kwargs : dict, optional
        Solver options for every run, over those of `tolerance`.
    title : str, optional
        Title of the table and the figure.
    tolerance : {'converged', 'scipy'}, optional
        rtol 1e-6, atol 1e-9 (default; figures within 1 % of their
        rtol 1e-10 values), or solve_ivp's defaults (`TOLERANCES`).
    engine : {None, 'numba', 'python'}, optional
        None (default): 'numba' where every contender's blocks have
        kernels, else 'python'.
    fine : bool, optional
        Take the figures on the fine grid (default True; see the module
        docstring), or on the output grid only.

    Returns
    -------
    Comparison

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> case = paper_case(1)
    >>> res = compare(case.plant, case.fault, case.reference,
    ...               [paper_contender(case.design)], x0=[1.0, 0.5, 0.0],
    ...               t_final=2.0)
    >>> res.rows[0]['success'], res.rows[0]['engine']
    (True, 'numba')
    """
    controllers = _contenders(controllers)
    t_final = positive_float("t_final", t_final)
    step = positive_float("step", step)
    count = int(round(t_final / step))
    if count < 2:
        raise ValueError(f"step must be at most t_final / 2 = "
                         f"{t_final / 2:g} s; got {step!r}")
    if tolerance not in TOLERANCES:
        raise ValueError(f"tolerance must be one of {list(TOLERANCES)}; "
                         f"got {tolerance!r}")
    ivp = dict(TOLERANCES[tolerance])
    ivp.update(solve_ivp_kwargs or {})
    if fine:
        timepts, keep = fine_grid(t_final, step)
    else:
        timepts = np.linspace(0.0, t_final, count + 1)
        keep = np.arange(timepts.size)
    windows = _windows(windows, t_final)
    n = plant.nstates
    x0 = sequence("x0", x0, n, finite_float)
    loops = [c.closed_loop(plant, fault, reference) for c in controllers]
    chosen = _engine(engine, loops)
    rows, responses = [], {}
    for c, loop in zip(controllers, loops):
        init = c.initial_state(loop, x0)
        start = time.perf_counter()
        resp = simulate(loop, timepts, init, params=params, engine=chosen,
                        ignore_errors=True, max_evaluations=max_evaluations,
                        solve_ivp_kwargs=ivp)
        wall = time.perf_counter() - start
        figures = _metrics(resp, windows)
        if not resp.success:
            # what a run that stopped reached measures its blow-up and
            # where the solver gave up, not the loop: kept aside
            figures['at_stop'] = {k: figures[k] for k in _AT_STOP}
            figures.update(peak_abs_u=math.nan, energy=math.nan,
                           delta_hat_range=[math.nan, math.nan])
        row = dict(name=c.name, **figures,
                   rhs_evaluations=int(resp.rhs_evaluations),
                   wall_time_s=wall,
                   us_per_evaluation=wall / max(resp.rhs_evaluations, 1)
                   * 1e6, success=bool(resp.success),
                   message=resp.message if not resp.success else None,
                   engine=chosen)
        rows.append(row)
        responses[c.name] = _thin(resp, keep) if fine else resp
    settings = dict(tolerance=tolerance, solve_ivp_kwargs=ivp,
                    fine=bool(fine), step=step, engine=chosen)
    return Comparison(rows=tuple(rows), responses=responses, title=title,
                      settings=settings)


def compare_case(case, controllers, fault=None, **kwargs):
    """`compare` on a `PaperCase`.

    Its plant, reference, x(0) and horizon.

    `fault` replaces the case's fault block; `kwargs` go to `compare`.
    """
    n = case.plant.nstates
    labels = list(case.closed_loop.state_labels)
    x0 = [float(case.initial_state[labels.index(x_name(i))])
          for i in range(1, n + 1)]
    kwargs.setdefault('t_final', case.t_final)
    return compare(case.plant, case.fault if fault is None else fault,
                   case.reference, controllers, x0, **kwargs)
