"""The measured results of README, computed into one data file.

Every table of README that reports measured results and is not a timing
(the three cases, Case 1 under each fault of `adsc_control.faults`, the
sizes of the complexity table of the baselines, Case 1's comparison of
the baselines and their bandwidth sweep) is computed by this module into
``adsc_control/data/report.json``, with the tolerances, engine and
library versions that produced it, and rendered into README between
markers ``<!-- report:NAME -->`` ... ``<!-- /report:NAME -->``. The
numbers in those tables are therefore generated, not typed: a release of
scipy that moves one cannot make README wrong silently
(``tests/test_report.py`` checks README against the data file, and the
data file against what the code computes now).

Command line (``python -m adsc_control.report``)::

    python -m adsc_control.report                 # recompute the data file
    python -m adsc_control.report --tables cases  # some tables only
    python -m adsc_control.report --write-readme  # data file -> README
    python -m adsc_control.report --check         # 1 if README differs

The simulations run at the converged tolerance of `PaperCase.simulate`
(`TOLERANCES`, see `adsc_control.convergence`) on the numba engine, whose steps do not depend on the installed scipy. The
complexity table's operation counts come from sympy; its timings are not
the report's (they belong with the machine that measured them). The
comparison and the sweep (``comparison``, ``sweep``) run as
``adsc-control compare --case 1 [--sweep]`` runs them, at `compare`'s
converged tolerance (rtol 1e-6, atol 1e-9, figures on its fine grid) on
the numba engine; their RHS evaluations are shown only for numba runs.
"""

import argparse
import dataclasses
import datetime
import json
import math
import pathlib
import platform
import re
import sys
import textwrap

from .cases import TOLERANCES as _CASE_TOLERANCES

_CONVERGED = _CASE_TOLERANCES['converged']
#: `adsc_control.baselines.compare`'s default (``tolerance='converged'``);
#: written here so that the module imports without sympy.
_COMPARE_CONVERGED = {'rtol': 1e-6, 'atol': 1e-9}

__all__ = ['compute', 'render', 'rewrite', 'check', 'load', 'save',
           'versions', 'with_fault', 'main', 'TABLES', 'TOLERANCES',
           'ENGINE', 'DATA', 'README', 'PAGES']

#: The data file.
DATA = pathlib.Path(__file__).parent / 'data' / 'report.json'
#: README of the checkout this module lives in.
README = pathlib.Path(__file__).parent.parent / 'README.md'
#: The Markdown files whose marked tables the report writes and checks.
PAGES = (README, README.parent / 'docs' / 'cases.md',
         README.parent / 'docs' / 'faults.md')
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

