"""Throughput, overhead, scaling and memory of `adsc_control.sweeps.sweep`.

Run: ``python benchmarks/bench_sweep.py [--repeat 3] [--quick]
[--tolerance scipy|converged] [--only 1 ...]``. Random fault scenarios
of Case 1 (`random_faults`), engine numba, the tolerance given (default
``'scipy'``, at which the targets of issue 19 were set; at
``'converged'``, the sweep's default, a scenario costs about 8 times the
evaluations). CPU is user + system time of every process involved (the
driver and its workers: ``getrusage`` of the process and its children,
or /proc of a pool's workers), counted from after ``import
adsc_control``; the machine's load average is printed with each item,
since on a loaded machine the wall times say little and the CPU times
grow too (shared caches), which the paired plain loop shows.

1. Targets of issue 19, each printed with the measured value, the target
   and the plain loop measured in the same run (paired: the two sides
   alternate, `--repeat` times; medians). The plain loop is what a user
   would write: one closed loop per fault kind, `simulate(params=...)`
   per scenario at the same tolerance, output times and accepted steps,
   `case_metrics` of each. Two settings:

   a. cold: ``sweep(case, scenarios, executor=2)`` in a fresh process
      (the pool's start-up, the workers' loading of the compiled loops
      and everything else counted) against the plain loop in a fresh
      process (its loading of the compiled loops counted);
   b. warm: a process pool of 2 that has run a sweep of the case before
      against the plain loop in a process that has run every kind once.

   Targets: >= 80 scenarios per CPU-second; the sweep's CPU at most 1.05x
   the plain loop's; 1000 scenarios on 2 workers in at most 7 s (on a
   quiet machine).
2. 300 scenarios on two workers against one: throughput ratio (target
   >= 1.7x), and scenarios per CPU-second of each;
3. 1000 scenarios on a dask ``LocalCluster`` (one process per core, one
   thread each) against the process pool (target within 1.3x);
4. 10 000 scenarios, metrics only, in a fresh process: peak memory of
   that driving process (target < 500 MB).

``--quick`` divides the sizes by 10; ``--only 1`` (repeatable) runs some.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import adsc_control as ac
from adsc_control.sweeps import random_faults, sweep

CASE = None
TOLERANCE = 'scipy'
TARGET_RATE, TARGET_RATIO, TARGET_WALL = 80.0, 1.05, 7.0


def _case():
    global CASE
    if CASE is None:
        CASE = ac.paper_case(1)
    return CASE


def _load():
    return os.getloadavg()[0]


def _cpu(pids):
    """User + system CPU seconds of processes, from /proc."""
    tick = os.sysconf('SC_CLK_TCK')
    total = 0.0
    for pid in pids:
        try:
            with open(f'/proc/{pid}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except OSError:
            pass
    return total


def _rusage():
    """CPU seconds of this process and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


# -- the plain loop -----------------------------------------------------------

class PlainLoop:
    """`simulate(params=...)` per scenario, one loop per fault kind.

    What the sweep is measured against (and tested against: the same
    figures): no sweep machinery, the same tolerance, output times,
    accepted steps and figures of merit (`case_metrics`).
    """

    def __init__(self, case, tolerance):
        from adsc_control.cases import TOLERANCES
        self.case, self.loops = case, {}
        self.ivp = dict(TOLERANCES[tolerance])
        self.base = dict(zip(case.closed_loop.state_labels,
                             case.initial_state))
        self.timepts = case.timepts()
        self.sim_cpu = 0.0          # CPU seconds inside simulate

    def loop(self, kind):
        if kind not in self.loops:
            from adsc_control.closed_loop import adsc_closed_loop
            from adsc_control.sweeps.fault_model import kind_fault
            c = self.case
            system = adsc_closed_loop(c.plant, kind_fault(kind), c.reference,
                                      c.design)
            x0 = [self.base.get(s, 0.0) for s in system.state_labels]
            # its code loaded now, as the sweep's warm-up does, so that
            # the runs' CPU is the runs' on both sides
            ac.simulate(system, [0.0, 1e-6], x0, engine='numba',
                        ignore_errors=True)
            self.loops[kind] = system, x0
        return self.loops[kind]

    def run(self, scenario):
        from adsc_control.metrics import case_metrics
        params = {k: v for k, v in scenario.items() if k != 'fault'}
        system, x0 = self.loop(scenario['fault'])
        cpu = time.process_time()
        resp = ac.simulate(system, self.timepts, x0, params=params,
                           engine='numba', ignore_errors=True,
                           solve_ivp_kwargs=self.ivp, record_steps=True)
        self.sim_cpu += time.process_time() - cpu
        T, end = float(self.timepts[-1]), float(resp.time[-1])
        spans = [(1.0, T), (0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, T)]
        return case_metrics(resp, windows=[w for w in spans
                                           if w[1] <= end])

    def __call__(self, scenarios):
        return [self.run(s) for s in scenarios]


def _warm_plain(plain):
    """Every kind's code loaded in this process."""
    plain(random_faults(40, seed=12345))


# -- 1. targets: cold (fresh processes) and warm ------------------------------

