"""The report's tables: each computed from simulations, with its
provenance (the tolerances, engine and library versions).

`compute` fills the data dictionary that `adsc_control.report.pages`
saves; `adsc_control.report.render` turns it into Markdown.
"""

import dataclasses
import datetime
import math
import platform

from ..cases import TOLERANCES as _CASE_TOLERANCES

__all__ = ['compute', 'versions', 'with_fault', 'TABLES', 'TOLERANCES',
           'ENGINE']

_CONVERGED = _CASE_TOLERANCES['converged']
#: `adsc_control.baselines.compare`'s default (``tolerance='converged'``);
#: written here so that the module imports without sympy.
_COMPARE_CONVERGED = {'rtol': 1e-6, 'atol': 1e-9}


#: The solver tolerance of each table's simulations: `PaperCase.simulate`'s
#: converged default (rtol 1e-8, atol 1e-11), at which every figure of the
#: three cases is within 1 % (or 1e-4) of its value at rtol 1e-10 (see
#: `adsc_control.convergence`). A fault run that blows up may make the
#: step size collapse before the state passes its bound: it is then
#: reported as stalled, at the same time to 1 %.
TOLERANCES = {'cases': dict(_CONVERGED), 'faults': dict(_CONVERGED)}
#: Case 1's comparison of README's Baselines (``comparison``, ``sweep``)
#: runs at the converged tolerance `adsc_control.baselines.compare` uses
#: by default (rtol 1e-6, atol 1e-9, figures on its fine grid).
TOLERANCES.update(comparison=dict(_COMPARE_CONVERGED),
                  sweep=dict(_COMPARE_CONVERGED))
#: The engine of every simulation of the report.
ENGINE = 'numba'
#: The tables the report computes, in order.
TABLES = ('cases', 'tolerance', 'faults', 'complexity', 'comparison',
          'sweep')

# -- provenance -------------------------------------------------------------

def versions():
    """The versions of python and of the libraries that shape the numbers.

    Examples
    --------
    >>> sorted(versions())
    ['adsc_control', 'control', 'numba', 'numpy', 'python', 'scipy', 'sympy']
    """
    import control
    import numpy
    import scipy
    from .. import __version__
    out = dict(python=platform.python_version(), numpy=numpy.__version__,
               scipy=scipy.__version__, control=control.__version__,
               adsc_control=__version__)
    for name in ('numba', 'sympy'):
        try:
            out[name] = __import__(name).__version__
        except ImportError:                             # pragma: no cover
            out[name] = None
    return out


def _provenance(table, **extra):
    return dict(versions=versions(), tolerance=dict(TOLERANCES[table]),
                engine=ENGINE, step=0.01,
                date=datetime.date.today().isoformat(), **extra)


# -- the tables ---------------------------------------------------------------

#: The three cases: the window of each one's headline max|e|, and what
#: README says about its plant.
CASES = {
    1: dict(window=(2.0, 20.0),
            plant="third-order system (61), fault from t1 = 5 s", unit=""),
    2: dict(window=(2.0, 20.0),
            plant="one-link manipulator with brush DC motor (64), f1 = 0, "
                  "same fault", unit=""),
    3: dict(window=(10.0, 30.0),
            plant="ship autopilot (65), n = 2, 30 s", unit=" deg"),
}


def _windows(t_final, headline):
    wins = [(0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, t_final)]
    if tuple(headline) not in wins:
        wins.append(tuple(headline))
    return wins


def _run(table, case, windows, **kwargs):
    from ..convergence import figures_of_merit
    run = figures_of_merit(case, engine=ENGINE, windows=windows,
                           **TOLERANCES[table], **kwargs)
    return {k: run[k] for k in ('figures', 'success', 'message', 't_end')}


def cases_table(numbers=(1, 2, 3)):
    """The three cases at the paper's parameters: every figure of merit
    (max|e| and RMS e on [0,1], [1,5], [5,10], [10,T] and the headline
    window, peak |u|, the δ̂ range, ...) at ``TOLERANCES['cases']`` on
    `ENGINE`."""
    from ..cases import paper_case
    rows = []
    for n in numbers:
        case = paper_case(n)
        window = CASES[n]['window']
        run = _run('cases', case, _windows(case.t_final, window))
        rows.append(dict(case=n, window=list(window), **run))
    return dict(rows=rows, **_provenance('cases'))


