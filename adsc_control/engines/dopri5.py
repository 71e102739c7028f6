"""Compiled Dormand-Prince 5(4), step for step scipy's RK45.

`integrate` is scipy's ``solve_ivp(method='RK45')`` for one segment,
written as one numba function: the same tableau, the same initial step
selection (``common.select_initial_step``), the same RMS error norm, step
size control (safety 0.9, factors 0.2..10, exponent -1/5), rejection rule,
"step size too small" test and quartic dense output (``RkDenseOutput``
with RK45's ``P``). Put it next to ``scipy/integrate/_ivp/rk.py``: the
helpers `_rk_step`, `_error_norm`, `_select_initial_step` and
`_dense_output` are its ``rk_step``, ``_estimate_error_norm``,
``select_initial_step`` and ``RkDenseOutput._call_impl``. The results
agree with scipy's to rounding (scipy sums its dot products in BLAS, in
another order), with the same number of right-hand-side evaluations.

The solver (`integrate_compiled`, which `integrate` calls) takes one
numba first-class function of one fixed signature, `EVAL_SIG`, so it is
compiled once (and cached on disk) for every system:
``f(t, x, p, w, derivative)`` writes the right-hand side into ``w`` when
``derivative > 0``, else the outputs (one function, not two: each
function compiled apart links and emits again every kernel it calls,
which is most of what a new diagram costs to compile). `solve` takes the
two as separate functions, the way one writes them, and `evaluation`
joins them::

    from numba import njit
    from adsc_control.engines.dopri5 import RHS_SIG, OUT_SIG, solve

    @njit(RHS_SIG, cache=True, error_model='numpy')
    def rhs(t, x, p, dx):          # writes dx = f(t, x; p)
        dx[0] = -p[0] * x[0]

    @njit(OUT_SIG, cache=True, error_model='numpy')
    def out(t, x, p, y):           # writes the outputs y(t, x; p)
        y[0] = 2.0 * x[0]

    res = solve(rhs, out, 0.0, 1.0, np.array([1.0]), np.array([0.5]),
                np.linspace(0.0, 1.0, 11), ny=1)

``p`` is a float64 vector handed to `rhs` and `out` untouched: a new
parameter value needs no recompilation. Compile `rhs` and `out` with
``error_model='numpy'``: under numba's default error model a division
by zero raises ZeroDivisionError out of `integrate` (the run is lost,
with no status); with IEEE arithmetic it gives inf or NaN, which the
guards below handle.

Unlike scipy, a run stops with a status code instead of raising or
running away (see the module constants): a state beyond a bound, a
non-finite trial step that the solver cannot shrink past, a spent
budget of evaluations, a step size below scipy's limit or a floor given
by the caller. What was computed up to the last accepted step is kept,
and kept track of in the ``progress`` array, updated in place as the
run goes on: if `f` raises (a bounds-checked user function, say), the
caller still knows how many output rows are written, the time
of the last accepted step and the evaluations made.
"""

import threading
import warnings

import numpy as np
from numba import njit, types
from numba.core.cpu import CPUTargetOptions

from ..exceptions import SolverWarning
from .cache import recovering

__all__ = ['integrate', 'integrate_compiled', 'solve', 'Solution',
           'evaluation', 'EVAL_SIG', 'RHS_SIG', 'OUT_SIG', 'no_output',
           'SUCCESS', 'STATE_BOUND', 'NONFINITE', 'BUDGET', 'STEP_TOO_SMALL',
           'MESSAGES',
           'PROGRESS', 'ROWS', 'T_ACCEPTED', 'EVALUATIONS', 'STEPS']

# ---------------------------------------------------------------- status
#: Reached ``t_end``.
SUCCESS = 0
#: max |x| exceeded ``state_bound`` after an accepted step.
STATE_BOUND = 1
#: The initial state or derivative is not finite, or the step size
#: collapsed while trial steps were not finite (the right-hand side
#: returned NaN/inf, or overflowed, ahead of the time reached).
NONFINITE = 2
#: The next step would take the evaluations beyond ``max_evals``.
BUDGET = 3
#: The step size fell below scipy's ``10 * spacing(t)`` or below the
#: caller's floor ``h_min`` (the step size collapsed).
STEP_TOO_SMALL = 4

