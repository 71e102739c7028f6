"""What a sweep may ask for: memory it needs, windows it can measure.

A sweep's table lives in the driving process: every scenario costs its
resolved job, its table columns, its row of figures of merit and its
share of the DataFrame, and every signal kept with ``keep=`` costs one
float per output point, twice (the worker's trace and the Dataset).
`check_memory` refuses a sweep whose estimate passes the memory the
machine has available, before anything is allocated, with a
`SweepSizeError` that gives the estimate and the way out.
"""

import math

import numpy as np

__all__ = ['SweepSizeError', 'ROW_BYTES', 'SCENARIO_BYTES',
           'available_memory', 'sweep_bytes', 'check_memory',
           'check_scenario_count', 'check_windows', 'size']

#: Bytes of the driving process per scenario: its resolved job, table
#: columns, row of figures of merit and DataFrame row (measured with
#: tracemalloc on `random_faults` scenarios of Case 1: about 5 kB).
ROW_BYTES = 6_000

#: Bytes of one `random_faults` scenario (its dict and random stream).
SCENARIO_BYTES = 1_500

#: Bytes per kept output point and signal: the worker's trace and the
#: Dataset's copy, 8 bytes each.
TRACE_BYTES = 16


class SweepSizeError(ValueError, MemoryError):
    """A sweep that would need more memory than the machine has.

    A ValueError (the arguments ask too much) and a MemoryError (what it
    would have ended in), raised before anything is allocated.
    """


def size(count):
    """A byte count for people: ``'1.5 GB'``."""
    for unit, scale in (('TB', 1e12), ('GB', 1e9), ('MB', 1e6),
                        ('kB', 1e3)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{int(count)} B"


def available_memory():
    """Bytes of memory available to a new allocation, or None if unknown.

    ``MemAvailable`` of /proc/meminfo (Linux), else the free physical
    pages (``SC_AVPHYS_PAGES``), else None (no check).
    """
    try:
        with open('/proc/meminfo') as f:
            for line in f:
                if line.startswith('MemAvailable:'):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os
        return os.sysconf('SC_AVPHYS_PAGES') * os.sysconf('SC_PAGE_SIZE')
    except (AttributeError, OSError, ValueError):
        return None


def sweep_bytes(count, points=0, signals=0):
    """Estimated bytes of a sweep's results in the driving process.

    Parameters
    ----------
    count : int
        Scenarios.
    points : int, optional
        Output points of the longest scenario (every kept trace has
        them).
    signals : int, optional
        Signals kept with ``keep=``.

    Returns
    -------
    (int, int)
        Bytes of the rows and of the kept traces.
    """
    return count * ROW_BYTES, count * points * signals * TRACE_BYTES


def check_memory(count, points=0, keep=()):
    """Raise SweepSizeError if a sweep's results would not fit.

    Parameters
    ----------
    count : int
        Scenarios.
    points : int, optional
        Output points of the longest scenario.
    keep : sequence of str, optional
        The signals kept.
    """
    rows, traces = sweep_bytes(count, points, len(keep))
    free = available_memory()
    if free is None or rows + traces <= free:
        return
    parts = f"{size(rows)} of table rows"
    if keep:
        parts += (f", {size(traces)} of traces: keep={list(keep)!r} over "
                  f"{points} output points")
    raise SweepSizeError(
        f"sweep needs about {size(rows + traces)} for {count} scenarios "
        f"({parts}), more than the {size(free)} of memory available; "
        f"sweep fewer scenarios (several sweeps of a part each)"
        + (", fewer output points (a shorter t_final) or keep= fewer "
           "signals (keep=None keeps none)" if keep else ""))


def check_scenario_count(name, count, per_scenario=SCENARIO_BYTES):
    """Raise SweepSizeError if `count` scenarios would not fit.

    For `random_faults` and the command line, before the scenarios are
    made.
    """
    free = available_memory()
    needed = count * per_scenario
    if free is None or needed <= free:
        return
    most = max(1, free // per_scenario)
    raise SweepSizeError(
        f"{name} = {count} scenarios need about {size(needed)} (about "
        f"{size(per_scenario)} each), more than the {size(free)} of memory "
        f"available; ask for at most {most} and run several parts (e.g. "
        f"other seeds)")


def check_windows(windows, horizons, start=0.0, grid=None):
    """Raise ValueError for a window the runs cannot measure.

    Parameters
    ----------
    windows : list of (float, float)
        The metrics windows, start < end.
    horizons : set of float
        The end times of the scenarios' runs.
    start : float, optional
        The runs' start time.
    grid : ndarray, optional
        The output times when every run has the same (a ClosedLoop);
        else each horizon's grid is 0..horizon every 0.01 s
        (`PaperCase.timepts`).
    """
    shortest = min(horizons)
    slack = 1e-9 * max(1.0, abs(shortest))
    for a, b in windows:
        if a < start - slack or b > shortest + slack:
            raise ValueError(
                f"windows has [{a:g}, {b:g}] s, beyond the horizon "
                f"[{start:g}, {shortest:g}] s of the "
                + ("runs" if len(horizons) == 1 else
                   "shortest scenario") +
                "; give windows within it (or a longer t_final)")
        for horizon in sorted(horizons):
            if not _has_point(a, b, horizon, grid):
                raise ValueError(
                    f"windows has [{a:g}, {b:g}] s, which holds no output "
                    f"point of the runs to {horizon:g} s; widen it")


def _has_point(a, b, horizon, grid):
    if grid is not None:
        grid = np.asarray(grid)
        return bool(np.any((grid >= a) & (grid <= b)))
    count = int(round(horizon / 0.01))
    step = horizon / count
    return math.floor(b / step + 1e-9) >= math.ceil(a / step - 1e-9)
