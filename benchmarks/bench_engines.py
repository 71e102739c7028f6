"""The compiled engine against its yardsticks, and its costs (issue 19).

Run: ``python benchmarks/bench_engines.py [--runs 15] [--quick]``. Prints,
each with the value measured, its target and the machine's load average
(these are 2-core machines shared with others: a load above 2 makes
every figure slower and noisier; quote the medians of interleaved runs):

1. Case 1 (0..20 s, default tolerances, 2001 output times), warm:
   ``simulate(..., engine='numba')`` against the hand-fused numba floor
   (`handfused_numba_case1.simulate`, target <= 1.25x) and against
   ``engine='python'`` (target at least 50x); medians of interleaved
   runs, with the solver's own share (time inside `dopri5.integrate`);
1b. one right-hand-side evaluation of the compiled diagram against the
   hand-fused one, both called through a function pointer from a
   compiled loop (target <= 1.2x);
1c. the outputs: what evaluating the 24 outputs at the 2001 output
   times costs, as a share of the warm run (target <= 10 %);
1d. the fixed cost per call: a 6-point, 0.05 s run against the same run
   of the hand-fused loop (target <= 0.3 ms more);
2. the cold compile of the first call, in a fresh process with empty
   caches (numba's and the engine's; target <= 10 s);
3. a fresh process with a warm disk cache, to the first result of
   Case 1 (target <= 0.3 s after ``import adsc_control``);
4. a new diagram made of known block kinds (Case 1 with another fault),
   in a fresh process whose kernels are cached but whose diagram is not
   (target <= 2.5 s);
5. a second call with other parameter values (target within 1.5x of a
   warm call with the same ones);
6. the peak memory of a 500 s Case 1 run, above the import baseline, in
   a fresh process (tracemalloc; target <= 2x its result arrays);
7. the cost per evaluation of a large fuzzy grid (n = 6, m = 5: 19 530
   rules; target <= 2 ns per rule).

``--quick`` skips the python engine's runs but one (they take a second
each).
"""

import argparse
import math
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import adsc_control as ac                        # noqa: E402
import handfused_numba_case1 as hand             # noqa: E402
from adsc_control.engines import dopri5          # noqa: E402
from adsc_control.engines import numba as engine  # noqa: E402


def median_ms(times):
    return 1e3 * statistics.median(times)


def load():
    """The machine's load average over the last minute, as text."""
    try:
        return f"load {os.getloadavg()[0]:.2f}"
    except OSError:                                 # pragma: no cover
        return "load unknown"


def verdict(value, target):
    return "met" if value <= target else "NOT met"


class SolverClock:
    """Time spent inside dopri5.integrate (patched around it)."""

    def __init__(self):
        self.total, self._orig = 0.0, dopri5.integrate

    def __enter__(self):
        def timed(*args):
            start = time.perf_counter()
            try:
                return self._orig(*args)
            finally:
                self.total += time.perf_counter() - start
        dopri5.integrate = hand.integrate = timed
        return self

    def __exit__(self, *exc):
        dopri5.integrate = hand.integrate = self._orig


def subprocess_run(code, env=None):
    """Run `code` in a fresh interpreter; return its stdout split."""
    env = dict(os.environ, **(env or {}))
    done = subprocess.run([sys.executable, '-c', code], check=True,
                          capture_output=True, text=True, env=env,
                          cwd=str(HERE))
    return done.stdout.split()


# -- 1. warm Case 1 -----------------------------------------------------------

