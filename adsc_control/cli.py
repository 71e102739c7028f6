"""Command line: ``adsc-control reproduce {case1,...} --out DIR``."""

import argparse
import json
import pathlib
import sys
import threading
import time

__all__ = ['main', 'reproduce_case']

CASES = {'case1': 1, 'case2': 2, 'case3': 3}


def reproduce_case(number, out, stream=sys.stdout):
    """Simulate case `number`, write its figures and metrics into `out`.

    Returns the metrics dictionary (also written as ``case<k>_metrics.json``).
    """
    import matplotlib
    matplotlib.use('Agg')
    from .cases import paper_case
    from .figures import CASE_FIGURES, make_figure
    from .metrics import case_metrics

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case = paper_case(number)
    print(f"case {number}: {case.title}, simulating 0..{case.t_final:g} s "
          f"({case.closed_loop.nstates} states) ...", file=stream, flush=True)
    start = time.perf_counter()
    with _Progress(case.closed_loop.evaluations, case.t_final, stream):
        response = case.simulate()
    wall = time.perf_counter() - start
    print(f"case {number}: done in {wall:.2f} s", file=stream, flush=True)
    metrics = case_metrics(response, case.t_final)
    metrics.update(case=number, rhs_evaluations=response.rhs_evaluations,
                   wall_time_s=wall)
    figures = []
    for k in CASE_FIGURES[number]:
        path = out / f"figure_{k:02d}.png"
        make_figure(k, response).savefig(path, dpi=100)
        figures.append(path.name)
    metrics['figures'] = figures
    (out / f"case{number}_metrics.json").write_text(
        json.dumps(metrics, indent=2) + "\n")
    return metrics


class _Progress:
    """Print the simulated time every `period` s while a run goes on."""

    def __init__(self, counter, t_final, stream, period=1.0):
        self.counter, self.t_final = counter, t_final
        self.stream, self.period = stream, period
        self.done = threading.Event()

    def _tick(self):
        while not self.done.wait(self.period):
            t = self.counter.t
            if t is not None:
                print(f"  ... t = {t:5.2f} of {self.t_final:g} s",
                      file=self.stream, flush=True)

    def __enter__(self):
        if self.counter is not None:
            self.thread = threading.Thread(target=self._tick, daemon=True)
            self.thread.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        return False


def build_parser():
    parser = argparse.ArgumentParser(
        prog='adsc-control',
        description="Reproduce the simulation cases of the adaptive fuzzy "
                    "DSC paper. Without arguments: case 1 into ./figures.")
    sub = parser.add_subparsers(dest='command')
    rep = sub.add_parser('reproduce', help="simulate cases, write figures "
                         "(PNG) and metrics (JSON), print the metrics")
    rep.add_argument('case', choices=[*CASES, 'all'],
                     help="which case to reproduce")
    rep.add_argument('--out', default='figures', metavar='DIR',
                     help="output folder (default: ./figures)")
    return parser


def main(argv=None):
    """Entry point of the ``adsc-control`` console script."""
    from .metrics import format_metrics
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(['reproduce', 'case1'])
    names = list(CASES) if args.case == 'all' else [args.case]
    for name in names:
        metrics = reproduce_case(CASES[name], args.out)
        print(format_metrics(f"{name} (figures and metrics in {args.out})",
                             metrics))
    return 0
