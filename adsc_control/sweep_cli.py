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
import sys
import time

__all__ = ['add_parser', 'run', 'figure']

#: Units of the tracking error of each case.
UNITS = {1: ' (-)', 2: ' (rad)', 3: ' (deg)'}


#: Longest --t-final: each scenario's budget of 200 000 right-hand-side
#: evaluations (`sweep`'s max_evaluations) ends the runs of the paper
#: cases after 70 to 105 s (measured with and without their fault), so
#: a longer horizon gives only failed rows.
MAX_T_FINAL = 100.0


def _integer(name, minimum):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(
                f"expected an integer >= {minimum}, got {text!r}")
        return value
    parse.__name__ = name
    return parse


def _scenario_count(text):
    """--scenarios: at least 1, at most what fits in memory."""
    from .sweeps.limits import (ROW_BYTES, SCENARIO_BYTES,
                                available_memory, size)
    value = _integer('scenarios', 1)(text)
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


def _case(text):
    if text.strip() not in ('1', '2', '3'):
        raise argparse.ArgumentTypeError(
            f"expected a paper case 1, 2 or 3, got {text!r}")
    return int(text)


def add_parser(subparsers):
    """Add the ``sweep`` subcommand; return its parser."""
    from .simulation import ENGINES
    parser = subparsers.add_parser(
        'sweep', help="simulate random actuator-fault scenarios of a case "
        "in parallel; write a table (CSV, Parquet) and a figure",
        description="Simulate random actuator-fault scenarios of a case "
        "(fault kind, constant or time-varying effectiveness and bias, "
        "onset; reproducible from --seed) on a process pool or a dask "
        "cluster, and write sweep.csv, sweep.parquet and sweep.png into "
        "--out.")
    parser.add_argument('--case', type=_case, default=1,
                        metavar='K', help="paper case 1, 2 or 3 (default 1)")
    parser.add_argument('--scenarios', type=_scenario_count,
                        default=1000, metavar='N',
                        help="number of random scenarios (default 1000; "
                             "at most what the memory holds)")
    parser.add_argument('--seed', type=_integer('seed', 0), default=0,
                        help="seed of the scenarios (default 0)")
    parser.add_argument('--out', default='sweep', metavar='DIR',
                        help="output folder, created if missing (default: "
                             "./sweep)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--workers', type=_integer('workers', 1),
                       metavar='N', help="worker processes (default: one "
                       "per core)")
    where.add_argument('--scheduler', metavar='ADDRESS',
                       help="run on the dask.distributed scheduler at "
                            "ADDRESS (e.g. tcp://10.0.0.5:8786)")
    parser.add_argument('--t-final', dest='t_final', type=_seconds,
                        metavar='SECONDS', help="horizon (default the "
                        "case's: 20 s for cases 1-2, 30 s for case 3; at "
                        f"most {MAX_T_FINAL:g})")
    parser.add_argument('--engine', choices=ENGINES, default='numba',
                        help="simulation engine (default numba)")
    parser.add_argument('--no-progress', dest='progress',
                        action='store_false', help="no progress bar")
    parser.set_defaults(subparser=parser, command='sweep')
    return parser


def _client(parser, address):
    try:
        from distributed import Client
    except ImportError:
        parser.error("argument --scheduler: needs dask.distributed (pip "
                     "install 'dask[distributed]')")
    try:
        return Client(address, timeout='10s')
    except (OSError, ValueError, TypeError) as exc:
        reason = str(exc).splitlines()[0].lower() if str(exc) else \
            type(exc).__name__
        parser.error(f"argument --scheduler: cannot connect to "
                     f"{address!r} ({reason})")


def _close(client):
    if client is not None:
        client.close()


