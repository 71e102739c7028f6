"""Redraw time of the explorer after a slider change, on Case 1.

Run: ``python benchmarks/bench_explore.py [--runs 15] [--python-runs 5]
[--profile 15]``. Builds ``explore(1)`` headless (ipywidgets without a
front end), warms it (the first run loads or compiles the compiled engine),
then moves sliders one at a time (τ3, c1, ϑ, Φ3, π, t1, each to a new
value and back, in turn) and times each redraw: the simulation, the drawing
(the figures of merit, the lines and limits, the matplotlib figure to PNG
into the image widget, the status line) and the total, in wall-clock
seconds, and the total in CPU seconds of this process. Prints median, min
and max per engine: the compiled engine (``engine='numba'``, compiled code
warm) and the python engine (the fallback); then the profile of one more
redraw on the compiled engine (the functions that take the most time of
their own). The target is a median total of at most 0.3 s with compiled
code warm.

Every run is at the explorer's tolerances (`adsc_control.explore.TOLERANCE`,
those `PaperCase.simulate` defaults to) and keeps the solver's accepted steps
for the figures of merit; the first line says which, with the machine's load
average, and the last line gives the load again: the wall-clock timings of a
shared machine move with it (a busy machine makes the wall-clock total
longer than the CPU total), the CPU seconds much less.
"""

import argparse
import cProfile
import io
import os
import pstats
import statistics
import time

from adsc_control.cases import TOLERANCES
from adsc_control.explore import TOLERANCE, Explorer, available_engine

#: The slider moves, in turn: (control, new value); each goes back after.
MOVES = (('tau3', 0.03), ('c1', 4.0), ('vartheta', 0.15), ('Phi3', 80.0),
         ('pi', 3.0), ('t1', 7.0))

TARGET = 0.3

#: The parts of a redraw (`Explorer.timings`), in the order printed; the
#: last line, ``cpu``, is measured here.
PARTS = ('simulate', 'draw', 'figures', 'plot', 'render', 'status', 'total')


def load():
    return ', '.join(f"{x:.2f}" for x in os.getloadavg())


def move(ex, k, defaults):
    """The `k`-th slider move of `MOVES` (even: to the new value, odd:
    back); the CPU seconds it took."""
    key, value = MOVES[(k // 2) % len(MOVES)]
    cpu = time.process_time()
    ex.controls[key].value = value if k % 2 == 0 else defaults[key]
    cpu = time.process_time() - cpu
    if ex.message is not None:
        raise SystemExit(f"{key} = {ex.controls[key].value}: {ex.message}")
    return cpu


def measure(engine, runs):
    """Timings of `runs` redraws after single slider moves; the explorer."""
    start = time.perf_counter()
    ex = Explorer(1, engine=engine)
    built = time.perf_counter() - start
    if ex.engine != engine:
        raise SystemExit(f"the explorer runs on '{ex.engine}', not "
                         f"'{engine}': {ex.engine_note}")
    defaults = {key: ex.controls[key].value for key, _ in MOVES}
    rows = []
    for k in range(runs):
        cpu = move(ex, k, defaults)
        rows.append(dict(ex.timings, cpu=cpu,
                         evaluations=ex.response.rhs_evaluations,
                         steps=ex.metrics['steps']))
    return built, rows, ex, defaults


def summary(name, rows):
    out = []
    for part in (*PARTS, 'cpu'):
        values = [r[part] for r in rows if part in r]
        if not values:
            continue
        label = {'cpu': 'total CPU', 'figures': '  figures', 'plot': '  plot',
                 'render': '  render', 'status': '  status'}.get(part, part)
        out.append(f"  {label:10s} median {statistics.median(values):7.3f} s"
                   f"   min {min(values):7.3f}   max {max(values):7.3f}")
    evaluations = statistics.median(r['evaluations'] for r in rows)
    steps = ("figures from the output points and the accepted steps"
             if all(r['steps'] for r in rows) else
             "NO accepted steps kept on some runs: figures from the output "
             "points only")
    return "\n".join([f"{name} ({len(rows)} redraws, median "
                      f"{evaluations:.0f} RHS evaluations per run; "
                      f"{steps})"] + out)


def profile(ex, defaults, k, lines):
    """The profile of one redraw (slider move `k`): the `lines` functions
    that take the most time of their own (not counting their callees)."""
    prof = cProfile.Profile()
    prof.enable()
    move(ex, k, defaults)
    prof.disable()
    text = io.StringIO()
    stats = pstats.Stats(prof, stream=text)
    stats.strip_dirs().sort_stats('tottime').print_stats(lines)
    body = [line for line in text.getvalue().splitlines() if line.strip()]
    return "\n".join(["profile of one more redraw, by own time (the profiler "
                      "slows the python parts down):"] +
                     ["  " + line for line in body[2:]])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=15,
                        help='redraws with the compiled engine')
    parser.add_argument('--python-runs', type=int, default=5,
                        help='redraws with the python engine (0: skip)')
    parser.add_argument('--profile', type=int, default=15,
                        help='functions in the profile of one redraw on '
                             'the compiled engine (0: no profile)')
    args = parser.parse_args(argv)
    tol = ', '.join(f"{k} {v:g}" for k, v in TOLERANCES[TOLERANCE].items())
    print(f"tolerances '{TOLERANCE}' ({tol or 'solve_ivp defaults'}); "
          f"load average {load()} on {os.cpu_count()} cores")
    results = {}
    if available_engine('auto') == 'numba':
        built, rows, ex, defaults = measure('numba', args.runs)
        print(f"explore(1) built in {built:.2f} s (first run included: "
              f"loads or compiles the compiled code)")
        print(summary("engine 'numba', compiled code warm", rows))
        results['numba'] = statistics.median(r['total'] for r in rows)
        if args.profile:
            print(profile(ex, defaults, args.runs, args.profile))
    else:
        print("the compiled engine is not available: numba does not "
              "import")
    if args.python_runs:
        _, rows, _, _ = measure('python', args.python_runs)
        print(summary("engine 'python' (the fallback)", rows))
        results['python'] = statistics.median(r['total'] for r in rows)
    if 'numba' in results:
        ok = results['numba'] <= TARGET
        print(f"median redraw after a slider change, compiled: "
              f"{results['numba']:.3f} s (target <= {TARGET} s: "
              f"{'met' if ok else 'NOT met'}); load average now {load()}")


if __name__ == '__main__':
    main()
