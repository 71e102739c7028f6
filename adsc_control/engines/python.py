"""The python engine: segments integrated by `control.input_output_response`.

`PythonEngine` is the reference runner (see `adsc_control.engines` for
the interface): each segment is one call of
`control.input_output_response` on the diagram evaluated in one pass per
call where the blocks declare their feedthrough (`one_pass_system`, in
`adsc_control.engines.onepass`), else on a private copy of the system
with python-control's own fixed-point loop. The state bound, the budget
and the stall rule are terminal events of `solve_ivp`, so that what was
computed up to them is kept; a block that raises is reported with the
rows up to the last accepted step (`BlockFailure`).
"""

import copy
import os

import numpy as np
import scipy

import control

from .diagram import flatten
from .onepass import OnePass, one_pass_system
from .segment import (STALL_WINDOW as _STALL_WINDOW, BlockFailure,
                      BudgetExceeded, Counter, Segment, exhausting, stalled)

__all__ = ['PythonEngine', 'one_pass_system', 'OnePass', 'BudgetExceeded',
           'Counter']


class PythonEngine:
    """Segments integrated by `control.input_output_response`.

    The runner interface of `adsc_control.engines` (see there).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The closed loop.
    diagram : Diagram or None
        ``flatten(sys)`` (None: flattened here).
    params : dict or None
        The run's parameters.
    counter : Counter
        Counts the evaluations and enforces their limit.
    ivp : dict
        Options for `scipy.integrate.solve_ivp` (``events`` included).
    method : str or OdeSolver, optional
        The `solve_ivp` method.
    record_steps : bool, optional
        Keep the state at every accepted step (see `step_outputs`).
    fast : bool, optional
        Evaluate the diagram in one pass where the blocks allow it
        (`one_pass_system`); False: python-control's own loop.
    """

    def __init__(self, sys, diagram, params, counter, ivp, method='RK45',
                 record_steps=False, fast=True):
        if diagram is None:
            diagram = flatten(sys)
        self.sys, self.counter = sys, counter
        self.method, self.ivp = method, ivp
        self.params = params
        #: (t, x) at every accepted step, when recorded (see `steps`)
        self.steps = [] if record_steps else None
        one = None
        if fast and isinstance(sys, control.InterconnectedSystem):
            one = one_pass_system(sys, params, counter, diagram)
        if one is None:
            # python-control keeps the current params on the system and
            # its blocks while it runs them: a private copy keeps threads
            # that share `sys` apart
            sys = copy.deepcopy(sys)
            diagram = flatten(sys)
            self.run_sys = _counted(sys, counter)
            self.leaf_inputs = _stock_leaf_inputs(sys, diagram, params)
            self.leaf_params = diagram.leaf_params(params)
        else:
            self.run_sys, self.leaf_inputs, self.leaf_params = one

    def output(self, t, x):
        """The system's outputs at (t, x)."""
        return self.run_sys.output(t, x, [], self.params)

    def step_outputs(self):
        """(times, outputs by row) at the accepted steps recorded."""
        steps = self.steps
        times = np.array([t for t, _ in steps])
        outputs = np.array([self.output(t, x) for t, x in steps]).reshape(
            len(steps), self.sys.noutputs)
        return times, outputs

    def run(self, t0, t1, tout, x0, Y, X, state_bound, budget, horizon):
        """Integrate from `t0` to `t1`, writing the outputs and states at
        the times `tout` into the rows of `Y` and `X`; return a
        `Segment`. `horizon` is the end of the whole run."""
        fired = {}
        counter = self.counter
        pts = np.unique(np.concatenate(([t0], tout, [t1])))

        def blowup(t, x):
            value = state_bound - np.max(np.abs(x))
            if value <= 0 and 'bound' not in fired:
                fired.update(bound=t, bound_x=np.array(x))
            return value
        blowup.terminal = True

        window = {'count': counter.count, 't': t0}
        accepted = [t0]                 # the last accepted step's time
        record = self.steps

        def spent(t, x):
            # the budget, and the pace of progress (see `stalled`). Once
            # tripped at t_stop the value is t_stop - t, which the solver's
            # event location finds at the step it was tripped on
            accepted[0] = t
            if record is not None and (not record or t > record[-1][0]):
                record.append((t, np.array(x)))
            if 'budget' in fired or 'stall' in fired:
                return fired['t_stop'] - t
            if counter.count > budget:
                fired.update(budget=t, t_stop=t)
                return 0.0
            done = counter.count - window['count']
            if done >= _STALL_WINDOW:
                rate = (t - window['t']) / done     # time per evaluation
                if stalled(rate, t, counter, horizon,
                           budget - counter.count):
                    fired.update(stall=(t, rate), t_stop=t)
                    return 0.0
                if exhausting(t, counter, horizon, budget):
                    fired.update(budget=t, t_stop=t)
                    return 0.0
                window.update(count=counter.count, t=t)
            return 1.0
        spent.terminal = True

        user = self.ivp.get('events')
        user = [] if user is None else list(np.atleast_1d(user))
        ivp = dict(self.ivp, events=user + [blowup, spent])
        try:
            response = control.input_output_response(
                self.run_sys, pts, 0, x0, params=self.params,
                solve_ivp_method=self.method, solve_ivp_kwargs=ivp,
                ignore_errors=True)
        except BudgetExceeded:
            raise
        except Exception as exc:
            raise _block_failure(self, exc, t0, accepted[0], tout, x0, Y,
                                 X) from exc
        time = response.time
        stop = None
        for what in ('bound', 'budget', 'stall'):
            if what in fired:
                stop = (what, fired[what])
                break
        if stop is None and response.success and time.size \
                and time[-1] < t1:
            stop = ('event', float(time[-1]))
        take = np.isin(time, tout)
        k = int(take.sum())
        Y[:k] = response.outputs[:, take].T
        X[:k] = response.states[:, take].T
        if time.size:
            x_end, t_end = np.array(response.states[:, -1]), float(time[-1])
        else:
            x_end, t_end = np.array(x0, dtype=float), float(t0)
        if 'bound' in fired:                # the state that passed it
            x_end = fired['bound_x']
        return Segment(k, x_end, t_end, bool(response.success),
                       response.message, stop)


