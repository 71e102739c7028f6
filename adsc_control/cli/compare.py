"""``adsc-control compare --case 1 --out DIR``.

Writes what notebook 07 shows: the complexity table of backstepping
against DSC (``complexity.txt``, ``complexity.json``,
``complexity.png``) and, for each scenario of Case 1 (the paper's fault,
a rate limit, a saturation), the comparison of the controllers
(``compare_<scenario>.txt``, ``.json``, ``.png``), and prints the tables.
The runs are converged (rtol 1e-6, atol 1e-9, figures on a fine grid)
and compiled (``engine='numba'``); ``--loose`` shows the first version's
look (solve_ivp's default tolerances, figures on the 0.01 s grid).
``--sweep`` adds the bandwidth sweep of the paper's law and
command-filtered backstepping (``bandwidth.txt``, ``.json``).
Wired into ``adsc-control`` by `add_parser` and `run`.
"""

import argparse
import json

from . import _common

__all__ = ['add_parser', 'run', 'parse_orders', 'scenario_keys']

#: Cases the comparison knows (backstepping needs the plant as a model).
CASES = (1,)

#: Controllers run under the paper's fault only, unless named by
#: ``--controllers``: command-filtered backstepping at its best bandwidth
#: (the paper fault's), whose fast filters cost 4-5 times the
#: evaluations of the other runs together.
_PAPER_ONLY = ('command-filtered-best',)


def parse_orders(text):
    """``'2-7'`` or ``'2,3,5'`` -> a tuple of orders >= 1."""
    text = str(text).strip()
    try:
        if '-' in text:
            a, b = (int(s) for s in text.split('-', 1))
            orders = tuple(range(a, b + 1))
        else:
            orders = tuple(int(s) for s in text.split(',') if s.strip())
    except ValueError:
        orders = ()
    if not orders or min(orders) < 1:
        raise ValueError(f"orders must be a range 'a-b' or a list 'a,b,c' "
                         f"of orders >= 1; got {text!r}")
    return orders


def scenario_keys(scenario, only=None):
    """The controllers run under one scenario: `only`, or all of
    `CASE1_KEYS` but `_PAPER_ONLY` away from the paper's fault."""
    from ..baselines import CASE1_KEYS
    if only is not None:
        return tuple(only)
    if scenario == 'paper fault':
        return CASE1_KEYS
    # the best tuning is the paper fault's; elsewhere it costs more than
    # the other runs together and shows nothing new
    return tuple(k for k in CASE1_KEYS if k not in _PAPER_ONLY)


DESCRIPTION = """\
Compare the paper's law (adaptive fuzzy DSC) with backstepping,
command-filtered backstepping, no compensation and the opt-in variants
(projection, saturation-aware) on a paper case, and write into --out:
the complexity table of the laws by plant order (complexity.txt, .json,
.png: size of the control law, time to generate it, cost per
right-hand-side evaluation, backstepping against DSC) and, for each
scenario of the case (the paper's fault, a rate limit, a saturation),
the comparison of the controllers (compare_<scenario>.txt, .json, .png:
max|e| and RMS e by window, peak |u|, control energy, the range of
delta-hat, evaluations). The tables are printed too. The runs are
converged (rtol 1e-6, atol 1e-9, figures on a fine grid) unless --loose;
--sweep adds the filter-bandwidth sweep (bandwidth.txt, .json)."""

EPILOG = """\
examples:
  adsc-control compare --out cmp                 every controller, 2-6
  adsc-control compare --controllers paper,backstepping --t-final 10
  adsc-control compare --orders 2-7 --sweep      the tables of README

exit status: 0 on success; 2 for bad arguments or an --out folder that
cannot be created or written."""


