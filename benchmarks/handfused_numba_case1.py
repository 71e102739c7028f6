"""The floor: Case 1 hand-fused into one numba right-hand side.

The same closed loop as `handfused_case1.py` (its numpy/scipy twin, read
side by side): the whole of Case 1 inlined in one compiled function, the
fuzzy basis factorized (the 125 rules of step 3 are products of three
5-vectors of memberships, never stored), integrated by the compiled
Dormand-Prince solver `adsc_control.engines.dopri5.integrate` (scipy's
RK45, step for step) and split at the fault onset t1 as the library's
`simulate` does. This is the yardstick of the compiled engine: the issue
asks the diagram-composed engine to stay within 2x of it.

The parameters live in the vector `P` (layout `PARAMS`), so another
design, fault or reference amplitude needs no recompilation.

Run as a script: compile (or cache load) time, warm wall time, right-hand
side evaluations, microseconds per evaluation, and the largest |y|
difference against `handfused_case1.simulate` at the same tolerances::

    .venv/bin/python benchmarks/handfused_numba_case1.py [--tight]

``--tight`` adds the comparison at rtol = atol = 1e-9 (about 77 000
evaluations; the scipy reference then needs a few seconds). ``--cold``
reruns the script in a fresh process with an empty numba cache, to
measure the compile times from scratch.
"""

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

_T0 = time.perf_counter()
from adsc_control.engines import dopri5  # noqa: E402
from adsc_control.engines.dopri5 import (OUT_SIG, RHS_SIG, SUCCESS,  # noqa
                                         MESSAGES, integrate)
#: The compiled solver (on release 0.2.0, which `bench_release.py` runs this
#: file on, `integrate` itself)
integrate_compiled = getattr(dopri5, 'integrate_compiled', integrate)
_T1 = time.perf_counter()

# ------------------------------------------------------------ parameters
PARAMS = ('c1', 'c2', 'c3', 'eps1', 'eps2', 'mu', 'vt', 'eta', 'phi1',
          'phi2', 'phi3', 'tau2', 'tau3', 'pi3', 'theta0', 't1', 'rho_mean',
          'rho_amp', 'f0_amp', 'delta_amp', 'width', 'center0', 'center1',
          'center2', 'center3', 'center4')
(C1, C2, C3, EPS1, EPS2, MU, VT, ETA, PHI1, PHI2, PHI3, TAU2, TAU3, PI3,
 THETA0, T1, RHO_MEAN, RHO_AMP, F0_AMP, DELTA_AMP, WIDTH,
 CENTER) = range(len(PARAMS) - 4)

#: The paper's Case 1 (SPEC.md).
CASE1 = dict(c1=2.7, c2=1.5, c3=1.0, eps1=1.2, eps2=5.5, mu=4.0, vt=0.09,
             eta=1e-3, phi1=85.0, phi2=1.0, phi3=40.0, tau2=0.02, tau3=0.02,
             pi3=5.0, theta0=0.025, t1=5.0, rho_mean=0.5, rho_amp=0.45,
             f0_amp=0.01, delta_amp=0.1, width=1.5, center0=-4.0,
             center1=-2.0, center2=0.0, center3=2.0, center4=4.0)


def parameters(**overrides):
    """The parameter vector P: Case 1, with overrides by name."""
    values = dict(CASE1, **overrides)
    return np.array([values[name] for name in PARAMS], dtype=float)


P = parameters()

# state layout: x1 x2 x3 | theta1 (5) | theta2 (25) | theta3 (125) |
# y2d y3d | delta_hat, the same order as adsc_closed_loop's
I1, I2, I3 = 3, 8, 33
IY = 158
N = IY + 3
OUTPUTS = ('y', 'yd', 'e', 'u', 'v', 'delta_hat')
NY = len(OUTPUTS)

_JIT = dict(cache=True, error_model='numpy')


# ------------------------------------------------------------- the loop
@njit(**_JIT)
def _row(x, p):
    """Normalized memberships of one variable (shifted exponents)."""
    x = min(max(x, -1e150), 1e150)
    c0, c1, c2 = p[CENTER], p[CENTER + 1], p[CENTER + 2]
    c3, c4 = p[CENTER + 3], p[CENTER + 4]
    cn = c0                               # the nearest centre, first on ties
    for c in (c1, c2, c3, c4):
        if abs(x - c) < abs(x - cn):
            cn = c
    w2 = p[WIDTH] ** 2
    w0 = math.exp((cn - c0) * (c0 + cn - 2.0 * x) / w2)
    w1 = math.exp((cn - c1) * (c1 + cn - 2.0 * x) / w2)
    w2_ = math.exp((cn - c2) * (c2 + cn - 2.0 * x) / w2)
    w3 = math.exp((cn - c3) * (c3 + cn - 2.0 * x) / w2)
    w4 = math.exp((cn - c4) * (c4 + cn - 2.0 * x) / w2)
    s = w0 + w1 + w2_ + w3 + w4
    return (w0 / s, w1 / s, w2_ / s, w3 / s, w4 / s)


