"""What every engine's `run` returns, and the rules both engines apply.

`simulate` (the front door) integrates a run segment by segment, from
breakpoint to breakpoint; an engine integrates one segment and returns
a `Segment`, or raises `BlockFailure` when a block raised, carrying what
was computed up to the last accepted step. The stall rule lives here so
that both engines apply the same one.
"""

from typing import NamedTuple

import numpy as np

__all__ = ['Segment', 'BlockFailure', 'stalled', 'STALL_WINDOW',
           'COLLAPSED']

#: Evaluations over which progress is measured to detect a stalled run.
STALL_WINDOW = 10_000
#: The mean step (six evaluations per RK45 step), as a fraction of the
#: run, below which the step size counts as collapsed.
COLLAPSED = 1e-5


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


def stalled(rate, t, t_start, t_final, left):
    """Whether a run's step size has collapsed beyond hope.

    `rate` is the simulated time per right-hand-side evaluation over the
    last `STALL_WINDOW` evaluations, `t` the time reached, `t_start` and
    `t_final` the span and `left` the evaluations left. Stalled: the mean
    step (six evaluations per step) is below `COLLAPSED` of the span and,
    at this pace, finishing would need more than twice the evaluations
    left. Both engines apply this rule.
    """
    collapsed = 6 * rate < COLLAPSED * (t_final - t_start)
    return left > STALL_WINDOW and collapsed and (
        rate <= 0 or (t_final - t) / rate > 2 * left)
