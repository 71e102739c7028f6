"""Cost of the RBF network approximator against the fuzzy one.

Run: ``python benchmarks/bench_rbf.py [--runs 5]``. Prints the microseconds
per call of the step-3 block's python callbacks (output then update at a
new input, as the python engine calls them; 125 weights each), and for
converged Case 1 (rtol 1e-8, atol 1e-11, engine='numba', compiled once
before timing) the median wall time, right-hand-side evaluations and
max|e| on [10, 20] s with fuzzy approximators, plain RBF networks and
normalized RBF networks (the last is the fuzzy system, to rounding).
"""

import argparse
import statistics
import time

import numpy as np

import adsc_control as ac
from adsc_control import rbf


def per_call(block, points):
    theta = np.full(block.nstates, 0.025)
    start = time.perf_counter()
    for u in points:
        block.output(0.0, theta, u)
        block.dynamics(0.0, theta, u)
    return (time.perf_counter() - start) / len(points) * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    points = [np.append(rng.uniform(-3, 3, 3), 0.1) for _ in range(2000)]
    fuzzy = ac.fuzzy_approximator(ac.FuzzyBasis(ac.PAPER_CENTERS,
                                                ac.PAPER_WIDTH, 3),
                                  40.0, 1e-3, 0.025)
    print("step-3 callbacks, output + update at a new input (us/call):")
    for label, block in (
            ("fuzzy", fuzzy),
            ("rbf", rbf.rbf_approximator(ac.PAPER_CENTERS, ac.PAPER_WIDTH,
                                         40.0, 1e-3, 0.025, n_inputs=3)),
            ("rbf normalized", rbf.rbf_approximator(
                ac.PAPER_CENTERS, ac.PAPER_WIDTH, 40.0, 1e-3, 0.025,
                n_inputs=3, normalize=True))):
        print(f"  {label:<15} {per_call(block, points):8.1f}")

    rows = {}
    for normalize in (False, True):
        rbf.case1_with_rbf(normalize=normalize)        # compile, warm up
        times = []
        for _ in range(args.runs):
            start = time.perf_counter()
            out = rbf.case1_with_rbf(normalize=normalize)
            times.append(time.perf_counter() - start)
        label = "rbf normalized" if normalize else "rbf"
        rows["fuzzy"] = out["fuzzy"]
        rows[label] = dict(out["rbf"], wall=statistics.median(times))
    print("\nconverged Case 1, engine='numba' (wall: median of both runs "
          "of case1_with_rbf):")
    print(f"  {'':<15} {'max|e| [10,20]':>15} {'evaluations':>12}")
    for label, run in rows.items():
        print(f"  {label:<15} {run['max_abs_e']:15.4g} "
              f"{run['rhs_evaluations']:12d}")
    print(f"  wall per comparison: "
          f"{rows['rbf']['wall']:.2f} s (plain), "
          f"{rows['rbf normalized']['wall']:.2f} s (normalized)")


if __name__ == "__main__":
    main()
