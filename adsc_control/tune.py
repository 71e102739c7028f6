"""Note 7 as a tool: a multi-objective design search.

The paper's bound (60), lim |e_1| <= sqrt(2 P_1) with P_1 = P_0 / (2φ),
ties the ultimate tracking error to the design: larger gains c_i and
faster filters (smaller τ_i) admit a larger decay rate φ through the
conditions (51)-(53), a smaller smoothing constant ϑ shrinks the term
0.2785 n ϑ of P_0; Note 7 adds that the parameters could be found "by
introducing the optimization method". What the bound leaves out is the
price: a faster, stiffer loop commands a larger control. `tune` measures
that trade-off on the simulated loop: it runs trials of the design
through `adsc_control.sweep` (the compiled engine, on a process pool, a
dask cluster or any executor) and returns every trial as a row, with the
Pareto front of the chosen objectives flagged, and a figure of the front.

The search: the case's own design (the paper's, for a `paper_case`),
then a scrambled Latin hypercube (`scipy.stats.qmc.LatinHypercube`) over
the space, then rounds of local refinement around the current front
(see `tune`).
"""

import inspect
import math
import numbers
import re
import time
import warnings
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

import control

from .cases import PaperCase
from .exceptions import AdscWarning, ParameterWarning
from .metrics import DEFAULT_WINDOWS
from .simulation import check_param_keys, param_keys
from .sweeps.driver import own_executor

__all__ = ['tune', 'pareto_front', 'front_figure', 'TuneResult',
           'OBJECTIVES', 'DEFAULT_SPACE', 'FAMILIES', 'default_window']

#: What a trial measures, each to be minimised: ``max_abs_e`` and
#: ``rms_e`` on the objective window, ``control_energy`` (∫u² dt) and
#: ``peak_abs_u`` (max |u|) over the whole run.
OBJECTIVES = ('max_abs_e', 'rms_e', 'control_energy', 'peak_abs_u')

#: The space searched when none is given: Note 7's three knobs.
DEFAULT_SPACE = {'c1': (1.0, 10.0), 'vartheta': (0.01, 1.0),
                 'tau': (0.005, 0.05)}

#: Family keys: one value for every indexed parameter of the family
#: (``'tau'`` sets tau2 .. taun, ``'theta0'`` every entry of theta1_0 ..
#: thetan_0), as the `paper_case` overrides of the same names.
FAMILIES = {'c': r'c(\d+)', 'eps': r'eps(\d+)', 'eta': r'eta(\d+)',
            'Phi': r'Phi(\d+)', 'tau': r'tau(\d+)',
            'theta0': r'theta(\d+)_0'}

#: Default right-hand-side budget of one trial: the trials of Case 1
#: over 20 s that run to the end need 5 000 to 130 000 evaluations at
#: the default tolerance ('scipy'); a design that would need more (a
#: loop chattering at a tiny step) is a failed row.
MAX_EVALUATIONS = 200_000

#: Default solver tolerances of the search (see `tune`).
TOLERANCE = 'scipy'
#: How many times `max_evaluations` a confirmation at 'converged' may
#: use (it needs about 8 times the evaluations of 'scipy').
CONFIRM_FACTOR = 10

_LABELS = {'max_abs_e': 'max |e| on [{a:g}, {b:g}] s',
           'rms_e': 'RMS e on [{a:g}, {b:g}] s',
           'control_energy': '∫u² dt over [{t0:g}, {T:g}] s',
           'peak_abs_u': 'peak |u| over [{t0:g}, {T:g}] s'}
_INITIAL_SHARE = 0.4        # of the budget after the case's own design
_SIGMA = (0.2, 0.02)        # refinement steps, first and last round
_AUGMENT = 0.05             # of the augmented Chebyshev scalarisation


class TuneResult(NamedTuple):
    """What `tune` returns: the trials and the figure of their front."""

    #: pandas.DataFrame, one row per trial (see `tune`).
    table: object
    #: matplotlib.figure.Figure from `front_figure`, or None.
    figure: object


class _Dim(NamedTuple):
    name: str
    lo: float
    hi: float
    scale: str
    targets: tuple          # the parameter keys it sets


