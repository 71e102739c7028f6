"""How the figures of merit move with the solver tolerance.

A figure of merit of an adaptive loop (max|e| on a window, peak |u|, the
range of δ̂, when a run stalls) is a number computed from a numerical
solution: at a loose tolerance it reports the solver's error as much as
the loop. `convergence` runs one case at a sequence of tolerances and
tabulates every figure `adsc_control.metrics.case_metrics` reports, its
relative change to the tightest run and whether it has converged.
`figures_of_merit` is one such run, the figures flattened into named
numbers (the report and the fidelity tests use it).

pandas is imported only when `convergence` is called.
"""

import math
import numbers
import re

import numpy as np

from ._validate import positive_float

__all__ = ['convergence', 'figures_of_merit', 'flatten_metrics',
           'format_convergence', 'DEFAULT_RTOLS', 'REL_TOL', 'ABS_TOL']

#: The tolerances `convergence` runs by default (loosest first).
DEFAULT_RTOLS = (1e-3, 1e-5, 1e-7, 1e-9)

#: A figure has converged when its change to the tightest run is within
#: `REL_TOL` relative (1 %) or `ABS_TOL` absolute.
REL_TOL = 0.01
#: See `REL_TOL`: for a figure near 0 (δ̂'s minimum) an absolute change
#: of up to 1e-4 counts as converged.
ABS_TOL = 1e-4

_WINDOWED = re.compile(r'\w+\[[^,\]]+,[^,\]]+\]')

#: Keys of `case_metrics` that are not figures of merit.
#: (``stop_time`` is the last output time of a run that stopped; the
#: table's ``t_end`` is the time the solver stopped, and is always there.)
_NOT_FIGURES = ('success', 'windows', 'case', 'engine', 'figures',
                'message', 'wall_time_s', 'rhs_evaluations', 'points',
                'steps', 'stop_time', 'tolerance')


def _window_label(window):
    a, b = window
    return f"[{float(a):g},{float(b):g}]"


def _is_number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def flatten_metrics(metrics):
    """Every numeric figure of a `case_metrics` dict, under a flat name.

    Per window: ``'max_abs_e[a,b]'``, ``'rms_e[a,b]'`` (and any other
    number a window entry carries); a ``*_range`` pair becomes ``*_min``
    and ``*_max`` (``delta_hat_min``, ``delta_hat_max``); any other
    number keeps its key (``peak_abs_u``, ``control_energy``); a list of
    numbers gets ``[k]`` suffixes, a dict its keys joined by ``.``.
    ``success``, ``rhs_evaluations``, ``wall_time_s``, ``points``,
    ``stop_time`` and the run's other bookkeeping are left out: they are
    not figures of merit (`figures_of_merit` adds ``t_end``, the time a
    run reached).

    Parameters
    ----------
    metrics : dict
        From `adsc_control.metrics.case_metrics`.

    Returns
    -------
    dict of str to float

    Examples
    --------
    >>> flatten_metrics({'windows': [{'window': [0, 1], 'max_abs_e': 1.0,
    ...                               'rms_e': 0.5}],
    ...                  'peak_abs_u': 3.0, 'delta_hat_range': [0.0, 2.0],
    ...                  'success': True})
    ... # doctest: +NORMALIZE_WHITESPACE
    {'max_abs_e[0,1]': 1.0, 'rms_e[0,1]': 0.5, 'peak_abs_u': 3.0,
     'delta_hat_min': 0.0, 'delta_hat_max': 2.0}
    """
    if not isinstance(metrics, dict):
        raise TypeError(f"metrics must be a dict from case_metrics; got "
                        f"{type(metrics).__name__}")
    out = {}
    for row in metrics.get('windows', ()):
        label = _window_label(row['window'])
        for key, value in row.items():
            if key != 'window' and _is_number(value):
                out[f"{key}{label}"] = float(value)
    for key, value in metrics.items():
        if key in _NOT_FIGURES:
            continue
        _flatten_into(out, key, value)
    return out


