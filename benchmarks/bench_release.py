"""This version against the current release, back to back (issue 19).

Run::

    python benchmarks/bench_release.py [--quick] [--release DIR]
    python benchmarks/bench_release.py --render     # README from the JSON
    python benchmarks/bench_release.py --check      # exit 1 if README differs

The first form measures and writes ``benchmarks/results/release.json``;
``--render`` rewrites README's tables between the markers
``<!-- bench_release:engines -->`` ... ``<!-- /bench_release:engines -->``
(and ``performance``) from that file, measuring nothing; ``--check``
exits 1 when README's tables are not what the file renders.

Two sides, each run only in fresh interpreters (``python -c``) whose
environment selects the package: ``PYTHONPATH=DIR`` of the release's
source tree (default ``/tmp/rel020``, release 0.2.0, commit d0c6b2d) or
of this checkout (the venv's editable install is shadowed either way;
every child reports ``adsc_control.__file__`` and the run stops if it is
not the side's). Each side has its own numba cache (``NUMBA_CACHE_DIR``)
and engine cache (``ADSC_CONTROL_CACHE``) under ``--cache-root``, and the
children run in a neutral directory. Only public API both versions have
is used: ``paper_case``, ``simulate(loop, T, x0, engine=...,
solve_ivp_kwargs=dict(rtol=1e-3, atol=1e-6), params=..., fast=...)``,
``case.closed_loop``, ``case.initial_state``, ``adsc_closed_loop``,
``faults``, ``sweep`` and ``random_faults``. The two sides alternate,
release first (A B A B ...), so that both see the same machine; every
item records the load average before and after it.

Items (Case 1, 0..20 s, 2001 output times, rtol 1e-3, atol 1e-6 unless
said otherwise; medians):

cold
    A fresh process with empty caches: after the import to the first
    result of Case 1 on ``engine='numba'`` (solver, kernels and diagram
    compiled), as ``bench_startup.py`` item 2.
import
    ``import adsc_control`` minus ``import control``, each in a fresh
    interpreter, paired (``bench_startup.py`` item 1).
first_result
    A fresh process with a warm disk cache: after the import to the first
    result (``bench_startup.py`` item 4, ``bench_engines.py`` item 3).
new_diagram
    Case 1 with a ``dead_zone`` fault in a fresh process whose kernels are
    cached but whose diagram never was (``bench_startup.py`` item 3).
warm
    In one process per run, after a warm-up: ``engine='numba'`` and the
    hand-fused numba loop (``handfused_numba_case1.simulate``, the side's
    own copy of the file, on the side's compiled solver) interleaved, and
    their ratio; a 6-point 0.05 s run of each (the fixed cost per call);
    a call with other ``params`` against one with the same; the python
    engine (one pass and the stock ``interconnect`` loop, ``fast=False``)
    and the hand-fused numpy RHS in ``solve_ivp`` (``handfused_case1``,
    no adsc_control code).
parts
    ``bench_engines.py``'s items 1b (one right-hand-side evaluation
    against the hand-fused one), 1c (the outputs' share of a warm run)
    and 7 (a fuzzy grid of 19 530 rules), this checkout's code run on
    each side's package.
memory
    ``bench_engines.py`` item 6: the peak memory of a 500 s run above the
    import baseline, against its result arrays.
sweep
    ``sweep(case, random_faults(n, seed=0), executor=2)`` in a fresh
    process (with ``tolerance='scipy'`` where the version has that
    keyword; 0.2.0 has none and runs at solve_ivp's defaults, the same
    tolerances): scenarios per CPU-second (this process and its workers,
    from after the import) and wall time.
bench_sweep
    This version only: ``bench_sweep.py --only 1`` (the sweep against a
    plain ``simulate`` loop, cold and warm; 0.2.0's sweep has no
    ``tolerance`` keyword, which that benchmark needs), run with this
    side's environment; its figures are parsed from what it prints (it
    reports no package path).

``--quick`` takes fewer repetitions and 100 sweep scenarios instead of
1000 (about 4 minutes on a loaded 2-core machine; the full run about
13). The caches under ``--cache-root`` are kept between runs (the cold
item uses empty ones of its own). ``--suite-minutes M`` records the test
suite's wall time measured elsewhere (it is not measured here).
"""

import argparse
import datetime
import hashlib
import json
import math
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
README = ROOT / 'README.md'
RESULTS = HERE / 'results' / 'release.json'
RELEASE_DIR = pathlib.Path('/tmp/rel020')
RELEASE_COMMIT = 'd0c6b2d'
RELEASE_NAME = '0.2.0'
TOLERANCE = dict(rtol=1e-3, atol=1e-6)
SCHEMA = 1

# -- the children's code ------------------------------------------------------

#: Every child but the import's: the package, Case 1's times, its output.
PRELUDE = r"""
import json, os, statistics, sys, time
_t0 = time.perf_counter()
import adsc_control as ac
IMPORT_S = time.perf_counter() - _t0
import numpy as np
ARGS = json.loads(sys.argv[1])
T = np.round(np.arange(2001) * 0.01, 10)
IVP = dict(rtol=1e-3, atol=1e-6)
med = statistics.median

def emit(**out):
    out['package'] = os.path.realpath(ac.__file__)
    print(json.dumps(out))
"""

IMPORT = r"""
import sys, time
t0 = time.perf_counter()
import {module}
dt = time.perf_counter() - t0
import json, os
import adsc_control
print(json.dumps(dict(seconds=dt,
                      package=os.path.realpath(adsc_control.__file__))))
"""

