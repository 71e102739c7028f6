"""Command line: ``adsc-control reproduce {case1,...} --out DIR``."""

import argparse
import json
import pathlib
import sys
import tempfile
import time

__all__ = ['main', 'reproduce_case', 'check_out', 'check_convergence']

CASES = {'case1': 1, 'case2': 2, 'case3': 3}


def reproduce_case(number, out, stream=sys.stdout, engine='numba',
                   tolerance='converged'):
    """Simulate case `number`, write its figures and metrics into `out`.

    Returns the metrics dictionary (also written as ``case<k>_metrics.json``).
    """
    import matplotlib
    matplotlib.use('Agg')
    from .cases import paper_case
    from .figures import CASE_FIGURES, make_figure
    from .cases import TOLERANCES
    from .metrics import case_metrics

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case = paper_case(number)
    print(f"case {number}: {case.title}, simulating 0..{case.t_final:g} s "
          f"({case.closed_loop.nstates} states) ...", file=stream, flush=True)
    start = time.perf_counter()
    response = case.simulate(progress=_Progress(case.t_final, stream),
                             engine=engine, tolerance=tolerance)
    wall = time.perf_counter() - start
    print(f"case {number}: done in {wall:.2f} s", file=stream, flush=True)
    metrics = case_metrics(response, case.t_final)
    tol = TOLERANCES[tolerance]
    metrics.update(case=number, engine=engine,
                   tolerance=(f"rtol {tol['rtol']:g}, atol {tol['atol']:g}"
                              if tol else "scipy's defaults (rtol 1e-3, "
                              "atol 1e-6): NOT converged"),
                   rhs_evaluations=response.rhs_evaluations,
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
    """A `simulate` progress callback: print the time every `period` s."""

    def __init__(self, t_final, stream, period=1.0):
        self.t_final, self.stream, self.period = t_final, stream, period
        self.last = time.perf_counter()

    def __call__(self, t):
        now = time.perf_counter()
        if now - self.last >= self.period:
            self.last = now
            print(f"  ... t = {t:5.2f} of {self.t_final:g} s",
                  file=self.stream, flush=True)


def check_convergence(numbers, engine, stream=None):
    """Print `adsc_control.convergence` of each case; 0 if every figure
    has converged, else 1 (``reproduce --check-convergence``)."""
    from .convergence import convergence, format_convergence
    stream = sys.stdout if stream is None else stream
    status = 0
    for number in numbers:
        print(f"case {number}: running at 4 tolerances on the {engine} "
              f"engine ...", file=stream, flush=True)
        table = convergence(number, engine=engine)
        print(format_convergence(table), file=stream, flush=True)
        late = list(table.index[~table['converged']])
        if late:
            status = 1
            print(f"case {number}: not converged: {', '.join(late)}",
                  file=stream, flush=True)
    return status


def build_parser():
    from . import __version__
    parser = argparse.ArgumentParser(
        prog='adsc-control',
        description="Reproduce the simulation cases of the adaptive fuzzy "
                    "DSC paper. Without arguments: case 1 into ./figures.")
    parser.add_argument('--version', action='version',
                        version=f'adsc-control {__version__}')
    sub = parser.add_subparsers(dest='command')
    rep = sub.add_parser('reproduce', help="simulate cases, write figures "
                         "(PNG) and metrics (JSON), print the metrics")
    rep.add_argument('case', choices=[*CASES, 'all'],
                     help="which case to reproduce")
    rep.add_argument('--engine', default='numba',
                     choices=['python', 'numba'],
                     help="numba (compiled, the default: its first run "
                          "compiles for 10-20 s, cached on disk) or python "
                          "(the reference, about 70 times slower)")
    rep.add_argument('--tolerance', default='converged',
                     choices=['converged', 'scipy'],
                     help="converged (rtol 1e-8, atol 1e-11, the default: "
                          "every figure within 1 %% of rtol 1e-10) or scipy "
                          "(solve_ivp's rtol 1e-3, atol 1e-6: the look of a "
                          "default run, figures not converged)")
    rep.add_argument('--out', default='figures', metavar='DIR',
                     help="output folder, created if missing (default: "
                          "./figures; use . for the working directory)")
    rep.add_argument('--check-convergence', action='store_true',
                     help="instead of figures: run each case at rtol 1e-3, "
                          "1e-5, 1e-7, 1e-9 (atol = rtol * 1e-3) on the "
                          "chosen engine and print every figure of merit "
                          "by tolerance (adsc_control.convergence); exit 1 "
                          "if one has not converged")
    rep.set_defaults(subparser=rep)
    from . import compare_cli, sweep_cli
    compare_cli.add_parser(sub)
    sweep_cli.add_parser(sub)
    return parser


def check_out(out):
    """Create the output folder `out` and check that files can be written
    into it; return an error message (argparse style) or None.

    Done before any simulation, so a bad ``--out`` fails at once.
    """
    if not out.strip():
        return ("argument --out: expected a folder, got an empty path "
                "(use --out . for the working directory)")
    path = pathlib.Path(out)
    if path.exists() and not path.is_dir():
        return f"argument --out: {out!r} is a file, not a folder"
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return (f"argument --out: {out!r} lies below the file "
                f"{str(parent)!r}, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix='.adsc-check-'):
            pass
    except OSError as exc:
        reason = (exc.strerror or str(exc)).lower()
        return (f"argument --out: cannot create or write into the folder "
                f"{out!r} ({reason})")
    return None


def main(argv=None):
    """Entry point of the ``adsc-control`` console script."""
    from .metrics import format_metrics
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(['reproduce', 'case1'])
    if args.command == 'sweep':
        from . import sweep_cli
        return sweep_cli.run(args)
    if getattr(args, 'run', None) is not None:     # compare
        return args.run(args)
    names = list(CASES) if args.case == 'all' else [args.case]
    if getattr(args, 'check_convergence', False):
        return check_convergence([CASES[n] for n in names], args.engine)
    message = check_out(args.out)
    if message is not None:
        args.subparser.error(message)
    for name in names:
        metrics = reproduce_case(CASES[name], args.out, engine=args.engine,
                                 tolerance=args.tolerance)
        print(format_metrics(f"{name} (figures and metrics in {args.out})",
                             metrics))
    return 0
