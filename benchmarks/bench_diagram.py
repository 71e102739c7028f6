"""Drawing time of `block_diagram` on the paper's loop.

Run: ``python benchmarks/bench_diagram.py [--runs 7]``. Prints the median
and the best of ``--runs`` renders (layout, matplotlib drawing and the SVG
text that Jupyter shows) of ``block_diagram(paper_case(1).closed_loop)``
for each `detail`, against the target of issue 21 (<= 1 s), and the first
render of the process apart (it loads fonts), with the machine's load.
"""

import argparse
import os
import statistics
import time

import adsc_control as ac
from adsc_control.diagram import block_diagram

TARGET = 1.0


def render(sys, detail):
    t0 = time.perf_counter()
    block_diagram(sys, detail)._repr_svg_()
    return time.perf_counter() - t0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=7)
    args = parser.parse_args(argv)
    loop = ac.paper_case(1).closed_loop
    load = os.getloadavg()[0]
    first = render(loop, 'blocks')
    print(f"first render of the process (fonts load): {first:.3f} s")
    for detail in ('blocks', 'signals'):
        times = [render(loop, detail) for _ in range(args.runs)]
        median = statistics.median(times)
        print(f"block_diagram(paper_case(1).closed_loop, {detail!r}) + SVG: "
              f"median {median:.3f} s, best {min(times):.3f} s of "
              f"{args.runs} (target <= {TARGET:g} s: "
              f"{'met' if median <= TARGET else 'NOT met'})")
    print(f"load average {load:.2f} before, {os.getloadavg()[0]:.2f} after "
          f"({os.cpu_count()} CPUs)")


if __name__ == '__main__':
    main()
