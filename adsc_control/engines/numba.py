"""The numba engine: a diagram's kernels fused, compiled.

``simulate(..., engine='numba')`` integrates the same blocks as the
python engine with the same steps (`adsc_control.engines.dopri5` is
scipy's RK45, compiled), on a right-hand side generated for the diagram
(`adsc_control.engines.codegen`):

1. each leaf gets its kernel: a `Block`'s own `Kernel`, the generic
   linear kernel for a `StateSpace`/`TransferFunction`
   (`adsc_control.engines.kernels`), or, for a plain
   `control.NonlinearIOSystem`, its own ``updfcn``/``outfcn``, compiled
   by numba and called as ``fn(t, x, u, None)``: such callbacks get no
   params (most ignore them; one that reads params cannot compile, and
   the error says so and suggests ``engine='python'``);
2. the module generated for the diagram (`adsc_control.engines.
   compiler`), one per hash of what shapes its code, is written once to
   the cache directory (`adsc_control.engines.cache`), imported, and its
   one function ``evaluate`` (right-hand side and outputs) compiled for
   `dopri5.EVAL_SIG` with numba's disk cache, so that a fresh process
   loads it instead of compiling;
3. each run packs the parameters (merged as python-control merges them,
   after a block's `Block.local_params`), the fault onset and the other
   data into the vector ``p``: other values recompile nothing.

The user's functions are compiled with bounds checks; one that raises
during a run (an index past its array) stops it with a
`adsc_control.engines.segment.BlockFailure` naming the block, the
function and the time, and counting the output rows written up to the
last accepted step (the solver keeps track of them as it goes).

What is cached where: the generated sources and their compiled code in
``cache_dir()`` (code in its ``__pycache__``); each kernel, compiled
alone, beside its module by numba (a new diagram of known kinds
compiles only its own glue); the solver once, beside `dopri5`. In a
process, a loaded program is kept by hash and by system. What
recompiles: a diagram wired otherwise, another kernel, another user
function (or another value frozen in one: a closure or global); never
another parameter value, initial state or time grid.
"""

import warnings

import numpy as np
from scipy.integrate import RK45

try:
    import numba                                        # noqa: F401
except ImportError as exc:                              # pragma: no cover
    raise ImportError("engine='numba' needs numba: pip install numba") \
        from exc

from ..blocks import block_info
from ..exceptions import SolverWarning
from . import dopri5
from .cache import cache_dir
from .codegen import NumbaCompileError
from .compiler import pack, program
from .diagram import flatten
from .options import check_solver_options
from .segment import (STALL_WINDOW as _STALL_WINDOW, BlockFailure, Segment,
                      exhausting, stalled)

__all__ = ['NumbaEngine', 'NumbaCompileError', 'cache_dir', 'program',
           'IVP_OPTIONS']

#: The solve_ivp options the engine honours.
IVP_OPTIONS = ('rtol', 'atol', 'max_step', 'first_step')

_EPS = np.finfo(float).eps


# -- the engine ---------------------------------------------------------------

_SCIPY_MESSAGES = {
    dopri5.SUCCESS: "The solver successfully reached the end of the "
                    "integration interval.",
    dopri5.STATE_BOUND: "A termination event occurred.",
    dopri5.STEP_TOO_SMALL: "Required step size is less than spacing "
                           "between numbers.",
}


def _options(ivp, method, nstates):
    """rtol, atol, max_step, first_step from solve_ivp's options.

    Checked as for any engine (`options.check_solver_options`), then by
    this engine's own rules: RK45, a scalar rtol, `IVP_OPTIONS` only.
    """
    if not ivp and (method is RK45 or (isinstance(method, str)
                                      and method == 'RK45')):
        return _DEFAULTS[0], _DEFAULTS[1].copy(), _DEFAULTS[2], None
    check_solver_options(ivp, method, nstates)
    if method is RK45:
        method = 'RK45'
    if method != 'RK45':
        raise ValueError(f"engine='numba' integrates with RK45 (compiled); "
                         f"got solve_ivp_method={method!r}: use "
                         f"engine='python' for other methods")
    unknown = sorted(k for k, v in ivp.items()
                     if k not in IVP_OPTIONS and not (k == 'events'
                                                      and v is None))
    if unknown:
        raise ValueError(f"engine='numba' honours only {list(IVP_OPTIONS)} "
                         f"of solve_ivp_kwargs; got {unknown}: use "
                         f"engine='python' for them")
    rtol = ivp.get('rtol', 1e-3)
    if np.ndim(rtol) != 0:
        raise ValueError("engine='numba' takes a scalar rtol; got "
                         f"{rtol!r}")
    rtol = float(rtol)
    if rtol < 100 * _EPS:
        warnings.warn(f"At least one element of `rtol` is too small. "
                      f"Setting `rtol = np.maximum(rtol, {100 * _EPS})`.",
                      SolverWarning, stacklevel=4)
    atol = np.array(ivp.get('atol', 1e-6), dtype=float).reshape(-1)
    max_step = float(ivp.get('max_step', np.inf))
    first = ivp.get('first_step')
    return rtol, atol, max_step, None if first is None else float(first)