def _child(kind, n, tolerance):
    """In a fresh process: CPU and wall of a plain loop or a sweep."""
    scenarios = random_faults(n, seed=0)
    case = _case()
    cpu0, start = _rusage(), time.perf_counter()
    if kind == 'plain':
        plain = PlainLoop(case, tolerance)
        plain(scenarios)
        sim = plain.sim_cpu
    else:
        sim = _sim(sweep(case, scenarios, executor=2, progress=False,
                         tolerance=tolerance))
    wall = time.perf_counter() - start
    print(json.dumps(dict(cpu=_rusage() - cpu0, wall=wall, sim=float(sim))))


def _fresh(kind, n):
    out = subprocess.run([sys.executable, __file__, '--child', kind,
                          str(n), '--tolerance', TOLERANCE],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def _warm_pool(pool):
    """A sweep of the case before: every kind loaded on every worker."""
    sweep(_case(), random_faults(80, seed=12345), executor=pool,
          progress=False, chunksize=1, tolerance=TOLERANCE)


def _timed(executor, scenarios, pids=()):
    cpu0, own0 = _cpu(pids), time.process_time()
    start = time.perf_counter()
    table = sweep(_case(), scenarios, executor=executor, progress=False,
                  tolerance=TOLERANCE)
    wall = time.perf_counter() - start
    cpu = _cpu(pids) - cpu0 + time.process_time() - own0
    return wall, cpu, table


def _sim(table):
    """CPU seconds of a sweep's simulate calls (NaN before cpu_time_s)."""
    if 'cpu_time_s' not in table:
        return float('nan')
    return float(table['cpu_time_s'].sum())


def _check(name, value, target, better, unit=''):
    ok = value >= target if better == 'higher' else value <= target
    sign = '>=' if better == 'higher' else '<='
    return (f"   {name}: {value:.3g}{unit} (target {sign} {target:g}{unit}) "
            f"{'met' if ok else 'NOT MET'}")


def _report(setting, n, sweeps, plains, loads):
    wall = statistics.median(s['wall'] for s in sweeps)
    cpu = statistics.median(s['cpu'] for s in sweeps)
    plain_cpu = statistics.median(p['cpu'] for p in plains)
    ratios = [s['cpu'] / p['cpu'] for s, p in zip(sweeps, plains)]
    ratio = statistics.median(ratios)
    # CPU outside the scenarios' simulate calls (the sweep's rows carry
    # each call's CPU time, measured in the worker): the overhead, free
    # of what the load does to the runs themselves
    over = statistics.median(s['cpu'] - s['sim'] for s in sweeps)
    plain_over = statistics.median(p['cpu'] - p['sim'] for p in plains)
    plain_sim = statistics.median(p['sim'] for p in plains)
    sim = statistics.median(s['sim'] for s in sweeps)
    print(f"1{setting}. {n} scenarios, medians of {len(sweeps)} paired runs "
          f"(load average {min(loads):.1f}..{max(loads):.1f}): sweep "
          f"{cpu:.2f} CPU-s, {wall:.2f} s wall; plain loop "
          f"{plain_cpu:.2f} CPU-s ({n / plain_cpu:.1f} scenarios per "
          f"CPU-second)", flush=True)
    print(_check("scenarios per CPU-second", n / cpu, TARGET_RATE,
                 'higher') + f" [plain loop {n / plain_cpu:.1f}]")
    print(_check("sweep CPU / plain loop CPU", ratio, TARGET_RATIO, 'lower')
          + f" [pairs: {', '.join(f'{r:.3f}' for r in ratios)}]")
    print(f"   CPU outside the simulate calls: sweep {over:.2f} s, plain "
          f"loop {plain_over:.2f} s (inside them: {sim:.2f} s and "
          f"{plain_sim:.2f} s); at equal simulation CPU the sweep costs "
          f"{(plain_sim + over) / (plain_sim + plain_over):.3f}x the "
          f"plain loop")
    print(_check(f"wall time, {n} scenarios on 2 workers", wall,
                 TARGET_WALL * n / 1000, 'lower', ' s')
          + f" [plain loop {plain_cpu:.2f} s on one core; load "
            f"{statistics.median(loads):.1f}]", flush=True)


def targets(n, repeat):
    print(f"1. targets of issue 19: {n} random fault scenarios, 2 workers, "
          f"tolerance={TOLERANCE!r}", flush=True)
    sweeps, plains, loads = [], [], []
    for _ in range(repeat):
        loads.append(_load())
        plains.append(_fresh('plain', n))
        sweeps.append(_fresh('sweep', n))
    _report('a (cold: fresh processes)', n, sweeps, plains, loads)
    scenarios = random_faults(n, seed=0)
    plain = PlainLoop(_case(), TOLERANCE)
    _warm_plain(plain)
    sweeps, plains, loads = [], [], []
    with ProcessPoolExecutor(2) as pool:
        _warm_pool(pool)
        pids = list(pool._processes)
        for _ in range(repeat):
            loads.append(_load())
            start, cpu0 = time.perf_counter(), time.process_time()
            sim0 = plain.sim_cpu
            plain(scenarios)
            plains.append(dict(cpu=time.process_time() - cpu0,
                               wall=time.perf_counter() - start,
                               sim=plain.sim_cpu - sim0))
            wall, cpu, table = _timed(pool, scenarios, pids)
            sweeps.append(dict(cpu=cpu, wall=wall,
                               sim=_sim(table)))
    _report('b (warm: pool and plain loop have run the case)', n, sweeps,
            plains, loads)


# -- 2-4 ---------------------------------------------------------------------

def scaling(n, repeat):
    """One worker against two, runs interleaved (the load changes)."""
    scenarios = random_faults(n, seed=1)
    walls, cpus = {1: [], 2: []}, {1: [], 2: []}
    with ProcessPoolExecutor(1) as one, ProcessPoolExecutor(2) as two:
        pools = {1: one, 2: two}
        for pool in pools.values():
            _warm_pool(pool)
        for _ in range(repeat):
            for workers, pool in pools.items():
                wall, cpu, _ = _timed(pool, scenarios, list(pool._processes))
                walls[workers].append(wall)
                cpus[workers].append(cpu)
    rate = {w: n / statistics.median(walls[w]) for w in walls}
    per_cpu = {w: n / statistics.median(cpus[w]) for w in cpus}
    print(f"2. {n} scenarios (interleaved, medians of {repeat}, load "
          f"{_load():.1f}): one worker {rate[1]:.1f}/s, two workers "
          f"{rate[2]:.1f}/s: {rate[2] / rate[1]:.2f}x (target >= 1.7x); "
          f"per CPU-second {per_cpu[1]:.0f} and {per_cpu[2]:.0f}",
          flush=True)


def dask_vs_pool(n, repeat):
    """A dask LocalCluster against the process pool, runs interleaved."""
    from distributed import Client, LocalCluster
    scenarios = random_faults(n, seed=0)
    workers = os.cpu_count()
    ratios, walls = [], {'pool': [], 'dask': []}
    with LocalCluster(n_workers=workers, threads_per_worker=1,
                      processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client, ProcessPoolExecutor(workers) as pool:
        executors = {'pool': pool, 'dask': client.get_executor()}
        for executor in executors.values():
            _warm_pool(executor)
        for _ in range(repeat):
            pair = {name: _timed(ex, scenarios)[0]
                    for name, ex in executors.items()}
            for name, wall in pair.items():
                walls[name].append(wall)
            ratios.append(pair['dask'] / pair['pool'])
    print(f"3. {n} scenarios, dask LocalCluster ({workers} processes) "
          f"against the process pool, interleaved (load {_load():.1f}): "
          f"{statistics.median(walls['dask']):.1f} s against "
          f"{statistics.median(walls['pool']):.1f} s, median ratio "
          f"{statistics.median(ratios):.2f}x (target <= 1.3x; "
          f"{', '.join(f'{r:.2f}' for r in ratios)})", flush=True)


def memory(n):
    start = time.perf_counter()
    out = subprocess.run([sys.executable, __file__, '--memory-child',
                          str(n), '--tolerance', TOLERANCE],
                         capture_output=True, text=True,
                         check=True).stdout.split()
    print(f"4. {n} scenarios, metrics only (load {_load():.1f}): peak memory "
          f"of the driving process {float(out[0]):.0f} MB (target < 500 MB; "
          f"largest worker {float(out[1]):.0f} MB), {float(out[2]):.0f} s "
          f"({time.perf_counter() - start:.0f} s with start-up)", flush=True)


def _memory_child(n):
    scenarios = random_faults(n, seed=2)
    start = time.perf_counter()
    sweep(_case(), scenarios, progress=False, tolerance=TOLERANCE)
    wall = time.perf_counter() - start
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(own, kids, wall)


def main(argv=None):
    global TOLERANCE
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--quick', action='store_true')
    parser.add_argument('--tolerance', choices=['scipy', 'converged'],
                        default='scipy')
    parser.add_argument('--only', choices=['1', '2', '3', '4'],
                        action='append')
    parser.add_argument('--scenarios', type=int, help="item 1's count "
                        "(default 1000, 100 with --quick)")
    parser.add_argument('--memory-child', type=int, help=argparse.SUPPRESS)
    parser.add_argument('--child', nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    TOLERANCE = args.tolerance
    if args.memory_child:
        return _memory_child(args.memory_child)
    if args.child:
        return _child(args.child[0], int(args.child[1]), TOLERANCE)
    scale = 10 if args.quick else 1
    only = set(args.only or '1234')
    print(f"random fault scenarios of Case 1, engine numba, tolerance="
          f"{TOLERANCE!r}, {os.cpu_count()} cores (load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())})", flush=True)
    if '1' in only:
        targets(args.scenarios or 1000 // scale, args.repeat)
    if '2' in only:
        scaling(300 // scale, args.repeat)
    if '3' in only:
        dask_vs_pool(1000 // scale, args.repeat)
    if '4' in only:
        memory(10_000 // scale)


if __name__ == '__main__':
    main()
