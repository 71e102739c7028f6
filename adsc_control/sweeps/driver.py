"""`sweep`: run many scenarios of one case on any executor."""

import concurrent.futures as cf
import dataclasses
import hashlib
import importlib.util
import math
import numbers
import os
import pickle
import uuid
import warnings

from ..cases import TOLERANCES
from ..exceptions import EngineWarning
from ..simulation import ENGINES
from .dispatch import run, workers
from .limits import check_memory, check_windows
from .plan import Target, resolve
from .worker import default_windows, preload

__all__ = ['sweep', 'SerialExecutor']

_MAX_CHUNK = 16


class SerialExecutor(cf.Executor):
    """An executor that runs each task at once, in this process.

    For debugging, profiling and unpicklable closed loops: a sweep on it
    gives the same table as on a process pool.
    """

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` now; return its done Future."""
        future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:        # as an executor would
            future.set_exception(exc)
        return future


def _engine(engine):
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}; got "
                         f"{engine!r}")
    if engine == 'numba' and importlib.util.find_spec('numba') is None:
        warnings.warn("numba is not installed: the sweep runs with "
                      "engine='python' (pip install numba for the "
                      "compiled engine)", EngineWarning, stacklevel=3)
        return 'python'
    return engine


def _require(progress, keep):
    needed = ['pandas'] + (['tqdm'] if progress else []) + (
        ['xarray'] if keep else [])
    missing = [m for m in needed if importlib.util.find_spec(m) is None]
    if missing:
        raise ImportError(f"sweep needs {', '.join(missing)}: pip install "
                          f"'adsc_control[sweeps]'")


def _options(target, engine, keep, windows, max_evaluations):
    if keep is None:
        keep = ()
    elif isinstance(keep, str):
        keep = (keep,)
    else:
        try:
            keep = tuple(keep)
        except TypeError:
            raise TypeError(f"keep must be a list of output names; got "
                            f"{keep!r}") from None
    outputs = list(target.system.output_labels)
    bad = [k for k in keep if not isinstance(k, str) or k not in outputs]
    if bad:
        raise ValueError(f"keep names {bad}, which are not outputs of "
                         f"'{target.system.name}'; its outputs are "
                         f"{outputs}")
    if windows is not None:
        try:
            windows = [(float(a), float(b)) for a, b in windows]
        except (TypeError, ValueError):
            raise TypeError(f"windows must be a list of (start, end) pairs "
                            f"in seconds; got {windows!r}") from None
        if not windows or any(not (math.isfinite(a) and math.isfinite(b)
                                   and 0 <= a < b) for a, b in windows):
            raise ValueError(f"windows must be non-empty pairs with "
                             f"0 <= start < end; got {windows!r}")
    if isinstance(max_evaluations, bool) or not isinstance(
            max_evaluations, numbers.Integral) or max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer; got "
                         f"{max_evaluations!r}")
    return dict(engine=_engine(engine), keep=keep, windows=windows,
                max_evaluations=int(max_evaluations))


def _windows(target, jobs, windows):
    """The metrics windows, checked against the runs' horizons.

    Default: those of `case_metrics` cut at the shortest horizon, so
    that every row has every window; given ones must lie within it.
    """
    horizons = {target.T if job[4] is None else job[4] for job in jobs}
    start = float(target.timepts[0])
    grid = target.timepts if target.case is None else None
    if windows is None:
        shortest = min(horizons)
        windows = [(max(a, start), b) for a, b in default_windows(shortest)
                   if b > start]
        windows = [w for w in windows if _measurable(w, horizons, start,
                                                     grid)]
        return windows if windows else [(start, shortest)]
    check_windows(windows, horizons, start, grid)
    return windows


def _measurable(window, horizons, start, grid):
    try:
        check_windows([window], horizons, start, grid)
    except ValueError:
        return False
    return True


def _memory(target, jobs, keep):
    """Refuse (SweepSizeError) traces that would not fit in memory."""
    if keep:
        check_memory(len(jobs), max(target.points(job[4]) for job in jobs),
                     keep)


def own_executor(executor):
    """(executor, owned): a pool of our own for None or a count (one
    process per core for None), else `executor` itself, checked."""
    if executor is None:
        cpus = os.cpu_count()
        return cf.ProcessPoolExecutor(1 if cpus is None else cpus), True
    if isinstance(executor, numbers.Integral) and not isinstance(
            executor, bool):
        if executor < 1:
            raise ValueError(f"executor must be at least 1 worker process; "
                             f"got {executor!r}")
        return cf.ProcessPoolExecutor(int(executor)), True
    if not isinstance(executor, cf.Executor):
        raise TypeError(f"executor must be a concurrent.futures.Executor "
                        f"(e.g. ProcessPoolExecutor(), or a dask client's "
                        f"client.get_executor()), a number of processes or "
                        f"None; got {executor!r}")
    return executor, False


def _scenarios(scenarios):
    if isinstance(scenarios, dict) or isinstance(scenarios, (str, bytes)) \
            or not hasattr(scenarios, '__iter__'):
        raise TypeError(f"scenarios must be a list of dicts (e.g. from "
                        f"grid(...) or random_faults(...)); got "
                        f"{type(scenarios).__name__}")
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("scenarios must hold at least one scenario; got "
                         "an empty list")
    return scenarios


def _chunksize(chunksize, n, workers):
    if chunksize is None:
        return max(1, min(_MAX_CHUNK, math.ceil(n / (4 * workers))))
    if isinstance(chunksize, bool) or not isinstance(
            chunksize, numbers.Integral) or chunksize < 1:
        raise ValueError(f"chunksize must be a positive integer; got "
                         f"{chunksize!r}")
    return int(chunksize)


def _payload(target, blocks, executor):
    """(token, payload, blocks): what the workers are sent, and its name.

    For worker processes the target and each fault block are pickled
    once, here, and the token is their digest: a worker that ran a sweep
    of the same case keeps its loops. In this process (SerialExecutor)
    they go as they are, under the same digest (the loops of an equal
    case are reused), or a token of their own if they do not pickle.
    """
    serial = isinstance(executor, SerialExecutor)
    digest = hashlib.sha256()
    try:
        payload = pickle.dumps(target)
        digest.update(payload)
        blobs = {}
        for j, block in enumerate(blocks):
            blobs[j] = pickle.dumps(block)
            digest.update(b'%d:' % len(blobs[j]) + blobs[j])
    except Exception as exc:
        if serial:                  # unpicklable: fine in this process
            return uuid.uuid4().hex, target, dict(enumerate(blocks))
        raise TypeError(f"case and fault blocks must pickle to go to "
                        f"worker processes ({type(exc).__name__}: {exc}); "
                        f"define their functions at module level, or "
                        f"sweep on SerialExecutor()") from exc
    if serial:                      # and the very blocks (see _target)
        for block in blocks:
            digest.update(b'id:%d' % id(block))
        return digest.hexdigest(), target, dict(enumerate(blocks))
    return digest.hexdigest(), payload, blobs


def _forks_later(executor):
    """Whether `executor` will fork its workers from this process.

    A ProcessPoolExecutor with the fork start method that has started
    none yet (it starts them at its first task): they will inherit what
    this process has loaded.
    """
    if not isinstance(executor, cf.ProcessPoolExecutor) \
            or getattr(executor, '_processes', None):
        return False
    context = getattr(executor, '_mp_context', None)
    try:
        return context is not None and \
            context.get_start_method() == 'fork'
    except Exception:                               # pragma: no cover
        return False


def sweep(case, scenarios, *, engine='numba', executor=None, progress=True,
          keep=None, chunksize=None, windows=None, max_evaluations=1_000_000,
          tolerance='converged'):
    """Simulate many scenarios of one case in parallel; tabulate.

    Parameters
    ----------
    case : PaperCase or ClosedLoop or tuple
        A case from `paper_case`, or a closed loop with its initial state
        and time points: ``ClosedLoop(system, x0, timepts)`` or the tuple
        ``(system, x0, timepts)``.
    scenarios : list of dict
        Each a scenario (from `grid`, `random_faults` or by hand). Keys:
        the loop's run-time parameters (``c1``, ``tau3``, ``t1``, ...;
        see `adsc_control.PARAMETERS`), `paper_case` overrides (``c``,
        ``tau``, ``theta0``, ``delta0``, ``x0``, ``t_final``, ``rho``,
        ``f0``, ...), state names (``delta_hat``, ``theta1``),
        ``params`` (a dict of parameters) and ``fault``: a kind name
        (``'dead_zone'``, see `adsc_control.sweeps.fault_model`), a bool
        (the paper's fault, or none) or a fault block (input ``u``,
        output ``v``). Numbers only: a time-varying ρ is ``rho``,
        ``rho_amp``, ``rho_freq``, ``rho_phase`` (f0 likewise); a fault
        kind starts at the case's t1 (0 included; 5 s for a case without
        fault) unless ``t1`` is given.
    engine : {'numba', 'python'}, optional
        Simulation engine (default 'numba'; 'python' if numba is not
        installed).
    executor : concurrent.futures.Executor or int, optional
        Where to run: any Executor (a dask client's
        ``client.get_executor()``, `SerialExecutor`), a number of worker
        processes, or None (default): a process pool over every core.
    progress : bool, optional
        Show a tqdm bar (count and ETA; terminal or Jupyter).
    keep : list of str, optional
        Outputs (``'e'``, ``'u'``, ...) whose trajectories to return.
    chunksize : int, optional
        Scenarios per task (default: about four tasks per worker, at
        most 16).
    windows : list of (float, float), optional
        Windows of max|e| and RMS e in seconds (default those of
        `case_metrics`: [0,1], [1,5], [5,10], [10,T], cut at the shortest
        scenario's horizon T). Each must lie within every scenario's run
        and hold one of its output points.
    max_evaluations : int, optional
        Right-hand-side budget per scenario (default one million).
    tolerance : {'converged', 'scipy'}, optional
        Solver tolerances, as `PaperCase.simulate`'s (default
        ``'converged'``: rtol 1e-8, atol 1e-11, figures taken with the
        solver's accepted steps; ``'scipy'``: solve_ivp's defaults, about
        8 times fewer evaluations, figures not converged).

    Returns
    -------
    pandas.DataFrame or (pandas.DataFrame, xarray.Dataset)
        One row per scenario (index ``scenario``): its keys (sequences
        as ``key_1``, ``key_2``, ...; ``fault`` as the kind or block
        name), ``max_abs_e`` (on [windows[1][0], T]), ``max_abs_e_<a>_<b>``
        and ``rms_e_<a>_<b>`` per window, ``peak_abs_u``,
        ``delta_hat_min``, ``delta_hat_max``, ``t_end``, ``success``,
        ``message``, ``evaluations``, ``wall_time_s`` and
        ``cpu_time_s`` (of the run: its `simulate` call, in the process
        that ran it; the CPU time is the fairer measure on a loaded
        machine). ``frame.attrs['timing']`` holds ``compile_s`` and
        ``run_s``: the seconds of the warm-up and of the runs, as their
        progress bars show them. With `keep`, also a Dataset of the kept
        outputs over (scenario, time), NaN after a failed run stops.

    Raises
    ------
    ValueError
        Before any run, for a scenario key that is neither a parameter
        of its loop (`adsc_control.check_param_keys`: the closest keys
        are named) nor one of the keys above, and for a window beyond
        the horizon.
    SweepSizeError
        Before anything is allocated, if the rows (about 6 kB per
        scenario, `adsc_control.sweeps.limits.ROW_BYTES`) and the kept
        traces (output points x kept signals x 16 bytes per scenario)
        would need more memory than is available.

    Notes
    -----
    A scenario that diverges, runs out of its budget, has a value a
    block refuses or raises SystemExit (a block's ``sys.exit``) is a row
    with ``success`` False and the reason in ``message``; the sweep goes
    on. So does one whose worker process dies (``os._exit``, a signal,
    the out-of-memory killer): the chunks that lost their worker
    (``BrokenProcessPool``, dask's ``KilledWorker``) are rerun one
    scenario at a time in fresh processes, the one that dies again
    becomes a failed row whose message says how its process ended, a
    broken process pool is replaced by a new one of the same size and
    start method (a pool given as `executor` is left broken) and the
    sweep goes on. On `SerialExecutor` such a scenario ends this
    process. Each worker builds or loads the compiled loop once per
    fault structure and changes only run-time parameters, so the same
    scenarios give the same numbers serially, in a process pool and on
    dask. A worker keeps its loops for later sweeps of the same case (a
    pool or dask cluster used again starts at once), and a process pool
    that will fork its workers from this process (Linux, none started
    yet) gets the library's loops loaded here first, so that its workers
    are born with them instead of each loading them.
    """
    target = Target(case)
    scenarios = _scenarios(scenarios)
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be True or False; got "
                        f"{progress!r}")
    options = _options(target, engine, keep, windows, max_evaluations)
    if tolerance not in TOLERANCES:
        raise ValueError(f"tolerance must be one of {list(TOLERANCES)}; "
                         f"got {tolerance!r}")
    options['solve_ivp_kwargs'] = dict(TOLERANCES[tolerance])
    _require(progress, options['keep'])
    check_memory(len(scenarios))        # the rows, before resolving them
    blocks, jobs, columns = [], [], []
    for k, scenario in enumerate(scenarios):
        job, cols = resolve(target, scenario, k, blocks)
        jobs.append(job)
        columns.append(cols)
    options['windows'] = _windows(target, jobs, options['windows'])
    _memory(target, jobs, options['keep'])
    pool, owned = own_executor(executor)
    try:
        size = _chunksize(chunksize, len(jobs), workers(pool))
        token, payload, sent = _payload(target, blocks, pool)
        warmed = ()
        if _forks_later(pool):
            # the workers are forked from here at the first task: load the
            # library's loops once, here, rather than once per worker
            warmed = preload(token, target, list(dict.fromkeys(
                job[1] for job in jobs)), options)
        timing = {}
        results = run(pool, target, token, payload, sent, jobs, options,
                      size, progress, warmed, timing)
    finally:
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)
    from .tables import dataset, table
    frame = table(columns, results, target)
    frame.attrs['timing'] = timing
    if options['keep']:
        return frame, dataset(results, options['keep'], frame,
                              _longest_grid(target, jobs))
    return frame


def _longest_grid(target, jobs):
    longest = max((job[4] for job in jobs if job[4] is not None),
                  default=None)
    if longest is None or longest <= target.T:
        return target.timepts
    return dataclasses.replace(target.case, t_final=longest).timepts()