#: After the import to the first result of Case 1 (or Case 1 with a fault).
FIRST = PRELUDE + r"""
from adsc_control import faults
t0 = time.perf_counter()
case = ac.paper_case(1)
loop, x0 = case.closed_loop, case.initial_state
if ARGS['fault']:
    loop = ac.adsc_closed_loop(case.plant, faults.FAULTS[ARGS['fault']](),
                               case.reference, case.design)
r = ac.simulate(loop, T, x0, engine='numba', solve_ivp_kwargs=IVP)
seconds = time.perf_counter() - t0
assert r.success, r.message
import platform
import control, numba, scipy
emit(seconds=seconds, imports=IMPORT_S, evaluations=int(r.rhs_evaluations),
     versions=dict(numpy=np.__version__, scipy=scipy.__version__,
                   numba=numba.__version__, control=control.__version__,
                   adsc_control=ac.__version__,
                   python=platform.python_version()))
"""

#: One process of warm runs, interleaved with their yardsticks.
WARM = PRELUDE + r"""
sys.path.append(ARGS['benchmarks'])          # after the package's own path
import handfused_numba_case1 as hand
import handfused_case1 as hand_np
case = ac.paper_case(1)
loop, x0 = case.closed_loop, case.initial_state

def run(**kw):
    return ac.simulate(loop, T, x0, solve_ivp_kwargs=IVP, **kw)

def timed(fn, out):
    c, w = time.process_time(), time.perf_counter()
    result = fn()
    out['wall'].append(time.perf_counter() - w)
    out['cpu'].append(time.process_time() - c)
    return result

new = lambda: dict(wall=[], cpu=[])
r = run(engine='numba')
evaluations = dict(numba=int(r.rhs_evaluations), hand=int(hand.simulate(T)[2]))
s = {k: new() for k in ('numba', 'hand', 'same', 'other', 'fixed',
                        'hand_fixed', 'python', 'stock', 'hand_numpy')}
for k in range(ARGS['runs']):
    pair = [('hand', lambda: hand.simulate(T)),
            ('numba', lambda: run(engine='numba'))]
    for name, fn in (pair if k % 2 == 0 else pair[::-1]):
        timed(fn, s[name])
for k in range(ARGS['runs']):
    params = {'c1': 2.7 + 0.01 * (k + 1), 'tau3': 0.02 + 1e-4 * k,
              't1': 5.0 + 0.01 * k}
    timed(lambda: run(engine='numba'), s['same'])
    timed(lambda: run(engine='numba', params=params), s['other'])
T6 = np.linspace(0.0, 0.05, 6)
ac.simulate(loop, T6, x0, engine='numba', solve_ivp_kwargs=IVP)
hand.simulate(T6)
for k in range(ARGS['fixed_runs']):
    timed(lambda: hand.simulate(T6), s['hand_fixed'])
    timed(lambda: ac.simulate(loop, T6, x0, engine='numba',
                              solve_ivp_kwargs=IVP), s['fixed'])
for k in range(ARGS['python_runs']):
    py = timed(lambda: run(engine='python'), s['python'])
    timed(lambda: hand_np.simulate(T), s['hand_numpy'])
evaluations['python'] = int(py.rhs_evaluations)
evaluations['hand_numpy'] = int(hand_np.simulate(T)[2])
for k in range(ARGS['stock_runs']):
    st = timed(lambda: run(engine='python', fast=False), s['stock'])
if ARGS['stock_runs']:
    evaluations['stock'] = int(st.rhs_evaluations)
emit(samples=s, evaluations=evaluations,
     handfused=os.path.realpath(hand.__file__))
"""

#: bench_engines.py's items 1b, 1c and 7 (this checkout's), on this side.
PARTS = PRELUDE + r"""
import contextlib, io, re
sys.path.append(ARGS['benchmarks'])
import bench_engines as be
case = ac.paper_case(1)
runs = ARGS['runs']
walls = []
ac.simulate(case.closed_loop, T, case.initial_state, engine='numba',
            solve_ivp_kwargs=IVP)
for _ in range(runs):
    t0 = time.perf_counter()
    ac.simulate(case.closed_loop, T, case.initial_state, engine='numba',
                solve_ivp_kwargs=IVP)
    walls.append(time.perf_counter() - t0)
out, text = {}, io.StringIO()
with contextlib.redirect_stdout(text):
    be.per_evaluation(case, runs)
    be.outputs_share(case, T, med(walls), runs)
    be.large_grid()
text = text.getvalue()
m = re.search(r"1b\..*?([\d.]+) us against ([\d.]+) us hand-fused: "
              r"([\d.]+)x", text)
if m:
    out.update(rhs_us=float(m[1]), hand_rhs_us=float(m[2]),
               rhs_ratio=float(m[3]))
m = re.search(r"1c\..*?the (\d+) outputs at the (\d+) output times: "
              r"([\d.]+) ms, ([\d.]+) %", text)
if m:
    out.update(outputs=int(m[1]), output_times=int(m[2]),
               outputs_ms=float(m[3]), outputs_share=float(m[4]) / 100,
               warm_s=med(walls))
m = re.search(r"(\d+) rules, (\d+) states: ([\d.]+) us per evaluation, "
              r"([\d.]+) ns per rule", text)
if m:
    out.update(rules=int(m[1]), grid_us=float(m[3]),
               grid_ns_per_rule=float(m[4]))
emit(text=text, bench_engines=os.path.realpath(be.__file__), **out)
"""