def _block_failure(engine, exc, t0, t_ok, tout, x0, Y, X):
    """A `BlockFailure` for `exc`, which the python `engine` met after
    the last accepted step `t_ok`, with the rows up to `t_ok` recomputed.

    solve_ivp keeps nothing of a run whose right-hand side raised, but
    its steps up to `t_ok` do not depend on where the run would have
    ended, so integrating again to `t_ok` gives those rows exactly.
    """
    counter = engine.counter
    t_fail = counter.t if counter.t is not None else t_ok
    block, where, cause = None, None, exc
    if isinstance(exc, BlockFailure):       # one leaf's, rows unknown
        block, where, cause = exc.block, exc.where, exc.cause
    where = _user_frame(cause) or where
    filled = 0
    keep = tout[tout <= t_ok]
    if t_ok > t0 and keep.size:
        count, t_seen = counter.count, counter.t
        pts = np.unique(np.concatenate(([t0], keep, [t_ok])))
        ivp = {k: v for k, v in engine.ivp.items() if k != 'events'}
        try:
            again = control.input_output_response(
                engine.run_sys, pts, 0, x0, params=engine.params,
                solve_ivp_method=engine.method, solve_ivp_kwargs=ivp,
                ignore_errors=True)
        except Exception:                   # pragma: no cover - not pure
            again = None
        counter.rewind(count, t_seen)
        if again is not None:
            take = np.isin(again.time, keep)
            filled = int(take.sum())
            Y[:filled] = again.outputs[:, take].T
            X[:filled] = again.states[:, take].T
    return BlockFailure(cause, t_fail, filled, block, where)



def _user_frame(exc):
    """The innermost function of `exc`'s traceback outside this package,
    numpy, scipy and python-control (a user's callable), or None."""
    skip = tuple(os.path.dirname(m.__file__) for m in (np, scipy, control))
    # the package adsc_control (this module's parent's parent)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    name = None
    tb = exc.__traceback__
    while tb is not None:
        path = os.path.abspath(tb.tb_frame.f_code.co_filename)
        if not path.startswith(skip + (here,)):
            name = tb.tb_frame.f_code.co_name
        tb = tb.tb_next
    return name


def _counted(sys, counter):
    """`sys` with its right-hand side counted (a new system, same names)."""
    def updfcn(t, x, u, params):
        counter.tick(t)
        return sys.dynamics(t, x, u, params)

    def outfcn(t, x, u, params):
        return sys.output(t, x, u, params)

    return control.NonlinearIOSystem(
        updfcn, outfcn, inputs=0, outputs=list(sys.output_labels),
        states=list(sys.state_labels), name=sys.name,
        params=dict(sys.params))


def _stock_leaf_inputs(sys, diagram, params):
    """Leaf inputs by the stock loop: settle the outputs, then map them."""
    def leaf_inputs(t, x):
        x = np.asarray(x, dtype=float)
        y = np.zeros(diagram.inputs.shape[1])
        merged = diagram.leaf_params(params)
        for _ in range(len(diagram.leaves) + 1):
            u_all = diagram.inputs @ y
            for k, leaf in enumerate(diagram.leaves):
                y[diagram.outputs[k]] = leaf.output(
                    t, x[diagram.states[k]], u_all[diagram.input_slices[k]],
                    merged[k])
        u_all = diagram.inputs @ y
        return [u_all[s] for s in diagram.input_slices]
    return leaf_inputs