def default_window(t_final):
    """The objective window of a run to `t_final`: the last of
    `adsc_control.metrics.DEFAULT_WINDOWS` that starts before it.

    [10, T] s for the paper's 20 s runs (after the transient and the
    fault's onset at 5 s), [5, T] for 5 < T <= 10, [1, T] for
    1 < T <= 5, [0, T] below.

    Examples
    --------
    >>> default_window(20.0), default_window(3.0)
    ((10.0, 20.0), (1.0, 3.0))
    """
    t_final = float(t_final)
    starts = [a for a, _ in DEFAULT_WINDOWS if a < t_final]
    return (float(starts[-1]) if starts else 0.0, t_final)


def pareto_front(values):
    """Which rows of a table of objectives are Pareto-optimal.

    Every objective is minimised. Row i is on the front if all its values
    are finite and no other row with finite values dominates it (is <= in
    every objective and < in one); a row with a NaN or an infinity is
    never on the front. Equal rows do not dominate each other.

    Parameters
    ----------
    values : array_like, shape (n, k) or (n,)
        n trials, k objectives (one objective for a 1-D array).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)

    Examples
    --------
    >>> pareto_front([[1, 2], [2, 1], [2, 2], [float('nan'), 0]])
    array([ True,  True, False, False])
    """
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2:
        raise ValueError(f"values must be a 2-d array (trials x "
                         f"objectives); got shape {values.shape}")
    finite = np.isfinite(values).all(axis=1)
    front = np.zeros(len(values), dtype=bool)
    index = np.flatnonzero(finite)
    points = values[index]
    dominated = np.zeros(len(points), dtype=bool)
    block = max(1, 2 ** 22 // max(1, points.size))
    for start in range(0, len(points), block):
        mine = points[start:start + block, None, :]
        le = (points[None, :, :] <= mine).all(axis=2)
        lt = (points[None, :, :] < mine).any(axis=2)
        dominated[start:start + block] = (le & lt).any(axis=1)
    front[index] = ~dominated
    return front


# -- arguments ----------------------------------------------------------------

def _system(case):
    """(case, system, t0, T, name): the case normalised for `sweep`."""
    from .sweeps import ClosedLoop
    if isinstance(case, tuple) and len(case) == 3:
        case = ClosedLoop(*case)
    if isinstance(case, PaperCase):
        t = case.timepts()
        return case, case.closed_loop, float(t[0]), float(t[-1]), \
            case.number
    if isinstance(case, ClosedLoop):
        if not isinstance(case.system, control.NonlinearIOSystem):
            raise TypeError(f"case.system must be a control."
                            f"NonlinearIOSystem; got {case.system!r}")
        t = np.asarray(case.timepts, dtype=float).ravel()
        if t.size < 2:
            raise ValueError(f"case.timepts must hold at least two times; "
                             f"got {case.timepts!r}")
        return case, case.system, float(t[0]), float(t[-1]), None
    raise TypeError(f"case must be a PaperCase (paper_case(1)), a "
                    f"ClosedLoop or a tuple (system, initial_state, "
                    f"timepts); got {type(case).__name__}")


def _defaults(system):
    """Every parameter's value in `system`, merged as python-control
    merges them (an enclosing system's params override a block's)."""
    values = {}

    def walk(sys, outer):
        if isinstance(sys, control.InterconnectedSystem):
            for sub in sys.syslist:
                walk(sub, {**sys.params, **outer})
        else:
            values.update({**sys.params, **outer})

    walk(system, dict(system.params))
    return values


def _targets(name, keys):
    """The parameter keys a space key sets: itself, or a family's."""
    if name in keys:
        return (name,)
    pattern = FAMILIES.get(name)
    if pattern is not None:
        found = [k for k in keys if re.fullmatch(pattern, k)]
        if found:
            return tuple(sorted(found, key=lambda k: int(
                re.fullmatch(pattern, k).group(1))))
    return ()


def _space(space, system):
    if space is None:
        space = DEFAULT_SPACE
    if not isinstance(space, Mapping):
        raise TypeError(f"space must be a dict {{key: (low, high)}}; got "
                        f"{space!r}")
    if not space:
        raise ValueError("space must name at least one parameter; got an "
                         "empty dict")
    keys = param_keys(system)
    dims, taken = [], {}
    for name, bounds in space.items():
        if not isinstance(name, str):
            raise TypeError(f"space keys must be parameter names (str); "
                            f"got {name!r}")
        targets = _targets(name, keys)
        if not targets:
            families = [f for f in FAMILIES if _targets(f, keys)]
            try:
                check_param_keys(system, {name: None}, what="space")
            except ValueError as exc:
                raise ValueError(f"{exc}; space also takes the family keys "
                                 f"{families} (one value for all of "
                                 f"them)") from None
        for key in targets:
            if key in taken:
                raise ValueError(f"space sets {key!r} twice: through "
                                 f"{taken[key]!r} and {name!r}")
            taken[key] = name
        dims.append(_Dim(name, *_bounds(name, bounds), targets))
    return dims


def _bounds(name, bounds):
    where = f"space[{name!r}]"
    if isinstance(bounds, (str, bytes, Mapping)) or not hasattr(
            bounds, '__len__') or len(bounds) not in (2, 3):
        raise TypeError(f"{where} must be a pair (low, high) or a triple "
                        f"(low, high, 'log' or 'lin'); got {bounds!r}")
    lo, hi = bounds[0], bounds[1]
    for value in (lo, hi):
        if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, numbers.Real):
            raise TypeError(f"{where} bounds must be real numbers; got "
                            f"{bounds!r}")
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{where} must be finite bounds with low < high; "
                         f"got {bounds!r}")
    scale = bounds[2] if len(bounds) == 3 else ('log' if lo > 0 else 'lin')
    if scale not in ('log', 'lin'):
        raise ValueError(f"{where}: the scale must be 'log' or 'lin'; got "
                         f"{scale!r}")
    if scale == 'log' and lo <= 0:
        raise ValueError(f"{where}: a 'log' scale needs low > 0; got "
                         f"{bounds!r}")
    return lo, hi, scale


