"""The command line, ``adsc-control`` (or ``python -m adsc_control``).

One module per subcommand, each with ``add_parser(subparsers)`` and
``run(args, stream=None)``:

- `reproduce`: ``adsc-control reproduce {case1,case2,case3,all} --out DIR``
- `compare`: ``adsc-control compare --case 1 --out DIR``
- `sweep`: ``adsc-control sweep --case 1 --scenarios N --out DIR``
- `tune`: ``adsc-control tune --case 1 --budget N --out DIR``

and `_common` for what they share (exit codes, the output folder, the
clock). This module builds the parser and dispatches; the subcommand
modules never import it.
"""

import argparse

from . import compare, reproduce, sweep, tune
from ._common import check_out
from .reproduce import check_convergence, reproduce_case

__all__ = ['main', 'build_parser', 'reproduce_case', 'check_out',
           'check_convergence', 'SUBCOMMANDS']

#: The subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = (reproduce, compare, sweep, tune)

DESCRIPTION = """\
Reproduce the simulation cases of the adaptive fuzzy DSC paper, compare
the law with baselines, sweep random faults. Without arguments: case 1
into ./figures."""

EPILOG = """\
subcommands:
  reproduce   the paper's cases: figures (PNG) and metrics (JSON)
  compare     the paper's law against backstepping and other baselines
  sweep       random actuator-fault scenarios, in parallel
  tune        the design's error/effort trade-off (Note 7): trials, front

'adsc-control COMMAND --help' describes each. Exit status: 0 on success;
1 if 'reproduce --check-convergence' finds a figure of merit that has
not converged; 2 for bad arguments or an unusable --out folder."""


def build_parser():
    """The ``adsc-control`` argument parser, every subcommand added."""
    from .. import __version__
    parser = argparse.ArgumentParser(
        prog='adsc-control',
        description=DESCRIPTION,
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--version', action='version',
                        version=f'adsc-control {__version__}')
    sub = parser.add_subparsers(dest='command')
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def main(argv=None):
    """Entry point of the ``adsc-control`` console script; returns the
    exit status (argparse exits with 2 on bad arguments)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(['reproduce', 'case1'])
    return args.run(args)
