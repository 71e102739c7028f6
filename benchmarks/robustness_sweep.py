"""Case 1 under random actuator-fault scenarios.

Run: ``python benchmarks/robustness_sweep.py [--scenarios 100] [--seed 0]``.
Each scenario draws a constant or time-varying effectiveness ρ in [0.1, 1],
a constant or sinusoidal bias with |f0| <= 0.1 and an onset t1 in [0, 15] s,
simulates Case 1 (the paper's design) to 20 s and records whether the run
stayed bounded and max|e| on [t1 + 2, 20] s. It prints one line per
scenario and a summary: how many stayed bounded, the worst error, and the
scenario it came from.
"""

import argparse
import math
import time

import numpy as np

import adsc_control as ac


def draw(rng):
    """One random fault scenario, as `paper_case` overrides plus a label."""
    t1 = float(rng.uniform(0, 15))
    if rng.random() < 0.5:
        level = float(rng.uniform(0.1, 1.0))
        rho, rho_text = level, f"rho={level:.2f}"
    else:
        lo, hi = np.sort(rng.uniform(0.1, 1.0, 2))
        w, ph = float(rng.uniform(0.2, 2.0)), float(rng.uniform(0, 2 * np.pi))
        mid, amp = float((lo + hi) / 2), float((hi - lo) / 2)

        def rho(t, mid=mid, amp=amp, w=w, ph=ph):
            return mid + amp * math.sin(w * t + ph)
        rho_text = f"rho={mid:.2f}+{amp:.2f}sin({w:.2f}t)"
    b = float(rng.uniform(-0.1, 0.1))
    if rng.random() < 0.5:
        f0, f0_text = b, f"f0={b:+.3f}"
    else:
        wb = float(rng.uniform(0.2, 3.0))

        def f0(t, b=b, wb=wb):
            return b * math.sin(wb * t)
        f0_text = f"f0={b:+.3f}sin({wb:.2f}t)"
    return dict(rho=rho, f0=f0, t1=t1), f"t1={t1:5.2f} {rho_text} {f0_text}"


def run(overrides, max_evaluations=300_000):
    """Simulate one scenario; returns (bounded, max|e| after t1 + 2, message)."""
    case = ac.paper_case(1, **overrides)
    try:
        resp = case.simulate(max_evaluations=max_evaluations)
    except ac.SimulationError as exc:
        return False, math.inf, str(exc)
    t = resp.time
    e = resp.outputs[resp.output_labels.index('e')]
    late = t >= min(overrides['t1'] + 2.0, t[-1])
    bounded = bool(np.all(np.isfinite(resp.states))
                   and np.abs(resp.states).max() < 1e6)
    return bounded, float(np.abs(e[late]).max()), ""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--scenarios', type=int, default=100)
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    results, start = [], time.perf_counter()
    for k in range(args.scenarios):
        overrides, label = draw(rng)
        bounded, err, msg = run(overrides)
        results.append((bounded, err, label))
        print(f"{k:3d} {'bounded ' if bounded else 'UNBOUNDED'} "
              f"max|e|[t1+2,20]={err:8.4f}  {label} {msg}", flush=True)
    n_ok = sum(r[0] for r in results)
    worst = max((r for r in results if r[0]), key=lambda r: r[1],
                default=None)
    print(f"\n{n_ok} of {len(results)} scenarios stayed bounded "
          f"({time.perf_counter() - start:.0f} s)")
    if worst:
        print(f"worst max|e| on [t1 + 2, 20] s among them: {worst[1]:.4f} "
              f"({worst[2]})")


if __name__ == '__main__':
    main()
