"""Wall time of Case 1 through the block diagram against the yardstick.

Run: ``python benchmarks/bench_case1.py [--runs 5]``. Prints, for
`paper_case(1).simulate()` (one-pass evaluation of the interconnect), for the
stock `control.input_output_response` on the same `InterconnectedSystem`
(once; it is slow) and for the hand-fused right-hand side of
`handfused_case1.py`: median, min and max wall time, right-hand-side
evaluations, microseconds per evaluation; the ratio blocks / hand-fused; the
largest trajectory differences; and the peak memory of one Case 1 run in a
fresh process. Runs are interleaved so that both see the same machine load.
"""

import argparse
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))

import control                                   # noqa: E402
import adsc_control as ac                        # noqa: E402
import handfused_case1 as hand                   # noqa: E402

MEMORY_PROBE = """
import resource, tracemalloc
import adsc_control as ac
case = ac.paper_case(1)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
case.simulate()
peak = tracemalloc.get_traced_memory()[1]
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(after / 1024, before / 1024, peak / 2**20)
"""


def hand_through_ioresp(T):
    """The hand-fused RHS wrapped as one block and run through
    `control.input_output_response`, with the same 24 outputs evaluated
    at every output time: what python-control's simulation itself costs
    on top of the yardstick, whatever the blocks do."""
    names = ['y', 'yd', 'e', 'u', 'delta_hat', 'alpha', 'v', 'rho', 'x1',
             'x2', 'x3', 'S1', 'S2', 'S3', 'y2d', 'psi2d', 'y3d', 'psi3d',
             'f1', 'f2', 'f3', 'f1_hat', 'f2_hat', 'f3_hat']

    def out(t, z, u, p):
        L = hand.laws(t, z)
        return [L['u']] * len(names)

    sys_h = control.nlsys(lambda t, z, u, p: hand.rhs(t, z), out, inputs=0,
                          outputs=names, states=hand.IY + 3, name='hand')
    return ac.simulate(sys_h, T, hand.initial_state(), breakpoints=[hand.T1])


def timed(fn):
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result


def stats(times):
    return statistics.median(times), min(times), max(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=5)
    args = parser.parse_args(argv)

    case = ac.paper_case(1)
    T = case.timepts()
    blocks, fused, floor = [], [], []
    for _ in range(args.runs):
        w, resp = timed(case.simulate)
        blocks.append(w)
        w, (t_h, y_h, nfev_h) = timed(lambda: hand.simulate(T))
        fused.append(w)
        w, _ = timed(lambda: hand_through_ioresp(T))
        floor.append(w)
    nfev_b = resp.rhs_evaluations
    w_stock, stock = timed(lambda: ac.simulate(case.closed_loop, T,
                                               case.initial_state, fast=False))
    direct = control.input_output_response(case.closed_loop, T, 0,
                                           case.initial_state)

    y = resp.outputs[resp.output_labels.index('y')]
    rows = [("blocks, one-pass (simulate)", stats(blocks), nfev_b),
            ("hand-fused numpy RHS", stats(fused), nfev_h),
            ("hand-fused RHS via input_output_resp", stats(floor), nfev_h),
            ("blocks, stock interconnect loop", (w_stock,) * 3,
             stock.rhs_evaluations)]
    print(f"Case 1, 161 states, RK45 rtol 1e-3 atol 1e-6, {args.runs} runs")
    print(f"{'way of simulating':38s} {'median':>8s} {'min':>8s} {'max':>8s}"
          f" {'RHS evals':>10s} {'us/eval':>8s}")
    for label, (med, lo, hi), nfev in rows:
        print(f"{label:38s} {med:8.3f} {lo:8.3f} {hi:8.3f} {nfev:10d}"
              f" {1e6 * med / nfev:8.1f}")
    ratio = statistics.median(blocks) / statistics.median(fused)
    print(f"ratio blocks / hand-fused (medians): {ratio:.2f}")
    print(f"ratio hand-fused via input_output_response / hand-fused: "
          f"{statistics.median(floor) / statistics.median(fused):.2f} "
          f"(python-control's own cost with a perfect right-hand side)")
    print(f"max |dy| one-pass vs stock loop (same tolerances): "
          f"{np.abs(y - stock.outputs[0]).max():.3g}")
    print(f"max |dy| blocks vs hand-fused (same tolerances): "
          f"{np.abs(y - y_h).max():.3g}")
    print(f"max |dy| simulate vs direct input_output_response "
          f"(no split at t1): {np.abs(y - direct.outputs[0]).max():.3g}")

    out = subprocess.run([sys.executable, '-c', MEMORY_PROBE], check=True,
                         capture_output=True, text=True).stdout.split()
    rss, rss_before, traced = map(float, out)
    print(f"peak memory of one Case 1 run: {rss:.0f} MB resident "
          f"({rss_before:.0f} MB after imports), {traced:.1f} MB allocated "
          f"by Python during the run")


if __name__ == '__main__':
    main()
