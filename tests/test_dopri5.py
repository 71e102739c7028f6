"""The compiled Dormand-Prince integrator against scipy's RK45.

Same algorithm, so the same number of right-hand-side evaluations and the
same trajectory up to rounding (scipy sums its dot products in BLAS, in
another order). The right-hand sides are compiled once per session (and
cached on disk), at import of this module.
"""

import math
import os
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import RK45, solve_ivp

numba = pytest.importorskip("numba")
from numba import njit  # noqa: E402

from adsc_control.engines import dopri5  # noqa: E402
from adsc_control.engines.dopri5 import (  # noqa: E402
    BUDGET, NONFINITE, OUT_SIG, RHS_SIG, STATE_BOUND, STEP_TOO_SMALL,
    EVALUATIONS, PROGRESS, ROWS, SUCCESS, T_ACCEPTED, evaluation, integrate,
    integrate_compiled, solve)

JIT = dict(cache=True, error_model='numpy')


# ------------------------------------------------------ right-hand sides
@njit(RHS_SIG, **JIT)
def decay(t, x, p, dx):
    for i in range(x.size):
        dx[i] = -p[i] * x[i]


@njit(RHS_SIG, **JIT)
def van_der_pol(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = p[0] * (1.0 - x[0] * x[0]) * x[1] - x[0]


@njit(RHS_SIG, **JIT)
def forced_linear(t, x, p, dx):
    """x' = M x + b sin(w t), p = (M row by row, b, w)."""
    n = x.size
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += p[i * n + j] * x[j]
        dx[i] = s + p[n * n + i] * np.sin(p[n * n + n] * t)


@njit(RHS_SIG, **JIT)
def square(t, x, p, dx):
    dx[0] = x[0] * x[0]


@njit(RHS_SIG, **JIT)
def nan_after(t, x, p, dx):
    """-x until t = p[0], NaN after."""
    dx[0] = -x[0] if t <= p[0] else np.nan


@njit(RHS_SIG, **JIT)
def time_jump(t, x, p, dx):
    """A jump of 1e20 at t = p[0]: no step can cross it."""
    dx[0] = 0.0 if t < p[0] else 1e20


@njit(OUT_SIG, **JIT)
def sum_and_time(t, x, p, y):
    s = 0.0
    for v in x:
        s += v
    y[0] = s
    y[1] = t


def _rng_linear(n=20):
    rng = np.random.default_rng(1)
    M = rng.normal(size=(n, n)) / np.sqrt(n) - 1.5 * np.eye(n)
    b = rng.normal(size=n)
    w = 2.0
    return (lambda t, x: M @ x + b * np.sin(w * t), rng.normal(size=n),
            np.concatenate([M.ravel(), b, [w]]))


_LIN_F, _LIN_X0, _LIN_P = _rng_linear()
ODES = {
    'decay': (decay, lambda t, x: -np.array([0.5, 1.0, 3.0]) * x,
              np.array([1.0, 2.0, -3.0]), np.array([0.5, 1.0, 3.0]), 10.0),
    'van_der_pol': (van_der_pol,
                    lambda t, x: np.array(
                        [x[1], 5.0 * (1 - x[0] ** 2) * x[1] - x[0]]),
                    np.array([2.0, 0.0]), np.array([5.0]), 20.0),
    'forced_linear': (forced_linear, _LIN_F, _LIN_X0, _LIN_P, 10.0),
}
TOLERANCES = [(1e-3, 1e-6), (1e-9, 1e-9)]


def _scipy_sensitivity(f, x0, T, tout, **kw):
    """How far scipy's own result moves when x0[0] moves by one ulp."""
    a = solve_ivp(f, (0, T), x0, t_eval=tout, **kw)
    x1 = x0.copy()
    x1[0] = np.nextafter(x1[0], np.inf)
    b = solve_ivp(f, (0, T), x1, t_eval=tout, **kw)
    return np.abs(a.y - b.y).max() / np.abs(a.y).max()


# ----------------------------------------------------- agreement with scipy
@pytest.mark.parametrize("name", list(ODES))
@pytest.mark.parametrize("tols", TOLERANCES, ids=["loose", "tight"])
@pytest.mark.parametrize("max_step", [np.inf, 0.1], ids=["inf", "0.1"])
@pytest.mark.parametrize("first_step", [None, 1e-3], ids=["auto", "1e-3"])
def test_matches_scipy_rk45(name, tols, max_step, first_step):
    nb, f, x0, p, T = ODES[name]
    rtol, atol = tols
    tout = np.linspace(0.0, T, 101)
    kw = dict(rtol=rtol, atol=atol, max_step=max_step, first_step=first_step)
    ours = solve(nb, sum_and_time, 0.0, T, x0, p, tout, 2, **kw)
    ref = solve_ivp(f, (0.0, T), x0, t_eval=tout, **kw)
    assert ours.success and ref.success
    assert ours.nfev == ref.nfev
    assert ours.t.size == tout.size and ours.t_reached == T
    rel = np.abs(ours.x - ref.y.T).max() / np.abs(ref.y).max()
    # Van der Pol at rtol 1e-3 amplifies rounding: there a one-ulp change
    # of x0 moves scipy's own result by ~3e-9; allow what scipy allows.
    bound = 1e-12
    if name == 'van_der_pol' and rtol > 1e-6:
        bound = max(bound, 10 * _scipy_sensitivity(f, x0, T, tout, **kw))
    assert rel <= bound
    # outputs: out(t, x) at each output time, t0 and t_end exact
    np.testing.assert_array_equal(ours.y[:, 1], tout)
    np.testing.assert_allclose(ours.y[:, 0], ours.x.sum(axis=1),
                               rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(ours.x[0], x0)


def test_vector_atol_and_backward_integration():
    nb, f, x0, p, T = ODES['forced_linear']
    atol = np.linspace(1e-8, 1e-6, x0.size)
    tout = np.linspace(0.0, T, 11)
    ours = solve(nb, None, 0.0, T, x0, p, tout, 0, rtol=1e-6, atol=atol)
    ref = solve_ivp(f, (0.0, T), x0, t_eval=tout, rtol=1e-6, atol=atol)
    assert ours.nfev == ref.nfev
    assert np.abs(ours.x - ref.y.T).max() <= 1e-12 * np.abs(ref.y).max()
    # backwards from T (unstable that way: 3 s only), output times falling
    tb = np.linspace(T, T - 3.0, 7)
    back = solve(nb, None, T, T - 3.0, ours.x_reached, p, tb, 0)
    ref = solve_ivp(f, (T, T - 3.0), ours.x_reached, t_eval=tb)
    assert back.success and back.nfev == ref.nfev
    assert np.abs(back.x - ref.y.T).max() <= 1e-12 * np.abs(ref.y).max()


def test_empty_interval():
    res = solve(decay, None, 1.0, 1.0, [2.0], [1.0], [1.0], 0)
    assert res.success and res.nfev == 1 and res.x[0, 0] == 2.0


def test_arguments_are_checked():
    with pytest.raises(ValueError, match="within"):
        solve(decay, None, 0.0, 1.0, [1.0], [1.0], [0.5, 1.5], 0)
    with pytest.raises(ValueError, match="sorted"):
        solve(decay, None, 0.0, 1.0, [1.0], [1.0], [0.5, 0.2], 0)
    with pytest.raises(ValueError, match="first_step"):
        solve(decay, None, 0.0, 1.0, [1.0], [1.0], [1.0], 0, first_step=2.0)
    with pytest.raises(ValueError, match="atol"):
        solve(decay, None, 0.0, 1.0, [1.0, 2.0], [1.0, 1.0], [1.0], 0,
              atol=[1e-6, 1e-6, 1e-6])


# ------------------------------------------------------------- the guards
def _scipy_steps(f, x0, t_bound, stop, **kw):
    """Step scipy's RK45 until `stop(t, y)`.

    Returns its history [(t, y, nfev)] and a function evaluating its
    dense output at times up to the last step.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        solver = RK45(f, 0.0, x0, t_bound, **kw)
        hist = [(solver.t, solver.y.copy(), solver.nfev)]
        pieces = []
        while solver.status == 'running' and not stop(solver.t, solver.y):
            solver.step()
            hist.append((solver.t, solver.y.copy(), solver.nfev))
            pieces.append(solver.dense_output())

    def dense(times):
        ends = np.array([q.t for q in pieces])
        return np.array([x0 if t == 0 else
                         pieces[np.searchsorted(ends, t)](t) for t in times])
    return hist, dense


def test_state_bound_stops_a_blow_up():
    """x' = x^2, x(0) = 1 blows up at t = 1."""
    tout = np.linspace(0.0, 2.0, 21)
    res = solve(square, None, 0.0, 2.0, [1.0], [], tout, 0,
                rtol=1e-6, atol=1e-9)
    assert res.status == STATE_BOUND and not res.success
    assert abs(res.t_reached - 1.0) < 1e-5
    assert res.x_reached[0] > 1e12 and np.isfinite(res.x_reached[0])
    # scipy takes the same steps up to there
    hist, dense = _scipy_steps(lambda t, x: x * x, [1.0], 2.0,
                               lambda t, y: abs(y[0]) > 1e12,
                               rtol=1e-6, atol=1e-9)
    t_ref, y_ref, nfev_ref = hist[-1]
    assert res.nfev == nfev_ref
    assert res.t_reached == pytest.approx(t_ref, rel=1e-12)
    # near the singularity a 1e-16 shift in t is a 1e-4 shift in x
    assert res.x_reached[0] == pytest.approx(y_ref[0], rel=1e-3)
    # the rows up to the stop (t = 0, 0.1, .., 0.9, and 1.0 if passed)
    k = res.t.size
    assert k == np.sum(tout <= res.t_reached) and k in (10, 11)
    np.testing.assert_array_equal(res.t, tout[:k])
    np.testing.assert_allclose(res.x[:10, 0], 1 / (1 - res.t[:10]),
                               rtol=1e-5)
    np.testing.assert_allclose(res.x[:10], dense(res.t[:10]), rtol=1e-10)


def test_state_bound_is_a_parameter():
    res = solve(square, None, 0.0, 2.0, [1.0], [], [0.0], 0,
                state_bound=10.0)
    assert res.status == STATE_BOUND
    assert 10.0 < res.x_reached[0] < 100.0
    assert 0.85 < res.t_reached < 0.99


def test_nonfinite_derivative_ahead():
    """NaN after t = 0.5: stops there, what came before is kept."""
    tout = np.linspace(0.0, 1.0, 11)
    res = solve(nan_after, None, 0.0, 1.0, [1.0], [0.5], tout, 0,
                max_evals=10_000)
    assert res.status == NONFINITE
    assert 0.5 - 1e-9 < res.t_reached <= 0.5
    assert res.nfev < 2000                      # a collapse, not the budget
    assert res.t.size in (5, 6)
    np.testing.assert_allclose(res.x[:, 0], np.exp(-res.t), rtol=1e-3)
    assert np.isfinite(res.x_reached).all()


def test_nonfinite_start():
    res = solve(nan_after, None, 0.0, 1.0, [1.0], [-1.0], [0.0, 1.0], 0)
    assert res.status == NONFINITE and res.nfev == 1 and res.t.size == 1
    res = solve(decay, None, 0.0, 1.0, [np.nan], [1.0], [0.0, 1.0], 0)
    assert res.status == NONFINITE and res.nfev == 0 and res.t.size == 0


def test_budget():
    nb, f, x0, p, T = ODES['van_der_pol']
    tout = np.linspace(0.0, T, 201)
    res = solve(nb, None, 0.0, T, x0, p, tout, 0, max_evals=200)
    assert res.status == BUDGET
    assert 200 - 6 < res.nfev <= 200
    hist, _ = _scipy_steps(f, x0, T, lambda t, y: False)
    t_ref = [t for t, _, n in hist if n <= res.nfev][-1]   # last accepted
    assert res.t_reached == pytest.approx(t_ref, rel=1e-12)
    full = solve(nb, None, 0.0, T, x0, p, tout, 0)
    k = res.t.size
    assert k == int(np.sum(tout <= res.t_reached)) and 0 < k < tout.size
    np.testing.assert_allclose(res.x, full.x[:k], rtol=1e-12, atol=1e-12)
    assert solve(nb, None, 0.0, T, x0, p, tout, 0, max_evals=0).status \
        == BUDGET


def test_step_too_small_as_scipy():
    """A jump of 1e20 in time: the step size collapses in front of it."""
    tout = np.linspace(0.0, 1.0, 11)
    res = solve(time_jump, None, 0.0, 1.0, [1.0], [0.5], tout, 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = solve_ivp(lambda t, x: [0.0 if t < 0.5 else 1e20], (0.0, 1.0),
                        [1.0], t_eval=tout, dense_output=True)
    assert res.status == STEP_TOO_SMALL and ref.status == -1
    assert res.nfev == ref.nfev
    assert res.t_reached == ref.sol.t_max
    assert res.h < 10 * np.spacing(0.5)
    np.testing.assert_array_equal(res.t, ref.t)


def test_step_size_floor_detects_a_stall():
    nb, f, x0, p, T = ODES['van_der_pol']
    res = solve(nb, None, 0.0, T, x0, p, [0.0], 0, rtol=1e-9, atol=1e-9,
                h_min=1e-2)
    assert res.status == STEP_TOO_SMALL
    assert res.h < 1e-2 and res.t_reached < T
    assert solve(nb, None, 0.0, T, x0, p, [0.0], 0, h_min=1e-6).success


def test_rows_past_the_stop_are_untouched():
    tout = np.linspace(0.0, 2.0, 21)
    xs = np.full((21, 1), -7.0)
    ys = np.full((21, 2), -7.0)
    x_end = np.empty(1)
    status, nfev, k, t, h = integrate(
        evaluation(square, sum_and_time), 0.0, 2.0, np.array([1.0]), np.empty(0), tout,
        1e-3, np.array([1e-6]), np.inf, 0.0, 0.0, 1e12, 10**6, xs, ys,
        x_end)
    assert status == STATE_BOUND and k == 10
    assert np.all(xs[k:] == -7.0) and np.all(ys[k:] == -7.0)
    assert np.all(xs[:k] > 0) and np.all(ys[:k, 1] == tout[:k])
    assert x_end[0] > 1e12 and t < 1.0


@njit(RHS_SIG, boundscheck=True, **JIT)
def growth_then_oob(t, x, p, dx):
    """x' = x, reading past x once x > p[0] (as a user's bug would)."""
    dx[0] = x[0]
    if x[0] > p[0]:
        dx[0] = x[50]


@njit(RHS_SIG, **JIT)
def growth(t, x, p, dx):
    dx[0] = x[0]


def run_with_progress(rhs, tout, max_step=np.inf):
    xs = np.full((tout.size, 1), -7.0)
    ys = np.full((tout.size, 2), -7.0)
    progress = np.full(PROGRESS, -1.0)
    args = (evaluation(rhs, sum_and_time), 0.0, float(tout[-1]), np.array([1.0]),
            np.array([1.2]), tout, 1e-6, np.array([1e-9]), max_step, 0.0,
            0.0, 1e12, 10**6, xs, ys, np.empty(1), progress)
    return args, xs, ys, progress


def test_progress_of_a_finished_run():
    tout = np.linspace(0.0, 1.0, 11)
    args, xs, ys, progress = run_with_progress(growth, tout)
    status, nfev, k, t, h = integrate(*args)
    assert status == SUCCESS and k == 11
    assert progress[ROWS] == k and progress[T_ACCEPTED] == t == 1.0
    assert progress[EVALUATIONS] == nfev


def test_progress_when_the_right_hand_side_raises():
    """An error in rhs: the rows up to the last accepted step are written
    (the same as a run that does not raise), the rest untouched, and the
    progress array says how many and when."""
    tout = np.linspace(0.0, 1.0, 51)
    args, xs, ys, progress = run_with_progress(growth_then_oob, tout, 0.01)
    with pytest.raises(IndexError, match="out of bounds"):
        integrate(*args)
    rows, t_ok = int(progress[ROWS]), progress[T_ACCEPTED]
    # x = e^t passes 1.2 at ln 1.2; the step that raised began at t_ok,
    # no more than two steps (of at most 0.01) before
    assert np.log(1.2) - 0.02 < t_ok <= np.log(1.2) + 1e-6
    assert rows == np.count_nonzero(tout <= t_ok) and rows > 1
    ref_args, ref_xs, ref_ys, _ = run_with_progress(growth, tout, 0.01)
    integrate(*ref_args)
    np.testing.assert_array_equal(xs[:rows], ref_xs[:rows])
    np.testing.assert_array_equal(ys[:rows], ref_ys[:rows])
    assert np.all(xs[rows:] == -7.0) and np.all(ys[rows:] == -7.0)
    # two calls to start, then six per step
    assert progress[EVALUATIONS] > 2 and (progress[EVALUATIONS] - 2) % 6 == 0


# ----------------------------------------------- outputs at accepted steps
@njit(dopri5.EVAL_SIG, **JIT)
def watched_decay(t, x, p, w, derivative):
    """x' = -x t, outputs x cos t and t. Like a generated `evaluate`, it
    remembers the point of its last evaluation (p[3:5]); a call with
    derivative < 0 made at another point, or after outputs, is counted
    in p[1] (p[0] counts derivative < 0 calls, p[2] those with 0)."""
    if derivative > 0.0:
        w[0] = -x[0] * t
        p[3], p[4], p[5] = t, x[0], 1.0
        return
    if derivative < 0.0:
        p[0] += 1.0
        if t != p[3] or x[0] != p[4] or p[5] != 1.0:
            p[1] += 1.0
    else:
        p[2] += 1.0
        p[3], p[4], p[5] = t, x[0], 0.0
    w[0] = x[0] * math.cos(t)
    w[1] = t


@njit(dopri5.EVAL_SIG, **JIT)
def plain_decay(t, x, p, w, derivative):
    """The same system for a function that knows no derivative < 0."""
    if derivative > 0.0:
        w[0] = -x[0] * t
    else:
        w[0] = x[0] * math.cos(t)
        w[1] = t


def _with_steps(f, p, tout):
    steps_t = np.full(10**4, -7.0)
    steps_y = np.full((10**4, 2), -7.0)
    progress = np.zeros(PROGRESS)
    ys = np.empty((tout.size, 2))
    integrate(f, 0.0, float(tout[-1]), np.array([1.0]), p, tout, 1e-6,
              np.array([1e-9]), np.inf, 0.0, 0.0, 1e12, 10**6,
              np.empty((tout.size, 1)), ys, np.empty(1), progress, steps_t,
              steps_y)
    k = int(progress[dopri5.STEPS])
    return steps_t[:k], steps_y[:k], ys


def test_outputs_at_a_step_are_asked_for_at_its_last_stage():
    """The solver asks for a step's outputs with derivative < 0 exactly
    where its last stage evaluated the derivative (or, should t + h and
    t_new differ in the last bit, with derivative 0); copying them from
    there gives what computing them again gives, bit for bit."""
    tout = np.linspace(0.0, 3.0, 31)
    p = np.zeros(6)
    t, y, ys = _with_steps(watched_decay, p, tout)
    assert t.size > 10 and p[1] == 0.0
    assert p[0] + p[2] - tout.size == t.size   # one call a step
    assert p[0] >= t.size - 2                  # all but a rounded t or two
    t_ref, y_ref, ys_ref = _with_steps(plain_decay, np.zeros(6), tout)
    np.testing.assert_array_equal(t, t_ref)
    np.testing.assert_array_equal(y, y_ref)
    np.testing.assert_array_equal(ys, ys_ref)
    np.testing.assert_allclose(y[:, 0], np.exp(-t ** 2 / 2) * np.cos(t),
                               rtol=1e-5)


# --------------------------------------------------------- compiled once
def test_compiled_once_for_all_right_hand_sides():
    """A new rhs reuses the compiled solver: no signature, no delay."""

    @njit(RHS_SIG, error_model='numpy')
    def growth(t, x, p, dx):
        dx[0] = p[0] * x[0]

    @njit(RHS_SIG, error_model='numpy')
    def rotation(t, x, p, dx):
        dx[0] = -p[0] * x[1]
        dx[1] = p[0] * x[0]

    assert len(integrate_compiled.signatures) == 1
    start = time.perf_counter()
    a = solve(growth, None, 0.0, 1.0, [1.0], [0.5], [1.0], 0, rtol=1e-10,
              atol=1e-12)
    b = solve(rotation, None, 0.0, np.pi, [1.0, 0.0], [1.0], [np.pi], 0,
              rtol=1e-10, atol=1e-12)
    elapsed = time.perf_counter() - start
    assert len(integrate_compiled.signatures) == 1
    assert elapsed < 0.5                  # compiling integrate takes seconds
    assert a.x[0, 0] == pytest.approx(np.exp(0.5), rel=1e-8)
    np.testing.assert_allclose(b.x[0], [-1.0, 0.0], atol=1e-8)


def test_each_helper_is_compiled_once():
    """The helpers compiled alone have one signature each (the others
    are inlined into the solver): nothing is compiled twice."""
    for fn in (integrate_compiled, dopri5._combine, dopri5._dense_output,
               dopri5.no_output):
        assert len(fn.signatures) == 1, fn


COUNT_COMPILES = textwrap.dedent("""
    from numba.core import event

    names = []

    class Listener(event.Listener):
        def on_start(self, ev):
            pass

        def on_end(self, ev):
            names.append(ev.data['dispatcher'].py_func.__qualname__)

    event.register('numba:compile', Listener())
    from adsc_control.engines import dopri5
    print(' '.join(names))
""")


def test_compiling_the_solver_compiles_few_functions(tmp_path):
    """With an empty cache, importing the solver compiles a handful of
    numba functions (issue 19: each is typed, lowered and optimised by
    LLVM alone, then again in its callers; one slice assignment once
    brought numba's shape-mismatch message along, string formatting and
    all: 25 functions, seconds of a cold start)."""
    done = subprocess.run([sys.executable, '-c', COUNT_COMPILES],
                          check=True, capture_output=True, text=True,
                          env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path)))
    names = done.stdout.split()
    assert 'integrate_compiled' in names
    assert len(names) <= 8, names


def test_parameters_change_without_recompiling():
    tout = np.array([0.0, 1.0])
    for k in (0.5, 2.0):
        res = solve(decay, None, 0.0, 1.0, [1.0], [k], tout, 0, rtol=1e-10,
                    atol=1e-12)
        assert res.x[-1, 0] == pytest.approx(np.exp(-k), rel=1e-8)
    assert len(integrate_compiled.signatures) == 1


def test_status_codes_are_distinct_and_documented():
    codes = [SUCCESS, STATE_BOUND, NONFINITE, BUDGET, STEP_TOO_SMALL]
    assert len(set(codes)) == len(codes)
    assert set(dopri5.MESSAGES) == set(codes)


def test_warm_run_is_fast():
    """Warm: a run of the 20-state system takes well under 10 ms."""
    nb, f, x0, p, T = ODES['forced_linear']
    tout = np.linspace(0.0, T, 101)
    solve(nb, None, 0.0, T, x0, p, tout, 0)
    best = min(_timed(lambda: solve(nb, None, 0.0, T, x0, p, tout, 0))
               for _ in range(5))
    assert best < 0.01


def _timed(fn):
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start



# ------------------------------------------------- the hand-fused floor
def test_handfused_numba_floor_matches_its_numpy_twin():
    """The numba floor is Case 1 just as handfused_case1 is."""
    bench = str(Path(__file__).resolve().parents[1] / 'benchmarks')
    sys.path.insert(0, bench)
    try:
        import handfused_case1 as numpy_twin
        import handfused_numba_case1 as floor
    finally:
        sys.path.remove(bench)
    timepts = np.round(np.arange(0, 601) * 0.01, 10)     # 0..6 s, past t1
    t_ref, y_ref, nfev_ref = numpy_twin.simulate(timepts, 1e-6, 1e-9)
    t, y, nfev = floor.simulate(timepts, 1e-6, 1e-9)
    np.testing.assert_array_equal(t, t_ref)
    assert np.abs(y - y_ref).max() < 1e-5                # measured 1.3e-7
    assert abs(nfev - nfev_ref) < 0.05 * nfev_ref