def _objectives(objectives):
    if isinstance(objectives, str):
        objectives = (objectives,)
    try:
        objectives = tuple(objectives)
    except TypeError:
        raise TypeError(f"objectives must be a sequence of names from "
                        f"{list(OBJECTIVES)}; got {objectives!r}") from None
    bad = [o for o in objectives if o not in OBJECTIVES]
    if bad or not objectives:
        raise ValueError(f"objectives must be names from "
                         f"{list(OBJECTIVES)}; got {list(objectives)!r}")
    if len(set(objectives)) != len(objectives):
        raise ValueError(f"objectives must not repeat a name; got "
                         f"{list(objectives)!r}")
    return objectives


def _integer(name, value, minimum):
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, numbers.Integral):
        raise TypeError(f"{name} must be an integer; got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be at least {minimum}; got "
                         f"{value!r}")
    return int(value)


def _window(window, t0, T):
    if window is None:
        a, b = default_window(T)
        return max(a, t0), b
    try:
        a, b = (float(v) for v in window)
    except (TypeError, ValueError):
        raise TypeError(f"window must be a pair (start, end) in seconds; "
                        f"got {window!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and t0 <= a < b <= T):
        raise ValueError(f"window must satisfy {t0:g} <= start < end <= "
                         f"{T:g} s (the run's span); got {window!r}")
    return a, b


# -- the search ---------------------------------------------------------------

def _to_value(dim, unit):
    if dim.scale == 'log':
        return float(math.exp(math.log(dim.lo) + unit * (
            math.log(dim.hi) - math.log(dim.lo))))
    return float(dim.lo + unit * (dim.hi - dim.lo))


def _to_unit(dim, value):
    if not np.isfinite(value) or (dim.scale == 'log' and value <= 0):
        return math.nan
    if dim.scale == 'log':
        return (math.log(value) - math.log(dim.lo)) / (
            math.log(dim.hi) - math.log(dim.lo))
    return (value - dim.lo) / (dim.hi - dim.lo)


def _base_value(dim, defaults):
    """The case's own value of a space key (or NaN).

    NaN where a family's entries differ (Case 1's c = (2.7, 1.5, 1.0)
    under 'c')."""
    found = [np.asarray(defaults.get(k, np.nan), dtype=float).ravel()
             for k in dim.targets]
    flat = np.concatenate(found) if found else np.array([np.nan])
    if flat.size and np.all(flat == flat[0]):
        return float(flat[0])
    return math.nan


def _scenario(dims, values, defaults):
    scenario = {}
    for dim, value in zip(dims, values):
        for key in dim.targets:
            shape = np.shape(defaults.get(key, 0.0))
            scenario[key] = value if shape == () else np.full(shape, value)
    return scenario


def _latin(d, n, seed):
    from scipy.stats import qmc
    params = inspect.signature(qmc.LatinHypercube).parameters
    key = 'rng' if 'rng' in params else 'seed'
    return qmc.LatinHypercube(d, scramble=True, **{key: seed}).random(n)


def _reflect(x):
    """Fold points into [0, 1] (a mirror at each face)."""
    x = np.mod(x, 2.0)
    return np.where(x > 1.0, 2.0 - x, x)


def _scaled(values):
    """Each objective on [0, 1] over the finite trials (log10 where
    positive: the figures span decades)."""
    out = np.full(values.shape, np.nan)
    for j in range(values.shape[1]):
        column = values[:, j]
        ok = np.isfinite(column)
        if not ok.any():
            continue
        v = column[ok]
        if np.all(v > 0):
            v = np.log10(v)
        span = v.max() - v.min()
        out[ok, j] = (v - v.min()) / span if span > 0 else 0.0
    return out


def _children(rng, units, values, n, sigma):
    """n new points around the front: for each, a random weighting of
    the objectives picks the trial that minimises the augmented Chebyshev
    scalarisation (a point of the front), and a Gaussian step of `sigma`
    (in the unit cube) moves off it. With no finite trial yet: a fresh
    uniform point."""
    d = units.shape[1]
    usable = np.isfinite(values).all(axis=1) & np.isfinite(units).all(
        axis=1) & (units >= 0).all(axis=1) & (units <= 1).all(axis=1)
    if not usable.any():
        return rng.random((n, d))
    scaled = _scaled(values[usable])
    parents = units[usable]
    out = np.empty((n, d))
    for i in range(n):
        w = rng.dirichlet(np.ones(values.shape[1]))
        score = (w * scaled).max(axis=1) + _AUGMENT * (w * scaled).sum(axis=1)
        parent = parents[int(np.argmin(score))]
        out[i] = _reflect(parent + sigma * rng.standard_normal(d))
    return out


def _split(total, parts):
    parts = max(1, min(parts, total))
    base, extra = divmod(total, parts)
    return [base + (k < extra) for k in range(parts)] if total else []


def _run(case, scenarios, window, options):
    from .sweeps import sweep
    table = sweep(case, scenarios, progress=False, windows=[window],
                  **options)
    a, b = window
    figures = {'max_abs_e': table[f'max_abs_e_{a:g}_{b:g}'],
               'rms_e': table[f'rms_e_{a:g}_{b:g}'],
               'control_energy': table['control_energy'],
               'peak_abs_u': table['peak_abs_u']}
    ok = table['success'].to_numpy(dtype=bool)
    rows = []
    for k in range(len(table)):
        row = {name: float(col.iloc[k]) if ok[k] else math.nan
               for name, col in figures.items()}
        row.update(success=bool(ok[k]),
                   message=str(table['message'].iloc[k]),
                   t_end=float(table['t_end'].iloc[k]),
                   evaluations=int(table['evaluations'].iloc[k]))
        rows.append(row)
    return rows


def _front(results, objectives):
    values = np.array([[row[o] for o in objectives] for row in results])
    ok = np.array([row['success'] for row in results], dtype=bool)
    return pareto_front(values) & ok


def _confirm(case, scenarios, results, objectives, window, options,
             confirm, bar):
    """Measure the case's own design and the front's trials again at
    `confirm`, in place, until every trial on the front is confirmed;
    return their indices."""
    done = set()
    if confirm is None:
        return done
    again = dict(options, tolerance=confirm, max_evaluations=min(
        10 ** 9, CONFIRM_FACTOR * options['max_evaluations']))
    if bar is not None:
        bar.set_description('tune: confirming the front')
    first = True
    while True:
        todo = [k for k in np.flatnonzero(_front(results, objectives))
                if k not in done]
        if first:           # the case's own design, to compare with
            todo = sorted(set(todo) | {0})
            first = False
        if not todo:
            return done
        rows = _run(case, [scenarios[k] for k in todo], window, again)
        for k, row in zip(todo, rows):
            if not row['success']:
                row['message'] = f"at tolerance {confirm!r}: " + \
                    row['message']
            results[k] = row
            done.add(int(k))


def tune(case, space=None, objectives=('max_abs_e', 'control_energy'), *,
         budget=500, seed=0, window=None, rounds=8, engine='numba',
         executor=None, max_evaluations=MAX_EVALUATIONS,
         tolerance=TOLERANCE, confirm='converged', progress=True,
         plot=True):
    """Search design parameters for the error/effort trade-off.

    Trial 0 is the case's own design (the paper's, for a `paper_case`);
    then a scrambled Latin hypercube over the space (40 % of the rest of
    the budget, at least two points per dimension); then `rounds`
    rounds of refinement around the current Pareto front, their steps
    shrinking from 0.2 to 0.02 of each range: each new trial starts from
    the trial that minimises a randomly weighted (Dirichlet) augmented
    Chebyshev scalarisation of the objectives, each scaled to [0, 1]
    over the trials so far (log10 where positive), a point of the front,
    and moves off it by a Gaussian step, mirrored into the space. Each
    batch runs through `adsc_control.sweep` at once. Last, the case's
    own design and the trials of the front are measured again at the
    `confirm` tolerance, until every trial on the front has been (a few
    more rows may join it).

    Parameters
    ----------
    case : PaperCase or ClosedLoop or tuple
        What `adsc_control.sweep` takes: ``paper_case(1)``, or
        ``ClosedLoop(system, x0, timepts)``.
    space : dict, optional
        ``{key: (low, high)}`` or ``{key: (low, high, scale)}``: a
        parameter key of the loop (``c1``, ``tau3``, ``vartheta``, ``mu``,
        ...; `adsc_control.param_keys`) or a family key of `FAMILIES`
        (``'c'``, ``'tau'``, ``'eps'``, ``'eta'``, ``'Phi'``,
        ``'theta0'``: one value for every member). Sampled uniformly in
        log(value) (``'log'``, the default for low > 0: the gains and time
        constants act multiplicatively) or in value (``'lin'``). Default
        `DEFAULT_SPACE`: c1 on [1, 10], ϑ on [0.01, 1], τ on [0.005,
        0.05] s.
    objectives : sequence of str, optional
        Names from `OBJECTIVES` to minimise (default max|e| on `window`
        and ∫u² dt).
    budget : int, optional
        Number of trials, the case's own design included (default 500).
    seed : int, optional
        Seed of the search: the same seed gives the same table.
    window : (float, float), optional
        Where max|e| and RMS e are measured, in seconds (default
        `default_window`: [10, T] for the paper's 20 s runs, after the
        initial transient and the fault's onset). ∫u² dt and peak |u|
        are over the whole run.
    rounds : int, optional
        Rounds of refinement (default 8).
    engine : {'numba', 'python'}, optional
        Simulation engine of the sweeps (default 'numba').
    executor : concurrent.futures.Executor or int, optional
        Where the trials run: any Executor (a dask client's
        ``client.get_executor()``, `SerialExecutor`), a number of worker
        processes, or None (default): a pool over every core, made once
        for the whole search.
    max_evaluations : int, optional
        Right-hand-side budget of one trial (default 200 000); a design
        that would need more is a failed row.
    tolerance : {'scipy', 'converged'}, optional
        Solver tolerances of the search, as `sweep`'s. Default 'scipy'
        (solve_ivp's rtol 1e-3, atol 1e-6): 5 to 8 times fewer
        evaluations than 'converged'. On Case 1 max|e| on the window
        agrees with the converged figure to within 1 %, but ∫u² dt of a
        design with a small ϑ and τ, whose control chatters, comes out
        up to 6 times too large (and 5 to 10 % off for the paper's).
    confirm : {'converged', 'scipy'} or None, optional
        Tolerances at which the case's own design and the trials of the
        front are measured again (default 'converged', with
        `CONFIRM_FACTOR` times `max_evaluations`); their figures replace
        the search's, the front is taken again, and so on until every
        trial on it is confirmed. These runs do not count in `budget`.
        None: none (every figure at `tolerance`).
    progress : bool, optional
        Show a tqdm bar over the trials.
    plot : bool, optional
        Draw the front (`front_figure`); False: ``figure`` is None.

    Returns
    -------
    TuneResult
        ``(table, figure)``. `table`: one row per trial (index
        ``trial``): ``origin`` ('paper' for a PaperCase's own design,
        'given' for a ClosedLoop's, 'initial', 'refine'), ``round`` (0
        for the first two), one column per space key (NaN for the
        case's own design where a family's members differ), then
        ``max_abs_e``, ``rms_e``, ``control_energy``, ``peak_abs_u``
        (NaN for a failed trial), ``success``, ``message`` (why a trial
        failed), ``t_end`` (where its run stopped), ``evaluations``,
        ``tolerance`` (of the row's figures: `confirm` for a confirmed
        trial) and ``pareto``. ``table.attrs`` holds the case, ``t_final``,
        ``window``, ``objectives``, ``space``, ``budget``, ``seed``,
        ``engine``, ``tolerance``, ``confirm``, ``confirmed`` (how many
        trials were) and ``wall_time_s``.

    Raises
    ------
    ValueError, TypeError
        At the call, before any run: an unknown space key (the closest
        valid ones are named), bounds that are not finite with low <
        high, an unknown objective, a budget below 1, a window outside
        the run.

    Notes
    -----
    A trial that diverges, stalls or runs out of `max_evaluations` is a
    row with ``success`` False, NaN figures and the reason in
    ``message``; it is never on the front. The case's own design may lie
    outside the space; it is a trial all the same (and may be on the
    front), but no refinement starts from it.

    Examples
    --------
    >>> import adsc_control as ac
    >>> from adsc_control.tune import tune
    >>> table, fig = tune(ac.paper_case(1, t_final=2.0),
    ...                   {'c1': (2.0, 4.0)}, budget=3, seed=0,
    ...                   executor=ac.SerialExecutor(), progress=False,
    ...                   plot=False)
    >>> list(table.origin), table.attrs['window']
    (['paper', 'initial', 'initial'], (1.0, 2.0))
    """
    case, system, t0, T, number = _system(case)
    dims = _space(space, system)
    objectives = _objectives(objectives)
    budget = _integer("budget", budget, 1)
    seed = _integer("seed", seed, 0)
    rounds = _integer("rounds", rounds, 1)
    window = _window(window, t0, T)
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be True or False; got "
                        f"{progress!r}")
    if not isinstance(plot, bool):
        raise TypeError(f"plot must be True or False; got {plot!r}")
    max_evaluations = _integer("max_evaluations", max_evaluations, 1)
    from .cases import TOLERANCES
    for name, value in (('tolerance', tolerance), ('confirm', confirm)):
        if value not in TOLERANCES and not (name == 'confirm'
                                            and value is None):
            raise ValueError(f"{name} must be one of {list(TOLERANCES)}"
                             f"{' or None' if name == 'confirm' else ''}; "
                             f"got {value!r}")
    if confirm == tolerance:
        confirm = None
    options = dict(engine=engine, max_evaluations=max_evaluations,
                   tolerance=tolerance)
    defaults = _defaults(system)
    origin_name = 'paper' if number is not None else 'given'
    base = [_base_value(dim, defaults) for dim in dims]
    outside = [f"{dim.name}={v:g}" for dim, v in zip(dims, base)
               if np.isfinite(v) and not dim.lo <= v <= dim.hi]
    if outside:
        warnings.warn(f"the case's own design lies outside the space "
                      f"({', '.join(outside)}): it is a trial all the same, "
                      f"but no refinement starts from it", ParameterWarning,
                      stacklevel=2)

    d = len(dims)
    rest = budget - 1
    n_initial = min(rest, max(2 * d, math.ceil(_INITIAL_SHARE * rest)))
    batches = [n_initial] + _split(rest - n_initial, rounds)
    stream = np.random.SeedSequence(seed)
    lhs_seed, refine_seed = stream.spawn(2)
    rng = np.random.default_rng(refine_seed)

    units = np.array([[_to_unit(dim, v) for dim, v in zip(dims, base)]])
    values = np.array([base])
    origin, round_of = [origin_name], [0]
    if n_initial:
        first = _latin(d, n_initial, int(lhs_seed.generate_state(1)[0]))
        units = np.vstack([units, first])
        values = np.vstack([values, [[_to_value(dim, u) for dim, u in
                                      zip(dims, point)] for point in first]])
        origin += ['initial'] * n_initial
        round_of += [0] * n_initial

    pool, owned = own_executor(executor)
    options['executor'] = pool
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=budget, desc='tune', unit='trial')
    start = time.perf_counter()
    results = []
    try:
        scenarios = [{}] + [_scenario(dims, v, defaults) for v in values[1:]]
        results += _run(case, scenarios, window, options)
        if bar is not None:
            bar.update(len(scenarios))
        sigmas = np.geomspace(*_SIGMA, num=max(1, len(batches) - 1))
        for r, n in enumerate(batches[1:], start=1):
            measured = np.array([[row[o] for o in objectives]
                                 for row in results])
            new = _children(rng, units, measured, n, sigmas[r - 1])
            new_values = np.array([[_to_value(dim, u) for dim, u in
                                    zip(dims, point)] for point in new])
            batch = [_scenario(dims, v, defaults) for v in new_values]
            scenarios += batch
            results += _run(case, batch, window, options)
            units = np.vstack([units, new])
            values = np.vstack([values, new_values])
            origin += ['refine'] * n
            round_of += [r] * n
            if bar is not None:
                bar.update(n)
        confirmed = _confirm(case, scenarios, results, objectives, window,
                             options, confirm, bar)
    finally:
        if bar is not None:
            bar.close()
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)
    wall = time.perf_counter() - start
    for k, row in enumerate(results):
        row['tolerance'] = confirm if k in confirmed else tolerance
    table = _table(dims, values, origin, round_of, results, objectives)
    table.attrs.update(
        case=system.name if number is None else number, t_start=t0,
        t_final=T,
        window=window, objectives=objectives,
        space={dim.name: (dim.lo, dim.hi, dim.scale) for dim in dims},
        budget=budget, seed=seed, engine=engine, tolerance=tolerance,
        confirm=confirm, confirmed=len(confirmed), wall_time_s=wall)
    if not table['pareto'].any():
        warnings.warn(f"no trial of the {budget} ran to the end with finite "
                      f"objectives: the front is empty (see the 'message' "
                      f"column)", AdscWarning, stacklevel=2)
    figure = front_figure(table) if plot else None
    return TuneResult(table, figure)