@njit(**_JIT)
def _laws(t, z, p):
    """Everything the right-hand side and the outputs need."""
    x1, x2, x3 = z[0], z[1], z[2]
    y2d, y3d, dh = z[IY], z[IY + 1], z[IY + 2]
    r1, r2, r3 = _row(x1, p), _row(x2, p), _row(x3, p)
    fh1 = 0.0
    fh2 = 0.0
    fh3 = 0.0
    for a in range(5):
        fh1 += z[I1 + a] * r1[a]
        for b in range(5):
            k = 5 * a + b
            xi2 = r1[a] * r2[b]
            fh2 += z[I2 + k] * xi2
            for c in range(5):
                fh3 += z[I3 + 5 * k + c] * (xi2 * r3[c])
    yd, dyd = math.sin(t), math.cos(t)
    S1 = x1 - yd
    psi2 = (-fh1 - p[EPS1] * math.tanh(p[EPS1] * S1 / p[VT]) - p[C1] * S1
            + dyd)
    dy2 = (psi2 - y2d) / p[TAU2]
    S2 = x2 - y2d
    psi3 = (-fh2 - p[EPS2] * math.tanh(p[EPS2] * S2 / p[VT]) - p[C2] * S2
            - S1 + dy2)
    dy3 = (psi3 - y3d) / p[TAU3]
    S3 = x3 - y3d
    alpha = fh3 + p[MU] * math.tanh(p[MU] * S3 / p[VT]) + p[C3] * S3 + S2 - dy3
    u = -dh * alpha
    if t >= p[T1]:
        v = (p[RHO_MEAN] + p[RHO_AMP] * math.sin(t)) * u \
            + p[F0_AMP] * math.sin(t)
    else:
        v = u
    return S1, S2, S3, r1, r2, r3, dy2, dy3, alpha, u, v, yd


@njit(inline='always', **_JIT)
def _rhs(t, z, p, dz):
    """Right-hand side of the whole Case 1 closed loop."""
    x1, x2, x3 = z[0], z[1], z[2]
    S1, S2, S3, r1, r2, r3, dy2, dy3, alpha, u, v, yd = _laws(t, z, p)
    dz[0] = x2 + 2.0 * x1 * x1 * math.sin(x1)
    dz[1] = x3 + x1 * x1 + x1 * x2 + x2 * math.cos(x1)
    dz[2] = (v + x1 * x3 + x2 * x2 + x3 * math.sin(x2)
             + p[DELTA_AMP] * math.sin(t))
    eta, th0 = p[ETA], p[THETA0]
    for a in range(5):
        dz[I1 + a] = p[PHI1] * (r1[a] * S1 - eta * (z[I1 + a] - th0))
        for b in range(5):
            k = 5 * a + b
            xi2 = r1[a] * r2[b]
            dz[I2 + k] = p[PHI2] * (xi2 * S2 - eta * (z[I2 + k] - th0))
            for c in range(5):
                j = I3 + 5 * k + c
                dz[j] = p[PHI3] * (xi2 * r3[c] * S3 - eta * (z[j] - th0))
    dz[IY] = dy2
    dz[IY + 1] = dy3
    dz[IY + 2] = S3 * alpha - p[PI3] * z[IY + 2]


@njit(inline='always', **_JIT)
def _out(t, z, p, y):
    """Outputs y, yd, e, u, v, delta_hat."""
    S1, S2, S3, r1, r2, r3, dy2, dy3, alpha, u, v, yd = _laws(t, z, p)
    y[0] = z[0]
    y[1] = yd
    y[2] = z[0] - yd
    y[3] = u
    y[4] = v
    y[5] = z[IY + 2]


@njit(RHS_SIG, **_JIT)
def rhs(t, z, p, dz):
    """Right-hand side of the whole Case 1 closed loop."""
    _rhs(t, z, p, dz)


@njit(OUT_SIG, **_JIT)
def out(t, z, p, y):
    """Outputs y, yd, e, u, v, delta_hat."""
    _out(t, z, p, y)


if hasattr(dopri5, 'EVAL_SIG'):
    @njit(dopri5.EVAL_SIG, **_JIT)
    def evaluate(t, z, p, w, derivative):
        """`rhs` or `out`, inlined: the one function the solver calls."""
        if derivative > 0.0:
            _rhs(t, z, p, w)
        else:
            _out(t, z, p, w)

    #: What `integrate` takes: the one function...
    SOLVER_FUNCTIONS = (evaluate,)
else:
    #: ... or, on release 0.2.0's solver (`bench_release.py` runs this
    #: file on it), the two.
    SOLVER_FUNCTIONS = (rhs, out)