MESSAGES = {
    SUCCESS: "The solver successfully reached the end of the "
             "integration interval.",
    STATE_BOUND: "A state exceeded the state bound.",
    NONFINITE: "The state or its derivative is not finite.",
    BUDGET: "The budget of right-hand-side evaluations is spent.",
    STEP_TOO_SMALL: "Required step size is less than spacing between "
                    "numbers (or than the step size floor).",
}

# -------------------------------------------------------------- progress
#: Size of the ``progress`` array `integrate` keeps up to date.
PROGRESS = 4
#: Its entry of the output rows written.
ROWS = 0
#: Its entry of the time of the last accepted step (t0 before the first).
T_ACCEPTED = 1
#: Its entry of the rhs evaluations made, a step's counted once computed
#: (those of a step that raises are not).
EVALUATIONS = 2
#: Its entry of the accepted steps recorded in ``steps_t``, ``steps_y``.
STEPS = 3

# ------------------------------------------------------------ signatures
_VEC = types.float64[::1]
#: ``rhs(t, x, p, dx)``: write dx/dt into ``dx``.
RHS_SIG = types.void(types.float64, _VEC, _VEC, _VEC)
#: ``out(t, x, p, y)``: write the outputs into ``y``.
OUT_SIG = types.void(types.float64, _VEC, _VEC, _VEC)
#: ``f(t, x, p, w, derivative)``: dx/dt into ``w`` if ``derivative > 0``,
#: else the outputs (the one function the solver calls); ``derivative <
#: 0`` says that (t, x) is the point of the last call, a derivative, so
#: that `f` may copy the outputs it computed then (or compute them again).
EVAL_SIG = types.void(types.float64, _VEC, _VEC, _VEC, types.float64)

# ------------------------------------------- RK45 (scipy's rk.py, verbatim)
SAFETY = 0.9
MIN_FACTOR = 0.2  # Minimum allowed decrease in a step size.
MAX_FACTOR = 10.0  # Maximum allowed increase in a step size.

ORDER = 5
ERROR_ESTIMATOR_ORDER = 4
N_STAGES = 6
ERROR_EXPONENT = -1 / (ERROR_ESTIMATOR_ORDER + 1)
EPS = np.finfo(float).eps

C = np.array([0, 1/5, 3/10, 4/5, 8/9, 1])
A = np.array([
    [0, 0, 0, 0, 0],
    [1/5, 0, 0, 0, 0],
    [3/40, 9/40, 0, 0, 0],
    [44/45, -56/15, 32/9, 0, 0],
    [19372/6561, -25360/2187, 64448/6561, -212/729, 0],
    [9017/3168, -355/33, 46732/5247, 49/176, -5103/18656]
])
B = np.array([35/384, 0, 500/1113, 125/192, -2187/6784, 11/84])
E = np.array([-71/57600, 0, 71/16695, -71/1920, 17253/339200, -22/525,
              1/40])
# Corresponds to the optimum value of c_6 from Shampine (1986).
P = np.array([
    [1, -8048581381/2820520608, 8663915743/2820520608,
     -12715105075/11282082432],
    [0, 0, 0, 0],
    [0, 131558114200/32700410799, -68118460800/10900136933,
     87487479700/32700410799],
    [0, -1754552775/470086768, 14199869525/1410260304,
     -10690763975/1880347072],
    [0, 127303824393/49829197408, -318862633887/49829197408,
     701980252875 / 199316789632],
    [0, -282668133/205662961, 2019193451/616988883, -1453857185/822651844],
    [0, 40617522/29380423, -110615467/29380423, 69997945/29380423]])
PT = np.ascontiguousarray(P.T)    # P by columns, for the loops below

# IEEE arithmetic (x/0 -> inf, no exception); no fastmath: the rounding
# must be scipy's.
_JIT = dict(cache=True, error_model='numpy')


def _compiled(sig, **options):
    """``njit(sig, **_JIT, **options)``, compiled now: from numba's disk
    cache, or again if its entry there is damaged (`cache.recovering`)."""
    def decorate(fn):
        return recovering(lambda: njit(sig, **_JIT, **options)(fn))
    return decorate