def _flatten_into(out, key, value):
    if _is_number(value):
        out[key] = float(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            _flatten_into(out, f"{key}.{k}", v)
    elif isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if key.endswith('_range') and len(items) == 2 \
                and all(_is_number(v) for v in items):
            base = key[:-len('_range')]
            out[f"{base}_min"], out[f"{base}_max"] = map(float, items)
        else:
            for k, v in enumerate(items):
                _flatten_into(out, f"{key}[{k}]", v)


def _as_case(case):
    from .cases import PaperCase, paper_case
    if isinstance(case, PaperCase):
        return case
    if isinstance(case, numbers.Integral) and not isinstance(case, bool):
        return paper_case(int(case))
    raise TypeError(f"case must be a PaperCase (from paper_case) or a case "
                    f"number 1, 2, 3; got {case!r}")


def _default_windows(response, t_final):
    """The windows `case_metrics` uses by default, read from a run that
    finished (so that a change of its defaults is followed here)."""
    from .metrics import case_metrics
    return [tuple(row['window'])
            for row in case_metrics(response, t_final)['windows']]


def _metrics(response, t_final, windows):
    """`case_metrics` of a response that may have stopped early, flattened:
    windows it did not reach are left out (their figures become NaN in
    `convergence`)."""
    from .metrics import case_metrics
    t = np.asarray(response.time) if response is not None else np.empty(0)
    if t.size < 2:
        return {}
    if response.success:
        return flatten_metrics(case_metrics(response, t_final, windows))
    if windows is None:                     # case_metrics' defaults
        from . import metrics
        default = getattr(metrics, 'DEFAULT_WINDOWS', (
            (0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, None)))
        windows = [(a, t_final if b is None else b) for a, b in default]
    reached = [(a, b) for a, b in windows
               if b <= t[-1] + 1e-12 and ((t >= a) & (t <= b)).any()]
    whole = (float(t[0]), float(t[-1]))
    try:
        flat = flatten_metrics(case_metrics(response, t_final,
                                            reached or [whole]))
    except Exception:                       # a response with nothing usable
        return {}
    if not reached:                         # keep the run-wide figures only
        flat = {k: v for k, v in flat.items()
                if not k.endswith(_window_label(whole))}
    return flat


def _simulate(case, rtol, atol, engine, timepts, params, max_evaluations,
              record_steps=True):
    """(response or None, run record without figures)."""
    from .simulation import SimulationError
    try:
        response = case.simulate(timepts, engine=engine, params=params,
                                 max_evaluations=max_evaluations,
                                 solve_ivp_kwargs=dict(rtol=rtol, atol=atol),
                                 record_steps=record_steps)
        t_end, message = float(np.asarray(response.time)[-1]), None
    except SimulationError as exc:
        response, message = exc.response, str(exc)
        if exc.t is not None:
            t_end = float(exc.t)
        elif response is not None and len(response.time):
            t_end = float(np.asarray(response.time)[-1])
        else:
            t_end = math.nan
    evaluations = getattr(response, 'rhs_evaluations', None)
    return response, dict(rtol=rtol, atol=atol, engine=engine,
                          success=message is None, message=message,
                          t_end=t_end,
                          rhs_evaluations=None if evaluations is None
                          else int(evaluations))


def figures_of_merit(case, *, rtol=None, atol=None, engine='numba',
                     timepts=None, params=None, windows=None,
                     max_evaluations=1_000_000, record_steps=True):
    """One run of a case and its figures of merit, flattened.

    Parameters
    ----------
    case : PaperCase or int
        The case (a number builds `paper_case(number)`).
    rtol, atol : float, optional
        Solver tolerances (default `PaperCase.simulate`'s converged ones,
        rtol 1e-8, atol 1e-11: see `convergence`).
    engine : {'numba', 'python'}, optional
        Engine of `simulate` (default 'numba': its step sequence is its
        own, not that of the installed scipy release).
    timepts : array_like, optional
        Output times (default the case's, every 0.01 s).
    params : dict, optional
        Parameter values for the run.
    windows : sequence of (float, float), optional
        Windows of max|e| and RMS e (default those of `case_metrics`).
    max_evaluations : int, optional
        Budget of right-hand-side evaluations.
    record_steps : bool, optional
        Take the figures from the solver's accepted steps as well as the
        output times (default True; False: the output times alone, to
        show what sampling misses).

    Returns
    -------
    dict
        ``figures`` (name to float, see `flatten_metrics`, plus ``t_end``:
        the time reached, the stall or divergence time of a run that
        stopped), ``success``, ``message``, ``t_end``,
        ``rhs_evaluations``, ``rtol``, ``atol``, ``engine``. A run that
        fails does not raise: ``success`` is False and ``message`` says
        why.

    Examples
    --------
    >>> from adsc_control.convergence import figures_of_merit
    >>> run = figures_of_merit(1, rtol=1e-6, atol=1e-9)
    >>> run['success'], round(run['figures']['max_abs_e[10,20]'], 3)
    (True, 0.037)
    """
    from .cases import TOLERANCES
    case = _as_case(case)
    default = TOLERANCES['converged']
    rtol = positive_float("rtol", default['rtol'] if rtol is None else rtol)
    atol = positive_float("atol", default['atol'] if atol is None else atol)
    if timepts is None:
        timepts = case.timepts()
    response, run = _simulate(case, rtol, atol, engine, timepts, params,
                              max_evaluations, record_steps)
    run['figures'] = _metrics(response, case.t_final, windows)
    run['figures']['t_end'] = run['t_end']
    return run


def _rtols(rtols):
    if isinstance(rtols, (str, bytes)) or not hasattr(rtols, '__iter__'):
        raise TypeError(f"rtols must be a sequence of tolerances; got "
                        f"{rtols!r}")
    values = [positive_float(f"rtols[{k}]", r) for k, r in enumerate(rtols)]
    if len(set(values)) < 2:
        raise ValueError(f"rtols must hold at least two distinct "
                         f"tolerances; got {list(rtols)!r}")
    if len(set(values)) != len(values):
        raise ValueError(f"rtols must be distinct; got {list(rtols)!r}")
    return sorted(values, reverse=True)


def _relative(value, ref):
    if not (math.isfinite(value) and math.isfinite(ref)):
        return math.nan
    if ref == 0:
        return 0.0 if value == 0 else math.copysign(math.inf, value)
    return (value - ref) / abs(ref)


def _within(value, ref, rel_tol, abs_tol):
    if not (math.isfinite(value) and math.isfinite(ref)):
        return False
    return abs(value - ref) <= max(rel_tol * abs(ref), abs_tol)


def convergence(case, rtols=DEFAULT_RTOLS, *, engine='numba',
                atol_ratio=1e-3, timepts=None, params=None, windows=None,
                rel_tol=REL_TOL, abs_tol=ABS_TOL,
                max_evaluations=1_000_000):
    """Every figure of merit of a case at each solver tolerance.

    The same run (same case, engine, output times and parameters) is
    repeated at each relative tolerance ``rtol`` in `rtols`, with the
    absolute tolerance ``atol = rtol * atol_ratio`` (default
    ``rtol * 1e-3``). Each figure that
    `adsc_control.metrics.case_metrics` reports (see `flatten_metrics`),
    and ``t_end``, the time the run reached, is compared with its value
    at the tightest tolerance. A figure has *converged* when its value
    at the second-tightest tolerance is within `rel_tol` (1 %) relative
    or `abs_tol` (1e-4) absolute of the tightest.

    A run that fails (diverges, stalls, runs out of its budget) does not
    raise: its figures are those of what it computed (NaN for the
    windows it did not reach), its ``t_end`` the time it stopped, and its
    message is in ``table.attrs['runs']``.

    Parameters
    ----------
    case : PaperCase or int
        The case (a number builds `paper_case(number)`).
    rtols : sequence of float, optional
        Relative tolerances (default 1e-3, 1e-5, 1e-7, 1e-9), at least
        two; sorted loosest first.
    engine : {'numba', 'python'}, optional
        Engine of every run (default 'numba', compiled: about 0.1 s per
        Case 1 run once compiled).
    atol_ratio : float, optional
        ``atol / rtol`` of every run (default 1e-3).
    timepts : array_like, optional
        Output times (default the case's, every 0.01 s).
    params : dict, optional
        Parameter values of every run.
    windows : sequence of (float, float), optional
        Windows of max|e| and RMS e (default those of `case_metrics`).
    rel_tol, abs_tol : float, optional
        The test of convergence (default 1 % and 1e-4).
    max_evaluations : int, optional
        Budget of right-hand-side evaluations per run.

    Returns
    -------
    pandas.DataFrame
        One row per figure (index ``figure``); columns, a two-level
        index: ``('value', rtol)`` the figure at each tolerance,
        ``('rel_change', rtol)`` its relative change to the tightest
        (0 at the tightest), ``('converged', '')`` the flag, and
        ``('converged_at', '')`` the loosest tolerance from which every
        tighter one is within the test of the tightest (NaN if none).
        ``table.attrs`` holds ``runs`` (per tolerance: ``rtol``,
        ``atol``, ``engine``, ``success``, ``t_end``, ``message``,
        ``rhs_evaluations``), ``case``, ``rel_tol`` and ``abs_tol``.

    Examples
    --------
    At the default rtol 1e-3 of scipy, Case 1's δ̂ dips to -0.23; at 1e-6
    to -0.026. The tracking error has converged at either:

    >>> import adsc_control as ac
    >>> table = ac.convergence(1, rtols=(1e-3, 1e-6))
    >>> table.loc['delta_hat_min', 'value'].round(3).tolist()
    [-0.231, -0.026]
    >>> bool(table.loc['max_abs_e[10,20]', ('converged', '')])
    True
    >>> table.attrs['runs'][0]['atol']
    1e-06
    """
    import pandas as pd
    case = _as_case(case)
    rtols = _rtols(rtols)
    atol_ratio = positive_float("atol_ratio", atol_ratio)
    rel_tol = positive_float("rel_tol", rel_tol)
    abs_tol = positive_float("abs_tol", abs_tol)
    if timepts is None:
        timepts = case.timepts()
    done = [_simulate(case, rtol, rtol * atol_ratio, engine, timepts,
                      params, max_evaluations) for rtol in rtols]
    if windows is None:             # those of case_metrics, for every run
        windows = next((_default_windows(resp, case.t_final)
                        for resp, run in done if run['success']), None)
    runs = []
    for response, run in done:
        run['figures'] = _metrics(response, case.t_final, windows)
        run['figures']['t_end'] = run['t_end']
        runs.append(run)
    del done
    names = _figure_names(runs, windows)
    values = np.array([[run['figures'].get(name, math.nan) for run in runs]
                       for name in names], dtype=float).reshape(
                           len(names), len(runs))
    ref = values[:, -1]
    rel = np.array([[_relative(v, r) for v in row]
                    for row, r in zip(values, ref)]).reshape(values.shape)
    ok = np.array([[_within(v, r, rel_tol, abs_tol) for v in row]
                   for row, r in zip(values, ref)]).reshape(values.shape)
    converged = ok[:, -2] if len(runs) > 1 else np.zeros(len(names), bool)
    converged_at = []
    for row in ok:
        at = math.nan
        for k in range(len(runs) - 2, -1, -1):
            if not row[k] or not row[-1]:
                break
            at = rtols[k]
        converged_at.append(at)
    columns = pd.MultiIndex.from_tuples(
        [('value', r) for r in rtols] + [('rel_change', r) for r in rtols]
        + [('converged', ''), ('converged_at', '')], names=[None, 'rtol'])
    data = [list(v) + list(c) + [bool(f), a]
            for v, c, f, a in zip(values, rel, converged, converged_at)]
    table = pd.DataFrame(data, index=pd.Index(names, name='figure'),
                         columns=columns)
    table['converged'] = table['converged'].astype(bool)
    table.attrs.update(
        case=case.number, engine=engine, atol_ratio=atol_ratio,
        rel_tol=rel_tol, abs_tol=abs_tol,
        runs=[{k: run[k] for k in ('rtol', 'atol', 'engine', 'success',
                                   't_end', 'message', 'rhs_evaluations')}
              for run in runs])
    return table


def _parse_window(name):
    a, b = name[name.index('[') + 1:-1].split(',')
    return float(a), float(b)


def _figure_names(runs, windows=None):
    """Names of every figure of the runs (windows first, max|e| first,
    then the run-wide figures in the order of the first run that has
    each, t_end last); every figure of every window in `windows`, even
    one that no run reached."""
    names = []
    for run in runs:
        for name in run['figures']:
            if name not in names and name != 't_end':
                names.append(name)
    windowed = [n for n in names if _WINDOWED.fullmatch(n)]
    keys = sorted({n.split('[')[0] for n in windowed}) or ['max_abs_e',
                                                           'rms_e']
    for w in windows or ():
        for key in keys:
            name = f"{key}{_window_label(w)}"
            if name not in windowed:
                windowed.append(name)
    rest = [n for n in names if n not in windowed]
    windowed.sort(key=lambda n: (n.split('[')[0] != 'max_abs_e',
                                 n.split('[')[0], _parse_window(n)))
    return windowed + rest + ['t_end']


def format_convergence(table):
    """Render a `convergence` table as text (the CLI prints this).

    One line per figure: its value at each tolerance, the relative change
    of each looser one to the tightest (``rel``, a fraction), and from
    which tolerance it has converged; under it, each run's evaluations
    and any failure.

    Examples
    --------
    >>> import adsc_control as ac
    >>> from adsc_control.convergence import format_convergence
    >>> print(format_convergence(ac.convergence(1)))     # doctest: +SKIP
    """
    rtols = list(table['value'].columns)
    runs = table.attrs.get('runs', [])
    head = f"{'figure':<20}" + "".join(f" {f'rtol {r:.0e}':>12}"
                                       for r in rtols) \
        + "".join(f" {f'rel {r:.0e}':>10}" for r in rtols[:-1]) \
        + "  converged"
    case = table.attrs.get('case')
    engine = table.attrs.get('engine')
    ratio = table.attrs.get('atol_ratio')
    lines = []
    if case is not None:
        lines.append(f"case {case}: figures of merit by solver tolerance "
                     f"({engine} engine, atol = rtol * {ratio:g}); "
                     f"converged: within "
                     f"{table.attrs['rel_tol'] * 100:g} % or "
                     f"{table.attrs['abs_tol']:g} of rtol "
                     f"{rtols[-1]:.0e}")
    lines.append(head)
    for name, row in table.iterrows():
        cells = "".join(f" {_num(row[('value', r)]):>12}" for r in rtols)
        changes = "".join(f" {_pct(row[('rel_change', r)]):>10}"
                          for r in rtols[:-1])
        at = row[('converged_at', '')]
        flag = (f"yes, from {at:.0e}" if row[('converged', '')]
                and math.isfinite(at) else "no")
        lines.append(f"{name:<20}{cells}{changes}  {flag}")
    for run in runs:
        status = "ok" if run['success'] else \
            f"stopped at t = {run['t_end']:.4g} s: {run['message']}"
        lines.append(f"  rtol {run['rtol']:.0e}, atol {run['atol']:.0e}: "
                     f"{run['rhs_evaluations']} evaluations, {status}")
    return "\n".join(lines)


def _num(value):
    return 'nan' if not math.isfinite(value) else f"{value:.6g}"


def _pct(value):
    if not math.isfinite(value):
        return 'nan' if value != value else ('+inf' if value > 0 else '-inf')
    return f"{value:+.1e}" if value else "0"