def warm_case1(runs, quick):
    case = ac.paper_case(1)
    T = np.round(np.arange(0, 2001) * 0.01, 10)
    numba_run = lambda: ac.simulate(case.closed_loop, T, case.initial_state,
                                    engine='numba')
    python_run = lambda: ac.simulate(case.closed_loop, T,
                                     case.initial_state)
    numba_run(), hand.simulate(T)
    walls = {'numba': [], 'hand': [], 'python': []}
    solver = {'numba': [], 'hand': []}
    for k in range(runs):
        for name, fn in (('hand', lambda: hand.simulate(T)),
                         ('numba', numba_run)):
            with SolverClock() as clock:
                start = time.perf_counter()
                fn()
                walls[name].append(time.perf_counter() - start)
            solver[name].append(clock.total)
        if not quick or k == 0:
            start = time.perf_counter()
            py = python_run()
            walls['python'].append(time.perf_counter() - start)
    resp = numba_run()
    print("1. Case 1, 0..20 s, 2001 output times, rtol 1e-3, atol 1e-6 "
          f"(medians of {runs} interleaved runs)")
    print(f"   engine='numba'   {median_ms(walls['numba']):8.2f} ms   "
          f"(in the solver {median_ms(solver['numba']):.2f} ms), "
          f"{resp.rhs_evaluations} evaluations")
    print(f"   hand-fused numba {median_ms(walls['hand']):8.2f} ms   "
          f"(in the solver {median_ms(solver['hand']):.2f} ms)")
    print(f"   engine='python'  {median_ms(walls['python']):8.2f} ms   "
          f"{py.rhs_evaluations} evaluations")
    ratio = statistics.median(walls['numba']) / statistics.median(
        walls['hand'])
    inner = statistics.median(solver['numba']) / statistics.median(
        solver['hand'])
    speedup = statistics.median(walls['python']) / statistics.median(
        walls['numba'])
    print(f"   numba / hand-fused: {ratio:.2f}x end to end, {inner:.2f}x in "
          f"the solver (target <= 1.25: {verdict(ratio, 1.25)}; {load()})")
    print(f"   python / numba: {speedup:.0f}x (target >= 50)")
    return case, T, statistics.median(walls['numba'])


# -- 1b-1d. one evaluation, the outputs, the fixed cost -------------------------

#: The solver's one function type (`dopri5.EVAL_SIG`), or None on a
#: release whose solver took rhs and out apart (0.2.0: `bench_release.py`
#: runs this file on it).
_EVAL_SIG = getattr(dopri5, 'EVAL_SIG', None)


def _driver():
    """A compiled loop calling f(t, x, p, w, derivative) on each row of
    X through a function pointer, as the solver calls it (on 0.2.0:
    f(t, x, p, w), derivative ignored)."""
    from numba import njit, types
    if _EVAL_SIG is None:
        fn_type = types.FunctionType(dopri5.RHS_SIG)

        @njit
        def call(fn, t, x, p, w, derivative):
            fn(t, x, p, w)
    else:
        fn_type = types.FunctionType(_EVAL_SIG)

        @njit
        def call(fn, t, x, p, w, derivative):
            fn(t, x, p, w, derivative)

    @njit(types.float64(fn_type, types.float64[::1], types.float64[:, ::1],
                        types.float64[::1], types.float64[::1],
                        types.float64))
    def drive(fn, t, X, p, w, derivative):
        s = 0.0
        for k in range(X.shape[0]):
            call(fn, t[k], X[k], p, w, derivative)
            s += w[0]
        return s
    return drive


def _rhs(program):
    """The engine's right-hand side as `_driver` calls it."""
    return program.rhs if _EVAL_SIG is None else program.f


def _out(program):
    """The engine's output function as `_driver` calls it."""
    return program.out if _EVAL_SIG is None else program.f


def _hand_rhs():
    return hand.rhs if _EVAL_SIG is None else hand.evaluate


def per_evaluation(case, runs):
    eng = engine.NumbaEngine(case.closed_loop, None, None, None, {})
    rng = np.random.default_rng(0)
    X = case.initial_state + rng.normal(
        scale=0.3, size=(4000, case.closed_loop.nstates))
    t = np.linspace(0.0, 20.0, X.shape[0])
    dx = np.empty(X.shape[1])
    drive = _driver()
    pairs = ((_hand_rhs(), hand.P), (_rhs(eng.program), eng.p))
    for fn, p in pairs:
        drive(fn, t, X, p, dx, 1.0)
    times = {0: [], 1: []}
    for _ in range(3 * runs):
        for k, (fn, p) in enumerate(pairs):
            start = time.perf_counter()
            drive(fn, t, X, p, dx, 1.0)
            times[k].append((time.perf_counter() - start) / X.shape[0])
    fused, ours = (statistics.median(times[k]) for k in (0, 1))
    ratio = ours / fused
    print(f"1b. one right-hand-side evaluation: {ours * 1e6:.3f} us against "
          f"{fused * 1e6:.3f} us hand-fused: {ratio:.2f}x (target <= 1.2: "
          f"{verdict(ratio, 1.2)}; {load()})")