#: For a function called only from compiled code (`_combine`,
#: `_dense_output`) no wrapper to call it from Python or through a C
#: pointer (njit's options, where this numba has them), and for one called
#: from Python only (`integrate_compiled`) no C pointer: numba lowers each
#: wrapper it is not told to leave out.
_INNER = {name: True for name in ('no_cpython_wrapper', 'no_cfunc_wrapper')
          if hasattr(CPUTargetOptions, name)}
_OUTER = {name: value for name, value in _INNER.items()
          if name == 'no_cfunc_wrapper'}


# --------------------------------------------------------------- helpers
# Compiling the solver is most of a cold start (issue 19), and most of
# that is per numba function: each is typed, lowered and optimised by
# LLVM, then linked into its callers and optimised and emitted again.
# So the helpers are inlined into `integrate_compiled` by numba
# (``inline='always'``: in numba's IR, before typing), but for the two
# with loops that LLVM does better alone (`_combine`, four call sites;
# `_dense_output`, which dominates a run with many output times), which
# are compiled once each, for their one signature. Nothing calls numpy
# functions that broadcast or builtins with overloads of their own: a
# slice assignment compiles numba's shape-mismatch message (string
# formatting and all: seconds), ``max``/``min`` compile overloads; loops
# and comparisons do the same.
_INLINE = dict(_JIT, inline='always')
_MAT = types.float64[:, ::1]
_ROW = types.Array(types.float64, 1, 'C', readonly=True)  # of A, B, E, PT


@njit(**_INLINE)
def _max_abs(x):
    """Largest |x_i|, NaN if any x_i is NaN (0 for an empty x)."""
    m = 0.0
    for i in range(x.size):
        a = abs(x[i])
        if a > m:
            m = a
        elif a != a:
            return a
    return m


@njit(**_INLINE)
def _all_finite(x):
    """True if every x_i is finite."""
    for i in range(x.size):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(**_INLINE)
def _rms_norm(x):
    """RMS norm, as scipy's ``common.norm``."""
    s = 0.0
    for i in range(x.size):
        s += x[i] * x[i]
    return np.sqrt(s) / x.size ** 0.5


@njit(**_INLINE)
def _py_max(a, b):
    """Python's ``max(a, b)``: a unless b > a (so a NaN b gives a)."""
    return b if b > a else a


@njit(**_INLINE)
def _py_min(a, b):
    """Python's ``min(a, b)``: a unless b < a (so a NaN b gives a)."""
    return b if b < a else a


@njit(**_INLINE)
def _copy(src, dst):
    """dst[:] = src (the same size), as a loop."""
    for i in range(dst.size):
        dst[i] = src[i]


@_compiled(types.void(_MAT, _ROW, types.int64, _VEC), **_INNER)
def _combine(K, w, m, out):
    """out = K[:m].T @ w[:m], summed in the order j = 0, 1, .., m-1.

    The loops run over i innermost, so that they vectorize; each out[i]
    is still the plain sum K[0, i] w[0] + K[1, i] w[1] + ...
    """
    n = out.size
    w0 = w[0]
    for i in range(n):
        out[i] = K[0, i] * w0
    for j in range(1, m):
        wj = w[j]
        for i in range(n):
            out[i] += K[j, i] * wj


@njit(**_INLINE)
def _select_initial_step(f, t0, y0, p, t_bound, max_step, f0, direction,
                         rtol, atol, y1, f1, scaled):
    """Empirically select a good initial step (scipy, one rhs call).

    Hairer, Norsett and Wanner, "Solving Ordinary Differential
    Equations I", Sec. II.4, as in scipy's ``select_initial_step``;
    ``y1``, ``f1`` and ``scaled`` are work arrays of size n.
    """
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    n = y0.size
    for i in range(n):
        scaled[i] = y0[i] / (atol[i] + abs(y0[i]) * rtol)
    d0 = _rms_norm(scaled)
    for i in range(n):
        scaled[i] = f0[i] / (atol[i] + abs(y0[i]) * rtol)
    d1 = _rms_norm(scaled)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    # Check t0+h0*direction doesn't take us beyond t_bound
    h0 = _py_min(h0, interval_length)
    for i in range(n):
        y1[i] = y0[i] + h0 * direction * f0[i]
    f(t0 + h0 * direction, y1, p, f1, 1.0)
    for i in range(n):
        scaled[i] = (f1[i] - f0[i]) / (atol[i] + abs(y0[i]) * rtol)
    d2 = _rms_norm(scaled) / h0

    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = _py_max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / _py_max(d1, d2)) ** (1 / (ERROR_ESTIMATOR_ORDER + 1))

    return _py_min(_py_min(_py_min(100 * h0, h1), interval_length),
                   max_step)