#: bench_engines.py's item 6, at rtol 1e-3 / atol 1e-6.
MEMORY = PRELUDE + r"""
import tracemalloc
case = ac.paper_case(1, t_final=500.0)
TT = np.linspace(0.0, 500.0, 50001)
case.simulate([0.0, 0.01], engine='numba', solve_ivp_kwargs=IVP)
tracemalloc.start()
base = tracemalloc.get_traced_memory()[0]
r = case.simulate(TT, engine='numba', solve_ivp_kwargs=IVP)
peak = tracemalloc.get_traced_memory()[1] - base
result = r.time.nbytes + r.outputs.nbytes + r.states.nbytes
emit(peak=peak, result=result, success=bool(r.success))
"""

#: A sweep in a fresh process: CPU of it and its workers, wall.
SWEEP = PRELUDE + r"""
import inspect, resource

def rusage():
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime

kw = dict(executor=2, progress=False)
if 'tolerance' in inspect.signature(ac.sweep).parameters:
    kw['tolerance'] = 'scipy'
scenarios = ac.random_faults(ARGS['n'], seed=ARGS['seed'])
case = ac.paper_case(1)
cpu0, t0 = rusage(), time.perf_counter()
table = ac.sweep(case, scenarios, **kw)
wall = time.perf_counter() - t0
emit(cpu=rusage() - cpu0, wall=wall, n=len(table),
     succeeded=int(table['success'].sum()),
     tolerance=kw.get('tolerance'))
"""


# -- running children ---------------------------------------------------------

class ChildError(RuntimeError):
    pass


class Side:
    """One version: the source tree its package is imported from."""

    def __init__(self, name, tree, cache_root, benchmarks=None):
        self.name = name
        self.tree = pathlib.Path(tree).resolve()
        self.package = str(self.tree / 'adsc_control')
        self.benchmarks = str(benchmarks or self.tree / 'benchmarks')
        self.cache = pathlib.Path(cache_root) / name
        self.env = dict(PYTHONPATH=str(self.tree),
                        NUMBA_CACHE_DIR=str(self.cache / 'numba'),
                        ADSC_CONTROL_CACHE=str(self.cache / 'engine'))

    def run(self, code, args=None, env=None, timeout=1800):
        """Run `code` in a fresh interpreter; the JSON it prints last."""
        full = dict(os.environ)
        full.pop('PYTHONSTARTUP', None)
        full.update(self.env, **(env or {}))
        with tempfile.TemporaryDirectory() as cwd:      # nothing to import
            done = subprocess.run(
                [sys.executable, '-c', code, json.dumps(args or {})],
                capture_output=True, text=True, env=full, cwd=cwd,
                timeout=timeout)
        if done.returncode:
            raise ChildError(f"{self.name}: exit {done.returncode}: "
                             f"{done.stderr.strip()[-1500:]}")
        out = json.loads(done.stdout.strip().splitlines()[-1])
        package = str(pathlib.Path(out.get('package', '')).parent)
        if package != self.package:
            raise ChildError(f"{self.name}: imported {package}, not "
                             f"{self.package}")
        return out


def interleaved(sides, reps, fn):
    """``fn(side, k)`` for k in range(reps), the sides alternating;
    {side: [results]} or {side: {'error': ...}} for a side that failed."""
    out = {s.name: [] for s in sides}
    for k in range(reps):
        for s in sides:
            if isinstance(out[s.name], dict):
                continue
            try:
                out[s.name].append(fn(s, k))
            except (ChildError, subprocess.TimeoutExpired, ValueError,
                    KeyError) as exc:
                out[s.name] = {'error': f"{type(exc).__name__}: {exc}"}
    return out


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:                                 # pragma: no cover
        return None


def _median(values):
    return statistics.median(values) if values else None


# -- the items ----------------------------------------------------------------

def item_cold(sides, reps):
    def one(side, k):
        with tempfile.TemporaryDirectory() as numba, \
                tempfile.TemporaryDirectory() as own:
            return side.run(FIRST, dict(fault=''), dict(
                NUMBA_CACHE_DIR=numba, ADSC_CONTROL_CACHE=own))
    return _summarize(interleaved(sides, reps, one), lambda runs: dict(
        seconds=_median([r['seconds'] for r in runs]),
        samples=[r['seconds'] for r in runs],
        imports=[r['imports'] for r in runs]))


def prime(sides, dead_zone):
    """Fill each side's caches (untimed): Case 1, then (if `dead_zone`)
    the dead_zone fault's kernels, its diagram in a throw-away engine
    cache. The versions each side imports."""
    def one(side, k):
        versions = side.run(FIRST, dict(fault=''))['versions']
        if dead_zone:
            with tempfile.TemporaryDirectory() as own:
                side.run(FIRST, dict(fault='dead_zone'),
                         dict(ADSC_CONTROL_CACHE=own))
        return versions
    return interleaved(sides, 1, one)


def item_import(sides, reps):
    def one(side, k):
        control = side.run(IMPORT.format(module='control'))['seconds']
        ours = side.run(IMPORT.format(module='adsc_control'))['seconds']
        return control, ours
    return _summarize(interleaved(sides, reps, one), lambda pairs: dict(
        extra=_median([a - c for c, a in pairs]),
        control=_median([c for c, _ in pairs]),
        adsc_control=_median([a for _, a in pairs]),
        samples=[list(p) for p in pairs]))


