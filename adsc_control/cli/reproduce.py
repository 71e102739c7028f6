"""``adsc-control reproduce {case1,case2,case3,all} --out DIR``.

Simulates the paper's cases, writes their figures (``figure_NN.png``)
and metrics (``case<k>_metrics.json``) and prints the metrics; with
``--check-convergence``, prints instead each case's figures of merit at
four solver tolerances (`adsc_control.convergence`).
"""

import argparse
import json
import pathlib

from . import _common

__all__ = ['add_parser', 'run', 'reproduce_case', 'check_convergence',
           'CASES']

#: The subcommand's names of the paper cases.
CASES = {'case1': 1, 'case2': 2, 'case3': 3}

DESCRIPTION = """\
Simulate the simulation cases of the adaptive fuzzy DSC paper and write,
into --out, each case's figures (figure_NN.png, the paper's figures 1-17)
and its figures of merit (caseK_metrics.json: max|e| and RMS e by time
window, peak |u|, the range of delta-hat, right-hand-side evaluations,
wall time); the metrics are printed too. The runs are converged (rtol
1e-8, atol 1e-11) unless --tolerance scipy. With --check-convergence,
nothing is written: each case runs at four tolerances and the figures of
merit are printed by tolerance."""

EPILOG = """\
examples:
  adsc-control reproduce case1                  figures 1-5 into ./figures
  adsc-control reproduce all --out results      every case into ./results
  adsc-control reproduce case2 --engine python  the reference engine
  adsc-control reproduce all --check-convergence

exit status: 0 on success; 1 if --check-convergence finds a figure of
merit that has not converged; 2 for bad arguments or an --out folder
that cannot be created or written."""


def add_parser(subparsers):
    """Add the ``reproduce`` subcommand to an argparse `subparsers`."""
    rep = subparsers.add_parser(
        'reproduce', help="simulate cases, write figures (PNG) and metrics "
        "(JSON), print the metrics", description=DESCRIPTION,
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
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
    rep.set_defaults(subparser=rep, run=run)
    return rep


def reproduce_case(number, out, stream=None, engine='numba',
                   tolerance='converged'):
    """Simulate case `number`, write its figures and metrics into `out`.

    Progress goes to `stream` (default sys.stdout). Returns the metrics
    dictionary (also written as ``case<k>_metrics.json``).
    """
    _common.use_agg()
    from ..cases import TOLERANCES, paper_case
    from ..figures import CASE_FIGURES, make_figure
    from ..metrics import case_metrics

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case = paper_case(number)
    _common.say(stream, f"case {number}: {case.title}, simulating "
                f"0..{case.t_final:g} s ({case.closed_loop.nstates} "
                f"states) ...")
    watch = _common.Stopwatch()
    response = case.simulate(progress=_Progress(case.t_final, stream),
                             engine=engine, tolerance=tolerance)
    wall = watch.elapsed()
    _common.say(stream, f"case {number}: done in {wall:.2f} s")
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
        self.last = _common.clock()

    def __call__(self, t):
        now = _common.clock()
        if now - self.last >= self.period:
            self.last = now
            _common.say(self.stream,
                        f"  ... t = {t:5.2f} of {self.t_final:g} s")


def check_convergence(numbers, engine, stream=None):
    """Print `adsc_control.convergence` of each case; 0 if every figure
    has converged, else 1 (``reproduce --check-convergence``)."""
    from ..convergence import convergence, format_convergence
    status = _common.EXIT_OK
    for number in numbers:
        _common.say(stream, f"case {number}: running at 4 tolerances on "
                    f"the {engine} engine ...")
        table = convergence(number, engine=engine)
        _common.say(stream, format_convergence(table))
        late = list(table.index[~table['converged']])
        if late:
            status = _common.EXIT_NOT_CONVERGED
            _common.say(stream, f"case {number}: not converged: "
                        f"{', '.join(late)}")
    return status


def run(args, stream=None):
    """Run the ``reproduce`` subcommand for parsed `args`; return the exit
    status (0, or 1 from ``--check-convergence``)."""
    from ..metrics import format_metrics
    names = list(CASES) if args.case == 'all' else [args.case]
    if args.check_convergence:
        return check_convergence([CASES[n] for n in names], args.engine,
                                 stream)
    _common.require_out(args.subparser, args.out)
    for name in names:
        metrics = reproduce_case(CASES[name], args.out, stream=stream,
                                 engine=args.engine,
                                 tolerance=args.tolerance)
        _common.say(stream, format_metrics(
            f"{name} (figures and metrics in {args.out})", metrics))
    return _common.EXIT_OK
