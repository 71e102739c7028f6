"""What the subcommands share: exit codes, the output folder, one clock.

Every subcommand module (`reproduce`, `compare`, `sweep`) imports this
module and nothing of the package's ``__init__``, so there is no import
circle: ``adsc_control.cli`` imports the subcommands, never the reverse.
"""

import argparse
import errno
import pathlib
import sys
import tempfile
import time

__all__ = ['EXIT_OK', 'EXIT_NOT_CONVERGED', 'EXIT_USAGE', 'check_out',
           'require_out', 'Stopwatch', 'say', 'use_agg', 'clock', 'integer',
           'case', 'add_where', 'client', 'close']

#: Exit status of a command that did what it was asked.
EXIT_OK = 0
#: ``reproduce --check-convergence``: a figure of merit has not converged.
EXIT_NOT_CONVERGED = 1
#: Bad arguments, an unusable ``--out`` (argparse's status for usage errors).
EXIT_USAGE = 2

#: The one clock of the command line: every time it prints (``done in``,
#: rates, ``wall_time_s`` in the metrics) is a difference of its readings.
clock = time.perf_counter


class Stopwatch:
    """Seconds since it was made, read off `clock`.

    Examples
    --------
    >>> watch = Stopwatch()
    >>> watch.elapsed() >= 0
    True
    """

    def __init__(self):
        self.start = clock()

    def elapsed(self):
        """Seconds since the stopwatch was made."""
        return clock() - self.start


def say(stream, text=''):
    """Print `text` to `stream` (sys.stdout if None), flushed at once."""
    print(text, file=sys.stdout if stream is None else stream, flush=True)


def use_agg():
    """Draw with matplotlib's Agg backend (files only, no window)."""
    import matplotlib
    matplotlib.use('Agg')


def _reason(exc, existing):
    """The true reason of an OSError raised while creating below the
    existing folder `existing`, lowercase."""
    code = getattr(exc, 'errno', None)
    if code == errno.ENOENT:
        # the nearest existing ancestor is a folder, so a missing entry
        # means its file system refuses new ones (/proc answers so)
        return (f"the file system of {str(existing)!r} does not allow new "
                f"files or folders in it")
    if code is not None and exc.strerror:
        return exc.strerror.lower()
    return (str(exc) or type(exc).__name__).lower()


def check_out(out, argument='--out'):
    """Create the output folder `out` and check that files can be written
    into it; return an error message (argparse style) or None.

    Done before any simulation, so a bad ``--out`` fails at once. The
    message names the argument, the path and the reason the system
    gives (``permission denied``, ``read-only file system``, ...).

    Examples
    --------
    >>> print(check_out(''))
    argument --out: expected a folder, got an empty path (use --out . for
    the working directory)
    """
    head = f"argument {argument}"
    if not str(out).strip():
        return (f"{head}: expected a folder, got an empty path (use "
                f"{argument} . for the working directory)")
    path = pathlib.Path(out)
    if path.exists() and not path.is_dir():
        return f"{head}: {str(out)!r} is a file, not a folder"
    existing = path.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        return (f"{head}: {str(out)!r} lies below the file "
                f"{str(existing)!r}, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return (f"{head}: cannot create the folder {str(out)!r}: "
                f"{_reason(exc, existing)}")
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix='.adsc-check-'):
            pass
    except OSError as exc:
        return (f"{head}: cannot write into the folder {str(out)!r}: "
                f"{_reason(exc, path.absolute())}")
    return None


def require_out(parser, out, argument='--out'):
    """`check_out`, exiting through ``parser.error`` (status 2) on a bad
    folder; returns the folder as a `pathlib.Path`."""
    message = check_out(out, argument)
    if message is not None:
        parser.error(message)
    return pathlib.Path(out)


def integer(name, minimum):
    """An argparse type: an integer of at least `minimum`."""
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


def case(text):
    """An argparse type: a paper case, 1, 2 or 3."""
    if text.strip() not in ('1', '2', '3'):
        raise argparse.ArgumentTypeError(
            f"expected a paper case 1, 2 or 3, got {text!r}")
    return int(text)


def add_where(parser):
    """--workers N or --scheduler ADDRESS: where the runs go."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument('--workers', type=integer('workers', 1),
                       metavar='N', help="worker processes (default: one "
                       "per core)")
    where.add_argument('--scheduler', metavar='ADDRESS',
                       help="run on the dask.distributed scheduler at "
                            "ADDRESS (e.g. tcp://10.0.0.5:8786)")


def client(parser, address):
    """A dask.distributed client of the scheduler at `address`; a usage
    error (exit 2) naming --scheduler when it cannot be had."""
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


def close(client):
    """Close a client of `client` (None: nothing)."""
    if client is not None:
        client.close()
