"""One segment run by an engine, and what went wrong in it, in words.

`run_segment` integrates one segment of a run with an engine's runner
and judges the rows it wrote: non-finite values, a state past the bound,
a spent budget, a stalled step size, a solver that gave up, or a block
that raised. Each becomes ``(message, t, kind)``, the message naming the
system, the time and the signal, as `adsc_control.simulation.simulate`
reports it in its `SimulationError`.
"""

import math

import numpy as np

from .segment import (STALL_WINDOW as _STALL_WINDOW, BlockFailure,
                      BudgetExceeded, needed)

__all__ = ['run_segment', 'CONFIRMED', 'CONFIRM_BUDGET']


#: Failures that the python engine confirms for the numba engine:
#: non-finite values (numba's NaN where Python raises, e.g. a domain
#: error). A block's error is the numba engine's own, at its exact time.
CONFIRMED = ('diverged', 'nonfinite')
#: Evaluations the python engine may spend confirming such a failure.
CONFIRM_BUDGET = 50_000


def run_segment(sys, runner, counter, T, i0, i1, a, b, x, Y, X, limits):
    """Integrate one segment into rows i0..i1 of Y and X.

    Returns (rows sound, None or (message, t, kind), `Segment` or None).
    """
    state_bound, budget, T_end = limits
    try:
        seg = runner.run(a, b, T[i0:i1], x, Y[i0:i1], X[i0:i1],
                         state_bound, budget, T_end)
    except BudgetExceeded as exc:
        return i0, (_budget_message(sys, exc.t, T_end, budget, counter),
                    exc.t, 'budget'), None
    except BlockFailure as exc:             # a block's own error
        good, failure = _check_rows(sys, T[i0:i0 + exc.filled],
                                    Y[i0:i0 + exc.filled],
                                    X[i0:i0 + exc.filled])
        return i0 + good, failure or (_block_message(sys, exc), exc.t,
                                      'block'), None
    except Exception as exc:                # an engine that kept nothing
        t = counter.t if counter.t is not None else a
        return i0, (_block_message(sys, BlockFailure(exc, t, 0)), t,
                    'block'), None
    good, failure = _check(sys, T[i0:i0 + seg.filled],
                           Y[i0:i0 + seg.filled], X[i0:i0 + seg.filled],
                           seg, b, state_bound, budget, T_end, counter)
    if failure is not None and failure[2] == 'diverged':
        failure = (_name_nonfinite(sys, runner, failure, seg),) + failure[1:]
    return i0 + good, failure, seg


def _name_nonfinite(sys, runner, failure, seg):
    """The failure's message, naming the first output of the loop that
    is not finite at the failure's time (a reference that turned NaN)."""
    message, t = failure[0], failure[1]
    try:
        y = np.asarray(runner.output(t, seg.x_end), dtype=float)
    except Exception:                       # the failure says enough
        return message
    bad = ~np.isfinite(y)
    if not bad.any():
        return message
    k = int(bad.argmax())
    head, _, tail = message.partition(" s: ")
    return (f"{head} s: output {sys.output_labels[k]} = {y[k]} at "
            f"t = {t:.6g} s; {tail}")


def _block_message(sys, exc):
    cause = exc.cause
    who = f"block '{exc.block}'" if exc.block else "a block"
    where = f" in {exc.where}" if exc.where else ""
    return (f"simulation of '{sys.name}' failed at t = {exc.t:.6g} s: "
            f"{who} raised {type(cause).__name__}{where}: {cause}")


def _budget_message(sys, t, T_end, budget, counter=None):
    need = needed(t, counter, T_end) if counter is not None else None
    hint = (f"; at its mean pace so far the whole run needs about "
            f"{need:.3g}: pass max_evaluations={_round_up(need)} (or "
            f"fewer output points or a shorter horizon), or look for a "
            f"loop chattering at a tiny step" if need else
            " (the loop is probably chattering at a tiny step)")
    spent = counter is None or counter.count >= budget
    verb = "needed" if spent else "would need"
    after = "" if spent else f" (it stopped after {counter.count})"
    return (f"simulation of '{sys.name}' stopped at t = {t:.6g} s of "
            f"{T_end:g} s: it {verb} more than {budget} right-hand-side "
            f"evaluations (max_evaluations){after}{hint}")


def _round_up(n):
    """`n` rounded up to two significant digits."""
    scale = 10 ** max(int(math.floor(math.log10(n))) - 1, 0)
    return int(math.ceil(n / scale) * scale)


def _largest(sys, x):
    x = np.asarray(x, dtype=float)
    bad = ~np.isfinite(x)
    k = int(bad.argmax()) if bad.any() else int(np.abs(x).argmax())
    return sys.state_labels[k], x[k]


def _check_rows(sys, times, Y, X):
    """(rows that are finite, None or (message, t, kind))."""
    if np.isfinite(X).all() and np.isfinite(Y).all():
        return len(times), None         # one pass each: the common case
    for what, values, labels in (('state', X, sys.state_labels),
                                 ('output', Y, sys.output_labels)):
        bad = ~np.isfinite(values).all(axis=1)
        if bad.any():
            k = int(bad.argmax())
            col = int((~np.isfinite(values[k])).argmax())
            return k, (f"simulation of '{sys.name}' diverged at t = "
                       f"{times[k]:.6g} s: {what} {labels[col]} = "
                       f"{values[k, col]}", float(times[k]), 'nonfinite')
    return len(times), None


def _check(sys, times, Y, X, seg, t_end, bound, budget, T_end, counter):
    """(rows that are sound, None or (message, t, kind)) for one
    segment."""
    name = sys.name
    rows, failure = _check_rows(sys, times, Y, X)
    if failure is not None:
        return rows, failure
    rows = len(times)
    if seg.stop is not None:
        what, when = seg.stop
        if what == 'bound':
            label, value = _largest(sys, seg.x_end)
            return rows, (f"simulation of '{name}' diverged near t = "
                          f"{when:.6g} s: |{label}| passed {bound:g}", when,
                          'bound')
        if what == 'budget':
            return rows, (_budget_message(sys, when, T_end, budget,
                                          counter), when, 'budget')
        if what == 'stall':
            t, rate = when
            return rows, (
                f"simulation of '{name}' stalled at t = {t:.6g} s of "
                f"{T_end:g} s: the step size collapsed to about "
                f"{6 * rate:.2g} s against "
                f"{6 * counter.best_rate:.2g} s at its fastest so far "
                f"(the last {_STALL_WINDOW} "
                f"right-hand-side evaluations advanced t by "
                f"{rate * _STALL_WINDOW:.3g} s), so finishing would need "
                f"more than max_evaluations = {budget}; the loop is "
                f"probably chattering", t, 'stall')
        return rows, None                   # a user's terminal event
    if not seg.success or seg.t_end < t_end:
        t = float(counter.t) if counter.t is not None else seg.t_end
        label, value = _largest(sys, seg.x_end) if seg.x_end.size \
            else ('?', math.nan)
        return rows, (f"simulation of '{name}' diverged near t = {t:.6g} s: "
                      f"{seg.message}; largest state {label} = {value:.4g}",
                      t, 'diverged')
    return rows, None
