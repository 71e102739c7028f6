"""``adsc-control tune``: the error/effort trade-off.

Two functions for the command line: `add_parser` adds the ``tune``
subcommand to an argparse subparsers object and `run` executes it::

    adsc-control tune --case 1 --budget 500 --seed 0 --out DIR
                      [--space KEY=LOW:HIGH[:log|lin] ...]
                      [--objectives max_abs_e,control_energy]
                      [--window START:END] [--t-final SECONDS]
                      [--workers N | --scheduler ADDRESS]
                      [--tolerance {scipy,converged}] [--no-progress]

It runs `adsc_control.tune.tune` and writes ``tune.csv`` (one row per
trial), ``tune.json`` (the settings, the front and the paper's design)
and ``tune_front.png`` (`adsc_control.tune.front_figure`) into DIR, and
prints the front.
"""

import argparse
import json
import math
import os

from . import _common
from .sweep import _seconds

__all__ = ['add_parser', 'run', 'format_front']


def _space_item(text):
    """--space KEY=LOW:HIGH or KEY=LOW:HIGH:SCALE."""
    key, sep, rest = text.partition('=')
    parts = rest.split(':')
    if not sep or not key.strip() or len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(
            f"expected KEY=LOW:HIGH or KEY=LOW:HIGH:log|lin (e.g. "
            f"c1=1:10), got {text!r}")
    try:
        bounds = (float(parts[0]), float(parts[1]))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected numbers LOW:HIGH, got {text!r}") from None
    return key.strip(), bounds + tuple(p.strip() for p in parts[2:])


def _objectives(text):
    return tuple(o.strip() for o in text.split(',') if o.strip())


def _window(text):
    try:
        a, b = (float(v) for v in text.split(':'))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected START:END in seconds (e.g. 10:20), got "
            f"{text!r}") from None
    return a, b


DESCRIPTION = """\
Search the design parameters of a case for the trade-off of the paper's
Note 7: a smaller tracking error (larger gains c_i, a smaller smoothing
constant vartheta, faster DSC filters tau_i) at the cost of a larger
control. The case's own design, a Latin hypercube over the space, then
rounds of refinement around the Pareto front, the trials of each batch
run in parallel as a sweep. Writes into --out tune.csv (one row per
trial: its parameters, max|e| and RMS e on the objective window, the
integral of u^2, peak |u|, success and the reason of a failed run, the
Pareto flag), tune.json (the settings, the front, the paper's design)
and tune_front.png (max|e| against the integral of u^2, peak |u| as
colour, the paper's design marked)."""

EPILOG = """\
examples:
  adsc-control tune --budget 500 --out tune           c1, vartheta, tau
  adsc-control tune --space c=1:10 --space tau=0.005:0.04 --budget 200
  adsc-control tune --case 2 --t-final 10 --window 5:10 --workers 2

Space keys are the loop's parameters (c1, tau3, vartheta, mu, pi, ...:
adsc_control.param_keys) or the families c, eps, eta, Phi, tau, theta0
(one value for every member); bounds are sampled in log(value) when
LOW > 0, unless :lin is given. max|e| is measured on the last window of
the figures of merit ([10, T] s for a 20 s run) unless --window is given.

exit status: 0 on success (failed trials are rows, not errors); 2 for
bad arguments (an unknown space key, bounds that are not LOW < HIGH, an
unknown objective), an unreachable --scheduler or an --out folder that
cannot be created or written."""


def add_parser(subparsers):
    """Add the ``tune`` subcommand; return its parser."""
    from ..simulation import ENGINES
    parser = subparsers.add_parser(
        'tune', help="search the design parameters for the tracking "
        "error / control effort trade-off (Note 7); write the trials and "
        "the Pareto front",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--case', type=_common.case, default=1, metavar='K',
                        help="paper case 1, 2 or 3 (default 1)")
    parser.add_argument('--budget', type=_common.integer('budget', 1), default=500,
                        metavar='N', help="number of trials, the paper's "
                        "design included (default 500)")
    parser.add_argument('--seed', type=_common.integer('seed', 0), default=0,
                        help="seed of the search (default 0)")
    parser.add_argument('--out', default='tune', metavar='DIR',
                        help="output folder, created if missing (default: "
                             "./tune)")
    parser.add_argument('--space', type=_space_item, action='append',
                        metavar='KEY=LOW:HIGH[:SCALE]',
                        help="a parameter and its range, repeatable "
                             "(default c1=1:10 vartheta=0.01:1 "
                             "tau=0.005:0.05)")
    parser.add_argument('--objectives', type=_objectives,
                        default=('max_abs_e', 'control_energy'),
                        metavar='A,B', help="objectives to minimise, from "
                        "max_abs_e, rms_e, control_energy, peak_abs_u "
                        "(default max_abs_e,control_energy)")
    parser.add_argument('--window', type=_window, metavar='START:END',
                        help="where max|e| and RMS e are measured, s "
                             "(default the last window: [10, T] for T > 10)")
    parser.add_argument('--t-final', dest='t_final', type=_seconds,
                        metavar='SECONDS', help="horizon (default the "
                        "case's: 20 s for cases 1-2, 30 s for case 3)")
    _common.add_where(parser)
    parser.add_argument('--engine', choices=ENGINES, default='numba',
                        help="simulation engine (default numba)")
    parser.add_argument('--tolerance', choices=('scipy', 'converged'),
                        default='scipy', help="solver tolerances of the "
                        "trials (default scipy: about 8 times cheaper; "
                        "check a chosen design at converged)")
    parser.add_argument('--no-progress', dest='progress',
                        action='store_false', help="no progress bar")
    parser.set_defaults(subparser=parser, command='tune', run=run)
    return parser


