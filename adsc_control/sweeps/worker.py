"""A sweep's worker side: run chunks of jobs, keep built loops.

A worker process keeps, per token, the target it was sent and every
closed loop it built from it (one per fault kind or block), so that
compiled code is built or loaded once per process and each scenario only
changes run-time ``params`` and the initial state. On a process pool or
dask the token is a digest of what the worker is sent (the pickled
target and fault blocks): a later sweep of the same case on the same
workers finds its loops built and their code loaded. A driver that is
about to fork its workers can `preload` the loops itself: the workers
are then born with them.
"""

import collections
import dataclasses
import math
import pickle
import threading
import time

import numpy as np

from ..metrics import merged_points, signal_figures
from ..closed_loop import adsc_closed_loop
from ..simulation import simulate
from .fault_model import kind_fault

__all__ = ['run_chunk', 'warm', 'preload', 'metrics', 'default_windows',
           'failed_row']

_LOCK = threading.Lock()
_TARGETS = collections.OrderedDict()        # token -> Target
_LOOPS = collections.OrderedDict()          # (token, structure) -> _Loop
_MAX_TARGETS, _MAX_LOOPS = 4, 32


def default_windows(T):
    """The windows of `case_metrics`, cut at the horizon T.

    [0,1], [1,5], [5,10], [10,T] s, those that start before T.
    """
    out = [(a, min(b, T)) for a, b in ((0.0, 1.0), (1.0, 5.0), (5.0, 10.0),
                                       (10.0, T)) if a < T]
    return out if out else [(0.0, T)]


class _Loop:
    """A built closed loop, its default initial state and state slots."""

    def __init__(self, system, x0):
        self.system, self.x0 = system, x0
        self.warm = set()           # engines whose code is loaded
        labels = list(system.state_labels)
        slots = {label: [k] for k, label in enumerate(labels)}
        for k, label in enumerate(labels):
            if '[' in label:
                slots.setdefault(label.split('[')[0] + '[*]', []).append(k)
        self.slots = slots

    def initial(self, entries):
        x = self.x0.copy()
        for name, value in entries.items():
            where = self.slots.get(name)
            if where is None:
                where = self.slots.get(name + '[*]')
            if where is None:
                raise ValueError(f"{name!r} is not a state of "
                                 f"'{self.system.name}'")
            x[where] = value
        return x


def _forget(token):
    _TARGETS.pop(token, None)
    for key in [k for k in _LOOPS if k[0] == token]:
        del _LOOPS[key]


def _target(token, payload):
    """The target of `token`: unpickled once per process, or `payload`.

    A target given as an object (this process: SerialExecutor, or the
    driver's `preload`) reuses the loops of its token only if it is the
    very object they were built from: an equal pickle may hide a
    function redefined since (pickled by name).
    """
    with _LOCK:
        target = _TARGETS.get(token)
        if target is not None and not isinstance(payload, bytes) \
                and target is not payload:
            _forget(token)
            target = None
        if target is None:
            target = pickle.loads(payload) if isinstance(payload, bytes) \
                else payload
            _TARGETS[token] = target
            while len(_TARGETS) > _MAX_TARGETS:
                _forget(next(iter(_TARGETS)))
        else:
            _TARGETS.move_to_end(token)
        return target


def _loop(token, target, structure, blocks):
    key = (token, structure)
    with _LOCK:
        loop = _LOOPS.get(key)
        if loop is not None:
            _LOOPS.move_to_end(key)
            return loop
    if structure is None:
        loop = _Loop(target.system, target.x0)
    else:
        case = target.case
        what, which = structure
        if what == 'kind':
            fault = kind_fault(which, t1=target.t1)
        else:                       # pickled by the driver, once
            fault = blocks[which]
            if isinstance(fault, bytes):
                fault = pickle.loads(fault)
        system = adsc_closed_loop(case.plant, fault, case.reference,
                                  case.design)
        base = dict(zip(target.system.state_labels, target.x0))
        x0 = np.array([base.get(s, 0.0) for s in system.state_labels])
        loop = _Loop(system, x0)
    with _LOCK:
        _LOOPS[key] = loop
        while len(_LOOPS) > _MAX_LOOPS:
            _LOOPS.popitem(last=False)
    return loop


def _signal(resp, name):
    labels = list(resp.output_labels)
    if name not in labels:
        return None
    return np.asarray(resp.outputs[labels.index(name)])


def metrics(resp, windows, T):
    """A scenario's figures of merit, from a (partial) response: those of
    `adsc_control.metrics.case_metrics` (the accepted steps counted),
    NaN for a window the run did not reach.

    Columns ``max_abs_e`` (on [windows[1][0], T]: after the first
    window), ``max_abs_e_<a>_<b>`` and ``rms_e_<a>_<b>`` per window,
    ``peak_abs_u``, ``control_energy``, ``delta_hat_min``,
    ``delta_hat_max``, ``t_end``.
    """
    nan = math.nan
    settle = windows[1][0] if len(windows) > 1 else windows[0][0]
    spans = [(settle, T)] + [tuple(w) for w in windows]
    names = ['max_abs_e'] + [f'{{}}_e_{a:g}_{b:g}' for a, b in windows]
    row = dict.fromkeys(['max_abs_e'], nan)
    for name in names[1:]:
        row[name.format('max_abs')] = row[name.format('rms')] = nan
    row.update(peak_abs_u=nan, control_energy=nan, delta_hat_min=nan,
               delta_hat_max=nan, t_end=nan)
    if resp is None or not np.size(resp.time) or _signal(resp, 'e') is None:
        if resp is not None and np.size(resp.time):
            row['t_end'] = float(np.asarray(resp.time)[-1])
        return row
    t, s = merged_points(resp, ('e', 'u', 'delta_hat'))
    reached = [(k, w) for k, w in enumerate(spans)
               if t[0] <= w[0] and w[1] <= t[-1]
               and ((t >= w[0]) & (t <= w[1])).any()]
    # one pass: the windows reached, and the whole run's figures (peak
    # |u|, control energy, the range of δ̂ do not depend on the windows)
    fig = signal_figures(t, s['e'], s['u'], s['delta_hat'],
                         [w for _, w in reached])
    for (k, _), w in zip(reached, fig['windows']):
        if k == 0:
            row['max_abs_e'] = w['max_abs_e']
        else:
            row[names[k].format('max_abs')] = w['max_abs_e']
            row[names[k].format('rms')] = w['rms_e']
    row.update(peak_abs_u=fig['peak_abs_u'],
               control_energy=fig['control_energy'],
               delta_hat_min=fig['delta_hat_range'][0],
               delta_hat_max=fig['delta_hat_range'][1],
               t_end=float(t[-1]))
    return row