def item_first_result(sides, reps):
    return _summarize(
        interleaved(sides, reps,
                    lambda side, k: side.run(FIRST, dict(fault=''))),
        lambda runs: dict(seconds=_median([r['seconds'] for r in runs]),
                          samples=[r['seconds'] for r in runs],
                          imports=_median([r['imports'] for r in runs])))


def item_new_diagram(sides, reps):
    def one(side, k):
        with tempfile.TemporaryDirectory() as own:
            return side.run(FIRST, dict(fault='dead_zone'),
                            dict(ADSC_CONTROL_CACHE=own))
    return _summarize(interleaved(sides, reps, one), lambda runs: dict(
        seconds=_median([r['seconds'] for r in runs]),
        samples=[r['seconds'] for r in runs]))


def item_warm(sides, reps, runs, fixed_runs, python_runs, stock_runs):
    args = dict(runs=runs, fixed_runs=fixed_runs, python_runs=python_runs,
                stock_runs=stock_runs)

    def one(side, k):
        return side.run(WARM, dict(args, benchmarks=side.benchmarks))

    def summary(procs):
        def per(name, key='wall'):
            return [_median(p['samples'][name][key]) for p in procs]

        def ratio(a, b, key='wall'):
            return _median([x / y for x, y in zip(per(a, key),
                                                  per(b, key))])
        out = dict(
            processes=len(procs), runs=runs, fixed_runs=fixed_runs,
            python_runs=python_runs, stock_runs=stock_runs,
            evaluations=procs[0]['evaluations'],
            handfused=procs[0]['handfused'],
            numba_s=_median(per('numba')), hand_s=_median(per('hand')),
            ratio=ratio('numba', 'hand'),
            ratio_cpu=ratio('numba', 'hand', 'cpu'),
            fixed_s=_median(per('fixed')),
            hand_fixed_s=_median(per('hand_fixed')),
            fixed_extra_s=_median([a - b for a, b in zip(
                per('fixed'), per('hand_fixed'))]),
            same_s=_median(per('same')), other_s=_median(per('other')),
            params_ratio=ratio('other', 'same'),
            python_s=_median(per('python')),
            python_ratio=ratio('python', 'numba'),
            hand_numpy_s=_median(per('hand_numpy')),
            samples=[p['samples'] for p in procs])
        if stock_runs:
            out['stock_s'] = _median(per('stock'))
        return out
    return _summarize(interleaved(sides, reps, one), summary)


def item_parts(sides, reps, runs, benchmarks):
    def one(side, k):
        return side.run(PARTS, dict(runs=runs, benchmarks=benchmarks))

    def summary(procs):
        keys = ('rhs_us', 'hand_rhs_us', 'rhs_ratio', 'outputs_ms',
                'outputs_share', 'warm_s', 'grid_us', 'grid_ns_per_rule')
        out = {k: _median([p[k] for p in procs if k in p]) for k in keys}
        for k in ('outputs', 'output_times', 'rules'):
            out[k] = next((p[k] for p in procs if k in p), None)
        out.update(runs=runs, processes=len(procs),
                   bench_engines=procs[0]['bench_engines'],
                   text=[p['text'] for p in procs])
        return out
    return _summarize(interleaved(sides, reps, one), summary)


def item_memory(sides):
    def summary(runs):
        r = runs[0]
        return dict(peak_mb=r['peak'] / 2**20, result_mb=r['result'] / 2**20,
                    ratio=r['peak'] / r['result'], success=r['success'])
    return _summarize(interleaved(sides, 1, lambda s, k: s.run(MEMORY)),
                      summary)


def item_sweep(sides, reps, n):
    # the loop of each fault kind compiled into the side's caches first
    warmup = interleaved(sides, 1, lambda s, k: s.run(SWEEP, dict(
        n=40, seed=12345)))
    results = interleaved(sides, reps, lambda s, k: s.run(SWEEP, dict(
        n=n, seed=0)))
    for name, w in warmup.items():
        if isinstance(w, dict):
            results[name] = w
    return _summarize(results, lambda runs: dict(
        n=n, reps=len(runs), cpu=_median([r['cpu'] for r in runs]),
        wall=_median([r['wall'] for r in runs]),
        rate=n / _median([r['cpu'] for r in runs]),
        succeeded=runs[0]['succeeded'], tolerance=runs[0]['tolerance'],
        samples=[dict(cpu=r['cpu'], wall=r['wall']) for r in runs]))


def item_bench_sweep(side, n, repeat):
    """``bench_sweep.py --only 1`` of this checkout, on `side`."""
    env = dict(os.environ, **side.env)
    with tempfile.TemporaryDirectory() as cwd:
        done = subprocess.run(
            [sys.executable, str(HERE / 'bench_sweep.py'), '--only', '1',
             '--repeat', str(repeat), '--scenarios', str(n),
             '--tolerance', 'scipy'],
            capture_output=True, text=True, env=env, cwd=cwd, timeout=3600)
    if done.returncode:
        return {side.name: {'error': f"exit {done.returncode}: "
                            f"{done.stderr.strip()[-1500:]}"}}
    text = done.stdout
    out = dict(n=n, repeat=repeat, text=text)
    parts = re.split(r"\n(?=1[ab][ .])", text)
    for label, setting in (('1a', 'cold'), ('1b', 'warm')):
        part = next((p for p in parts if p.startswith(label)), '')
        got = {}
        for key, pattern in (
                ('rate', r"scenarios per CPU-second: ([\d.]+)"),
                ('ratio', r"sweep CPU / plain loop CPU: ([\d.]+)"),
                ('ratio_equal_sim', r"the sweep costs ([\d.]+)x"),
                ('wall', r"scenarios on 2 workers: ([\d.]+) s")):
            m = re.search(pattern, part)
            if m:
                got[key] = float(m[1])
        out[setting] = got
    return {side.name: out}


