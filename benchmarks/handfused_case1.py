"""The yardstick: Case 1 as one hand-written right-hand side.

This is how simulation code for such a paper is usually written: one
function, the whole closed loop inlined, the fuzzy basis factorized, scalar
math in plain floats, straight into `scipy.integrate.solve_ivp`. It lives in
benchmarks/ (not in the library) and serves two purposes: the speed target
of the block diagram is a ratio to it, and it is an independent formulation
of the same closed loop that the tests compare the blocks against.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

CENTERS = (-4.0, -2.0, 0.0, 2.0, 4.0)
WIDTH = 1.5
C1, C2, C3 = 2.7, 1.5, 1.0
EPS1, EPS2, MU = 1.2, 5.5, 4.0
VT = 0.09
ETA = 1e-3
PHI1, PHI2, PHI3 = 85.0, 1.0, 40.0
TAU2 = TAU3 = 0.02
PI3 = 5.0
THETA0 = 0.025
T1 = 5.0

# state layout: x1 x2 x3 | theta1 (5) | theta2 (25) | theta3 (125) | y2d y3d
# | delta_hat, the same order as adsc_closed_loop's
I1, I2, I3 = 3, 8, 33
IY = 158


def row(x):
    """Normalized memberships of one variable (shifted exponents)."""
    x = min(max(x, -1e150), 1e150)
    cn = min(CENTERS, key=lambda c: abs(x - c))
    w = [math.exp((cn - c) * (c + cn - 2.0 * x) / WIDTH ** 2)
         for c in CENTERS]
    s = sum(w)
    return np.array([v / s for v in w])


def laws(t, z):
    """Everything the right-hand side and the outputs need."""
    x1, x2, x3 = z[0], z[1], z[2]
    y2d, y3d, dh = z[IY], z[IY + 1], z[IY + 2]
    r1, r2, r3 = row(x1), row(x2), row(x3)
    xi1 = r1
    xi2 = np.outer(r1, r2).ravel()
    xi3 = np.outer(xi2, r3).ravel()
    th1, th2, th3 = z[I1:I2], z[I2:I3], z[I3:IY]
    fh1, fh2, fh3 = float(th1 @ xi1), float(th2 @ xi2), float(th3 @ xi3)
    yd, dyd = math.sin(t), math.cos(t)
    S1 = x1 - yd
    psi2 = -fh1 - EPS1 * math.tanh(EPS1 * S1 / VT) - C1 * S1 + dyd
    dy2 = (psi2 - y2d) / TAU2
    S2 = x2 - y2d
    psi3 = -fh2 - EPS2 * math.tanh(EPS2 * S2 / VT) - C2 * S2 - S1 + dy2
    dy3 = (psi3 - y3d) / TAU3
    S3 = x3 - y3d
    alpha = fh3 + MU * math.tanh(MU * S3 / VT) + C3 * S3 + S2 - dy3
    u = -dh * alpha
    if t >= T1:
        v = (0.5 + 0.45 * math.sin(t)) * u + 0.01 * math.sin(t)
    else:
        v = u
    return dict(S=(S1, S2, S3), xi=(xi1, xi2, xi3), dy=(dy2, dy3), u=u, v=v,
                alpha=alpha, yd=yd)


def rhs(t, z):
    """Right-hand side of the whole Case 1 closed loop."""
    x1, x2, x3 = z[0], z[1], z[2]
    L = laws(t, z)
    S1, S2, S3 = L['S']
    xi1, xi2, xi3 = L['xi']
    dz = np.empty_like(z)
    dz[0] = x2 + 2.0 * x1 * x1 * math.sin(x1)
    dz[1] = x3 + x1 * x1 + x1 * x2 + x2 * math.cos(x1)
    dz[2] = (L['v'] + x1 * x3 + x2 * x2 + x3 * math.sin(x2)
             + 0.1 * math.sin(t))
    dz[I1:I2] = PHI1 * (xi1 * S1 - ETA * (z[I1:I2] - THETA0))
    dz[I2:I3] = PHI2 * (xi2 * S2 - ETA * (z[I2:I3] - THETA0))
    dz[I3:IY] = PHI3 * (xi3 * S3 - ETA * (z[I3:IY] - THETA0))
    dz[IY], dz[IY + 1] = L['dy']
    dz[IY + 2] = S3 * L['alpha'] - PI3 * z[IY + 2]
    return dz


def initial_state():
    z = np.zeros(IY + 3)
    z[:3] = (1.0, 0.5, 0.0)
    z[I1:IY] = THETA0
    z[IY + 2] = 0.01
    return z


def simulate(t_eval, rtol=1e-3, atol=1e-6):
    """Integrate, split at the fault onset like `adsc_control.simulate`.

    Returns (t, y, nfev) with y = x1 at `t_eval`.
    """
    z0, ts, ys, nfev = initial_state(), [], [], 0
    for a, b in ((t_eval[0], T1), (T1, t_eval[-1])):
        keep = (t_eval >= a) & ((t_eval < b) if b < t_eval[-1] else True)
        pts = np.unique(np.concatenate(([a], t_eval[keep], [b])))
        sol = solve_ivp(rhs, (a, b), z0, t_eval=pts, rtol=rtol, atol=atol)
        nfev += sol.nfev
        z0 = sol.y[:, -1]
        take = np.isin(sol.t, t_eval[keep])
        ts.append(sol.t[take])
        ys.append(sol.y[0, take])
    return np.concatenate(ts), np.concatenate(ys), nfev