@njit(**_INLINE)
def _rk_step(f, t, y, p, h, K, y_stage, y_new):
    """Perform a single Runge-Kutta step (scipy's ``rk_step``).

    On entry ``K[0]`` holds f(t, y); on exit ``K[1..6]`` hold the
    stages, ``y_new`` the fifth-order solution at t + h and ``K[6]`` its
    derivative f(t + h, y_new) (first same as last). Six rhs calls.
    """
    n = y.size
    for s in range(1, N_STAGES):
        _combine(K, A[s], s, y_stage)            # dy = K[:s].T @ a[:s]
        for i in range(n):
            y_stage[i] = y[i] + y_stage[i] * h   # y + dy * h
        f(t + C[s] * h, y_stage, p, K[s], 1.0)
    _combine(K, B, N_STAGES, y_new)              # K[:-1].T @ B
    for i in range(n):
        y_new[i] = y[i] + h * y_new[i]
    f(t + h, y_new, p, K[N_STAGES], 1.0)


@njit(**_INLINE)
def _error_norm(K, h, y, y_new, rtol, atol, err):
    """RMS of the error estimate (K.T @ E) h over its scale.

    scipy's ``_estimate_error_norm`` with
    ``scale = atol + max(|y|, |y_new|) rtol``; ``err`` is a work array.
    Returns (norm, finite): finite is False if ``y_new`` or the error
    estimate is not finite (the norm is then meaningless).
    """
    n = y.size
    _combine(K, E, N_STAGES + 1, err)
    s = 0.0
    check = 0.0                  # stays 0 unless an inf or a NaN shows up
    for i in range(n):
        e = err[i] * h
        check += e * 0.0 + y_new[i] * 0.0
        r = e / (atol[i] + _py_max(abs(y[i]), abs(y_new[i])) * rtol)
        s += r * r
    norm = np.sqrt(s) / n ** 0.5
    # a NaN norm with finite values is 0/0: a zero scale (atol = 0, x = 0)
    return norm, check == 0.0 and norm == norm


@njit(**_INLINE)
def _dense_coefficients(K, Q):
    """Q = (K.T @ P).T, the interpolant's coefficients (4 x n)."""
    for j in range(4):
        _combine(K, PT[j], N_STAGES + 1, Q[j])


@_compiled(types.void(types.float64, types.float64, types.float64, _VEC,
                     _MAT, _VEC), **_INNER)
def _dense_output(t, t_old, h, y_old, Q, y):
    """RK45's quartic interpolant at t (``RkDenseOutput._call_impl``)."""
    x = (t - t_old) / h
    p1 = x                                    # cumprod([x, x, x, x])
    p2 = p1 * x
    p3 = p2 * x
    p4 = p3 * x
    for i in range(y.size):
        y[i] = h * (Q[0, i] * p1 + Q[1, i] * p2 + Q[2, i] * p3
                    + Q[3, i] * p4) + y_old[i]


@_compiled(OUT_SIG)
def no_output(t, x, p, y):
    """An output function with no outputs (use with ny = 0)."""
    return


_EVALUATIONS = {}                 # (rhs, out) -> their `EVAL_SIG` function
_EVALUATIONS_LOCK = threading.Lock()