_MARK = re.compile(r"(<!-- report:(?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                   r"(<!-- /report:(?P=name) -->)", re.S)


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
    from . import __version__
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
    from .convergence import figures_of_merit
    run = figures_of_merit(case, engine=ENGINE, windows=windows,
                           **TOLERANCES[table], **kwargs)
    return {k: run[k] for k in ('figures', 'success', 'message', 't_end')}


def cases_table(numbers=(1, 2, 3)):
    """The three cases at the paper's parameters: every figure of merit
    (max|e| and RMS e on [0,1], [1,5], [5,10], [10,T] and the headline
    window, peak |u|, the δ̂ range, ...) at ``TOLERANCES['cases']`` on
    `ENGINE`."""
    from .cases import paper_case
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
    from .closed_loop import adsc_closed_loop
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
    from . import faults
    from .cases import paper_case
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
    from .baselines import complexity_table as measure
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
    from .baselines import CASE1_KEYS
    plain = [k for k in CASE1_KEYS if k in keys and k != 'saturation-aware']
    if len(contenders) == len(plain) + 1:
        plain.append('saturation-aware')
    assert len(plain) == len(contenders), (plain, contenders)
    return plain


def _tuning(design):
    from .baselines import (CASE1_BEST_BANDWIDTH, CASE1_PEAK_SCALE,
                            filter_bandwidth, matched_backstepping_gains,
                            matched_omega)
    from .baselines.contenders import DEFAULT_OMEGA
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
    from .baselines import case1_contenders, case1_scenarios, compare_case
    from .cases import paper_case
    from .cli.compare import scenario_keys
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
    from .baselines import (BANDWIDTHS, command_filtered_contender,
                            compare_case, matched_omega, paper_contender)
    from .cases import paper_case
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
    from .cases import paper_case
    from .convergence import figures_of_merit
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


# -- the data file ------------------------------------------------------------

def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def save(data, path=DATA):
    """Write the data dictionary as JSON (NaN as null)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_clean(data), indent=1, ensure_ascii=False)
                    + "\n", encoding='utf-8')


def load(path=DATA):
    """Read the data file (see `save`)."""
    path = pathlib.Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no data file at {str(path)!r}: run "
                                f"python -m adsc_control.report")
    return json.loads(path.read_text(encoding='utf-8'))


# -- rendering ----------------------------------------------------------------

def _g(value, digits=3):
    """A number as README writes it: `digits` significant digits, in
    exponent form from 1e5 on (and below 1e-4).

    Examples
    --------
    >>> [_g(v) for v in (0.0370259, 14751.7, 5.45e9, -0.025744, 10.5469)]
    ['0.0370', '14800', '5.45e9', '-0.0257', '10.5']
    """
    if value is None or (isinstance(value, float) and not math.isfinite(
            value)):
        return "n/a"
    value = float(value)
    if value == 0:
        return "0"
    mag = math.floor(math.log10(abs(float(f"{value:.{digits - 1}e}"))))
    if mag >= 5 or mag < -4:
        mantissa, exponent = f"{value:.{digits - 1}e}".split('e')
        return f"{mantissa}e{int(exponent)}"
    if mag >= digits - 1:
        return f"{round(value, digits - 1 - mag):.0f}"
    return f"{value:.{digits - 1 - mag}f}"


def _int(value):
    return f"{int(value):,}".replace(',', ' ')


def _window(w):
    return f"[{w[0]:g}, {w[1]:g}]"


def _key(w):
    return f"[{float(w[0]):g},{float(w[1]):g}]"


def _e(value):
    """A tolerance as README writes it: 1e-9, not 1e-09."""
    return re.sub(r"e([+-])0*(\d)", r"e\1\2", f"{value:g}").replace("e+", "e")


def _note(table):
    tol = table['tolerance']
    v = table['versions']
    return (f"Generated by `python -m adsc_control.report` into "
            f"`adsc_control/data/report.json` (engine {table['engine']}, "
            f"rtol {_e(tol['rtol'])}, atol {_e(tol['atol'])}, outputs every "
            f"{table['step']:g} s; numpy {v['numpy']}, scipy {v['scipy']}, "
            f"python-control {v['control']}, numba {v['numba']}, "
            f"Python {v['python']}).")


def render_cases(table):
    """The table of README's "The three cases"."""
    lines = ["| case | plant | max\\|e\\| (window) | peak \\|u\\| | "
             "δ̂ range |", "|---|---|---|---|---|"]
    for row in table['rows']:
        n, f = row['case'], row['figures']
        info = CASES[n]
        e = f.get(f"max_abs_e{_key(row['window'])}")
        lines.append(
            f"| `paper_case({n})` | {info['plant']} | {_g(e)}{info['unit']}"
            f" on {_window(row['window'])} s | {_g(f.get('peak_abs_u'))} | "
            f"[{_g(f.get('delta_hat_min'))}, {_g(f.get('delta_hat_max'))}]"
            f" |")
    return "\n".join(lines) + "\n\n" + _note(table) + "\n"


def _outcome(run, window):
    """(kind, text): 'tracks', 'lost' (finished, max|e| on `window` above
    `TRACKS`) or 'fails' (diverged, stalled or out of its budget)."""
    f = run['figures']
    if not run['success']:
        message = run.get('message') or ''
        verb = ('stalls' if 'stalled' in message else
                'runs out of its budget' if 'max_evaluations' in message
                else 'diverges')
        hi = f.get('delta_hat_max')
        windup = (", δ̂ winds up" if hi is not None and abs(hi) >= 1e3
                  else "")
        return 'fails', f"{verb} at {run['t_end']:.1f} s{windup}"
    e = f.get(f"max_abs_e{_key(window)}")
    where = f"max\\|e\\| {_g(e, 2)} on {_window(window)} s"
    if e is not None and e <= TRACKS:
        return 'tracks', f"tracks ({where})"
    return 'lost', f"tracking lost ({where})"


#: Why, where a run goes as expected: (name, outcome) -> note; a note
#: whose outcome is not the measured one is left out.
FAULT_NOTES = {
    ('lock_in_place', 'lost'): "no authority",
    ('float_fault', 'fails'): "open loop",
    ('reversal', 'fails'): "wrong sign",
}


def _extra_note(name, table):
    extras = table.get('extras', {})
    window = table['window']
    if name == 'backlash' and 'backlash(tau=0.005)' in extras:
        kind, text = _outcome(extras['backlash(tau=0.005)'], window)
        return f"slower engagement, τ_b = 0.005, {text}"
    if name == 'rate_limit' and 'rate_limit(rate=1e6)' in extras:
        kind, text = _outcome(extras['rate_limit(rate=1e6)'], window)
        return f"its 5 ms lag alone (rate 1e6) {text}; see Baselines"
    return None


def render_faults(table):
    """The table of README's "Faults and plants to swap in"."""
    window = table['window']
    rows = {r['name']: r for r in table['rows']}
    lines = ["| block | v inside [t1, t2) | Case 1 with the paper's design |",
             "|---|---|---|"]
    for name, call, _, what in FAULT_ROWS:
        row = rows.get(name)
        if row is None or 'figures' not in row:
            text = ""
        else:
            kind, text = _outcome(row, window)
            if name == 'actuator_fault':
                text += ", Case 1 itself"
            note = FAULT_NOTES.get((name, kind))
            extra = _extra_note(name, table)
            if note:
                text += f": {note}"
            if extra:
                text += f"; {extra}"
        lines.append(f"| `{call}` | {what} | {text} |")
    return "\n".join(lines) + (
        f"\n\nCase 1 with each fault at its defaults (from t1 = 5 s); "
        f"\"tracks\": max|e| <= {table['tracks']:g} on {_window(window)} "
        f"s. " + _note(table) + "\n")


def render_complexity(table):
    """The table of README's "The explosion of complexity, measured": the
    size of u for each law and its growth per order."""
    by = {(r['order'], r['law']): r['sizes']['ops'] for r in table['rows']}
    orders = sorted({r['order'] for r in table['rows']})
    lines = ["| n | backstepping ops | growth | DSC ops | growth |",
             "|---|---|---|---|---|"]
    for k, n in enumerate(orders):
        bs, ds = by[n, 'backstepping'], by[n, 'dsc']
        if k:
            prev = orders[k - 1]
            grow = (f"× {bs / by[prev, 'backstepping']:.1f}",
                    f"+ {ds - by[prev, 'dsc']}")
        else:
            grow = ("", "")
        lines.append(f"| {n} | {_int(bs)} | {grow[0]} | {_int(ds)} | "
                     f"{grow[1]} |")
    v = table['versions']
    return "\n".join(lines) + (
        f"\n\nsympy `count_ops` of u. Generated by `python -m "
        f"adsc_control.report` into `adsc_control/data/report.json` "
        f"(sympy {v['sympy']}, Python {v['python']}).\n")


def _m(value):
    """A max|e| of the comparison: 3 significant digits, 2 in exponent
    form below 1e-3 (1.2e-4)."""
    if value is None or not math.isfinite(value):
        return "n/a"
    if value != 0 and abs(value) < 1e-3:
        return re.sub(r"e([+-])0*(\d)", r"e\1\2",
                      f"{value:.1e}").replace("e+", "e")
    return _g(value)


def _peak(value):
    """A peak |u| of the comparison: 4 significant digits (thousands
    spaced) below 2e4, 2 in exponent form from there (2.9e5)."""
    if value is None or not math.isfinite(value):
        return "n/a"
    if abs(value) < 2e4:
        digits = max(int(math.floor(math.log10(abs(value)))) - 3, 0) \
            if value else 0
        return _int(round(value, -digits))
    return re.sub(r"e([+-])0*(\d)", r"e\1\2", f"{value:.1e}").replace(
        "e+", "e")


def _figure(row, window):
    for w in row['windows']:
        if [float(x) for x in w['window']] == [float(x) for x in window]:
            return w['max_abs_e']
    return None


def _stopped(row):
    """How a run that stopped stopped: 'diverges at 7.5 s', 'stalls at
    8.3 s, tracking lost' (its |e| above `TRACKS` before it stalled)."""
    message = row.get('message') or ''
    verb = ('stalls' if 'stalled' in message else
            'runs out of its budget' if 'max_evaluations' in message
            else 'diverges')
    text = f"{verb} at {row['t_end']:.1f} s"
    lost = row.get('max_abs_e_to_stop')
    if verb != 'diverges' and lost is not None and lost > TRACKS:
        text += ", tracking lost"
    return text


def _compare_cell(row, scenario, window):
    """One cell of the comparison: max|e| on `window` and what goes with
    it (δ̂ of the projected and saturation-aware laws, a winding-up δ̂,
    the figure after the fault where it is 10 times smaller)."""
    if row is None:
        return ""
    if not row['success']:
        return _stopped(row)
    e = _figure(row, window)
    text = _m(e)
    after = _figure(row, (5.0, window[1]))
    if window[0] < 5.0 and after is not None and e and after < e / 10:
        text += f" ({_m(after)} on [5, {window[1]:g}])"
    lo, hi = row['delta_hat_range']
    if row['key'] == 'projection':
        text += f", δ̂ in [{lo:.2g}, {_g(hi)}]"
    elif row['key'] == 'saturation-aware':
        text += f", δ̂ <= {_g(hi, 2)}"
    elif hi is not None and abs(hi) >= 1e3:
        text += f" (δ̂ winds up to {_peak(hi)})"
    return text


def _compare_label(key, t):
    """README's name of one contender of `case1_contenders`."""
    gains = ", ".join(f"{g:.1f}" for g in t['gains'])
    c = ", ".join(f"{x:g}" for x in t['c'])
    bw = 1.0 / t['tau']
    return {
        'paper': f"paper's law, τ = {t['tau']:g} s (1/τ = {bw:g} rad/s)",
        'paper-matched': f"paper's law, 1/τ = {t['omega_bandwidth']:.0f} "
                         f"rad/s (command filters' bandwidth at ω = "
                         f"{t['omega']:g})",
        'backstepping': f"backstepping, the paper's c = ({c})",
        'backstepping-gain': f"backstepping, matched gains ({gains})",
        'backstepping-peak': f"backstepping, matched peak \\|u\\| "
                             f"({t['peak_scale']:g} × matched gains)",
        'command-filtered': f"command-filtered, ω = {t['omega']:g} rad/s "
                            f"(the first tuning)",
        'command-filtered-matched':
            f"command-filtered, ω = {_int(round(t['omega_matched']))} rad/s "
            f"(DSC's bandwidth, {bw:g} rad/s)",
        'command-filtered-best':
            f"command-filtered, ω = {_int(round(t['omega_best']))} rad/s "
            f"(its best, {_int(t['best_bandwidth'])} rad/s)",
        'no-compensation': "no compensation, δ̂ ≡ 1",
        'projection': f"projection, δ̂ ∈ [{t['delta_min']:g}, "
                      f"{t['delta_max']:g}], ‖θ̂_i‖ <= {t['theta_max']:g}",
        'saturation-aware': "saturation-aware, limits known from 5 s",
    }[key]


def _engines(rows):
    return sorted({r.get('engine') for r in rows})


def _compare_note(table, engines, what):
    tol = table['tolerance']
    v = table['versions']
    if engines == ['numba']:
        evals = ("RHS evaluations are the numba engine's, whose steps do "
                 "not depend on scipy")
    else:
        evals = (f"engine {'/'.join(map(str, engines))}: RHS evaluations "
                 f"left out, they depend on the installed scipy")
    return (f"{what} Generated by `python -m adsc_control.report` into "
            f"`adsc_control/data/report.json` (`compare`, engine "
            f"{'/'.join(map(str, engines))}, rtol {_e(tol['rtol'])}, atol "
            f"{_e(tol['atol'])}, figures on its fine grid; {evals}; numpy "
            f"{v['numpy']}, scipy {v['scipy']}, python-control "
            f"{v['control']}, numba {v['numba']}, Python {v['python']}).")


def render_comparison(table):
    """The table of README's "Case 1: like with like": max|e| per
    scenario, peak |u| and RHS evaluations under the paper's fault."""
    by = {s['name']: {r['key']: r for r in s['rows']}
          for s in table['scenarios']}
    rows = [r for s in table['scenarios'] for r in s['rows']]
    engines = _engines(rows)
    numba = engines == ['numba']
    keys = []
    for s in table['scenarios']:
        keys += [r['key'] for r in s['rows'] if r['key'] not in keys]
    lines = ["| controller | the paper's fault | `rate_limit()` (100 /s, "
             "5 ms lag) | `saturation(-8, 8)` (on [5, 20] s) | peak \\|u\\| "
             "| RHS evaluations (paper's fault) |",
             "|---|---|---|---|---|---|"]
    for key in keys:
        cells = [_compare_cell(by[name].get(key), name, window)
                 for name, window in COMPARE_COLUMNS]
        first = next((by[name][key] for name, _ in COMPARE_COLUMNS
                      if key in by[name] and by[name][key]['success']), None)
        peak = _peak(first['peak_abs_u']) if first else ""
        paper = by['paper fault'].get(key)
        evals = _int(paper['rhs_evaluations']) if paper and numba else ""
        lines.append(f"| {_compare_label(key, table['tuning'])} | "
                     + " | ".join(cells) + f" | {peak} | {evals} |")
    return "\n".join(lines) + "\n\n" + _compare_note(
        table, engines, "Case 1, T = 20 s, the faults from 5 s.") + "\n"


def render_sweep(table):
    """The table of README's bandwidth sweep: the paper's law and
    command-filtered backstepping at each -3 dB bandwidth."""
    rows = {(r['law'], r['bandwidth']): r for r in table['rows']}
    engines = _engines(table['rows'])
    numba = engines == ['numba']
    window = table['window']
    lines = ["| bandwidth rad/s | paper's law, τ s | max\\|e\\| | "
             "evaluations | command-filtered, ω rad/s | max\\|e\\| | "
             "evaluations |", "|---|---|---|---|---|---|---|"]

    def figure(r):
        return _m(_figure(r, window)) if r['success'] else _stopped(r)

    for w in table['bandwidths']:
        p, c = rows['paper', w], rows['command-filtered', w]
        tau = f"{p['parameter']:.2g}"
        if math.isclose(p['parameter'], table['paper_tau']):
            tau += " (the paper's)"
        omega = c['parameter']
        omega = _int(round(omega)) if omega >= 1000 else _g(omega)
        ev = [_int(r['rhs_evaluations']) if numba else "" for r in (p, c)]
        lines.append(f"| {_int(w)} | {tau} | {figure(p)} | {ev[0]} | "
                     f"{omega} | {figure(c)} | {ev[1]} |")
    return "\n".join(lines) + "\n\n" + _compare_note(
        table, engines, f"Case 1 under the paper's fault, max\\|e\\| on "
        f"{_window(window)} s.") + "\n"


def render_reproduce(table, number=1):
    """What ``adsc-control reproduce case<number>`` prints of its figures
    of merit (README's sample), from the cases table."""
    from .metrics import DEFAULT_WINDOWS, format_metrics
    row = next(r for r in table['rows'] if r['case'] == number)
    f = row['figures']
    t_final = 30.0 if number == 3 else 20.0
    windows = [(a, t_final if b is None else b) for a, b in DEFAULT_WINDOWS]
    metrics = dict(
        windows=[dict(window=[a, b], max_abs_e=f[f"max_abs_e{_key((a, b))}"],
                      rms_e=f[f"rms_e{_key((a, b))}"]) for a, b in windows],
        peak_abs_u=f['peak_abs_u'], control_energy=f['control_energy'],
        delta_hat_range=[f['delta_hat_min'], f['delta_hat_max']],
        success=row['success'],
        tolerance=(f"rtol {table['tolerance']['rtol']:g}, atol "
                   f"{table['tolerance']['atol']:g}"))
    text = format_metrics(f"case{number} (figures and metrics in figures)",
                          metrics)
    return "```\n" + text + "\n```\n"


def render_tolerance(table):
    """The table of README's "Numbers you can trust"."""
    rtols = [f"{r:g}" for r in table['rtols']]
    def label(r):
        return "rtol " + re.sub(r"e([+-])0*(\d)", r"e\1\2",
                                f"{float(r):.0e}")
    head = " | ".join(label(r) for r in rtols)
    lines = [f"| case | figure | {head} | {label(rtols[-1])}, "
             f"output times only |",
             "|---|---|" + "---|" * (len(rtols) + 1)]
    for row in table['rows']:
        for key, label in TOLERANCE_FIGURES:
            cells = [_g(row['runs'][r]['figures'].get(key)) for r in rtols]
            cells.append(_g(row['sampled']['figures'].get(key)))
            lines.append(f"| {row['case']} | {label} | " + " | ".join(cells)
                         + " |")
    v = table['versions']
    note = (f"Generated by `python -m adsc_control.report` (engine "
            f"{table['engine']}, atol = rtol / 1000, outputs every "
            f"{table['step']:g} s, the accepted steps counted but in the "
            f"last column; numpy {v['numpy']}, scipy {v['scipy']}, numba "
            f"{v['numba']}).")
    return "\n".join(lines) + "\n\n" + note + "\n"


_RENDER = {'cases': render_cases, 'tolerance': render_tolerance,
           'faults': render_faults, 'complexity': render_complexity,
           'comparison': render_comparison, 'sweep': render_sweep}
#: Renderings of one table under another name: name -> (table, renderer).
_ALSO = {'reproduce': ('cases', render_reproduce)}


def _wrap(text, width=76):
    """`text` with its prose lines (not table rows) wrapped at `width`."""
    out = []
    for line in text.split("\n"):
        if line.startswith("|") or len(line) <= width:
            out.append(line)
        else:
            out.append(textwrap.fill(line, width, break_long_words=False,
                                     break_on_hyphens=False))
    return "\n".join(out)


def render(data):
    """Every table of the data dictionary as Markdown, by name (the table,
    a blank line and a paragraph saying how it was made).

    Examples
    --------
    >>> tables = render(load())
    >>> print(tables['cases'].splitlines()[0])
    | case | plant | max\\|e\\| (window) | peak \\|u\\| | δ̂ range |
    """
    tables = data.get('tables', {})
    out = {name: _wrap(_RENDER[name](table))
           for name, table in tables.items() if name in _RENDER}
    out.update({name: fn(tables[source])
                for name, (source, fn) in _ALSO.items() if source in tables})
    return out


def marked(text):
    """The marked tables of a Markdown text, by name (their bodies)."""
    return {m['name']: m['body'] for m in _MARK.finditer(text)}


def rewrite(text, rendered):
    """`text` with each marked table replaced by its rendering.

    Raises ValueError if `text` marks a table `rendered` lacks.
    """
    missing = sorted(set(marked(text)) - set(rendered))
    if missing:
        raise ValueError(f"text marks table(s) {missing} that the data file "
                         f"does not hold; its tables are {sorted(rendered)}")

    def body(m):
        return m.group(1) + rendered[m['name']] + m.group(4)
    return _MARK.sub(body, text)


def check(data, paths=(README,)):
    """Differences between the marked tables of `paths` and the data.

    Returns a list of messages, empty when every marked table equals its
    rendering; a file with no marked table is one message too.
    """
    rendered = render(data)
    problems = []
    for path in paths:
        path = pathlib.Path(path)
        text = path.read_text(encoding='utf-8')
        found = marked(text)
        if not found:
            problems.append(f"{path.name}: no marked table "
                            f"(<!-- report:NAME -->)")
        for name, body in found.items():
            if name not in rendered:
                problems.append(f"{path.name}: table {name!r} is not in the "
                                f"data file")
            elif body != rendered[name]:
                problems.append(f"{path.name}: table {name!r} differs from "
                                f"the data file; run python -m "
                                f"adsc_control.report --write-readme")
    return problems


# -- command line -------------------------------------------------------------

def build_parser():
    parser = argparse.ArgumentParser(
        prog='python -m adsc_control.report',
        description="Recompute README's tables of measured results into "
                    "the data file, render them into README, or check "
                    "README against the data file.")
    parser.add_argument('--tables', nargs='+', choices=TABLES,
                        metavar='NAME', help=f"recompute only these "
                        f"({', '.join(TABLES)}; default all)")
    parser.add_argument('--write-readme', action='store_true',
                        help="render the data file into README's marked "
                             "tables (no simulation)")
    parser.add_argument('--check', action='store_true',
                        help="exit 1 if README's marked tables differ from "
                             "the data file (no simulation)")
    parser.add_argument('--data', default=str(DATA), metavar='PATH',
                        help="the data file (default: the package's)")
    parser.add_argument('--readme', action='append', metavar='PATH',
                        help="a Markdown file (default: README.md, "
                             "docs/cases.md, docs/faults.md)")
    return parser


def main(argv=None):
    """Entry point of ``python -m adsc_control.report``."""
    args = build_parser().parse_args(argv)
    pages = [pathlib.Path(p) for p in (args.readme or PAGES)]
    if args.check:
        problems = check(load(args.data), pages)
        for p in problems:
            print(p, file=sys.stderr)
        if not problems:
            print(f"{', '.join(map(str, pages))}: every marked table equals "
                  f"the data file")
        return 1 if problems else 0
    if args.write_readme:
        rendered = render(load(args.data))
        for path in pages:
            text = path.read_text(encoding='utf-8')
            new = rewrite(text, rendered)
            if new != text:
                path.write_text(new, encoding='utf-8')
            print(f"{path}: {len(marked(new))} marked table(s) rendered")
        return 0
    data = load(args.data) if pathlib.Path(args.data).exists() else None
    data = compute(args.tables or TABLES, data,
                   progress=lambda name: print(f"computing {name} ...",
                                               flush=True))
    save(data, args.data)
    print(f"wrote {args.data}; render it with --write-readme")
    return 0


if __name__ == '__main__':
    sys.exit(main())
