"""``adsc-control sweep``: random fault scenarios of a case.

Two functions for the command line: `add_parser` adds the ``sweep``
subcommand to an argparse subparsers object and `run` executes it::

    adsc-control sweep --case 1 --scenarios 1000 --seed 0 --out DIR
                       [--workers N | --scheduler ADDRESS]
                       [--t-final SECONDS] [--engine {numba,python}]
                       [--no-progress]

It writes ``sweep.csv``, ``sweep.parquet`` (one row per scenario, see
`adsc_control.sweeps.sweep`) and ``sweep.png`` (the distribution of
max|e|, and max|e| against the smallest ρ and against t1) into DIR.
"""

import argparse
import os

from . import _common

__all__ = ['add_parser', 'run', 'figure', 'elapsed']

#: Units of the tracking error of each case.
UNITS = {1: ' (-)', 2: ' (rad)', 3: ' (deg)'}


#: Longest --t-final: each scenario's budget of 200 000 right-hand-side
#: evaluations (`sweep`'s max_evaluations) ends the runs of the paper
#: cases after 70 to 105 s (measured with and without their fault), so
#: a longer horizon gives only failed rows.
MAX_T_FINAL = 100.0


def _scenario_count(text):
    """--scenarios: at least 1, at most what fits in memory."""
    from ..sweeps.limits import (ROW_BYTES, SCENARIO_BYTES,
                                available_memory, size)
    value = _common.integer('scenarios', 1)(text)
    each = ROW_BYTES + SCENARIO_BYTES
    free = available_memory()
    if free is not None and value * each > free:
        raise argparse.ArgumentTypeError(
            f"expected at most {max(1, free // each)} scenarios, got "
            f"{text!r}: each holds about {size(each)} of this process's "
            f"memory ({size(value * each)} in all) and {size(free)} are "
            f"available; run several sweeps with other --seed values")
    return value


def _seconds(text):
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not 1.0 < value <= MAX_T_FINAL:
        raise argparse.ArgumentTypeError(
            f"expected a horizon in seconds above 1 and at most "
            f"{MAX_T_FINAL:g}, got {text!r}: each scenario's budget of "
            f"200 000 right-hand-side evaluations ends the paper cases' "
            f"runs after 70 to 105 s")
    return value


DESCRIPTION = """\
Simulate random actuator-fault scenarios of a case (fault kind, constant
or time-varying effectiveness and bias, onset; reproducible from --seed)
on a process pool or a dask cluster, and write into --out: sweep.csv and
sweep.parquet (one row per scenario: its fault, max|e| and RMS e by
window, peak |u|, the range of delta-hat, success and the reason of a
failed run) and sweep.png (the distribution of max|e|, and max|e|
against the smallest effectiveness and against the fault onset)."""

EPILOG = """\
examples:
  adsc-control sweep --scenarios 200 --out sweep     one process per core
  adsc-control sweep --case 2 --scenarios 50 --workers 2 --t-final 10
  adsc-control sweep --scheduler tcp://10.0.0.5:8786 --scenarios 10000

The first numba sweep compiles one loop per fault kind (about 30 s for
all ten on 2 cores); later ones load them from numba's disk cache.

exit status: 0 on success (failed scenarios are rows, not errors); 2 for
bad arguments, a sweep larger than the memory, an unreachable --scheduler
or an --out folder that cannot be created or written."""


def add_parser(subparsers):
    """Add the ``sweep`` subcommand; return its parser."""
    from ..simulation import ENGINES
    parser = subparsers.add_parser(
        'sweep', help="simulate random actuator-fault scenarios of a case "
        "in parallel; write a table (CSV, Parquet) and a figure",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--case', type=_common.case, default=1,
                        metavar='K', help="paper case 1, 2 or 3 (default 1)")
    parser.add_argument('--scenarios', type=_scenario_count,
                        default=1000, metavar='N',
                        help="number of random scenarios (default 1000; "
                             "at most what the memory holds)")
    parser.add_argument('--seed', type=_common.integer('seed', 0), default=0,
                        help="seed of the scenarios (default 0)")
    parser.add_argument('--out', default='sweep', metavar='DIR',
                        help="output folder, created if missing (default: "
                             "./sweep)")
    _common.add_where(parser)
    parser.add_argument('--t-final', dest='t_final', type=_seconds,
                        metavar='SECONDS', help="horizon (default the "
                        "case's: 20 s for cases 1-2, 30 s for case 3; at "
                        f"most {MAX_T_FINAL:g})")
    parser.add_argument('--engine', choices=ENGINES, default='numba',
                        help="simulation engine (default numba)")
    parser.add_argument('--no-progress', dest='progress',
                        action='store_false', help="no progress bar")
    parser.set_defaults(subparser=parser, command='sweep', run=run)
    return parser


