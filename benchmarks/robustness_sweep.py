"""Case 1 under random actuator-fault scenarios, with `sweep`.

Run: ``python benchmarks/robustness_sweep.py [--scenarios 100] [--seed 0]
[--workers N] [--engine numba]``. Each scenario draws a constant or
time-varying effectiveness ρ in [0.1, 1], a constant or sinusoidal bias
with |f0| <= 0.1 and an onset t1 in [0, 15] s (the paper's fault model
(2), as `adsc_control.sweeps.fault_model` parameters), simulates Case 1
(the paper's design) to 20 s and records whether the run stayed bounded
and max|e| on [t1 + 2, 20] s. It prints one line per scenario and a
summary: how many stayed bounded, the worst error, and the scenario it
came from. For faults of every kind of the library, see
``adsc-control sweep`` (adsc_control/cli/sweep.py).
"""

import argparse
import math
import time

import numpy as np

import adsc_control as ac
from adsc_control.sweeps import SerialExecutor, sweep


_CASE = []


def _case():
    """Case 1, one object: serial sweeps of it reuse its built loops."""
    if not _CASE:
        _CASE.append(ac.paper_case(1))
    return _CASE[0]


def draw(rng):
    """One random fault scenario, as a `sweep` scenario plus a label."""
    t1 = float(rng.uniform(0, 15))
    if rng.random() < 0.5:
        level = float(rng.uniform(0.1, 1.0))
        rho = dict(rho=level, rho_amp=0.0)
        rho_text = f"rho={level:.2f}"
    else:
        lo, hi = np.sort(rng.uniform(0.1, 1.0, 2))
        w, ph = float(rng.uniform(0.2, 2.0)), float(rng.uniform(0, 2 * np.pi))
        mid, amp = float((lo + hi) / 2), float((hi - lo) / 2)
        rho = dict(rho=mid, rho_amp=amp, rho_freq=w, rho_phase=ph)
        rho_text = f"rho={mid:.2f}+{amp:.2f}sin({w:.2f}t)"
    b = float(rng.uniform(-0.1, 0.1))
    if rng.random() < 0.5:
        f0, f0_text = dict(f0=b, f0_amp=0.0), f"f0={b:+.3f}"
    else:
        wb = float(rng.uniform(0.2, 3.0))
        f0 = dict(f0=0.0, f0_amp=b, f0_freq=wb, f0_phase=0.0)
        f0_text = f"f0={b:+.3f}sin({wb:.2f}t)"
    scenario = dict(fault='actuator_fault', t1=t1, **rho, **f0)
    return scenario, f"t1={t1:5.2f} {rho_text} {f0_text}"


def _late_error(table, traces):
    """max|e| on [t1 + 2, T] of each row (inf where the run failed)."""
    t = traces['time'].to_numpy()
    e = np.abs(traces['e'].to_numpy())
    out = []
    for k, (t1, ok) in enumerate(zip(table.t1, table.success)):
        late = t >= min(t1 + 2.0, t[-1])
        out.append(float(np.nanmax(e[k, late])) if ok else math.inf)
    return out


def run(scenario, max_evaluations=300_000, engine='numba'):
    """Simulate one scenario.

    Returns (bounded, max|e| after t1 + 2, message).
    """
    table, traces = sweep(_case(), [scenario], engine=engine,
                          executor=SerialExecutor(), progress=False,
                          keep=['e'], max_evaluations=max_evaluations)
    bounded = bool(table.success[0]) and np.isfinite(table.max_abs_e[0])
    return bounded, _late_error(table, traces)[0], table.message[0]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenarios', type=int, default=100)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--workers', type=int, default=None)
    parser.add_argument('--engine', default='numba')
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    drawn = [draw(rng) for _ in range(args.scenarios)]
    start = time.perf_counter()
    table, traces = sweep(_case(), [s for s, _ in drawn],
                          engine=args.engine, executor=args.workers,
                          keep=['e'], max_evaluations=300_000)
    errors = _late_error(table, traces)
    for k, ((_, label), err) in enumerate(zip(drawn, errors)):
        ok = bool(table.success[k])
        print(f"{k:3d} {'bounded ' if ok else 'UNBOUNDED'} "
              f"max|e|[t1+2,20]={err:8.4f}  {label} {table.message[k]}")
    bounded = [(err, label) for (_, label), err, ok in
               zip(drawn, errors, table.success) if ok]
    print(f"\n{len(bounded)} of {len(table)} scenarios stayed bounded "
          f"({time.perf_counter() - start:.0f} s)")
    if bounded:
        err, label = max(bounded)
        print(f"worst max|e| on [t1 + 2, 20] s among them: {err:.4f} "
              f"({label})")


if __name__ == '__main__':
    main()
