"""The measured results of README, computed into one data file.

Every table of README that reports measured results and is not a timing
(the three cases, Case 1 under each fault of `adsc_control.faults`, the
sizes of the complexity table of the baselines, Case 1's comparison of
the baselines and their bandwidth sweep) is computed by this module into
``adsc_control/data/report.json``, with the tolerances, engine and
library versions that produced it, and rendered into README between
markers ``<!-- report:NAME -->`` ... ``<!-- /report:NAME -->``. The
numbers in those tables are therefore generated, not typed: a release of
scipy that moves one cannot make README wrong silently
(``tests/test_report.py`` checks README against the data file, and the
data file against what the code computes now).

Command line (``python -m adsc_control.report``)::

    python -m adsc_control.report                 # recompute the data file
    python -m adsc_control.report --tables cases  # some tables only
    python -m adsc_control.report --write-readme  # data file -> README
    python -m adsc_control.report --check         # 1 if README differs

The simulations run at the converged tolerance of `PaperCase.simulate`
(`TOLERANCES`, see `adsc_control.convergence`) on the numba engine, whose steps do not depend on the installed scipy. The
complexity table's operation counts come from sympy; its timings are not
the report's (they belong with the machine that measured them). The
comparison and the sweep (``comparison``, ``sweep``) run as
``adsc-control compare --case 1 [--sweep]`` runs them, at `compare`'s
converged tolerance (rtol 1e-6, atol 1e-9, figures on its fine grid) on
the numba engine; their RHS evaluations are shown only for numba runs.
"""

import argparse
import pathlib
import sys

from .tables import (compute, versions, with_fault, TABLES, TOLERANCES,
                     ENGINE)
from .tables import _run, _windows, FAULT_ROWS           # noqa: F401
from .render import render
from .render import _ALSO, _g, _int, _m, _outcome, _peak  # noqa: F401
from .pages import save, load, marked, rewrite, check, DATA, README, PAGES

__all__ = ['compute', 'render', 'rewrite', 'check', 'load', 'save',
           'versions', 'with_fault', 'main', 'TABLES', 'TOLERANCES',
           'ENGINE', 'DATA', 'README', 'PAGES']


# -- command line -------------------------------------------------------------

def build_parser():
    parser = argparse.ArgumentParser(
        prog='python -m adsc_control.report',
        description="Recompute README's tables of measured results into "
                    "the data file, render them into README, or check "
                    "README against the data file.")
    parser.add_argument('--tables', nargs='+', choices=TABLES,
                        metavar='NAME', help=f"recompute only these "
                        f"({', '.join(TABLES)}; default all)")
    parser.add_argument('--write-readme', action='store_true',
                        help="render the data file into README's marked "
                             "tables (no simulation)")
    parser.add_argument('--check', action='store_true',
                        help="exit 1 if README's marked tables differ from "
                             "the data file (no simulation)")
    parser.add_argument('--data', default=str(DATA), metavar='PATH',
                        help="the data file (default: the package's)")
    parser.add_argument('--readme', action='append', metavar='PATH',
                        help="a Markdown file (default: README.md, "
                             "docs/cases.md, docs/faults.md)")
    return parser


def main(argv=None):
    """Entry point of ``python -m adsc_control.report``."""
    args = build_parser().parse_args(argv)
    pages = [pathlib.Path(p) for p in (args.readme or PAGES)]
    if args.check:
        problems = check(load(args.data), pages)
        for p in problems:
            print(p, file=sys.stderr)
        if not problems:
            print(f"{', '.join(map(str, pages))}: every marked table equals "
                  f"the data file")
        return 1 if problems else 0
    if args.write_readme:
        rendered = render(load(args.data))
        for path in pages:
            text = path.read_text(encoding='utf-8')
            new = rewrite(text, rendered)
            if new != text:
                path.write_text(new, encoding='utf-8')
            print(f"{path}: {len(marked(new))} marked table(s) rendered")
        return 0
    data = load(args.data) if pathlib.Path(args.data).exists() else None
    data = compute(args.tables or TABLES, data,
                   progress=lambda name: print(f"computing {name} ...",
                                               flush=True))
    save(data, args.data)
    print(f"wrote {args.data}; render it with --write-readme")
    return 0