def _summarize(results, fn):
    """{side: fn(list)} where the side ran, its error where not."""
    out = {}
    for name, value in results.items():
        if isinstance(value, dict):
            out[name] = value
        else:
            try:
                out[name] = fn(value)
            except (KeyError, TypeError, ValueError,
                    ZeroDivisionError) as exc:
                out[name] = {'error': f"{type(exc).__name__}: {exc}",
                             'raw': value}
    return out


# -- provenance ---------------------------------------------------------------

def _cpu_model():
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:                                 # pragma: no cover
        pass
    return platform.processor() or platform.machine()


def _commit(path):
    """``git rev-parse HEAD`` of `path`, or None (read only)."""
    try:
        done = subprocess.run(['git', '-C', str(path), 'rev-parse', 'HEAD'],
                              capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if done.returncode:
        return None
    return done.stdout.strip() or None


def _fingerprint(tree):
    """sha256 of the package's .py files (the tree may hold changes no
    commit has)."""
    digest = hashlib.sha256()
    package = pathlib.Path(tree) / 'adsc_control'
    for path in sorted(package.rglob('*.py')):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _same_file(a, b):
    try:
        return pathlib.Path(a).read_bytes() == pathlib.Path(b).read_bytes()
    except OSError:
        return False


# -- measuring ----------------------------------------------------------------

def measure(args):
    cache_root = pathlib.Path(args.cache_root)
    cache_root.mkdir(parents=True, exist_ok=True)
    release = Side('release', args.release, cache_root)
    current = Side('current', ROOT, cache_root)
    sides = (release, current)
    q = args.quick
    plan = dict(
        cold=1 if q else 2, imports=3 if q else 7, first=3 if q else 7,
        new=1 if q else 3, warm=1 if q else 3, runs=5 if q else 15,
        fixed=30 if q else 150, python=1 if q else 3, stock=1,
        parts=1 if q else 3, sweep=1 if q else 3,
        scenarios=100 if q else 1000, bench_sweep_repeat=1 if q else 3)
    start = time.perf_counter()
    data = dict(
        schema=SCHEMA,
        command="python benchmarks/bench_release.py" + (" --quick" if q
                                                         else ""),
        quick=q, plan=plan,
        date=datetime.datetime.now().astimezone().isoformat(
            timespec='seconds'),
        machine=dict(cpu=_cpu_model(), cpu_count=os.cpu_count(),
                     platform=platform.platform(),
                     python=platform.python_version()),
        load_start=_load(),
        tolerance=TOLERANCE,
        sides=dict(
            release=dict(name=RELEASE_NAME, tree=str(release.tree),
                         commit=RELEASE_COMMIT,
                         fingerprint=_fingerprint(release.tree)),
            current=dict(tree=str(current.tree), commit=_commit(ROOT),
                         fingerprint=_fingerprint(current.tree))),
        handfused_identical=_same_file(
            pathlib.Path(release.benchmarks) / 'handfused_numba_case1.py',
            pathlib.Path(current.benchmarks) / 'handfused_numba_case1.py'),
        items={})

    def step(key, fn, *fargs):
        before = _load()
        t0 = time.perf_counter()
        print(f"[{time.perf_counter() - start:6.0f} s] {key} (load "
              f"{before})", flush=True)
        result = fn(*fargs)
        result = dict(result, load=dict(before=before, after=_load()),
                      seconds=round(time.perf_counter() - t0, 1))
        data['items'][key] = result
        for name in ('release', 'current'):
            if isinstance(result.get(name), dict) and \
                    'error' in result[name]:
                print(f"   {name}: {result[name]['error']}", flush=True)
        return result

    only = set(args.only or ITEMS)
    if 'cold' in only:
        step('cold', item_cold, sides, plan['cold'])
    versions = prime(sides, 'new_diagram' in only)
    data['versions'] = {k: (v[0] if isinstance(v, list) else v)
                        for k, v in versions.items()}
    for name, v in versions.items():
        if isinstance(v, dict):
            print(f"   {name} cannot run: {v['error']}", flush=True)
    if 'import' in only:
        step('import', item_import, sides, plan['imports'])
    if 'first_result' in only:
        step('first_result', item_first_result, sides, plan['first'])
    if 'new_diagram' in only:
        step('new_diagram', item_new_diagram, sides, plan['new'])
    if 'warm' in only:
        step('warm', item_warm, sides, plan['warm'], plan['runs'],
             plan['fixed'], plan['python'], plan['stock'])
    if 'parts' in only:
        step('parts', item_parts, sides, plan['parts'],
             3 if q else 15, str(HERE))
    if 'memory' in only:
        step('memory', item_memory, sides)
    if 'sweep' in only:
        step('sweep', item_sweep, sides, plan['sweep'], plan['scenarios'])
    if 'bench_sweep' in only:
        step('bench_sweep', item_bench_sweep, current, plan['scenarios'],
             plan['bench_sweep_repeat'])
    if args.suite_minutes is not None:
        data['items']['suite'] = dict(current=dict(
            minutes=args.suite_minutes, given=True))
    data['load_end'] = _load()
    data['sides']['current']['fingerprint_end'] = _fingerprint(current.tree)
    data['duration_s'] = round(time.perf_counter() - start)
    return data


ITEMS = ('cold', 'import', 'first_result', 'new_diagram', 'warm', 'parts',
         'memory', 'sweep', 'bench_sweep')


def save(data, path=RESULTS):
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n",
                    encoding='utf-8')