def evaluation(rhs, out=None):
    """The one function of `EVAL_SIG` that calls `rhs` or `out`.

    Parameters
    ----------
    rhs : numba dispatcher compiled for `RHS_SIG`
        ``rhs(t, x, p, dx)``.
    out : numba dispatcher compiled for `OUT_SIG`, or None
        ``out(t, x, p, y)``; None for `no_output`.

    Returns
    -------
    numba dispatcher
        ``f(t, x, p, w, derivative)``: ``rhs(t, x, p, w)`` if
        ``derivative > 0``, else ``out(t, x, p, w)``; compiled once per
        pair in a process (not on disk: it is a closure over them).
    """
    out = no_output if out is None else out
    with _EVALUATIONS_LOCK:
        f = _EVALUATIONS.get((rhs, out))
        if f is None:
            def f(t, x, p, w, derivative):
                if derivative > 0.0:
                    rhs(t, x, p, w)
                else:
                    out(t, x, p, w)
            f = _EVALUATIONS[rhs, out] = njit(
                EVAL_SIG, error_model='numpy')(f)
        return f


# ------------------------------------------------------------ the solver
_FN = types.FunctionType(EVAL_SIG)
_RESULT = types.Tuple((types.int64, types.int64, types.int64,
                       types.float64, types.float64))
INTEGRATE_SIG = _RESULT(
    _FN,                                       # f
    types.float64, types.float64,              # t0, t_end
    _VEC, _VEC, _VEC,                          # x0, p, tout
    types.float64, _VEC,                       # rtol, atol
    types.float64, types.float64,              # max_step, first_step
    types.float64, types.float64,              # h_min, state_bound
    types.int64,                               # max_evals
    types.float64[:, ::1], types.float64[:, ::1],  # xs, ys
    _VEC, _VEC,                                # x_end, progress
    _VEC, types.float64[:, ::1])               # steps_t, steps_y