def outputs_share(case, T, warm, runs):
    resp = ac.simulate(case.closed_loop, T, case.initial_state,
                       engine='numba')
    eng = engine.NumbaEngine(case.closed_loop, None, None, None, {})
    X = np.ascontiguousarray(resp.states.T)
    y = np.empty(case.closed_loop.noutputs)
    drive = _driver()
    drive(_out(eng.program), T, X, eng.p, y, 0.0)
    times = []
    for _ in range(3 * runs):
        start = time.perf_counter()
        drive(_out(eng.program), T, X, eng.p, y, 0.0)
        times.append(time.perf_counter() - start)
    cost = statistics.median(times)
    share = cost / warm
    print(f"1c. the {y.size} outputs at the {T.size} output times: "
          f"{cost * 1e3:.2f} ms, {100 * share:.1f} % of the warm run "
          f"(target <= 10 %: {verdict(share, 0.10)}; {load()})")


def fixed_cost(case, runs):
    T = np.linspace(0.0, 0.05, 6)
    loop, x0 = case.closed_loop, case.initial_state
    ac.simulate(loop, T, x0, engine='numba'), hand.simulate(T)
    ours, fused = [], []
    for _ in range(10 * runs):
        start = time.perf_counter()
        hand.simulate(T)
        fused.append(time.perf_counter() - start)
        start = time.perf_counter()
        ac.simulate(loop, T, x0, engine='numba')
        ours.append(time.perf_counter() - start)
    extra = statistics.median(ours) - statistics.median(fused)
    print(f"1d. a 6-point, 0.05 s run: {median_ms(ours):.3f} ms against "
          f"{median_ms(fused):.3f} ms hand-fused: {extra * 1e3:+.3f} ms "
          f"(target <= +0.3 ms: {verdict(extra, 3e-4)}; {load()})")


# -- 2-4. compile and load times, in fresh processes -------------------------

FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
import adsc_control as ac
from adsc_control import faults
t1 = time.perf_counter()
case = ac.paper_case(1)
loop, x0 = case.closed_loop, case.initial_state
if {new_fault!r}:
    loop = ac.adsc_closed_loop(case.plant, faults.FAULTS[{new_fault!r}](),
                               case.reference, case.design)
    x0 = ac.state_vector(loop, x1=1.0, x2=0.5, theta1=0.025, theta2=0.025,
                         theta3=0.025, delta_hat=0.01)