def load(path=RESULTS):
    return json.loads(pathlib.Path(path).read_text(encoding='utf-8'))


# -- rendering ----------------------------------------------------------------

def _num(x, digits=3):
    """`digits` significant digits, plainly (no exponent)."""
    if x is None or not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    mag = math.floor(math.log10(abs(float(f"{x:.{digits - 1}e}"))))
    return f"{x:.{max(digits - 1 - mag, 0)}f}"


def _time(seconds):
    """A duration in s, ms or µs, 3 significant digits."""
    if seconds is None or not math.isfinite(seconds):
        return "n/a"
    if abs(seconds) >= 1:
        return f"{_num(seconds)} s"
    if abs(seconds) >= 1e-3:
        return f"{_num(seconds * 1e3)} ms"
    return f"{_num(seconds * 1e6)} µs"


def _signed(seconds):
    text = _time(abs(seconds))
    return ("+" if seconds >= 0 else "-") + text


def _x(ratio):
    return "n/a" if ratio is None else f"{ratio:.2f}x"


def _int(n):
    return f"{int(n):,}".replace(',', ' ')


def _side(data, key, side):
    """The item's value for a side, or (None, why not)."""
    value = data.get('items', {}).get(key, {}).get(side)
    if value is None:
        return None, "not measured"
    if 'error' in value:
        return None, "failed (see `release.json`)"
    return value, None


#: Engines rows: (figure, target, item, cell(value, data) -> text,
#: value(value) -> number, met(number) -> bool)
def _engine_rows(data):
    n = data.get('plan', {}).get('scenarios', 1000)
    wall_target = 7.0 * n / 1000
    rows = [
        ("`engine='numba'`, warm, against the hand-fused numba loop "
         "(`benchmarks/handfused_numba_case1.py`) in the same process",
         "<= 1.25x", 'warm',
         lambda v: f"{_time(v['numba_s'])} / {_time(v['hand_s'])}: "
                   f"{_x(v['ratio'])}",
         lambda v: v['ratio'], lambda r: r <= 1.25),
        ("one right-hand-side evaluation against the hand-fused one "
         "(`bench_engines.py` 1b)", "<= 1.2x", 'parts',
         lambda v: f"{_num(v['rhs_us'])} µs / {_num(v['hand_rhs_us'])} µs: "
                   f"{_x(v['rhs_ratio'])}",
         lambda v: v['rhs_ratio'], lambda r: r <= 1.2),
        ("the 24 outputs at the 2001 output times, share of a warm run "
         "(1c)", "<= 10 %", 'parts',
         lambda v: f"{_num(v['outputs_ms'])} ms: "
                   f"{_num(100 * v['outputs_share'])} %",
         lambda v: v['outputs_share'], lambda r: r <= 0.10),
        ("fixed cost per call: a 6-point 0.05 s run over the hand-fused "
         "loop's (1d)", "<= +0.3 ms", 'warm',
         lambda v: f"{_time(v['fixed_s'])} against "
                   f"{_time(v['hand_fixed_s'])}: "
                   f"{_signed(v['fixed_extra_s'])}",
         lambda v: v['fixed_extra_s'], lambda r: r <= 3e-4),
        ("`engine='python'` / `engine='numba'`, warm", ">= 50x", 'warm',
         lambda v: f"{_time(v['python_s'])} / {_time(v['numba_s'])}: "
                   f"{v['python_ratio']:.0f}x",
         lambda v: v['python_ratio'], lambda r: r >= 50),
        ("cold first call, empty caches: after the import to the first "
         "result, fresh process", "<= 10 s", 'cold',
         lambda v: _time(v['seconds']),
         lambda v: v['seconds'], lambda r: r <= 10),
        ("a new diagram of known block kinds (Case 1 with `dead_zone`), "
         "fresh process", "<= 2.5 s", 'new_diagram',
         lambda v: _time(v['seconds']),
         lambda v: v['seconds'], lambda r: r <= 2.5),
        ("fresh process, disk cache warm: after the import to the first "
         "result", "<= 0.3 s", 'first_result',
         lambda v: f"{_time(v['seconds'])} (import {_time(v['imports'])})",
         lambda v: v['seconds'], lambda r: r <= 0.3),
        ("`import adsc_control` over `import control`, fresh "
         "interpreters (the median of paired differences; the medians)",
         "<= +0.2 s", 'import',
         lambda v: f"{_signed(v['extra'])} ({_time(v['adsc_control'])} "
                   f"against {_time(v['control'])})",
         lambda v: v['extra'], lambda r: r <= 0.2),
        ("a call with other `params` against one with the same",
         "<= 1.5x", 'warm',
         lambda v: f"{_time(v['other_s'])} / {_time(v['same_s'])}: "
                   f"{_x(v['params_ratio'])}",
         lambda v: v['params_ratio'], lambda r: r <= 1.5),
        ("peak memory of a 500 s run (50 001 output times), above the "
         "import baseline", "<= 2x its result arrays", 'memory',
         lambda v: f"{v['peak_mb']:.0f} MB for {v['result_mb']:.0f} MB: "
                   f"{_x(v['ratio'])}",
         lambda v: v['ratio'], lambda r: r <= 2.0),
        ("a large fuzzy grid, n = 6, m = 5 (19 530 rules), one "
         "evaluation", "<= 2 ns per rule", 'parts',
         lambda v: f"{_num(v['grid_us'])} µs: "
                   f"{_num(v['grid_ns_per_rule'])} ns per rule",
         lambda v: v['grid_ns_per_rule'], lambda r: r <= 2.0),
        (f"sweep of {_int(n)} random fault scenarios, `executor=2`, "
         f"`tolerance='scipy'` (0.2.0: no such keyword, the same "
         f"tolerances), fresh process: scenarios per CPU-second", ">= 80",
         'sweep',
         lambda v: f"{_num(v['rate'])} ({_time(v['cpu'])} CPU)",
         lambda v: v['rate'], lambda r: r >= 80),
        ("the same sweep's wall time", f"<= {wall_target:g} s"
         + ("" if n == 1000 else " (7 s per 1000)"), 'sweep',
         lambda v: _time(v['wall']),
         lambda v: v['wall'], lambda r: r <= wall_target),
        (f"sweep CPU / a plain `simulate` loop's (`bench_sweep.py` item 1, "
         f"{_int(n)} scenarios)", "<= 1.05x", 'bench_sweep',
         lambda v: f"cold {_x(v['cold'].get('ratio'))}, warm "
                   f"{_x(v['warm'].get('ratio'))}",
         lambda v: max(v['cold']['ratio'], v['warm']['ratio']),
         lambda r: r <= 1.05),
    ]
    if 'suite' in data.get('items', {}):
        rows.append((
            "the test suite (`python -m pytest`), wall time", "<= 6 min",
            'suite',
            lambda v: f"{_num(v['minutes'])} min (given with "
                      f"`--suite-minutes`)",
            lambda v: v['minutes'], lambda r: r <= 6))
    return rows