def format_front(table):
    """The front of a `tune` table as text, by increasing ∫u² dt.

    Examples
    --------
    >>> import pandas as pd
    >>> table = pd.DataFrame({'origin': ['paper', 'initial'],
    ...     'c1': [2.7, 5.0], 'max_abs_e': [0.04, 0.02],
    ...     'control_energy': [9e5, 2e6], 'peak_abs_u': [1.4e4, 3e4],
    ...     'pareto': [True, True]})
    >>> table.attrs.update(space={'c1': (1, 10, 'log')}, window=(10, 20))
    >>> print(format_front(table))
    trial  origin           c1    max|e|  ∫u² dt  peak|u|
        0  paper           2.7      0.04   9e+05  1.4e+04
        1  initial           5      0.02   2e+06    3e+04
    """
    keys = list(table.attrs.get('space', {}))
    front = table[table['pareto']].sort_values('control_energy')
    head = (f"{'trial':>5}  {'origin':<8}" + ''.join(
        f"  {k:>10}" for k in keys) + f"  {'max|e|':>8}  {'∫u² dt':>6}  "
        f"{'peak|u|':>7}")
    lines = [head]
    for trial, row in front.iterrows():
        values = ''.join(f"  {row[k]:>10.4g}" for k in keys)
        lines.append(f"{trial:>5}  {row['origin']:<8}{values}  "
                     f"{row['max_abs_e']:>8.4g}  "
                     f"{row['control_energy']:>6.3g}  "
                     f"{row['peak_abs_u']:>7.3g}")
    return "\n".join(lines)


def _number(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _records(rows, keys):
    out = []
    for trial, row in rows.iterrows():
        record = {'trial': int(trial), 'origin': row['origin']}
        record.update({k: _number(row[k]) for k in keys})
        record.update(success=bool(row['success']),
                      pareto=bool(row['pareto']))
        if not row['success']:
            record['message'] = row['message']
        out.append(record)
    return out


def _summary(table):
    attrs = table.attrs
    keys = list(attrs['space']) + ['max_abs_e', 'rms_e', 'control_energy',
                                   'peak_abs_u']
    own = table[table['origin'].isin(['paper', 'given'])]
    return {
        'case': attrs['case'], 't_final': attrs['t_final'],
        'window': list(attrs['window']),
        'objectives': list(attrs['objectives']),
        'space': {k: list(v) for k, v in attrs['space'].items()},
        'budget': attrs['budget'], 'seed': attrs['seed'],
        'engine': attrs['engine'], 'tolerance': attrs['tolerance'],
        'wall_time_s': attrs['wall_time_s'],
        'trials': len(table), 'succeeded': int(table['success'].sum()),
        'paper': _records(own, keys)[0] if len(own) else None,
        'front': _records(table[table['pareto']].sort_values(
            'control_energy'), keys),
    }


def run(args, stream=None):
    """Run ``adsc-control tune`` for parsed `args`; return 0.

    A bad space, objective or window exits with status 2 through
    ``args.subparser.error``, before any run.
    """
    parser = args.subparser
    _common.require_out(parser, args.out)
    _common.use_agg()
    from ..cases import paper_case
    from ..tune import tune
    case = paper_case(args.case) if args.t_final is None else \
        paper_case(args.case, t_final=args.t_final)
    space = None if args.space is None else dict(args.space)
    client = _common.client(parser, args.scheduler) if args.scheduler else None
    workers = os.cpu_count() if args.workers is None else args.workers
    where = (f"dask scheduler {args.scheduler}" if client else
             f"{workers} worker process{'es' if workers != 1 else ''}")
    _common.say(stream, f"case {args.case}: {args.budget} trials (seed "
                f"{args.seed}) on {where}, engine {args.engine}, tolerance "
                f"{args.tolerance}")
    try:
        table, fig = tune(case, space, args.objectives, budget=args.budget,
                          seed=args.seed, window=args.window,
                          engine=args.engine, tolerance=args.tolerance,
                          executor=client.get_executor() if client
                          else args.workers, progress=args.progress)
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    finally:
        _common.close(client)
    out = os.path.abspath(args.out)
    table.to_csv(os.path.join(out, 'tune.csv'))
    with open(os.path.join(out, 'tune.json'), 'w') as f:
        json.dump(_summary(table), f, indent=1)
    fig.savefig(os.path.join(out, 'tune_front.png'), dpi=100)
    a, b = table.attrs['window']
    _common.say(stream, f"done in {table.attrs['wall_time_s']:.1f} s: "
                f"{int(table['success'].sum())} of {len(table)} trials ran "
                f"to {case.t_final:g} s, {int(table['pareto'].sum())} on the "
                f"front of {', '.join(table.attrs['objectives'])} (max|e| on "
                f"[{a:g}, {b:g}] s)")
    _common.say(stream, format_front(table))
    paper = table.iloc[0]
    _common.say(stream, f"the paper's design (trial 0): max|e| "
                f"{paper['max_abs_e']:.4g}, ∫u² dt "
                f"{paper['control_energy']:.3g}, peak |u| "
                f"{paper['peak_abs_u']:.3g}; "
                f"{'on' if paper['pareto'] else 'not on'} the front")
    _common.say(stream, f"wrote tune.csv, tune.json, tune_front.png into "
                f"{args.out}")
    return _common.EXIT_OK