def _table(dims, values, origin, round_of, results, objectives):
    import pandas as pd
    frame = pd.DataFrame({'origin': origin, 'round': round_of})
    for j, dim in enumerate(dims):
        frame[dim.name] = values[:, j]
    rows = pd.DataFrame.from_records(results)
    frame = pd.concat([frame, rows], axis=1)
    frame['pareto'] = pareto_front(frame[list(objectives)].to_numpy(
        dtype=float)) & frame['success'].to_numpy(dtype=bool)
    frame.index = pd.RangeIndex(len(frame), name='trial')
    return frame


# -- the figure ---------------------------------------------------------------

def _units(number):
    from .figures import UNITS
    units = UNITS.get(number)
    if units is None:
        return '', '', ''
    e, u = units['y'], units['u']
    e = ' (-)' if e == 'dimensionless' else f' ({e})'
    energy = ' (s)' if u == 'dimensionless' else (
        f' ({u}² s)' if ' ' not in u else f' (({u})² s)')
    peak = ' (-)' if u == 'dimensionless' else f' ({u})'
    return e, energy, peak


def _label(name, attrs):
    a, b = attrs['window']
    T = attrs['t_final']
    case = attrs.get('case')
    number = case if isinstance(case, int) else None
    units = _units(number) if number is not None else ('', '', '')
    unit = {'max_abs_e': units[0], 'rms_e': units[0],
            'control_energy': units[1], 'peak_abs_u': units[2]}[name]
    t0 = attrs.get('t_start', 0.0)
    return _LABELS[name].format(a=a, b=b, t0=t0, T=T) + unit