t2 = time.perf_counter()
r = ac.simulate(loop, case.timepts(), x0, engine='numba')
t3 = time.perf_counter()
print(t1 - t0, t3 - t1, r.success)
"""


def fresh_processes():
    start = time.perf_counter()
    subprocess_run('pass')
    interpreter = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as numba_cache, \
            tempfile.TemporaryDirectory() as own_cache:
        env = dict(NUMBA_CACHE_DIR=numba_cache, ADSC_CONTROL_CACHE=own_cache)
        imports, cold, ok = subprocess_run(
            FIRST_CALL.format(new_fault=''), env)
        print(f"2. cold first call (empty caches), Case 1 0..20 s: "
              f"{float(cold):.2f} s (target <= 10 s: "
              f"{verdict(float(cold), 10)}; solver, kernels, diagram "
              f"compiled; imports {float(imports):.2f} s; {load()})")
        start = time.perf_counter()
        imports, warm, ok = subprocess_run(
            FIRST_CALL.format(new_fault=''), env)
        whole = time.perf_counter() - start
        print(f"3. fresh process, warm disk cache, to the first result of "
              f"Case 1: {float(warm):.3f} s after the imports (target <= "
              f"0.3 s: {verdict(float(warm), 0.3)}); imports "
              f"{float(imports):.2f} s, the whole process {whole:.2f} s (a "
              f"bare interpreter {interpreter:.2f} s; {load()})")
    # the kernels are cached by numba (compiled here, if they were not);
    # in the fresh process the diagram's own code is new
    case = ac.paper_case(1)
    loop = ac.adsc_closed_loop(case.plant, ac.faults.dead_zone(),
                               case.reference, case.design)
    ac.simulate(loop, [0.0, 0.01], np.zeros(loop.nstates), engine='numba')
    with tempfile.TemporaryDirectory() as own_cache:
        _, new, ok = subprocess_run(FIRST_CALL.format(new_fault='dead_zone'),
                                    dict(ADSC_CONTROL_CACHE=own_cache))
    print(f"4. a new diagram of known kinds (Case 1 with a dead_zone "
          f"fault), fresh process, its code never compiled: to the first "
          f"result {float(new):.2f} s (target <= 2.5 s: "
          f"{verdict(float(new), 2.5)}; {load()})")


# -- 5. other parameters ------------------------------------------------------

def other_parameters(case, T, runs):
    same, other = [], []
    for k in range(runs):
        start = time.perf_counter()
        ac.simulate(case.closed_loop, T, case.initial_state, engine='numba')
        same.append(time.perf_counter() - start)
        params = {'c1': 2.7 + 0.01 * (k + 1), 'tau3': 0.02 + 1e-4 * k,
                  't1': 5.0 + 0.01 * k}
        start = time.perf_counter()
        ac.simulate(case.closed_loop, T, case.initial_state, engine='numba',
                    params=params)
        other.append(time.perf_counter() - start)
    ratio = statistics.median(other) / statistics.median(same)
    print(f"5. a call with other parameter values: {median_ms(other):.2f} ms "
          f"against {median_ms(same):.2f} ms warm: {ratio:.2f}x (target "
          f"<= 1.5x; nothing recompiles)")


# -- 6. memory ----------------------------------------------------------------

MEMORY = """
import tracemalloc
import numpy as np
import adsc_control as ac
case = ac.paper_case(1, t_final=500.0)
T = case.timepts()
case.simulate([0.0, 0.01], engine='numba')         # load the program
tracemalloc.start()
base = tracemalloc.get_traced_memory()[0]
r = case.simulate(T, engine='numba', tolerance='scipy')   # as item 1
peak = tracemalloc.get_traced_memory()[1] - base
result = r.time.nbytes + r.outputs.nbytes + r.states.nbytes
print(peak, result, r.success)
"""


def memory():
    peak, result, ok = subprocess_run(MEMORY)
    peak, result = float(peak), float(result)
    print(f"6. peak memory of a 500 s Case 1 run (50 001 output times, "
          f"tolerance='scipy'): "
          f"{peak / 2**20:.0f} MB above the baseline, for {result / 2**20:.0f}"
          f" MB of result arrays: {peak / result:.2f}x (target <= 2x)")


# -- 7. large grids -----------------------------------------------------------

def large_grid(n=6, m=5, calls=300):
    plant = ac.strict_feedback_plant(
        [(lambda t, x, i=i: 0.5 * math.sin(x[i])) for i in range(n)])
    design = ac.adsc_design(
        c=[2.0] * n, eps=1.0, mu=1.0, vartheta=0.1, eta=1e-3, Phi=1.0,
        tau=0.02, pi=5.0, theta0=0.0, delta0=1.0,
        centers=np.linspace(-4, 4, m), width=8.0 / (m - 1) * 0.75)
    loop = ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(math.sin, math.cos),
                               design)
    eng = engine.NumbaEngine(loop, None, None, None, {})
    rules = sum(m ** i for i in range(1, n + 1))
    rng = np.random.default_rng(0)
    X = rng.normal(scale=0.5, size=(calls, loop.nstates))
    t = 0.01 * np.arange(calls)
    dx = np.empty(loop.nstates)
    drive, rhs = _driver(), _rhs(eng.program)
    drive(rhs, t, X, eng.p, dx, 1.0)
    times = []
    for _ in range(7):
        start = time.perf_counter()
        drive(rhs, t, X, eng.p, dx, 1.0)
        times.append((time.perf_counter() - start) / calls)
    per = statistics.median(times)
    print(f"7. large grid n = {n}, m = {m}: {rules} rules, {loop.nstates} "
          f"states: {per * 1e6:.1f} us per evaluation, "
          f"{per / rules * 1e9:.2f} ns per rule (target <= 2)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=15)
    parser.add_argument('--quick', action='store_true')
    args = parser.parse_args(argv)
    case, T, warm = warm_case1(args.runs, args.quick)
    per_evaluation(case, args.runs)
    outputs_share(case, T, warm, args.runs)
    fixed_cost(case, args.runs)
    fresh_processes()
    other_parameters(case, T, args.runs)
    memory()
    large_grid()


if __name__ == '__main__':
    main()