#: rtol, atol, max_step of no options (what `_options` reads from {})
_DEFAULTS = (1e-3, np.array([1e-6]), np.inf)


class NumbaEngine:
    """Segments integrated by the compiled RK45 on the diagram.

    The interface `adsc_control.simulation.simulate` uses: `leaf_inputs`,
    `leaf_params`, `output` and `run`, as the python engine's.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The closed loop.
    diagram : Diagram or None
        ``flatten(sys)`` (None: flattened here).
    params : dict or None
        The run's parameters.
    counter : Counter
        Counts the evaluations (``count``) and keeps the time (``t``).
    ivp : dict
        solve_ivp options: ``rtol``, ``atol``, ``max_step``,
        ``first_step``; anything else is refused.
    method : str, optional
        Must be ``'RK45'``.
    record_steps : bool, optional
        Keep the outputs at every accepted step (see `step_outputs`).
    fast : bool, optional
        Ignored (the compiled diagram is always evaluated in one pass).
    token : tuple, optional
        ``diagram.params_token(params)``, if at hand (`simulate` has it).

    Notes
    -----
    The data vector ``p`` depends on the program and the parameter
    values only: it is packed once per parameter values
    (`Diagram.params_token`) and program, kept read-only on the diagram,
    and each engine works on its own copy (the solver writes its status
    and scratch there). `leaf_params` are merged here if a block of the
    diagram has resets (which read them), else when first asked for.
    """

    def __init__(self, sys, diagram, params, counter, ivp, method='RK45',
                 record_steps=False, fast=True, token=None):
        self.sys, self.counter = sys, counter
        #: (times, outputs) of the accepted steps, chunk by chunk, when
        #: recorded (see `step_outputs`)
        self.steps = [] if record_steps else None
        self.rtol, self.atol, self.max_step, self.first_step = _options(
            dict(ivp or {}), method, sys.nstates)
        prog, specs, layout = program(sys, diagram)
        self.diagram = diagram = flatten(sys) if diagram is None \
            else diagram
        self.params, self._leaf_params = params, None
        if diagram.remember('numba.resets', (), lambda: any(
                block_info(leaf).resets for leaf in diagram.leaves)):
            # merged now, as before the run, for the resets to read
            self._leaf_params = diagram.leaf_params(params)
        if token is None:
            token = diagram.params_token(params)
        self.program = prog

        def packed():
            p = pack(layout, specs, diagram.leaves, self.leaf_params)
            p.setflags(write=False)
            return layout, specs, p     # the program's, kept alive

        # keyed by the program's identity too (its entries are kept
        # alive by the value, so their ids are not reused meanwhile)
        kept = diagram.remember('numba.p', None if token is None else (
            id(layout), id(specs), token), packed)
        self.p = kept[2].copy()

    @property
    def leaf_params(self):
        """Each leaf's merged parameters (`Diagram.leaf_params`), this
        engine's own."""
        if self._leaf_params is None:
            self._leaf_params = self.diagram.leaf_params(self.params)
        return self._leaf_params

    def leaf_inputs(self, t, x):
        """Each leaf's input vector at (t, x), in leaf order."""
        p, y = self.p, np.empty(self.sys.noutputs)
        self.program.evaluate(float(t), np.array(x, dtype=float), p, y, 0.0)
        r = self.program.layout.region('Y')
        u = self.diagram.inputs @ p[int(p[r]):int(p[r + 1])]
        return [u[s] for s in self.diagram.input_slices]

    def step_outputs(self):
        """(times, outputs by row) at the accepted steps recorded."""
        ny = self.sys.noutputs
        if not self.steps:
            return np.empty(0), np.empty((0, ny))
        return (np.concatenate([t for t, _ in self.steps]),
                np.concatenate([y for _, y in self.steps]))

    def _step_arrays(self, allowed):
        """Room for every step one call of the solver can take."""
        if self.steps is None:
            return None, None
        room = int(allowed) // dopri5.N_STAGES + 2
        return np.empty(room), np.empty((room, self.sys.noutputs))

    def _keep_steps(self, steps_t, steps_y, progress):
        if steps_t is not None:
            k = int(progress[dopri5.STEPS])
            self.steps.append((steps_t[:k].copy(), steps_y[:k].copy()))

    def output(self, t, x):
        """The system's outputs at (t, x)."""
        y = np.empty(self.sys.noutputs)
        self.program.out(float(t), np.array(x, dtype=float), self.p, y)
        return y

    def _failure(self, exc, progress, filled):
        """The `BlockFailure` of an error raised inside the solver (by a
        user's function: the kernels raise nothing), after `filled` rows
        of earlier calls; the evaluations made are counted."""
        prog, p = self.program, self.p
        block, where = prog.culprit(p)
        t = prog.status_time(p)
        if not np.isfinite(t):
            t = float(progress[dopri5.T_ACCEPTED])
        self.counter.add(int(progress[dopri5.EVALUATIONS]), t)
        return BlockFailure(exc, t, filled + int(progress[dopri5.ROWS]),
                            block=block, where=where)

    def run(self, t0, t1, tout, x0, Y, X, state_bound, budget, horizon):
        """Integrate from `t0` to `t1`, writing the outputs and states at
        `tout` straight into the rows of `Y` and `X` (no copy); return a
        `Segment`, as the python engine does.

        Raises
        ------
        BlockFailure
            If a user's function raised; the rows up to the last accepted
            step are written.
        """
        counter = self.counter
        tout = np.ascontiguousarray(tout, dtype=float)
        t0, t1 = float(t0), float(t1)
        first = self.first_step
        if first is not None and first > t1 - t0:
            raise ValueError("`first_step` exceeds bounds.")
        x = np.array(x0, dtype=float)
        x_end = np.empty(x.size)
        progress = np.zeros(dopri5.PROGRESS)
        filled, t, stop = 0, t0, None
        window = (counter.count, t0)
        while True:
            left = budget - counter.count
            allowed = min(left, window[0] + _STALL_WINDOW - counter.count)
            self.program.clear_status(self.p)
            steps_t, steps_y = self._step_arrays(allowed)
            try:
                status, nfev, k, t, h = dopri5.integrate(
                    self.program.f, t, t1, x, self.p,
                    tout[filled:], self.rtol, self.atol, self.max_step,
                    first or 0.0, 0.0, float(state_bound), int(allowed),
                    X[filled:], Y[filled:], x_end, progress, steps_t,
                    steps_y)
            except Exception as exc:        # a user's function raised
                self._keep_steps(steps_t, steps_y, progress)
                raise self._failure(exc, progress, filled) from exc
            self._keep_steps(steps_t, steps_y, progress)
            counter.add(nfev, t)
            filled += k
            if status != dopri5.BUDGET:
                break
            if allowed >= left:             # the budget itself is spent
                stop = ('budget', t)
                break
            done = counter.count - window[0]
            rate = (t - window[1]) / done     # time per evaluation
            if stalled(rate, t, counter, float(horizon),
                       budget - counter.count):
                stop = ('stall', (t, rate))
                break
            if exhausting(t, counter, float(horizon), budget):
                stop = ('budget', t)
                break
            window = (counter.count, t)
            x, first = x_end.copy(), h      # go on where it stopped
        if status == dopri5.STATE_BOUND:
            stop = ('bound', t)
        message = _SCIPY_MESSAGES.get(status, dopri5.MESSAGES[status])
        success = status in (dopri5.SUCCESS, dopri5.STATE_BOUND)
        return Segment(filled, x_end, t, success, message, stop)