_T2 = time.perf_counter()


def initial_state():
    """Case 1's x(0), θ̂(0), y_id(0), δ̂(0)."""
    z = np.zeros(N)
    z[:3] = (1.0, 0.5, 0.0)
    z[I1:IY] = CASE1['theta0']
    z[IY + 2] = 0.01
    return z


# ------------------------------------------------------------- simulate
def run(timepts, rtol=1e-3, atol=1e-6, p=P, z0=None, state_bound=1e12,
        max_evals=10**6):
    """Integrate in two segments split at t1; all rows and counts.

    Returns
    -------
    t : ndarray, shape (m,)
        The output times reached.
    z : ndarray, shape (m, 161)
        States.
    y : ndarray, shape (m, 6)
        Outputs `OUTPUTS`.
    nfev : int
        Right-hand-side evaluations, both segments.
    status : int
        The dopri5 status of the last segment run.
    """
    T = np.ascontiguousarray(timepts, dtype=float)
    z = np.full((T.size, N), np.nan)
    y = np.full((T.size, NY), np.nan)
    x = initial_state() if z0 is None else np.array(z0, dtype=float)
    x_end = np.empty(N)
    atol_v = np.array([atol], dtype=float)
    t1 = float(p[T1])
    edges = [T[0], *([t1] if T[0] < t1 < T[-1] else []), T[-1]]
    nfev, k0, status = 0, 0, SUCCESS
    for a, b in zip(edges[:-1], edges[1:]):
        k1 = int(np.searchsorted(T, b, side='left' if b < T[-1] else 'right'))
        status, n, filled, t, h = integrate(
            *SOLVER_FUNCTIONS, a, b, x, p, T[k0:k1], rtol, atol_v, np.inf, 0.0, 0.0,
            state_bound, max_evals - nfev, z[k0:k1], y[k0:k1], x_end)
        nfev += n
        k0 += filled
        if status != SUCCESS:
            break
        x = x_end.copy()
    return T[:k0], z[:k0], y[:k0], nfev, status


def simulate(timepts, rtol=1e-3, atol=1e-6):
    """Like `handfused_case1.simulate`: (t, y, nfev) with y = x1."""
    t, _, y, nfev, status = run(timepts, rtol, atol)
    if status != SUCCESS:
        raise RuntimeError(MESSAGES[status])
    return t, y[:, 0], nfev


# ------------------------------------------------------------- the script
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=20)
    parser.add_argument('--tight', action='store_true',
                        help='also compare at rtol = atol = 1e-9')
    parser.add_argument('--cold', action='store_true',
                        help='rerun with an empty numba cache')
    args = parser.parse_args(argv)
    if args.cold:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            cmd = [sys.executable, __file__, '--runs', str(args.runs)]
            return subprocess.run(cmd + ['--tight'] * args.tight,
                                  env=env).returncode
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import handfused_case1 as reference

    timepts = np.round(np.arange(0, 2001) * 0.01, 10)
    start = time.perf_counter()
    simulate(timepts)
    first = time.perf_counter() - start
    cached = any(integrate_compiled.stats.cache_hits.values())
    walls = []
    for _ in range(args.runs):
        start = time.perf_counter()
        t, y, nfev = simulate(timepts)
        walls.append(time.perf_counter() - start)
    wall = statistics.median(walls)
    print("Case 1, hand-fused numba rhs + compiled RK45, 0..20 s, "
          f"{N} states, {timepts.size} output times, rtol 1e-3, atol 1e-6")
    how = 'cache load' if cached else 'compile'
    print(f"  solver integrate ({how:10s})  {_T1 - _T0:8.3f} s")
    how = 'cache load' if any(rhs.stats.cache_hits.values()) else 'compile'
    print(f"  rhs, out, evaluate ({how:10s}) {_T2 - _T1:8.3f} s")
    print(f"  first run                      {first:8.3f} s")
    print(f"  warm wall time, median of {args.runs:<3d}  "
          f"{wall * 1e3:8.2f} ms")
    print(f"  rhs evaluations                {nfev:8d}")
    print(f"  per evaluation                 {wall / nfev * 1e6:8.2f} us")
    tols = [(1e-3, 1e-6)] + ([(1e-9, 1e-9)] if args.tight else [])
    for rtol, atol in tols:
        start = time.perf_counter()
        t_ref, y_ref, nfev_ref = reference.simulate(timepts, rtol, atol)
        ref_wall = time.perf_counter() - start
        t, y, nfev = simulate(timepts, rtol, atol)
        assert np.array_equal(t, t_ref)
        print(f"  vs handfused_case1 (scipy) at rtol {rtol:g}: "
              f"max|dy| = {np.abs(y - y_ref).max():.3g}, nfev {nfev} vs "
              f"{nfev_ref}, scipy {ref_wall:.2f} s")


if __name__ == '__main__':
    main()