def _axes_of(objectives):
    objectives = list(objectives)
    if len(objectives) >= 2:
        x, y = objectives[1], objectives[0]
    elif objectives[0] == 'control_energy':
        x, y = 'control_energy', 'max_abs_e'
    else:
        x, y = 'control_energy', objectives[0]
    colour = next(m for m in ('peak_abs_u', 'control_energy', 'max_abs_e',
                              'rms_e') if m not in (x, y))
    return x, y, colour


def front_figure(table):
    """Draw the trials of `tune` and their Pareto front.

    The first objective against the second (default: max|e| on the
    objective window against ∫u² dt), log axes, colour the peak |u| of
    each trial (log scale), the front's trials ringed in black and joined
    by a staircase, the case's own design a red star; failed trials are
    counted in the legend, not drawn.

    Parameters
    ----------
    table : pandas.DataFrame
        From `tune`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    attrs = table.attrs
    x, y, colour = _axes_of(attrs.get('objectives', ('max_abs_e',
                                                     'control_energy')))
    ok = table[table['success'] & np.isfinite(table[x]) & np.isfinite(
        table[y]) & np.isfinite(table[colour])]
    positive = ok[(ok[x] > 0) & (ok[y] > 0) & (ok[colour] > 0)]
    fig, ax = plt.subplots(figsize=(7.2, 4.8), layout='constrained')
    norm = None
    if len(positive):
        lo, hi = positive[colour].min(), positive[colour].max()
        norm = LogNorm(lo, hi if hi > lo else lo * 1.0001)
    rest = positive[~positive['pareto']]
    front = positive[positive['pareto']].sort_values(x)
    image = ax.scatter(rest[x], rest[y], c=rest[colour], norm=norm, s=14,
                       cmap='viridis', alpha=0.7, linewidths=0,
                       label='trial')
    if len(front):
        ax.step(front[x], front[y], where='post', color='k', lw=0.8,
                ls='--', zorder=2)
        image = ax.scatter(front[x], front[y], c=front[colour], norm=norm,
                           s=40, cmap='viridis', edgecolors='k',
                           linewidths=1.0, zorder=3,
                           label=f'Pareto front ({len(front)} trials)')
    own = table[table['origin'].isin(['paper', 'given'])]
    own = own[own.index.isin(positive.index)]
    who = "the paper's design" if (table['origin'] == 'paper').any() \
        else "the case's own design"
    if len(own):
        ax.scatter(own[x], own[y], marker='*', s=260, color='C3',
                   edgecolors='k', linewidths=0.8, zorder=4,
                   label=who + (' (on the front)' if own['pareto'].iloc[0]
                                else ''))
    failed = int((~table['success']).sum())
    if failed:
        ax.plot([], [], ls='none', marker='x', color='C3',
                label=f'{failed} failed trials (not drawn)')
    if len(positive):
        ax.set_xscale('log')
        ax.set_yscale('log')
        bar = fig.colorbar(image, ax=ax)
        bar.set_label(_label(colour, attrs))
    ax.set_xlabel(_label(x, attrs))
    ax.set_ylabel(_label(y, attrs))
    case = attrs.get('case')
    name = f"Case {case}" if isinstance(case, int) else str(case)
    ax.set_title(f"{name}: {len(table)} trials, Pareto front of "
                 f"{' and '.join(attrs.get('objectives', ()))}", fontsize=10)
    ax.legend(loc='best', fontsize=8)
    return fig