#: Why a side has no value for an item it never runs.
NOT_RUN = {
    ('bench_sweep', 'release'): "not measured: 0.2.0's `sweep` has no "
                                "`tolerance` keyword, which the benchmark "
                                "needs",
    ('suite', 'release'): "not measured",
}


def _cell(data, key, side, cell, value):
    v, why = _side(data, key, side)
    if v is None:
        return NOT_RUN.get((key, side), why), None
    try:
        return cell(v), value(v)
    except (KeyError, TypeError, ValueError):
        return "not measured", None


def render_engines(data):
    lines = ["| figure | target | release " + RELEASE_NAME
             + " | this version | met? |", "|---|---|---|---|---|"]
    for figure, target, key, cell, value, met in _engine_rows(data):
        old, _ = _cell(data, key, 'release', cell, value)
        new, number = _cell(data, key, 'current', cell, value)
        verdict = "" if number is None else ("yes" if met(number)
                                             else "**no**")
        lines.append(f"| {figure} | {target} | {old} | {new} | {verdict} |")
    return "\n".join(lines) + "\n\n" + _note(data) + "\n"


def _way(v, wall, evals):
    if v.get(wall) is None:
        return "not measured"
    text = _time(v[wall])
    if evals in v.get('evaluations', {}) and v.get(wall) is not None:
        e = v['evaluations'][evals]
        text += f", {_int(e)} evaluations, {_num(v[wall] / e * 1e6)} µs each"
    return text


def render_performance(data):
    ways = [
        ("`paper_case(1)` on `engine='python'` (one pass per evaluation)",
         'python_s', 'python'),
        ("the same blocks through python-control's stock `interconnect` "
         "loop (`fast=False`)", 'stock_s', 'stock'),
        ("hand-fused numpy RHS straight into `solve_ivp` "
         "(`benchmarks/handfused_case1.py`, no adsc_control code: a "
         "yardstick)", 'hand_numpy_s', 'hand_numpy'),
        ("`engine='numba'`, warm (see Engines)", 'numba_s', 'numba'),
        ("hand-fused numba loop (`benchmarks/handfused_numba_case1.py`, "
         "on the version's compiled solver: a yardstick)", 'hand_s',
         'hand'),
    ]
    old, _ = _side(data, 'warm', 'release')
    new, _ = _side(data, 'warm', 'current')
    lines = ["| way of simulating Case 1 | release " + RELEASE_NAME
             + " | this version | this / release |", "|---|---|---|---|"]
    for label, wall, evals in ways:
        a = _way(old, wall, evals) if old else "not measured"
        b = _way(new, wall, evals) if new else "not measured"
        ratio = ""
        if old and new and old.get(wall) and new.get(wall):
            ratio = _x(new[wall] / old[wall])
        lines.append(f"| {label} | {a} | {b} | {ratio} |")
    return "\n".join(lines) + "\n\n" + _performance_note(data) + "\n"


def _loads(data):
    values = [x for x in (data.get('load_start'), data.get('load_end'))
              if x]
    for item in data.get('items', {}).values():
        for k in ('before', 'after'):
            x = item.get('load', {}).get(k)
            if x:
                values.append(x)
    return [v[0] for v in values]


def _e(value):
    """A tolerance as README writes it: 1e-3, not 0.001."""
    return re.sub(r"e([+-])0*(\d)", r"e\1\2", f"{value:.0e}").replace(
        "e+", "e")