@_compiled(INTEGRATE_SIG, **_OUTER)
def integrate_compiled(f, t0, t_end, x0, p, tout, rtol, atol,
                       max_step, first_step, h_min, state_bound, max_evals,
                       xs, ys, x_end, progress, steps_t, steps_y):
    """Integrate x' = f(t, x; p) from t0 to t_end, as scipy's RK45.

    The compiled solver: `integrate` with a `progress` array always
    given (callable from nopython code).

    Parameters
    ----------
    f : numba function of signature `EVAL_SIG`
        ``f(t, x, p, w, 1.0)`` writes the derivative into ``w``;
        ``f(t, x, p, w, 0.0)`` writes the outputs at (t, x) into ``w``
        (`evaluation` makes one from two functions). The outputs at an
        accepted step are asked for with ``f(t, x, p, w, -1.0)``, right
        after the step's last stage evaluated the derivative at that
        very (t, x): an `f` that keeps what it computed may copy the
        outputs from it, any other computes them again.
    t0, t_end : float
        Start and end of the segment (t_end < t0 integrates backwards).
    x0 : ndarray, shape (n,)
        State at t0.
    p : ndarray
        Parameters, passed to `f` untouched.
    tout : ndarray, shape (m,)
        Output times within [t0, t_end], ordered from t0 towards t_end.
    rtol : float
        Relative tolerance (raised to 100 eps if smaller, as scipy).
    atol : ndarray, shape (1,) or (n,)
        Absolute tolerance, one for all states or one per state.
    max_step : float
        Largest step size (``inf`` for none).
    first_step : float
        Initial step size; 0 (or less) selects it as scipy does.
    h_min : float
        Step size floor (0 for scipy's rule alone): a step size below
        it stops the run with `STEP_TOO_SMALL`, the stall detector.
    state_bound : float
        A run stops with `STATE_BOUND` when max |x| exceeds it after an
        accepted step.
    max_evals : int
        Budget of rhs evaluations; the run stops with `BUDGET` before a
        step that would exceed it.
    xs : ndarray, shape (m, n)
        Written: the state at each output time.
    ys : ndarray, shape (m, ny)
        Written: the outputs at each output time.
    x_end : ndarray, shape (n,)
        Written: the state at the time reached.
    progress : ndarray, shape (PROGRESS,)
        Written as the run goes on: ``progress[ROWS]`` the rows of `xs`
        and `ys` written, ``progress[T_ACCEPTED]`` the time of the last
        accepted step, ``progress[EVALUATIONS]`` the rhs evaluations of
        the calls and steps completed: what is known if `f`
        raises; ``progress[STEPS]`` the accepted steps recorded.
    steps_t : ndarray, shape (k,)
        Written: the time of each accepted step, while there is room
        (size 0: none recorded; ``max_evals // 6 + 1`` entries hold every
        step a call can take).
    steps_y : ndarray, shape (k, ny)
        Written: the outputs at those steps.

    Returns
    -------
    status : int
        `SUCCESS`, `STATE_BOUND`, `NONFINITE`, `BUDGET` or
        `STEP_TOO_SMALL`.
    nfev : int
        Number of rhs evaluations (counted as scipy's ``nfev``).
    n_filled : int
        Rows 0..n_filled-1 of `xs` and `ys` are written: the output
        times up to the time reached.
    t : float
        Time reached (the last accepted step; t_end on success).
    h : float
        The step size the solver was about to try (the one that was
        too small, for `STEP_TOO_SMALL`).

    Notes
    -----
    An output time inside a step is evaluated with RK45's quartic
    interpolant, as scipy's ``t_eval``; one at t0, or exactly at the end
    of a step (t_end in particular), gets that exact state.

    A trial step that is not finite is rejected with the factor 0.2
    (what scipy does with its NaN error norm): an overflow of a too
    long step is recovered; a right-hand side that returns NaN ahead of
    t makes the step size collapse, reported as `NONFINITE`.
    """
    n = x0.size
    m = tout.size
    direction = 1.0 if t_end >= t0 else -1.0
    if rtol < 100 * EPS:
        rtol = 100 * EPS
    # separate arrays: rows of one (one allocation less to compile) make
    # the steps slower
    atol_v = np.empty(n)
    y = np.empty(n)
    y_new = np.empty(n)
    y_stage = np.empty(n)
    K = np.empty((N_STAGES + 1, n))           # K[0] = f(t, y) throughout
    Q = np.empty((4, n))                      # dense output of a step
    for i in range(n):
        atol_v[i] = atol[0] if atol.size == 1 else atol[i]

    t = t0
    _copy(x0, y)
    nfev = 0
    filled = 0
    h_abs = 0.0
    status = -1                               # running
    progress[ROWS] = 0.0
    progress[T_ACCEPTED] = t0
    progress[EVALUATIONS] = 0.0
    progress[STEPS] = 0.0
    recorded = 0

    if not _all_finite(x0):
        status = NONFINITE
    elif max_evals < 1:
        status = BUDGET
    else:
        f(t, y, p, K[0], 1.0)
        nfev = 1
        progress[EVALUATIONS] = 1.0
        while filled < m and direction * (tout[filled] - t0) <= 0.0:
            _copy(y, xs[filled])
            f(tout[filled], xs[filled], p, ys[filled], 0.0)
            filled += 1
            progress[ROWS] = filled
        if t0 == t_end or n == 0:
            t = t_end
            while filled < m:                 # n = 0: outputs of t alone
                f(tout[filled], xs[filled], p, ys[filled], 0.0)
                filled += 1
                progress[ROWS] = filled
            status = SUCCESS
        elif not _all_finite(K[0]):
            status = NONFINITE
        elif first_step > 0.0:
            h_abs = first_step
        elif nfev + 1 > max_evals:
            status = BUDGET
        else:
            h_abs = _select_initial_step(
                f, t, y, p, t_end, max_step, K[0], direction, rtol,
                atol_v, y_stage, K[1], y_new)
            nfev += 1
            progress[EVALUATIONS] = nfev

    while status < 0:
        # --- one step: scipy's RungeKutta._step_impl
        min_step = 10 * abs(np.nextafter(t, direction * np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step

        step_accepted = False
        step_rejected = False
        nonfinite = False
        t_new = t
        h = 0.0
        while not step_accepted:
            if h_abs < min_step or h_abs < h_min:
                status = NONFINITE if nonfinite else STEP_TOO_SMALL
                break
            if nfev + N_STAGES > max_evals:
                status = BUDGET
                break

            h = h_abs * direction
            t_new = t + h
            if direction * (t_new - t_end) > 0:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)

            _rk_step(f, t, y, p, h, K, y_stage, y_new)
            nfev += N_STAGES
            progress[EVALUATIONS] = nfev
            error_norm, finite = _error_norm(K, h, y, y_new, rtol, atol_v,
                                             y_stage)
            nonfinite = not finite

            if finite and error_norm < 1:
                if error_norm == 0:
                    factor = MAX_FACTOR
                else:
                    factor = _py_min(MAX_FACTOR,
                                     SAFETY * error_norm ** ERROR_EXPONENT)
                if step_rejected:
                    factor = _py_min(1.0, factor)
                h_abs *= factor
                step_accepted = True
            elif finite:
                h_abs *= _py_max(MIN_FACTOR,
                                 SAFETY * error_norm ** ERROR_EXPONENT)
                step_rejected = True
            else:                 # scipy: max(MIN_FACTOR, nan) == 0.2
                h_abs *= MIN_FACTOR
                step_rejected = True
        if not step_accepted:
            break

        # --- the step recorded: its last stage (FSAL) evaluated f at
        # (t + h, y_new), so f may copy its outputs from that evaluation
        if recorded < steps_t.size:
            steps_t[recorded] = t_new
            f(t_new, y_new, p, steps_y[recorded],
              -1.0 if t + h == t_new else 0.0)
            recorded += 1
            progress[STEPS] = recorded

        # --- outputs in (t, t_new]: solve_ivp's t_eval with dense output
        have_q = False
        while filled < m and direction * (tout[filled] - t_new) <= 0.0:
            tk = tout[filled]
            if tk == t_new:
                _copy(y_new, xs[filled])
            else:
                if not have_q:
                    _dense_coefficients(K, Q)
                    have_q = True
                _dense_output(tk, t, h, y, Q, xs[filled])
            f(tk, xs[filled], p, ys[filled], 0.0)
            filled += 1
            progress[ROWS] = filled

        # --- accept: FSAL, and the guards
        _copy(K[N_STAGES], K[0])
        y, y_new = y_new, y
        t = t_new
        progress[T_ACCEPTED] = t
        if _max_abs(y) > state_bound:
            status = STATE_BOUND
        elif direction * (t - t_end) >= 0:
            status = SUCCESS

    _copy(y, x_end)
    return status, nfev, filled, t, h_abs


def integrate(f, t0, t_end, x0, p, tout, rtol, atol, max_step,
              first_step, h_min, state_bound, max_evals, xs, ys, x_end,
              progress=None, steps_t=None, steps_y=None):
    """Integrate x' = f(t, x; p) from t0 to t_end, as scipy's RK45.

    `integrate_compiled` (see it for the parameters and the returns),
    whose `progress` array is optional here: None gives a private one,
    and so are the arrays of the accepted steps (None: none recorded).
    No argument is checked (`solve` checks them).
    """
    if progress is None:
        progress = np.empty(PROGRESS)
    if steps_t is None:
        steps_t, steps_y = _NO_STEPS, np.empty((0, ys.shape[1]))
    return integrate_compiled(f, t0, t_end, x0, p, tout, rtol, atol,
                              max_step, first_step, h_min, state_bound,
                              max_evals, xs, ys, x_end, progress, steps_t,
                              steps_y)


_NO_STEPS = np.empty(0)


# ------------------------------------------------------ Python interface
class Solution:
    """The result of `solve`: what was computed, and why it stopped.

    Attributes
    ----------
    t : ndarray, shape (k,)
        The output times reached (the first k of ``tout``).
    x : ndarray, shape (k, n)
        States at `t`.
    y : ndarray, shape (k, ny)
        Outputs at `t`.
    status : int
        One of the module's status codes.
    message : str
        What the status means.
    success : bool
        ``status == SUCCESS``.
    nfev : int
        Number of right-hand-side evaluations.
    t_reached : float
        Time of the last accepted step.
    x_reached : ndarray, shape (n,)
        State at `t_reached` (for instance, the state that passed the
        bound).
    h : float
        The step size the solver was about to try when it stopped.
    """

    __slots__ = ('t', 'x', 'y', 'status', 'message', 'success', 'nfev',
                 't_reached', 'x_reached', 'h')

    def __init__(self, t, x, y, status, nfev, t_reached, x_reached, h):
        self.t, self.x, self.y = t, x, y
        self.status = int(status)
        self.message = MESSAGES[self.status]
        self.success = self.status == SUCCESS
        self.nfev = int(nfev)
        self.t_reached = float(t_reached)
        self.x_reached = x_reached
        self.h = float(h)

    def __repr__(self):
        return (f"Solution(status={self.status}, nfev={self.nfev}, "
                f"t_reached={self.t_reached!r}, rows={self.t.size})")


def solve(rhs, out, t0, t_end, x0, p, tout, ny, rtol=1e-3, atol=1e-6,
          max_step=np.inf, first_step=None, state_bound=1e12,
          max_evals=10**6, h_min=0.0):
    """Integrate one segment with `integrate`; check arguments.

    Parameters
    ----------
    rhs : numba dispatcher compiled for `RHS_SIG`
        ``rhs(t, x, p, dx)``.
    out : numba dispatcher compiled for `OUT_SIG`, or None
        ``out(t, x, p, y)``; None for no outputs (then ny is 0).
    t0, t_end : float
        The segment.
    x0 : array_like, shape (n,)
        Initial state.
    p : array_like
        Parameters handed to `rhs` and `out`.
    tout : array_like, shape (m,)
        Output times in [t0, t_end], ordered from t0 towards t_end.
    ny : int
        Number of outputs written by `out`.
    rtol : float, optional
        Relative tolerance (default 1e-3, scipy's).
    atol : float or array_like, optional
        Absolute tolerance, scalar or one per state (default 1e-6).
    max_step : float, optional
        Largest step size (default inf).
    first_step : float or None, optional
        Initial step size; None selects it as scipy does.
    state_bound : float, optional
        Stop when max |x| exceeds it (default 1e12).
    max_evals : int, optional
        Budget of rhs evaluations (default one million).
    h_min : float, optional
        Step size floor: a smaller step size stops the run (default 0,
        scipy's rule alone).

    Returns
    -------
    Solution
        The output rows computed, the status and the counts.
    """
    x0 = np.ascontiguousarray(x0, dtype=float).reshape(-1)
    p = np.ascontiguousarray(p, dtype=float).reshape(-1)
    tout = np.ascontiguousarray(tout, dtype=float).reshape(-1)
    atol = np.ascontiguousarray(atol, dtype=float).reshape(-1)
    t0, t_end = float(t0), float(t_end)
    n = x0.size
    if out is None:
        out, ny = no_output, 0
    if atol.size not in (1, n):
        raise ValueError("`atol` has wrong shape.")
    if np.any(atol < 0):
        raise ValueError("`atol` must be positive.")
    if not max_step > 0:
        raise ValueError("`max_step` must be positive.")
    direction = 1.0 if t_end >= t0 else -1.0
    if first_step is None:
        first_step = 0.0
    elif not 0 < first_step <= abs(t_end - t0):
        raise ValueError("`first_step` must be positive and within the "
                         "interval.")
    if tout.size and (np.any(direction * (tout - t0) < 0)
                      or np.any(direction * (tout - t_end) > 0)):
        raise ValueError("Values in `tout` are not within [t0, t_end].")
    if np.any(direction * np.diff(tout) < 0):
        raise ValueError("Values in `tout` are not properly sorted.")
    if rtol < 100 * EPS:
        warnings.warn(f"`rtol` is too small; using {100 * EPS}.",
                      SolverWarning, stacklevel=2)
    xs = np.full((tout.size, n), np.nan)
    ys = np.full((tout.size, int(ny)), np.nan)
    x_end = np.empty(n)
    status, nfev, k, t, h = integrate(
        evaluation(rhs, out), t0, t_end, x0, p, tout, float(rtol), atol,
        float(max_step), float(first_step), float(h_min),
        float(state_bound), int(max_evals), xs, ys, x_end)
    return Solution(tout[:k], xs[:k], ys[:k], status, nfev, t, x_end, h)