#: The faults of README's table, in its order: (name, the call shown, how
#: to build it, what v is inside [t1, t2)); `fault_chain` has no run.
FAULT_ROWS = (
    ('actuator_fault', 'actuator_fault(rho, f0, t1)', None,
     "ρ(t) u + f0(t), the paper's (2)"),
    ('loss_of_effectiveness', 'loss_of_effectiveness(rho=0.5)', {},
     "ρ(t) u"),
    ('bias', 'bias(b=0.1)', {}, "u + b(t)"),
    ('lock_in_place', 'lock_in_place()', {},
     "u(t1), held in the block's state"),
    ('float_fault', 'float_fault()', {}, "0"),
    ('saturation', 'saturation(lower=-50, upper=50)', {}, "clip(u)"),
    ('dead_zone', 'dead_zone(width=0.5)', {},
     "0 inside the zone, u ∓ d outside"),
    ('backlash', 'backlash(width=0.2, tau=0.002)', {},
     "play of width w (state)"),
    ('quantization', 'quantization(step=0.1)', {}, "q round(u/q)"),
    ('rate_limit', 'rate_limit(rate=100)', {}, "\\|dv/dt\\| <= r (state)"),
    ('reversal', 'reversal()', {}, "-u"),
    ('fault_chain', 'fault_chain(f1, f2, ...)', None,
     "faults in series, a `control.interconnect`"),
)

#: Runs that back the notes of the fault table: (key, fault, kwargs).
FAULT_EXTRAS = (
    ('backlash(tau=0.005)', 'backlash', dict(tau=0.005)),
    ('rate_limit(rate=1e6)', 'rate_limit', dict(rate=1e6)),
)

#: The fault table's window of max|e| (after the fault's transient).
FAULT_WINDOW = (10.0, 20.0)
#: Largest max|e| on `FAULT_WINDOW` that the table calls tracking.
TRACKS = 0.05


def with_fault(case, fault):
    """`case` with its fault block replaced (a new `PaperCase`): the same
    plant, reference, design and initial state by name, the new block's
    own states at 0.

    Examples
    --------
    >>> from adsc_control import paper_case, faults
    >>> case = with_fault(paper_case(1), faults.lock_in_place())
    >>> case.closed_loop.nstates - paper_case(1).closed_loop.nstates
    1
    """
    import numpy as np
    from ..closed_loop import adsc_closed_loop
    loop = adsc_closed_loop(case.plant, fault, case.reference, case.design)
    old = dict(zip(case.closed_loop.state_labels, case.initial_state))
    x0 = np.array([old.get(label, 0.0) for label in loop.state_labels])
    return dataclasses.replace(case, fault=fault, closed_loop=loop,
                               initial_state=x0)


def faults_table():
    """Case 1 under the paper's fault and each fault of
    `adsc_control.faults.FAULTS` at its defaults, and the runs behind the
    table's notes (`FAULT_EXTRAS`), at ``TOLERANCES['faults']`` on
    `ENGINE`."""
    from .. import faults
    from ..cases import paper_case
    base = paper_case(1)
    windows = _windows(base.t_final, (5.0, base.t_final))
    rows, extras = [], {}
    for name, call, kwargs, _ in FAULT_ROWS:
        if name == 'actuator_fault':
            case = base
        elif kwargs is None:
            rows.append(dict(name=name))
            continue
        else:
            case = with_fault(base, faults.FAULTS[name](**kwargs))
        rows.append(dict(name=name, **_run('faults', case, windows)))
    for key, name, kwargs in FAULT_EXTRAS:
        case = with_fault(base, faults.FAULTS[name](**kwargs))
        extras[key] = _run('faults', case, windows)
    return dict(rows=rows, extras=extras, window=list(FAULT_WINDOW),
                tracks=TRACKS, **_provenance('faults'))


def _is_timing(key):
    return key.endswith('_s') or key.endswith('_us')


def complexity_table(orders=range(2, 8)):
    """The explosion of complexity (`adsc_control.baselines.
    complexity_table`), order by order and law by law: the sizes of u
    (sympy operation counts, and whatever other count it reports). Its
    timings are left out: they belong to the machine that measures them
    (``adsc-control compare`` prints them)."""
    from ..baselines import complexity_table as measure
    table = measure(orders=orders, repeat=1)
    rows = [dict(order=int(r['order']), law=r['law'],
                 sizes={k: v for k, v in r.items()
                        if k not in ('order', 'law') and not _is_timing(k)})
            for r in table.rows]
    return dict(rows=rows, versions=versions(),
                date=datetime.date.today().isoformat())


