"""Cost of one right-hand-side evaluation against the rules.

Run: ``python benchmarks/bench_scaling.py [--no-python]``. For a
strict-feedback plant of order n with f_i = 0.5 sin(x_i) and the
approximators of every step, it times the closed loop's right-hand side
at states that change from call to call (so that no memo helps): the
python engine's one-pass evaluation (as `simulate` uses it) and the
compiled one of ``engine='numba'`` (called from a compiled loop, as the
solver calls it). It prints microseconds per evaluation, the total number
of fuzzy rules (sum of m**i) and the cost per rule. Two tables: n = 2..6
with 5 memberships per variable, and 3, 5, 7 memberships at n = 3.
``--no-python`` skips the python column (slow for n = 6).
"""

import argparse
import math
import statistics
import time

import numpy as np

import adsc_control as ac
from adsc_control.engines.python import one_pass_system


def closed_loop(n, m):
    plant = ac.strict_feedback_plant(
        [lambda t, x, i=i: 0.5 * math.sin(x[i]) for i in range(n)])
    design = ac.adsc_design(
        c=[2.0] * n, eps=1.0, mu=1.0, vartheta=0.1, eta=1e-3, Phi=1.0,
        tau=0.02, pi=5.0, theta0=0.0, delta0=1.0,
        centers=np.linspace(-4, 4, m), width=8.0 / (m - 1) * 0.75)
    return ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(math.sin, math.cos),
                               design)


def python_cost(loop, states, repeats=3):
    fast = one_pass_system(loop).system
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for k, x in enumerate(states):
            fast.dynamics(0.01 * k, x, [])
        times.append((time.perf_counter() - start) / len(states))
    return statistics.median(times)


_DRIVER = None


def numba_cost(loop, states, repeats=7):
    global _DRIVER
    from numba import njit, types
    from adsc_control.engines import dopri5
    from adsc_control.engines.numba import NumbaEngine
    if _DRIVER is None:
        f_type = types.FunctionType(dopri5.EVAL_SIG)

        @njit(types.float64(f_type, types.float64[:, ::1],
                            types.float64[::1], types.float64[::1]))
        def drive(f, X, p, dx):
            s = 0.0
            for k in range(X.shape[0]):
                f(0.01 * k, X[k], p, dx, 1.0)
                s += dx[0]
            return s
        _DRIVER = drive
    eng = NumbaEngine(loop, None, None, None, {})
    X = np.ascontiguousarray(states)
    dx = np.empty(loop.nstates)
    _DRIVER(eng.program.f, X, eng.p, dx)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        _DRIVER(eng.program.f, X, eng.p, dx)
        times.append((time.perf_counter() - start) / len(X))
    return statistics.median(times)


def rules_of(n, m):
    return sum(m ** i for i in range(1, n + 1))


def table(title, cases, with_python):
    print(title)
    print(f"{'n':>3s} {'m':>3s} {'rules':>7s} {'states':>7s} "
          f"{'python us':>10s} {'us/1000 r':>10s} {'numba us':>9s} "
          f"{'ns/rule':>8s} {'ratio':>6s}")
    for n, m in cases:
        loop = closed_loop(n, m)
        rules = rules_of(n, m)
        rng = np.random.default_rng(0)
        calls = 300 if rules < 5000 else 60
        states = rng.normal(scale=0.5, size=(calls, loop.nstates))
        py = python_cost(loop, states) if with_python else math.nan
        nb = numba_cost(loop, states)
        print(f"{n:3d} {m:3d} {rules:7d} {loop.nstates:7d} {py * 1e6:10.1f}"
              f" {1e9 * py / rules:10.2f} {nb * 1e6:9.2f}"
              f" {1e9 * nb / rules:8.2f} {py / nb:6.0f}")
    print()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--no-python', action='store_true')
    args = parser.parse_args(argv)
    table("Order n, 5 memberships per variable",
          [(n, 5) for n in range(2, 7)], not args.no_python)
    table("Memberships m at order n = 3", [(3, m) for m in (3, 5, 7)],
          not args.no_python)


if __name__ == '__main__':
    main()