def run(args, stream=None):
    """Run ``adsc-control sweep`` for parsed `args`; return 0.

    Bad values, and a sweep too large for the memory (`SweepSizeError`),
    exit with status 2 through ``args.subparser.error``.
    """
    from .cli import check_out
    stream = sys.stdout if stream is None else stream
    parser = args.subparser
    message = check_out(args.out)
    if message is not None:
        parser.error(message)
    client = _client(parser, args.scheduler) if args.scheduler else None
    import matplotlib
    matplotlib.use('Agg')
    from .cases import paper_case
    from .sweeps import SweepSizeError, random_faults, sweep
    case = paper_case(args.case) if args.t_final is None else \
        paper_case(args.case, t_final=args.t_final)
    try:
        # onsets on [0, 15] s, or the first 3/4 of a shorter horizon
        scenarios = random_faults(args.scenarios, seed=args.seed,
                                  t1=(0.0, min(15.0, 0.75 * case.t_final)))
    except SweepSizeError as exc:
        _close(client)
        parser.error(f"argument --scenarios: {exc}")
    workers = os.cpu_count() if args.workers is None else args.workers
    where = (f"dask scheduler {args.scheduler}" if client else
             f"{workers} worker processes")
    print(f"case {args.case}: {args.scenarios} random fault scenarios "
          f"(seed {args.seed}) on {where}, engine {args.engine}",
          file=stream, flush=True)
    start = time.perf_counter()
    try:
        table = sweep(case, scenarios, engine=args.engine,
                      executor=client.get_executor() if client
                      else args.workers, progress=args.progress)
    except SweepSizeError as exc:
        parser.error(f"argument --scenarios: {exc}")
    finally:
        _close(client)
    wall = time.perf_counter() - start
    table['rho_min'] = table['rho'] - table['rho_amp'].abs()
    out = os.path.abspath(args.out)
    table.to_csv(os.path.join(out, 'sweep.csv'))
    table.to_parquet(os.path.join(out, 'sweep.parquet'))
    fig = figure(table, case)
    fig.savefig(os.path.join(out, 'sweep.png'), dpi=100)
    ok = table[table.success]
    print(f"done in {wall:.1f} s ({len(table) / wall:.1f} scenarios/s): "
          f"{len(ok)} of {len(table)} ran to {case.t_final:g} s; largest "
          f"max|e| on [1, {case.t_final:g}] s among them "
          f"{ok.max_abs_e.max():.4g}", file=stream)
    print(f"wrote sweep.csv, sweep.parquet, sweep.png into {args.out}",
          file=stream)
    return 0


def figure(table, case):
    """Max|e|: distribution, against the smallest ρ and against t1.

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
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), layout='constrained')
    values = ok.max_abs_e[ok.max_abs_e > 0]
    if len(values):
        lo = 10 ** np.floor(np.log10(values.min()))
        hi = 10 ** np.ceil(np.log10(values.max() * 1.0001))
        axes[0].hist(values, bins=np.geomspace(lo, hi, 31), color='C0')
        axes[0].set_xscale('log')
        axes[0].set_xlim(lo, hi)
    axes[0].set_xlabel(label)
    axes[0].set_ylabel("scenarios (count)")
    axes[0].set_title(f"{len(ok)} ran to {case.t_final:g} s, "
                      f"{len(failed)} diverged")
    top = ok.max_abs_e.max() if len(ok) else 1.0
    for ax, x, xlabel in ((axes[1], rho_min, "smallest effectiveness "
                           "min ρ(t) (-)"),
                          (axes[2], table['t1'], "fault onset t1 (s)")):
        ax.scatter(x[ok.index], ok.max_abs_e, s=8, color='C0',
                   label='ran to the end')
        if len(failed):
            ax.scatter(x[failed.index], np.full(len(failed), top * 2),
                       s=14, marker='x', color='C3',
                       label='diverged (drawn at the top)')
        ax.set_yscale('log')
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.legend(loc='lower right', fontsize=8)
    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
    fig.suptitle(f"Case {case.number}: {len(table)} random actuator-fault "
                 f"scenarios")
    return fig