# -- the comparison of Case 1 (README's Baselines) ---------------------------

#: The windows of `compare` in ``adsc-control compare`` (Case 1, T = 20 s).
COMPARE_WINDOWS = ((0.0, 2.0), (2.0, 5.0), (5.0, 20.0), (2.0, 20.0))
#: The window of each scenario's column in README (the saturation acts
#: from 5 s on, so its column is taken on [5, 20] s).
COMPARE_COLUMNS = (('paper fault', (2.0, 20.0)), ('rate limit', (2.0, 20.0)),
                   ('saturation', (5.0, 20.0)))
#: The bounds `case1_contenders` gives the projected law.
PROJECTION_BOUNDS = dict(delta_max=25.0, theta_max=20.0)


def _compare_row(key, row, response, t_from=2.0):
    """A row of a `Comparison` without its timings, with the largest
    |e| from `t_from` to where a run that stopped stopped (on the output
    grid), which tells a run that lost the reference before it stopped."""
    import numpy as np
    out = {k: v for k, v in row.items() if not _is_timing(k)
           and k != 'us_per_evaluation'}
    out['key'] = key
    if not row['success']:
        t = np.asarray(response.time)
        labels = list(response.output_labels)
        y = np.asarray(response.outputs)
        e = y[labels.index('y')] - y[labels.index('yd')]
        mask = (t >= t_from) & np.isfinite(e)
        out['max_abs_e_to_stop'] = (float(np.abs(e[mask]).max())
                                    if mask.any() else None)
    return out


def _keys(contenders, keys):
    """The `CASE1_KEYS` of what `case1_contenders` returned for `keys`."""
    from ..baselines import CASE1_KEYS
    plain = [k for k in CASE1_KEYS if k in keys and k != 'saturation-aware']
    if len(contenders) == len(plain) + 1:
        plain.append('saturation-aware')
    assert len(plain) == len(contenders), (plain, contenders)
    return plain


def _tuning(design):
    from ..baselines import (CASE1_BEST_BANDWIDTH, CASE1_PEAK_SCALE,
                            filter_bandwidth, matched_backstepping_gains,
                            matched_omega)
    from ..baselines.contenders import DEFAULT_OMEGA
    tau = float(design.tau[0])
    best = CASE1_BEST_BANDWIDTH['command-filtered']
    return dict(tau=tau, c=[float(c) for c in design.c],
                gains=[float(g) for g in matched_backstepping_gains(design)],
                peak_scale=CASE1_PEAK_SCALE, omega=DEFAULT_OMEGA,
                omega_bandwidth=filter_bandwidth(DEFAULT_OMEGA, 0.9),
                omega_matched=matched_omega(tau, 0.9),
                best_bandwidth=best,
                omega_best=best / filter_bandwidth(1.0, 0.9),
                delta_min=float(design.delta0), **PROJECTION_BOUNDS)


def comparison_table():
    """Case 1's comparison as ``adsc-control compare --case 1`` runs it:
    each scenario of `case1_scenarios` (the paper's fault, a rate limit,
    a saturation at ±8) with the contenders `scenario_keys` gives it, at
    `compare`'s converged tolerance on `ENGINE`, figures on the fine
    grid. The timings of the runs are left out."""
    from ..baselines import case1_contenders, case1_scenarios, compare_case
    from ..cases import paper_case
    from ..cli.compare import scenario_keys
    case = paper_case(1)
    T = COMPARE_WINDOWS[-1][1]
    scenarios = []
    for name, fault in case1_scenarios().items():
        contenders = case1_contenders(case.design, fault,
                                      only=scenario_keys(name))
        keys = _keys(contenders, scenario_keys(name))
        result = compare_case(case, contenders, fault=fault, t_final=T,
                              windows=list(COMPARE_WINDOWS), engine=ENGINE)
        rows = [_compare_row(k, r, result.responses[r['name']])
                for k, r in zip(keys, result.rows)]
        scenarios.append(dict(name=name, rows=rows,
                              settings=_clean(dict(result.settings))))
    return dict(scenarios=scenarios, windows=[list(w) for w in
                                              COMPARE_WINDOWS],
                tuning=_tuning(case.design),
                **_provenance('comparison', fine=True))


