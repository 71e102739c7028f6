"""Start-up costs: the import, the first compile, the first result.

Run: ``python benchmarks/bench_startup.py [--runs 7] [--cold-runs 2]``.
Each figure is measured in fresh interpreters (``python -c``), the
median of ``--runs`` interleaved runs, and printed with its target
(issue 19) and the machine's load:

1. ``import adsc_control`` against ``import control`` (paired, in
   alternation; target: at most 0.2 s more);
2. the cold first call: Case 1 (0..20 s, converged tolerances, the
   compiled engine) in a process whose caches (numba's and the
   engine's) are empty (target <= 10 s);
3. a new diagram of known block kinds: Case 1 with a ``dead_zone``
   fault, in a process whose kernels are cached but whose diagram was
   never compiled (target <= 2.5 s);
4. a fresh process with a warm cache: from after the import to the first
   result of Case 1 (target <= 0.3 s).

The figures are wall times of whole steps, so a loaded machine inflates
them: the load average before and after is printed beside them.
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent

IMPORT = """
import time
t0 = time.perf_counter()
import {module}
print(time.perf_counter() - t0)
"""

FIRST_RESULT = """
import time
import adsc_control as ac
t0 = time.perf_counter()
case = ac.paper_case(1)
loop, x0 = case.closed_loop, case.initial_state
if {fault!r}:
    loop = ac.adsc_closed_loop(case.plant, ac.faults.FAULTS[{fault!r}](),
                               case.reference, case.design)
r = ac.simulate(loop, case.timepts(), x0, engine='numba',
                solve_ivp_kwargs=dict(ac.cases.TOLERANCES['converged']))
assert r.success, r.message
print(time.perf_counter() - t0)
"""


def load():
    """The 1-minute load average, as text."""
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except OSError:                                 # pragma: no cover
        return "unknown"


def seconds(code, env=None):
    """Run `code` in a fresh interpreter; the float it prints."""
    done = subprocess.run([sys.executable, '-c', code], check=True,
                          capture_output=True, text=True, cwd=str(HERE),
                          env=dict(os.environ, **(env or {})))
    return float(done.stdout.split()[-1])


def verdict(value, target):
    return "met" if value <= target else "NOT met"


def imports(runs):
    pairs = [(seconds(IMPORT.format(module='control')),
              seconds(IMPORT.format(module='adsc_control')))
             for _ in range(runs)]
    control = statistics.median(c for c, _ in pairs)
    ours = statistics.median(a for _, a in pairs)
    extra = statistics.median(a - c for c, a in pairs)
    print(f"1. import control {control:.3f} s, import adsc_control "
          f"{ours:.3f} s: {extra:+.3f} s more (median of {runs} pairs; "
          f"target <= 0.2 s: {verdict(extra, 0.2)})")


def cold(runs):
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as numba_cache, \
                tempfile.TemporaryDirectory() as own_cache:
            times.append(seconds(FIRST_RESULT.format(fault=''), dict(
                NUMBA_CACHE_DIR=numba_cache, ADSC_CONTROL_CACHE=own_cache)))
    value = statistics.median(times)
    print(f"2. cold first call, Case 1, empty caches: {value:.2f} s "
          f"(median of {runs}; all {', '.join(f'{t:.1f}' for t in times)}"
          f" s; target <= 10 s: {verdict(value, 10)})")


def new_diagram(runs):
    # compile the kernels once (numba's cache), then each run gets an
    # empty engine cache: its diagram's own code is new
    with tempfile.TemporaryDirectory() as own_cache:
        seconds(FIRST_RESULT.format(fault='dead_zone'),
                dict(ADSC_CONTROL_CACHE=own_cache))
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as own_cache:
            times.append(seconds(FIRST_RESULT.format(fault='dead_zone'),
                                 dict(ADSC_CONTROL_CACHE=own_cache)))
    value = statistics.median(times)
    print(f"3. a new diagram of known kinds (Case 1, dead_zone fault), "
          f"to the first result: {value:.2f} s (median of {runs}; target "
          f"<= 2.5 s: {verdict(value, 2.5)})")


def warm(runs):
    seconds(FIRST_RESULT.format(fault=''))           # the cache, warm
    times = [seconds(FIRST_RESULT.format(fault='')) for _ in range(runs)]
    value = statistics.median(times)
    print(f"4. fresh process, warm cache, after the import to the first "
          f"result of Case 1: {value:.3f} s (median of {runs}; target "
          f"<= 0.3 s: {verdict(value, 0.3)})")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=7,
                        help='fresh processes per figure (default 7)')
    parser.add_argument('--cold-runs', type=int, default=2,
                        help='cold compiles (default 2; ~10-20 s each)')
    args = parser.parse_args(argv)
    print(f"python {sys.version.split()[0]} on {os.cpu_count()} CPUs; "
          f"load average {load()} before")
    imports(args.runs)
    cold(args.cold_runs)
    new_diagram(args.runs)
    warm(args.runs)
    print(f"load average {load()} after")


if __name__ == '__main__':
    main()
