"""Wall time of `adsc_control.tune` on Case 1, warm.

Run: ``python benchmarks/bench_tune.py [--budget 500] [--workers 2]
[--seed 0] [--tolerance converged]``.

``tune(paper_case(1), budget=500)`` with its defaults (Note 7's space
c1, ϑ, τ; objectives max|e| on [10, 20] s and ∫u² dt; the search at
tolerance 'scipy' with 200 000 right-hand-side evaluations per trial at
most, then the front confirmed at 'converged') on a process pool of
``--workers`` made by the call itself, as a user's call makes it.
Warm: a small tune first fills numba's disk cache and loads the
compiled loop, so the timed call measures the search, not the
compiler. Printed: the measured wall time against the target (60 s on 2
cores), the CPU seconds of this process and its workers, the trials
per second, how many ran to the end, the size of the front, and the
load average before and after (on a loaded machine the wall time says
little: compare the CPU seconds).
"""

import argparse
import os
import resource
import time

import adsc_control as ac
from adsc_control.tune import tune

TARGET_S = 60.0


def _cpu():
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _load():
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--budget', type=int, default=500)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--tolerance', default='scipy',
                        choices=('converged', 'scipy'))
    parser.add_argument('--save', metavar='CSV', help="write the table")
    args = parser.parse_args(argv)
    case = ac.paper_case(1)
    # warm: compile or load the loop, in this process and the cache
    tune(ac.paper_case(1, t_final=1.0), budget=2, executor=1,
         progress=False, plot=False)
    print(f"cores {os.cpu_count()}, workers {args.workers}; load average "
          f"before: {_load()}")
    cpu, start = _cpu(), time.perf_counter()
    table, _ = tune(case, budget=args.budget, seed=args.seed,
                    executor=args.workers, tolerance=args.tolerance,
                    progress=False, plot=False)
    wall, cpu = time.perf_counter() - start, _cpu() - cpu
    ok = int(table.success.sum())
    print(f"tune(paper_case(1), budget={args.budget}, tolerance="
          f"{args.tolerance!r}) on {args.workers} workers: {wall:.1f} s "
          f"wall (target <= {TARGET_S:g} s on 2 cores), {cpu:.1f} CPU s, "
          f"{args.budget / wall:.1f} trials/s")
    print(f"  confirmed at {table.attrs['confirm']!r}: "
          f"{table.attrs['confirmed']} trials")
    print(f"  {ok} of {len(table)} trials ran to the end, "
          f"{int(table.pareto.sum())} on the front; paper's design on the "
          f"front: {bool(table.pareto.iloc[0])}; evaluations: median "
          f"{int(table.evaluations.median())}, total "
          f"{int(table.evaluations.sum())}")
    failed = table[~table.success]
    print(f"  failed trials: {len(failed)}, their share of the evaluations "
          f"{failed.evaluations.sum() / max(1, table.evaluations.sum()):.0%}"
          f"; most evaluations of a trial that ran to the end: "
          f"{int(table.evaluations[table.success].max())}")
    if args.save:
        table.to_csv(args.save)
    print(f"load average after: {_load()}")
    print(f"CPU seconds / workers: {cpu / args.workers:.1f} s (the wall "
          f"time on {args.workers} otherwise idle cores, roughly)")
    print(f"{'PASS' if wall <= TARGET_S else 'OVER'}: {wall:.1f} s against "
          f"{TARGET_S:g} s")


if __name__ == '__main__':
    main()