def sweep_table():
    """`bandwidth_sweep` of Case 1 under the paper's fault, max|e| on
    [2, 20] s: the paper's law (τ = 1/ω_b) and command-filtered
    backstepping (ω = `matched_omega`) at each bandwidth of `BANDWIDTHS`,
    run by `compare_case` as `bandwidth_sweep` runs them, with the whole
    row of each run (where a run stopped, and its largest |e| until
    then)."""
    from ..baselines import (BANDWIDTHS, command_filtered_contender,
                            compare_case, matched_omega, paper_contender)
    from ..cases import paper_case
    case = paper_case(1)
    design = case.design
    window = (2.0, 20.0)
    rows = []
    for law in ('paper', 'command-filtered'):
        contenders = [
            paper_contender(design.replace(tau=1.0 / w), name=f"paper {w:g}")
            if law == 'paper' else
            command_filtered_contender(design, matched_omega(1.0 / w, 0.9),
                                       0.9, name=f"cf {w:g}")
            for w in BANDWIDTHS]
        result = compare_case(case, contenders, windows=[window],
                              t_final=window[1], engine=ENGINE)
        for w, r in zip(BANDWIDTHS, result.rows):
            row = _compare_row(law, r, result.responses[r['name']])
            row.update(law=law, bandwidth=w,
                       parameter=1.0 / w if law == 'paper'
                       else matched_omega(1.0 / w, 0.9))
            rows.append(row)
    return dict(rows=rows, bandwidths=list(BANDWIDTHS), window=list(window),
                paper_tau=float(design.tau[0]),
                **_provenance('sweep', fine=True))


#: The tolerances of README's table of what tolerance and sampling do.
TOLERANCE_RTOLS = (1e-3, 1e-6, 1e-8, 1e-10)
#: Its figures: (key of `figures_of_merit`, how README names it).
TOLERANCE_FIGURES = (('delta_hat_min', 'min δ̂'), ('peak_abs_u', 'peak \\|u\\|'),
                     ('control_energy', '∫u² dt'))


def tolerance_table(numbers=(1, 2, 3)):
    """What the solver tolerance and the output sampling do to the
    figures of merit: each case at `TOLERANCE_RTOLS` (atol = rtol / 1000)
    with the accepted steps counted, and at the tightest from the output
    times (every 0.01 s) alone."""
    from ..cases import paper_case
    from ..convergence import figures_of_merit
    rows = []
    for n in numbers:
        case = paper_case(n)
        runs = {f"{r:g}": figures_of_merit(case, rtol=r, atol=r * 1e-3,
                                           engine=ENGINE)
                for r in TOLERANCE_RTOLS}
        sampled = figures_of_merit(case, rtol=TOLERANCE_RTOLS[-1],
                                   atol=TOLERANCE_RTOLS[-1] * 1e-3,
                                   engine=ENGINE, record_steps=False)
        keep = ('figures', 'success', 'message', 't_end')
        rows.append(dict(case=n, runs={k: {f: v[f] for f in keep}
                                       for k, v in runs.items()},
                         sampled={f: sampled[f] for f in keep}))
    return dict(rows=rows, rtols=list(TOLERANCE_RTOLS), versions=versions(),
                engine=ENGINE, step=0.01,
                date=datetime.date.today().isoformat())


_COMPUTE = {'cases': cases_table, 'tolerance': tolerance_table,
            'faults': faults_table, 'complexity': complexity_table,
            'comparison': comparison_table, 'sweep': sweep_table}


def compute(tables=TABLES, data=None, progress=None):
    """Recompute `tables` into the data dictionary `data` (a new one by
    default) and return it.

    Parameters
    ----------
    tables : sequence of str, optional
        Names among `TABLES` (default all).
    data : dict, optional
        A data dictionary (from `load`) whose other tables are kept.
    progress : callable, optional
        ``progress(name)`` before each table.

    Examples
    --------
    >>> data = compute(['cases'])                       # doctest: +SKIP
    >>> data['tables']['cases']['rows'][0]['case']      # doctest: +SKIP
    1
    """
    tables = _names(tables)
    data = dict(data or {})
    data.setdefault('generated_by', 'python -m adsc_control.report')
    data['tables'] = dict(data.get('tables', {}))
    for name in tables:
        if progress is not None:
            progress(name)
        data['tables'][name] = _COMPUTE[name]()
    return data


def _names(tables):
    if isinstance(tables, str):
        tables = [tables]
    tables = list(tables)
    unknown = [t for t in tables if t not in TABLES]
    if unknown:
        raise ValueError(f"tables must name tables among {list(TABLES)}; "
                         f"got {unknown}")
    return tables


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value