def run(args, stream=None):
    """Run ``adsc-control sweep`` for parsed `args`; return 0.

    Bad values, and a sweep too large for the memory (`SweepSizeError`),
    exit with status 2 through ``args.subparser.error``. The times it
    prints are those of `elapsed`: one measurement, with the rate taken
    over the same seconds.
    """
    parser = args.subparser
    _common.require_out(parser, args.out)
    client = _common.client(parser, args.scheduler) if args.scheduler else None
    _common.use_agg()
    from ..cases import paper_case
    from ..sweeps import SweepSizeError, random_faults, sweep
    case = paper_case(args.case) if args.t_final is None else \
        paper_case(args.case, t_final=args.t_final)
    try:
        # onsets on [0, 15] s, or the first 3/4 of a shorter horizon
        scenarios = random_faults(args.scenarios, seed=args.seed,
                                  t1=(0.0, min(15.0, 0.75 * case.t_final)))
    except SweepSizeError as exc:
        _common.close(client)
        parser.error(f"argument --scenarios: {exc}")
    workers = os.cpu_count() if args.workers is None else args.workers
    where = (f"dask scheduler {args.scheduler}" if client else
             f"{workers} worker process{'es' if workers != 1 else ''}")
    _common.say(stream, f"case {args.case}: {args.scenarios} random fault "
                f"scenarios (seed {args.seed}) on {where}, engine "
                f"{args.engine}")
    watch = _common.Stopwatch()
    try:
        table = sweep(case, scenarios, engine=args.engine,
                      executor=client.get_executor() if client
                      else args.workers, progress=args.progress)
    except SweepSizeError as exc:
        parser.error(f"argument --scenarios: {exc}")
    finally:
        _common.close(client)
    wall = watch.elapsed()
    table['rho_min'] = table['rho'] - table['rho_amp'].abs()
    out = os.path.abspath(args.out)
    table.to_csv(os.path.join(out, 'sweep.csv'))
    table.to_parquet(os.path.join(out, 'sweep.parquet'))
    fig = figure(table, case)
    fig.savefig(os.path.join(out, 'sweep.png'), dpi=100)
    ok = table[table.success]
    largest = (f"largest max|e| on [1, {case.t_final:g}] s among them "
               f"{ok.max_abs_e.max():.4g}" if len(ok) else
               "no max|e| to show")
    _common.say(stream, f"{elapsed(table, wall)}: {len(ok)} of "
                f"{len(table)} ran to {case.t_final:g} s; {largest}")
    _common.say(stream, f"wrote sweep.csv, sweep.parquet, sweep.png into "
                f"{args.out}")
    return _common.EXIT_OK


def elapsed(table, wall):
    """``'done in ... s (... scenarios/s)'`` for a sweep's `table`.

    When the sweep reports its phases in ``table.attrs['timing']``
    (``compile_s`` and ``run_s``, the seconds its progress bars showed),
    the run's seconds are those of its bar and the rate is over them;
    otherwise `wall`, the stopwatch's reading around the whole sweep.

    Examples
    --------
    >>> import pandas as pd
    >>> table = pd.DataFrame({'success': [True] * 30})
    >>> elapsed(table, 12.0)
    'done in 12.0 s (2.5 scenarios/s)'
    >>> table.attrs['timing'] = {'compile_s': 2.0, 'run_s': 10.0}
    >>> elapsed(table, 12.1)
    'done in 10.0 s (3.0 scenarios/s) after 2.0 s compiling'
    """
    timing = table.attrs.get('timing') or {}
    seconds = timing.get('run_s', wall)
    text = (f"done in {seconds:.1f} s ({len(table) / max(seconds, 1e-9):.1f}"
            f" scenarios/s)")
    if timing.get('compile_s'):
        text += f" after {timing['compile_s']:.1f} s compiling"
    return text


def figure(table, case):
    """Max|e|: distribution, against the smallest ρ and against t1.

    Each panel has a centred title and axes labelled with units; the
    legend of the markers lies below the panels, outside the axes, so it
    covers no data.

    Parameters
    ----------
    table : pandas.DataFrame
        From `sweep` on `random_faults` (columns ``max_abs_e``,
        ``rho``, ``rho_amp``, ``t1``, ``success``).
    case : PaperCase
        The case swept (for the horizon and units).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.ticker import NullFormatter
    unit = UNITS.get(case.number, '')
    label = f"max |e| on [1, {case.t_final:g}] s{unit}"
    ok = table[table.success & np.isfinite(table.max_abs_e)]
    failed = table[~table.success]
    rho_min = table['rho'] - table['rho_amp'].abs()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4), layout='constrained')
    values = ok.max_abs_e[ok.max_abs_e > 0]
    if len(values):
        lo = 10 ** np.floor(np.log10(values.min()))
        hi = 10 ** np.ceil(np.log10(values.max() * 1.0001))
        axes[0].hist(values, bins=np.geomspace(lo, hi, 31), color='C0')
        axes[0].set_xscale('log')
        axes[0].set_xlim(lo, hi)
    axes[0].set_xlabel(label)
    axes[0].set_ylabel("scenarios (count)")
    axes[0].set_title(f"distribution: {len(ok)} ran to {case.t_final:g} s, "
                      f"{len(failed)} diverged")
    top = ok.max_abs_e.max() if len(ok) else 1.0
    for ax, x, xlabel, title in (
            (axes[1], rho_min, "smallest effectiveness min ρ(t) (-)",
             "against the smallest effectiveness"),
            (axes[2], table['t1'], "fault onset t1 (s)",
             "against the fault onset")):
        ax.scatter(x[ok.index], ok.max_abs_e, s=8, color='C0',
                   label='ran to the end')
        if len(failed):
            ax.scatter(x[failed.index], np.full(len(failed), top * 2),
                       s=14, marker='x', color='C3',
                       label='diverged (drawn at the top)')
        ax.set_yscale('log')
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.set_title(title)
    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc='outside lower center',
               ncols=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"Case {case.number}: {len(table)} random actuator-fault "
                 f"scenarios, max |e| of each")
    return fig