def add_parser(subparsers):
    """Add the ``compare`` subcommand to an argparse `subparsers`."""
    p = subparsers.add_parser(
        'compare', help="compare the paper's law with backstepping, "
        "command-filtered backstepping, no compensation and the opt-in "
        "variants; write tables (TXT, JSON) and figures (PNG)",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--case', type=int, default=1, choices=CASES,
                   help="which case (default 1)")
    p.add_argument('--out', default='figures', metavar='DIR',
                   help="output folder, created if missing (default: "
                        "./figures)")
    p.add_argument('--orders', default='2-6', metavar='A-B',
                   help="orders of the complexity table (default 2-6, a "
                        "few seconds; 2-7 adds 10-20 s of sympy "
                        "derivation; 'a,b,c' also works)")
    p.add_argument('--t-final', type=float, default=20.0, metavar='S',
                   help="horizon of the comparison runs, s (default 20)")
    p.add_argument('--controllers', default=None, metavar='A,B',
                   help="a subset of paper, paper-matched, backstepping, "
                        "backstepping-gain, backstepping-peak, "
                        "command-filtered, command-filtered-matched, "
                        "command-filtered-best, no-compensation, projection, "
                        "saturation-aware (default: all; "
                        "command-filtered-best under the paper's fault only)")
    p.add_argument('--saturation-limit', type=float, default=8.0,
                   metavar='U', help="limit of the saturation scenario "
                   "(default 8)")
    p.add_argument('--engine', default=None, choices=('numba', 'python'),
                   help="simulation engine (default: numba where every "
                        "block has a kernel, as all the baselines do)")
    p.add_argument('--loose', action='store_true',
                   help="solve_ivp's default tolerances and figures on the "
                        "output grid (the first version's look; not "
                        "converged)")
    p.add_argument('--sweep', action='store_true',
                   help="also sweep the filter bandwidth of the paper's law "
                        "and of command-filtered backstepping (about 15 s)")
    p.set_defaults(subparser=p, run=run)
    return p


def _slug(name):
    return name.replace(' ', '_')


def run(args, stream=None):
    """Run the ``compare`` subcommand; return the exit status (0)."""
    _common.use_agg()
    from ..cases import paper_case
    from ..baselines import (case1_contenders, case1_scenarios, compare_case,
                             complexity_table, bandwidth_sweep, CASE1_KEYS,
                             CASE1_VARIANT_KEYS)

    try:
        orders = parse_orders(args.orders)
    except ValueError as exc:
        args.subparser.error(f"argument --orders: {exc}")
    if not args.t_final > 5.5:
        args.subparser.error(f"argument --t-final: must exceed 5.5 s (the "
                             f"faults start at 5 s); got {args.t_final!r}")
    only = None
    if args.controllers is not None:
        only = tuple(s.strip() for s in args.controllers.split(',')
                     if s.strip())
        known = CASE1_KEYS + CASE1_VARIANT_KEYS
        unknown = sorted(set(only) - set(known))
        if unknown or not only:
            args.subparser.error(f"argument --controllers: choose among "
                                 f"{','.join(known)}; got "
                                 f"{args.controllers!r}")
    if not args.saturation_limit > 0:
        args.subparser.error(f"argument --saturation-limit: must be "
                             f"positive; got {args.saturation_limit!r}")
    out = _common.require_out(args.subparser, args.out)
    total = _common.Stopwatch()
    look = dict(tolerance='scipy', fine=False) if args.loose else {}
    _common.say(stream, f"complexity of the laws, orders "
                f"{orders[0]}..{orders[-1]} ...")
    table = complexity_table(orders)
    (out / 'complexity.txt').write_text(table.format() + "\n")
    (out / 'complexity.json').write_text(
        json.dumps(table.as_dict(), indent=2) + "\n")
    table.figure().savefig(out / 'complexity.png', dpi=100)
    _common.say(stream, table.format())

    case = paper_case(args.case)
    T = args.t_final
    windows = [(0.0, 2.0), (2.0, 5.0), (5.0, T), (2.0, T)]
    for name, fault in case1_scenarios(args.saturation_limit).items():
        _common.say(stream, f"\ncase {args.case}, {name}: simulating "
                    f"0..{T:g} s ...")
        watch = _common.Stopwatch()
        result = compare_case(case, case1_contenders(
                                  case.design, fault,
                                  only=scenario_keys(name, only)),
                              fault=fault, t_final=T, windows=windows,
                              title=f"case {args.case}, {name}",
                              engine=args.engine, **look)
        wall = watch.elapsed()
        slug = _slug(name)
        (out / f'compare_{slug}.txt').write_text(result.format() + "\n")
        (out / f'compare_{slug}.json').write_text(
            json.dumps(result.as_dict(), indent=2) + "\n")
        result.figure(t1=fault.params.get('t1')).savefig(
            out / f'compare_{slug}.png', dpi=100)
        _common.say(stream, result.format())
        _common.say(stream, f"({wall:.1f} s)")
    if args.sweep:
        _common.say(stream, f"\ncase {args.case}, paper fault: filter "
                    f"bandwidths ...")
        sweep = bandwidth_sweep(case, t_final=T, engine=args.engine,
                                window=(2.0, T), **look)
        (out / 'bandwidth.txt').write_text(sweep.format() + "\n")
        (out / 'bandwidth.json').write_text(
            json.dumps(sweep.as_dict(), indent=2) + "\n")
        _common.say(stream, sweep.format())
    _common.say(stream, f"\ntotal {total.elapsed():.1f} s")
    return _common.EXIT_OK