def _timepts(target, t_final):
    if t_final is None:
        return target.timepts
    return dataclasses.replace(target.case, t_final=t_final).timepts()


def _exit_message(exc):
    return (f"SystemExit: the scenario called sys.exit({exc.code!r}) (in a "
            f"block or a function it calls); the sweep caught it")


def _run(target, loop, job, options):
    index, structure, params, initial, t_final = job
    pts = _timepts(target, t_final)
    resp, error = None, None
    start, cpu = time.perf_counter(), time.process_time()
    try:
        resp = simulate(loop.system, pts, loop.initial(initial),
                        params=params or None, engine=options['engine'],
                        ignore_errors=True,
                        max_evaluations=options['max_evaluations'],
                        solve_ivp_kwargs=options.get('solve_ivp_kwargs'),
                        record_steps=True)
    except TypeError as exc:
        if type(exc).__name__ == 'NumbaCompileError':
            raise                   # no scenario of this loop can run
        error = exc
    except Exception as exc:        # a value a block refuses, ...
        error = exc
    except SystemExit as exc:       # sys.exit in a block: this run only
        error = exc
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu
    if resp is None:
        message = _exit_message(error) if isinstance(error, SystemExit) \
            else f"{type(error).__name__}: {error}"
        return failed_row(target, job, options, message, wall, cpu)
    row = metrics(resp, options['windows'], float(pts[-1]))
    row.update(success=bool(resp.success),
               message='' if resp.success else str(resp.message),
               evaluations=int(resp.rhs_evaluations), wall_time_s=wall,
               cpu_time_s=cpu)
    traces = None
    if options['keep']:
        traces = {}
        for name in options['keep']:
            trace = np.full(pts.size, np.nan)
            values = _signal(resp, name)
            if values is not None:
                trace[:values.size] = values
            traces[name] = trace
    return index, row, traces


def failed_row(target, job, options, message, wall=0.0, cpu=0.0):
    """The result of a scenario that has no response: NaN, `message`.

    Returns
    -------
    (int, dict, dict or None)
        As `run_chunk` gives for each job.
    """
    pts = _timepts(target, job[4])
    row = metrics(None, options['windows'], float(pts[-1]))
    row.update(success=False, message=message, evaluations=0,
               wall_time_s=wall, cpu_time_s=cpu)
    traces = {name: np.full(pts.size, np.nan) for name in options['keep']} \
        if options['keep'] else None
    return job[0], row, traces


def warm(token, payload, blocks, structure, options):
    """Build a structure's loop and compile (or load) its code.

    Run once per structure before the chunks, so that each program is
    compiled by one worker while the others load it from the disk cache.
    A loop this process has already warmed for the engine is left as it
    is.
    """
    target = _target(token, payload)
    loop = _loop(token, target, structure, blocks)
    if options['engine'] in loop.warm:
        return structure
    t0 = float(target.timepts[0])
    try:
        simulate(loop.system, [t0, t0 + 1e-6], loop.x0,
                 engine=options['engine'], ignore_errors=True)
    except TypeError as exc:
        if type(exc).__name__ == 'NumbaCompileError':
            raise
    except (Exception, SystemExit):  # the scenarios will say what is wrong
        pass
    loop.warm.add(options['engine'])
    return structure


def preload(token, target, structures, options, budget_s=3.0):
    """Warm the loops of `structures` in this process (the driver).

    For a driver about to fork its workers: they are born with the
    target, the loops and their loaded code, and neither unpickle nor
    load anything. Only the library's loops (the case's own, a fault
    kind's) are run here: a fault block of the user's might end the
    process. Stops, leaving the rest to the workers, once one structure
    took more than `budget_s` CPU seconds (compiling: a cold cache,
    better done by several workers at once).

    Returns
    -------
    list
        The structures warmed.
    """
    done = []
    for structure in structures:
        ours = target.case is not None and (structure is None
                                            or structure[0] == 'kind')
        if not ours:
            continue
        start = time.process_time()
        warm(token, target, {}, structure, options)
        done.append(structure)
        if time.process_time() - start > budget_s:
            break
    return done


def run_chunk(token, payload, blocks, jobs, options):
    """Run `jobs` of the sweep `token`; one result per job.

    Each result is ``(index, row, traces)``.

    Parameters
    ----------
    token : str
        The sweep's identity (what this process may have cached).
    payload : bytes or Target
        The pickled `Target` (unpickled once per process and token).
    blocks : dict
        Fault blocks by number, for ``('block', j)`` structures.
    jobs : list
        From `plan.resolve`.
    options : dict
        ``engine``, ``max_evaluations``, ``windows``, ``keep``.
    """
    target = _target(token, payload)
    out = []
    for job in jobs:
        loop = _loop(token, target, job[1], blocks)
        out.append(_run(target, loop, job, options))
    return out