def _when(data):
    """Command, date, machine and load of the run."""
    m = data['machine']
    loads = _loads(data)
    load = (f"1-minute load average {min(loads):.1f} to {max(loads):.1f}"
            if loads else "load not recorded")
    return (f"`{data['command']}` into `benchmarks/results/release.json` "
            f"on {data['date'][:10]} (a {data.get('duration_s', 0) / 60:.0f}"
            f" min run): {m['cpu']}, {m['cpu_count']} CPUs shared with "
            f"other jobs, {load} (each item's before and after are in the "
            f"file)")


def _note(data):
    sides = data['sides']
    current = sides['current']
    commit = current.get('commit')
    this = (f"this version ({commit[:7]} and the working tree, package "
            f"sha256 {current['fingerprint'][:8]}" if commit else
            f"this version (package sha256 {current['fingerprint'][:8]}")
    end = current.get('fingerprint_end')
    if end and end != current['fingerprint']:
        this += (f", which changed during the run: sha256 {end[:8]} at its "
                 f"end")
    this += ")"
    v = data.get('versions', {}).get('current', {})
    versions = (f" numpy {v['numpy']}, scipy {v['scipy']}, python-control "
                f"{v['control']}, numba {v['numba']}, Python "
                f"{v['python']}." if 'numpy' in v else "")
    p = data['plan']
    tol = data['tolerance']
    return (f"Generated by {_when(data)}. Release {RELEASE_NAME} "
            f"({sides['release']['commit']}) and {this} run back to back, "
            f"alternately, each only in fresh processes with its own "
            f"caches. Case 1, 0..20 s, 2001 output times, rtol "
            f"{_e(tol['rtol'])}, atol {_e(tol['atol'])}; medians of "
            f"{p['warm']} process(es) per version of {p['runs']} warm runs "
            f"and {p['fixed']} short runs each; of {p['cold']} cold, "
            f"{p['new']} new-diagram, {p['first']} warm-cache and "
            f"{p['imports']} import processes; of {p['sweep']} sweep(s) of "
            f"{_int(p['scenarios'])} scenarios.{versions}")


def _performance_note(data):
    p = data['plan']
    return (f"Measured with the Engines table by {_when(data)}: medians of "
            f"{p['warm']} process(es) per version, each of {p['runs']} "
            f"numba and hand-fused numba runs, {p['python']} python-engine "
            f"and hand-fused numpy run(s) and {p['stock']} stock-loop "
            f"run(s), after a warm-up; rtol {_e(data['tolerance']['rtol'])},"
            f" atol {_e(data['tolerance']['atol'])}. This / release: the "
            f"ratio of the wall times.")


def render(data):
    """README's tables from the data: {'engines': md, 'performance': md}."""
    return {'engines': render_engines(data),
            'performance': render_performance(data)}


_MARK = re.compile(r"(<!-- bench_release:(?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                   r"(<!-- /bench_release:(?P=name) -->)", re.S)


def marked(text):
    """README's marked tables, by name (their bodies)."""
    return {m['name']: m['body'] for m in _MARK.finditer(text)}


def rewrite(text, rendered):
    """`text` with each marked table replaced by its rendering."""
    missing = sorted(set(rendered) - set(marked(text)))
    if missing:
        raise ValueError(f"README marks no table(s) {missing}")
    return _MARK.sub(lambda m: m.group(1) + rendered[m['name']] + m.group(4),
                     text)


def check(data, path=README):
    """Differences between README's marked tables and the data."""
    found = marked(pathlib.Path(path).read_text(encoding='utf-8'))
    problems = []
    for name, body in render(data).items():
        if name not in found:
            problems.append(f"{pathlib.Path(path).name}: no table {name!r} "
                            f"(<!-- bench_release:{name} -->)")
        elif found[name] != body:
            problems.append(f"{pathlib.Path(path).name}: table {name!r} "
                            f"differs from benchmarks/results/release.json: "
                            f"run python benchmarks/bench_release.py "
                            f"--render")
    return problems


# -- the command --------------------------------------------------------------

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true',
                        help='fewer repetitions, 100 sweep scenarios')
    parser.add_argument('--release', default=str(RELEASE_DIR),
                        help='source tree of release 0.2.0 (default '
                             '%(default)s)')
    parser.add_argument('--cache-root', default=os.path.join(
        tempfile.gettempdir(), 'adsc_bench_release'),
        help="each side's numba and engine caches (default %(default)s)")
    parser.add_argument('--only', action='append', choices=ITEMS,
                        help='measure some items only (repeatable)')
    parser.add_argument('--suite-minutes', type=float,
                        help="the test suite's wall time, measured "
                             "elsewhere, to record")
    parser.add_argument('--out', default=str(RESULTS))
    parser.add_argument('--readme', default=str(README))
    parser.add_argument('--render', action='store_true',
                        help="rewrite README's tables from the JSON")
    parser.add_argument('--check', action='store_true',
                        help="exit 1 if README's tables differ from the "
                             "JSON's")
    args = parser.parse_args(argv)
    if args.check:
        problems = check(load(args.out), args.readme)
        for p in problems:
            print(p, file=sys.stderr)
        return 1 if problems else 0
    if args.render:
        path = pathlib.Path(args.readme)
        text = path.read_text(encoding='utf-8')
        path.write_text(rewrite(text, render(load(args.out))),
                        encoding='utf-8')
        print(f"rewrote the tables of {path}")
        return 0
    data = measure(args)
    save(data, args.out)
    print(f"wrote {args.out} in {data['duration_s']} s")
    for name, body in render(data).items():
        print(f"\n{name}:\n{body}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
