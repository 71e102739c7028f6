"""What every engine's `run` returns, and the rules both engines apply.

`simulate` (the front door) integrates a run segment by segment, from
breakpoint to breakpoint; an engine integrates one segment and returns
a `Segment`, or raises `BlockFailure` when a block raised, carrying what
was computed up to the last accepted step. The `Counter` of a run's
evaluations and the stall rule live here so that both engines apply the
same ones.
"""

import math
from typing import NamedTuple

import numpy as np

__all__ = ['Segment', 'BlockFailure', 'Counter', 'BudgetExceeded',
           'stalled', 'exhausting', 'needed', 'STALL_WINDOW', 'COLLAPSED']

#: Evaluations over which progress is measured to detect a stalled run.
STALL_WINDOW = 10_000
#: The pace (time per evaluation) of the last window, as a fraction of
#: the run's mean pace or its fastest window's (whichever is larger),
#: below which the step size counts as collapsed.
COLLAPSED = 1e-2


class Segment(NamedTuple):
    """What an engine's `run` returns for one segment."""

    filled: int             #: rows of the segment's output times written
    x_end: np.ndarray       #: the state at `t_end`
    t_end: float            #: the time reached
    success: bool           #: the solver reached its end or a stop event
    message: object         #: the solver's message
    stop: object            #: None, or ('bound'|'budget'|'stall'|'event', t)


class BlockFailure(Exception):
    """A block raised during a segment.

    Raised by an engine's `run`; `simulate` turns it into a
    `SimulationError` that keeps the rows computed.

    Attributes
    ----------
    cause : BaseException
        What the block raised.
    t : float
        Time of the evaluation that raised.
    filled : int
        Rows of the segment's output times written before it raised
        (those up to the last accepted step).
    block : str or None
        Name of the block that raised, where known.
    where : str or None
        Which of its callables raised (``'updfcn'``, ``'outfcn'``, or a
        user function's name), where known.
    """

    def __init__(self, cause, t, filled, block=None, where=None):
        super().__init__(cause)
        self.cause, self.t, self.filled = cause, float(t), int(filled)
        self.block, self.where = block, where


class BudgetExceeded(Exception):
    """The right-hand side was called more often than allowed."""

    def __init__(self, t):
        super().__init__(t)
        self.t = t


class Counter:
    """Right-hand-side evaluations of one run, and the latest time."""

    def __init__(self, limit=None, progress=None, t_start=0.0):
        self.count, self.t, self.limit = 0, None, limit
        self.progress = progress
        self.t_start = t_start          #: when the run started
        self.best_rate = 0.0            #: fastest pace of a stall window

    def tick(self, t):
        """One evaluation at time t: count it, enforce the limit, and now
        and then report the time to `progress`."""
        self.count += 1
        self.t = t
        if self.limit is not None and self.count > self.limit:
            raise BudgetExceeded(t)
        if self.progress is not None and not self.count & 255:
            self.progress(t)

    def pace(self, rate):
        """The fastest pace (time per evaluation) of a stall window so
        far, before this one's `rate`; then note `rate`."""
        best, self.best_rate = self.best_rate, max(self.best_rate, rate)
        return best

    def rewind(self, count, t):
        """Forget evaluations made since the count was `count` at `t`."""
        self.count, self.t = count, t

    def add(self, evaluations, t):
        """`evaluations` made by a compiled solver, up to time t."""
        self.count += evaluations
        self.t = t
        if self.progress is not None:
            self.progress(t)


def stalled(rate, t, counter, t_final, left):
    """Whether a run's step size has collapsed beyond hope.

    `rate` is the simulated time per right-hand-side evaluation over the
    last `STALL_WINDOW` evaluations, `t` the time reached, `counter` the
    run's `Counter` (its evaluations so far and the run's start time),
    `t_final` the end of the run and `left` the evaluations left. The
    counter keeps the fastest window's pace (`Counter.best_rate`).

    Stalled: the pace of the last window is below `COLLAPSED` times the
    run's mean pace so far or that of its fastest window before (the
    step size has collapsed against the run's own steps: a loop
    chattering at a tiny step), and at this pace
    finishing would need more than twice the evaluations left. The rule
    compares the run with itself, so it does not depend on the length
    of the horizon, and a tight tolerance, which makes every step small,
    does not trip it. Both engines apply this rule.
    """
    mean = (t - counter.t_start) / counter.count
    reference = max(mean, counter.pace(rate))
    if left <= STALL_WINDOW:
        return False
    return rate < COLLAPSED * reference and (
        rate <= 0 or (t_final - t) / rate > 2 * left)


def needed(t, counter, t_final):
    """Evaluations the whole run would take at its mean pace so far
    (None before it has advanced)."""
    done = t - counter.t_start
    if not done > 0:
        return None
    return int(math.ceil(counter.count * (t_final - counter.t_start) / done))


def exhausting(t, counter, t_final, budget):
    """Whether the run, at its mean pace so far, would need more than
    twice `budget` evaluations (judged once a tenth of it is done, so
    that a slow start does not count for the whole)."""
    span = t_final - counter.t_start
    if t - counter.t_start < 0.1 * span:
        return False
    need = needed(t, counter, t_final)
    return need is not None and need > 2 * budget
