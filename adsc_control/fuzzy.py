"""Fuzzy logic system (3)-(5) and its adaptive approximator block (16).

The rule base is the full grid of Gaussian memberships over the inputs
with the product t-norm, so the normalized basis (4) factorizes into the
Kronecker product of one normalized membership vector per input. That is
how it is evaluated here: ``n_inputs * m`` exponentials instead of
``m**n_inputs`` products (the compiled kernel needs two per input when
the centres are evenly spaced: `_kernel_row_uniform`), and no 0/0 far
outside the universe.

Beyond the paper, ``fuzzy_approximator(..., theta_max=r)`` projects θ̂_i
onto the ball |θ̂_i| <= r (`project_ball`, the smooth projection of
Pomet and Praly 1992 in the form of Lavretsky and Gibson 2011; see
`adsc_control.baselines.projection` for its properties and what it was
measured to do). It needs nothing beyond numpy (and numba for its
kernel).
"""

import math
import threading
from functools import partial

import numpy as np

from ._validate import positive_float, spd_gain, vector
from .blocks import (Block, Kernel, KernelFamily, fhat_name, param_name,
                     surface_name, theta_name, x_name)

__all__ = ['FuzzyBasis', 'fuzzy_approximator', 'project_ball']

# Largest magnitude of a centre or width: products of such numbers stay
# finite, so the shifted exponents below never overflow to NaN.
_LIMIT = 1e100


def _uniform_step(centers, width):
    """Δ if the centres ascend by the spacing Δ (to 4 ulps) and Δ <= 26 w
    (so that e^(-(Δ/w)²) stays well inside the doubles): then a row is
    computed by recurrence (`_kernel_row`); else 0.0."""
    m = len(centers)
    if m < 2:
        return 0.0
    cmin, cmax = centers[0], centers[-1]
    step = (cmax - cmin) / (m - 1)
    slack = 4.0 * np.finfo(float).eps * max(abs(cmin), abs(cmax))
    if not 0.0 < step <= 26.0 * width or any(
            abs(c - (cmin + k * step)) > slack for k, c in enumerate(centers)):
        return 0.0
    return step


class FuzzyBasis:
    """Normalized fuzzy basis ξ(x̄) of a full Gaussian rule grid.

    Each input variable has the memberships
    ``mu_k(x) = exp(-((x - c_k) / w)**2)``, k = 1..m. Rule l combines one
    membership per input with the product t-norm; the basis (4) is each
    rule's product divided by the sum over all ``M = m**n_inputs`` rules.
    Rules are ordered like ``np.kron``: the index of x1 varies slowest.

    Parameters
    ----------
    centers : array_like
        Membership centres c_1..c_m (the same for every input).
    width : float
        Membership width w > 0.
    n_inputs : int
        Number of input variables (i for the approximator of step i).

    Examples
    --------
    >>> basis = FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=2)
    >>> xi = basis([0.3, -1.0])
    >>> xi.shape, round(float(xi.sum()), 12)
    ((25,), 1.0)
    """

    def __init__(self, centers, width, n_inputs):
        if isinstance(centers, (str, bytes)) or np.ndim(centers) != 1:
            raise ValueError(f"centers must be a 1-D sequence of membership "
                             f"centres; got {centers!r}")
        centers = np.array(centers, dtype=float)
        if centers.size == 0:
            raise ValueError("centers must hold at least one centre; got []")
        if not np.all(np.isfinite(centers)):
            raise ValueError(f"centers must be finite; got {centers.tolist()}")
        if np.unique(centers).size != centers.size:
            raise ValueError(
                f"centers must be distinct; got {centers.tolist()}")
        if np.abs(centers).max() > _LIMIT:
            raise ValueError(f"centers must lie within +-{_LIMIT:g}; got "
                             f"{centers.tolist()}")
        if centers.size > 1 and np.diff(np.sort(centers)).min() < 1 / _LIMIT:
            raise ValueError(f"centers must be at least {1 / _LIMIT:g} "
                             f"apart; got {centers.tolist()}")
        if isinstance(n_inputs, bool) or not isinstance(
                n_inputs, (int, np.integer)) or n_inputs < 1:
            raise ValueError(
                f"n_inputs must be a positive integer; got {n_inputs!r}")
        self.centers = centers
        self.width = positive_float("width", width)
        if not 1 / _LIMIT <= self.width <= _LIMIT:
            raise ValueError(f"width must lie in [{1 / _LIMIT:g}, "
                             f"{_LIMIT:g}]; got {self.width!r}")
        self.n_inputs = int(n_inputs)
        self.size = self.centers.size ** self.n_inputs
        self._grid = _Grid.shared(self.centers.tolist(), self.width)

    def __repr__(self):
        return (f"FuzzyBasis(centers={self.centers.tolist()}, "
                f"width={self.width}, n_inputs={self.n_inputs})")

    def membership(self, x):
        """Raw memberships μ_k(x) of one variable (Figure 1), unnormalized.

        `x` may be an array; the result has a trailing axis of length m.
        """
        x = np.asarray(x, dtype=float)[..., None]
        return np.exp(-((x - self.centers) / self.width) ** 2)

    def normalized_memberships(self, xbar):
        """Per-variable normalized memberships, shape (n_inputs, m).

        Row j is μ(x_j) / Σ_k μ_k(x_j), computed with the exponents shifted
        so that the nearest centre c_n has exponent 0:
        ``-((x-c_k)^2 - (x-c_n)^2)/w^2 = -(c_n-c_k)(2x-c_k-c_n)/w^2``.
        Every entry is finite and each row sums to 1 for any finite x.
        """
        return np.array([self._grid.row(float(x))
                         for x in np.asarray(xbar, dtype=float).reshape(-1)])

    def __call__(self, xbar):
        """Return ξ(x̄), the normalized basis of length m**n_inputs.

        The result is read-only: recent values are memoized (and shared
        by every basis on the same centres and width), since each block
        is evaluated more than once per step at the same input, and the
        basis of x̄_i is the Kronecker product of that of x̄_(i-1) and the
        memberships of x_i.
        """
        key = tuple(np.asarray(xbar, dtype=float).reshape(-1).tolist())
        if len(key) != self.n_inputs:
            raise ValueError(
                f"xbar must have {self.n_inputs} entries; got {len(key)}")
        return self._grid.basis(key)


class _Grid:
    """Memoized memberships and basis products of one set of centres.

    The memo is per thread (values depend on the input only, so threads
    could share it, but they need not contend for it).
    """

    _shared = {}

    @classmethod
    def shared(cls, centers, width):
        key = (tuple(centers), width)
        grid = cls._shared.get(key)
        if grid is None:
            if len(cls._shared) >= 16:      # a sweep over widths: forget
                cls._shared.clear()         # (bases keep their own grid)
            grid = cls._shared[key] = cls(*key)
        return grid

    def __init__(self, centers, width):
        self.centers = [float(c) for c in centers]
        self.cmin, self.cmax = min(self.centers), max(self.centers)
        self.width, self.inv_w2 = width, 1.0 / width ** 2
        # beyond this distance from the outer centres the nearest corner
        # carries all of the weight in floating point: clipping there
        # changes no result and keeps every product finite
        gap = min((b - a for a, b in zip(sorted(self.centers),
                                         sorted(self.centers)[1:])),
                  default=width)
        self.reach = 1000.0 * width * (1.0 + width / gap)
        self.step = _uniform_step(self.centers, width)
        self._local = threading.local()

    def head(self):
        """The grid's part of an approximator's packed parameters: the
        head that `_kernel_row` reads (see the layout below)."""
        m, step = len(self.centers), self.step
        if step:                    # the recurrence's constants
            a, b = 2.0 * step * self.inv_w2, step * step * self.inv_w2
            uniform = [1.0 / step, a, b, math.exp(-2.0 * b)]
        else:
            uniform = [0.0, 0.0, 0.0, 0.0]
        return [float(m), self.inv_w2, self.reach, self.cmin, self.cmax,
                *uniform, *self.centers]

    def __reduce__(self):
        return (_Grid.shared, (tuple(self.centers), self.width))

    def _memo(self):
        local = self._local
        try:
            return local.rows, local.products
        except AttributeError:
            local.rows, local.products = {}, {}
            return local.rows, local.products

    def row(self, x, rows=None):
        """Normalized memberships of one variable at x (read-only)."""
        if rows is None:
            rows = self._memo()[0]
        r = rows.get(x)
        if r is not None:
            return r
        key = x
        if x != x:
            r = np.full(len(self.centers), math.nan)
        else:
            # plain floats: for m ~ 5 several times faster than numpy
            x = min(max(x, self.cmin - self.reach), self.cmax + self.reach)
            if x >= self.cmax:
                cn = self.cmax
            elif x <= self.cmin:
                cn = self.cmin
            else:
                cn, gap = self.centers[0], abs(x - self.centers[0])
                for ck in self.centers:
                    if abs(x - ck) < gap:
                        cn, gap = ck, abs(x - ck)
            two_x, scale = 2.0 * x, self.inv_w2
            w = [math.exp((cn - ck) * (ck + cn - two_x) * scale)
                 for ck in self.centers]
            total = sum(w)
            r = np.array([wk / total for wk in w])
        r.setflags(write=False)
        if len(rows) >= 64:
            rows.clear()
        rows[key] = r
        return r

    def basis(self, key, memo=None):
        """ξ at the point `key` (a tuple): kron of the rows, memoized."""
        rows, products = self._memo() if memo is None else memo
        if len(key) == 1:
            return self.row(key[0], rows)
        xi = products.get(key)
        if xi is None:
            xi = (self.basis(key[:-1], (rows, products))[:, None]
                  * self.row(key[-1], rows)).reshape(-1)
            xi.setflags(write=False)
            if len(products) >= 64:
                products.clear()
            products[key] = xi
        return xi


# OpenBLAS runs a dot product on several threads only past about 10 000
# entries; below this size np.dot is the fast and thread-free choice
_DOT_LIMIT = 4096


def theta_rate(xi, S, theta, theta0, gain, eta):
    """The adaptive law (16)/(30)/(42) for any regressor `xi`:
    dθ̂_i/dt = Φ_i ξ_i S_i - η_i Φ_i (θ̂_i - θ̂_i^0), Φ_i = `gain` (a scalar,
    Φ_i = gain I, or a matrix). The approximators of this module and of
    `adsc_control.rbf` share it."""
    if np.ndim(gain) == 0:                          # Φ_i = gain I
        # summed in the kernel's order: the engines round alike
        leak = gain * eta
        drive = xi * (gain * S)
        drive -= leak * theta
        drive += leak * theta0
        return drive
    # einsum, not BLAS: the hot path must not depend on BLAS threads
    return np.einsum('ij,j->i', gain, xi * S - eta * (theta - theta0))


class _Approximator:
    """An approximator's structure and its callbacks (picklable methods).

    `grid` is the shared, memoized basis, `nx` the number of x inputs and
    `keys` the parameter keys of Φ_i, η_i and θ̂_i^0.
    """

    def __init__(self, grid, nx, keys):
        self.grid, self.nx, self.keys = grid, nx, keys

    def xi(self, u):
        """ξ_i(x̄_i) from the block input, memoized in the shared grid."""
        return self.grid.basis(tuple(u[:self.nx].tolist()))

    def update(self, t, theta, u, params):
        """dθ̂_i/dt = Φ_i ξ_i S_i - η_i Φ_i (θ̂_i - θ̂_i^0)   (16)/(30)/(42)."""
        Phi_key, eta_key, theta0_key = self.keys
        gain, eta = params[Phi_key], params[eta_key]
        return theta_rate(self.xi(u), u[self.nx], theta, params[theta0_key],
                          gain, eta)

    def output(self, t, theta, u, params):
        """f̂_i = θ̂_iᵀ ξ_i(x̄_i)   (5)."""
        xi = self.xi(u)
        if xi.size < _DOT_LIMIT:
            return [xi.dot(theta)]
        return [np.einsum('i,i->', xi, theta)]


# -- kernel (engine='numba') --------------------------------------------------
#
# p = [n_x, M, matrix, η_i,                      (the approximator's)
#      m, 1/w², reach, c_min, c_max, 1/Δ, 2Δ/w², Δ²/w², e^(-2Δ²/w²),
#      c_1..c_m,                               (the grid's: `_Grid.head`)
#      θ̂_i^0 (M), Φ_i (1, or M*M row by row)]     matrix: 1.0 if Φ_i is one
# 1/Δ > 0: the centres ascend by the spacing Δ; 0.0: they do not (then the
# three after it are 0.0 too)
# w = [memberships of x_1..x_(n_x) (n_x*m), ξ_i (M), a spare (M/m),
#      Φ_i's operand (M, if matrix)]
_CENTERS = 4 + 9    # where c_1 is: after the approximator's 4, the grid's 9


def _kernel_row(x, p, row, m):
    """Normalized memberships of one input at x (as `_Grid.row`)."""
    if x != x:
        for k in range(m):
            row[k] = math.nan
        return
    inv_w2, reach, cmin, cmax = p[5], p[6], p[7], p[8]
    x = min(max(x, cmin - reach), cmax + reach)
    if p[9] > 0.0:
        _kernel_row_uniform(x, p, row, m)
        return
    centers = p[_CENTERS:_CENTERS + m]
    if x >= cmax:
        cn = cmax
    elif x <= cmin:
        cn = cmin
    else:                       # the nearest centre (the first of a tie)
        cn, gap = centers[0], abs(x - centers[0])
        for k in range(m):
            if abs(x - centers[k]) < gap:
                cn, gap = centers[k], abs(x - centers[k])
    # exponents shifted so that the nearest centre's is 0: no overflow
    total = 0.0
    for k in range(m):
        ck = centers[k]
        row[k] = math.exp((cn - ck) * (ck + cn - 2.0 * x) * inv_w2)
        total += row[k]
    scale = 1.0 / total
    for k in range(m):
        row[k] = row[k] * scale


def _kernel_row_uniform(x, p, row, m):
    """`_kernel_row` for centres c_k = c_n + jΔ (k = n + j), x clipped:
    with d = x - c_n, c_n the nearest centre, the shifted memberships are
    e^(-jΔ(jΔ - 2d)/w²), so from c_n outwards each is the last times a
    ratio that shrinks by e^(-2Δ²/w²) a step: two exponentials a row,
    whatever m. |d| <= Δ/2 inside the universe and every ratio is < 1
    outside it: no overflow."""
    cmin, cmax = p[7], p[8]
    if x >= cmax:
        n = m - 1
    elif x <= cmin:
        n = 0
    else:
        n = min(int((x - cmin) * p[9] + 0.5), m - 1)
    d = x - p[_CENTERS + n]
    a, b, q = p[10], p[11], p[12]
    row[n] = total = 1.0
    if n < m - 1:               # rightwards: ratio e^((2Δd - Δ²)/w²) first
        ratio, v = math.exp(a * d - b), 1.0
        for k in range(n + 1, m):
            v *= ratio
            row[k] = v
            total += v
            ratio *= q
    if n > 0:                   # leftwards: ratio e^((-2Δd - Δ²)/w²) first
        ratio, v = math.exp(-a * d - b), 1.0
        for k in range(n - 1, -1, -1):
            v *= ratio
            row[k] = v
            total += v
            ratio *= q
    scale = 1.0 / total
    for k in range(m):
        row[k] = row[k] * scale


def _kernel_row_shared(x, p, row, z, m):
    """`_kernel_row`, through the memo z that the approximators of one
    grid share: z[0] counts the rows stored, then (x, row) entries, the
    oldest replaced first. A row depends on x and the grid alone, so a
    stored row of an equal x is the row (a NaN x never matches)."""
    if z.size == 0:
        _kernel_row(x, p, row, m)
        return
    stride = m + 1
    room = (z.size - 1) // stride
    n = int(z[0])
    for e in range(min(n, room)):
        b = 1 + e * stride
        if z[b] == x:
            for k in range(m):
                row[k] = z[b + 1 + k]
            return
    _kernel_row(x, p, row, m)
    if room > 0:
        b = 1 + (n % room) * stride
        z[b] = x
        for k in range(m):
            z[b + 1 + k] = row[k]
        z[0] = n + 1.0


def _kernel_dot(a, b):
    """Σ a_k b_k, in four partial sums (the loop need not wait)."""
    n = a.size
    s0 = s1 = s2 = s3 = 0.0
    for k in range(0, n - 3, 4):
        s0 += a[k] * b[k]
        s1 += a[k + 1] * b[k + 1]
        s2 += a[k + 2] * b[k + 2]
        s3 += a[k + 3] * b[k + 3]
    for k in range(n - n % 4, n):
        s0 += a[k] * b[k]
    return (s0 + s1) + (s2 + s3)


def _approx_output(nx, m, theta, u, p, w, y, z):
    """f̂_i = θ̂_iᵀ ξ_i(x̄_i) (5) for n_x inputs and m centres; ξ_i stays
    in w for the update; the memberships are read from and kept in z,
    which the approximators of this grid share (`Kernel.shared`; size 0:
    none)."""
    M = m ** nx
    rows = w[:nx * m]                   # row j: the memberships of x_(j+1)
    xi = w[nx * m:nx * m + M]
    spare = w[nx * m + M:nx * m + M + M // m]
    for j in range(nx):
        _kernel_row_shared(u[j], p, rows[j * m:(j + 1) * m], z, m)
    # ξ_i = kron(row_1, ..., row_(n_x)), one factor at a time from [1];
    # the partial products alternate between spare and xi so that the
    # last lands in xi, and θ̂ᵀξ is summed while that one is formed
    src = xi if nx % 2 == 0 else spare
    src[0] = 1.0
    size = 1
    for j in range(nx - 1):
        dst = spare if (nx - 1 - j) % 2 else xi
        row = rows[j * m:(j + 1) * m]
        for a in range(size):           # dst[a m + b] = src[a] row[b]
            h = src[a]
            for b in range(m):
                dst[a * m + b] = h * row[b]
        src, size = dst, size * m
    last = rows[(nx - 1) * m:]
    total = 0.0
    for a in range(size):
        h, q = src[a], 0.0
        for b in range(m):
            xi[a * m + b] = h * last[b]
            q += theta[a * m + b] * last[b]
        total += h * q
    y[0] = total


def _approx_update(nx, m, theta, u, p, w, dtheta):
    """dθ̂_i/dt = Φ_i ξ_i S_i - η_i Φ_i (θ̂_i - θ̂_i^0)   (16)/(30)."""
    M = m ** nx
    xi = w[nx * m:nx * m + M]
    theta0 = p[_CENTERS + m:_CENTERS + m + M]
    gain = p[_CENTERS + m + M:]
    v = w[nx * m + M + M // m:nx * m + 2 * M + M // m]
    _kernel_theta_rate(xi, u[nx], p[3], theta, theta0, gain, p[2] != 0.0, v,
                       dtheta)


def _approx_kernel_output(t, theta, u, p, c, w, y):
    """f̂_i = θ̂_iᵀ ξ_i(x̄_i) (5), any grid (n_x and m read from p)."""
    _approx_output(int(p[0]), int(p[4]), theta, u, p, w, y, w[:0])


def _make_shape(nx, m):
    def output(t, theta, u, p, c, w, y, z):
        _approx_output(nx, m, theta, u, p, w, y, z)

    def update(t, theta, u, p, c, w, dtheta):
        _approx_update(nx, m, theta, u, p, w, dtheta)

    return {'output': output, 'update': update}


#: ``_shaped_kernels(nx, m) -> (output, update)``: the approximator's
#: kernel for n_x inputs and m centres, `_approx_output` and
#: `_approx_update` with n_x and m constants of the compiled code, so that
#: numba sizes and unrolls their loops (what that saves per right-hand-side
#: evaluation: ``benchmarks/bench_engines.py``, item 1b). They are named
#: ``_approx_kernel_output_<n_x>x<m>`` and ``_approx_kernel_update_...``
#: in this module.
_shaped_kernels = KernelFamily(__name__, '_approx_kernel', _make_shape)
__getattr__ = _shaped_kernels.lookup


def _kernel_theta_rate(xi, S, eta, theta, theta0, gain, matrix, v, dtheta):
    """`theta_rate` in a kernel: Φ_i = gain[0] I (summed as `theta_rate`
    sums), or with `matrix` the M x M matrix `gain` (row-major; `v`
    scratch of size M)."""
    M = dtheta.size
    if not matrix:
        g = gain[0]
        drive, leak = g * S, g * eta
        for k in range(M):
            dtheta[k] = xi[k] * drive - leak * theta[k] + leak * theta0[k]
    else:
        for k in range(M):
            v[k] = xi[k] * S - eta * (theta[k] - theta0[k])
        for k in range(M):
            dtheta[k] = _kernel_dot(gain[k * M:(k + 1) * M], v)


def _approx_pack(params, *, grid, nx, keys):
    Phi_key, eta_key, theta0_key = keys
    gain = np.asarray(params[Phi_key], dtype=float)
    theta0 = np.asarray(params[theta0_key], dtype=float).reshape(-1)
    M = len(grid.centers) ** nx
    head = [nx, M, float(gain.ndim > 0), params[eta_key], *grid.head()]
    return np.concatenate((head, np.broadcast_to(theta0, (M,)),
                           gain.reshape(-1)))


def _approx_scratch(params, *, nx, m, size, keys):
    matrix = np.ndim(params[keys[0]]) > 0
    return nx * m + size + size // m + (size if matrix else 0)


def _approx_validate(params, *, keys, size):
    Phi_key, eta_key, theta0_key = keys
    spd_gain(Phi_key, params[Phi_key], size)
    positive_float(eta_key, params[eta_key])
    vector(theta0_key, params[theta0_key], size)


def fuzzy_approximator(basis, Phi, eta, theta0, *, step=None,
                       theta_max=None, eps=0.1, eps_key='proj_eps',
                       **kwargs):
    """Adaptive fuzzy approximator f̂_i = θ̂_iᵀ ξ_i(x̄_i) of step i.

    The block holds the rule consequents θ̂_i as its state and adapts
    them with the σ-modified law (16)/(30)/(42)::

        dθ̂_i/dt = Φ_i ξ_i(x̄_i) S_i - η_i Φ_i (θ̂_i - θ̂_i^0)
        f̂_i     = θ̂_iᵀ ξ_i(x̄_i)

    ============  ===========================  ==========================
    signal        names (step i)               meaning
    ============  ===========================  ==========================
    inputs        ``x1 .. xi``, ``Si``         x̄_i and the surface S_i
    outputs       ``fi_hat``                   the estimate f̂_i
    states        ``thetai[0] .. [M-1]``       θ̂_i, M = m**i entries
    ============  ===========================  ==========================

    Parameters
    ----------
    basis : FuzzyBasis
        The basis ξ_i; its `n_inputs` is the number of x inputs.
    Phi : float or array_like
        Adaptation gain Φ_i: a positive scalar (Φ_i = Phi·I) or a
        symmetric positive definite M x M matrix.
    eta : float
        σ-modification gain η_i > 0.
    theta0 : float or array_like
        The vector θ̂_i^0 the leak pulls toward (a scalar fills it).
    step : int, optional
        Step index i used in the signal names (default `basis.n_inputs`).
    theta_max : float, optional
        Radius r of a ball about the origin that θ̂_i is projected onto
        (default None: the paper's law). It must exceed |θ̂_i^0|. The law
        becomes ``dθ̂_i/dt = Proj(θ̂_i, Φ_i (ξ_i S_i - η_i (θ̂_i -
        θ̂_i^0)))`` (`project_ball`), with the parameters
        ``theta{i}_max`` (r) and `eps_key` (ε) besides the paper's; the
        operator keeps the state in the ball in exact arithmetic, and the
        output uses θ̂_i scaled back onto the ball where the solver's
        error (of the order of its tolerance) carried it outside.
    eps : float, optional
        Width ε > 0 of the projection's boundary layer (default 0.1;
        read only with `theta_max`).
    eps_key : str, optional
        The key of ε in ``params`` (default ``'proj_eps'``; the blocks
        `adsc_control.adsc_approximators` builds use ``theta{i}_eps``;
        read only with `theta_max`).
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem
        A `Block` with a numba kernel.

    Examples
    --------
    >>> basis = FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=1)
    >>> approx = fuzzy_approximator(basis, Phi=85, eta=1e-3, theta0=0.025)
    >>> approx.input_labels, approx.output_labels
    (['x1', 'S1'], ['f1_hat'])
    >>> round(float(approx.output(0, approx.nstates * [0.025], [0.3, 0.0])[0]),
    ...       12)
    0.025
    >>> proj = fuzzy_approximator(basis, 85, 1e-3, 0.025, theta_max=5.0)
    >>> sorted(proj.params)
    ['Phi1', 'eta1', 'proj_eps', 'theta1_0', 'theta1_max']
    """
    if not isinstance(basis, FuzzyBasis):
        raise TypeError(f"basis must be a FuzzyBasis; got {basis!r}")
    i = basis.n_inputs if step is None else _step_index(step, basis.n_inputs)
    if theta_max is not None:
        return _projected(basis, i, Phi, eta, theta0, theta_max, eps,
                          eps_key, kwargs)
    nx, size = basis.n_inputs, basis.size
    keys = (param_name('Phi', i), param_name('eta', i),
            param_name('theta0', i))
    defaults = dict(zip(keys, (spd_gain("Phi", Phi, size),
                               positive_float("eta", eta),
                               vector("theta0", theta0, size))))
    static = dict(grid=basis._grid, nx=nx, keys=keys)
    xs = [x_name(j) for j in range(1, nx + 1)]
    kwargs.setdefault('name', f'approx{i}')
    kwargs.setdefault('inputs', xs + [surface_name(i)])
    kwargs.setdefault('outputs', [fhat_name(i)])
    kwargs.setdefault('states', [theta_name(i, k) for k in range(size)])
    kwargs['params'] = {**defaults, **kwargs.get('params', {})}
    law = _Approximator(**static)
    return Block(law.update, law.output,
                 feedthrough=kwargs['inputs'][:nx],   # f̂_i: x̄_i, not S_i
                 validate=partial(_approx_validate, keys=keys, size=size),
                 kernel=Kernel(*_shaped_kernels(nx, basis.centers.size),
                               partial(_approx_pack, **static),
                               scratch=partial(_approx_scratch, keys=keys,
                                               nx=nx, m=basis.centers.size,
                                               size=size),
                               shared=(('fuzzy memberships',
                                        tuple(basis._grid.centers),
                                        basis._grid.width),
                                       1 + nx * (basis.centers.size + 1))),
                 **kwargs)


def _step_index(step, n_inputs):
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) \
            or step < n_inputs:
        raise ValueError(f"step must be an integer >= {n_inputs} (the "
                         f"basis inputs); got {step!r}")
    return int(step)


# -- the projected law (theta_max) --------------------------------------------

def project_ball(theta, rate, radius, eps, gain):
    """Projection of dθ/dt = Γ `rate` keeping |θ| <= `radius`.

    With f(θ) = ((1 + ε) |θ|² - r²) / (ε r²)::

        Proj(θ, Γy) = Γy - Γ ∇f ∇fᵀ Γ y f / (∇fᵀ Γ ∇f)   if f > 0, yᵀΓ∇f > 0
                    = Γy                                   otherwise

    Lipschitz, the identity inside |θ| <= r/sqrt(1 + ε), never outward on
    |θ| = r, and (θ - θ*)ᵀ Γ⁻¹ (Proj(θ, Γy) - Γy) <= 0 for every θ* of
    the inner ball.

    Parameters
    ----------
    theta, rate : ndarray
        The estimate θ and the unprojected direction y.
    radius, eps : float
        Ball radius r and boundary-layer width ε > 0.
    gain : float or ndarray
        Γ: a positive scalar or an SPD matrix.

    Returns
    -------
    ndarray
        Proj(θ, Γ y).

    Examples
    --------
    >>> th = np.array([1.0, 0.0])             # on the boundary, r = 1
    >>> [round(float(v), 12) + 0.0 for v in
    ...  project_ball(th, np.array([1.0, 1.0]), 1.0, 0.1, 2.0)]
    [0.0, 2.0]
    """
    scalar = np.ndim(gain) == 0
    gy = gain * rate if scalar else gain @ rate
    r2 = radius * radius
    f = ((1.0 + eps) * float(theta @ theta) - r2) / (eps * r2)
    if f <= 0.0:
        return gy
    grad = (2.0 * (1.0 + eps) / (eps * r2)) * theta
    push = float(grad @ gy)
    if push <= 0.0:
        return gy
    ggrad = gain * grad if scalar else gain @ grad
    return gy - ggrad * (push * f / float(grad @ ggrad))


def _xi(basis, nx, u):
    return basis(u[:nx])


def _papprox_update(t, theta, u, params, *, basis, nx, keys):
    """dθ̂_i/dt = Proj(θ̂_i, Φ_i (ξ_i S_i - η_i (θ̂_i - θ̂_i^0)))."""
    Phi, eta, theta0, radius, eps = keys
    xi = _xi(basis, nx, u)
    y = xi * u[nx] - params[eta] * (theta - params[theta0])
    return project_ball(theta, y, params[radius], params[eps], params[Phi])


def _papprox_output(t, theta, u, params, *, basis, nx, keys):
    """f̂_i = θ̂_iᵀ ξ_i(x̄_i) (5), θ̂_i scaled into the ball."""
    # the projection keeps the state in the ball; scaling the value used
    # back onto it removes what the solver's error adds
    norm = float(np.sqrt(theta @ theta))
    radius = params[keys[3]]
    value = float(_xi(basis, nx, u) @ theta)
    return [value * radius / norm if norm > radius else value]


# kernel (engine='numba'):
# p = the fuzzy approximator's (`_approx_pack`), then [r, ε]
# w = the fuzzy approximator's scratch (ξ_i at w[n_x m:n_x m + M]), then
#     y, Γy and Γ∇f (M each)

def _papprox_kernel_output(t, theta, u, p, c, w, y):
    """f̂_i = θ̂_iᵀ ξ_i (5), θ̂_i scaled into the ball (as the Python)."""
    _approx_kernel_output(t, theta, u, p, c, w, y)
    radius = p[p.size - 2]
    s = 0.0
    for k in range(theta.size):
        s += theta[k] * theta[k]
    norm = math.sqrt(s)
    if norm > radius:
        y[0] = y[0] * radius / norm


def _papprox_kernel_update(t, theta, u, p, c, w, dtheta):
    """dθ̂_i/dt = Proj(θ̂_i, Φ_i (ξ_i S_i - η_i (θ̂_i - θ̂_i^0)))."""
    nx, m, M = int(p[0]), int(p[4]), int(p[1])
    matrix = p[2] != 0.0
    S, eta = u[nx], p[3]
    theta0 = p[_CENTERS + m:_CENTERS + m + M]
    gain = p[_CENTERS + m + M:p.size - 2]
    radius, eps = p[p.size - 2], p[p.size - 1]
    xi = w[nx * m:nx * m + M]
    base = w.size - 3 * M
    yv, gy, gg = w[base:base + M], w[base + M:base + 2 * M], \
        w[base + 2 * M:]
    for k in range(M):
        yv[k] = xi[k] * S - eta * (theta[k] - theta0[k])
    _apply(gain, matrix, yv, gy)
    r2 = radius * radius
    s = 0.0
    for k in range(M):
        s += theta[k] * theta[k]
    f = ((1.0 + eps) * s - r2) / (eps * r2)
    push = 0.0
    scale = 2.0 * (1.0 + eps) / (eps * r2)
    if f > 0.0:
        for k in range(M):
            push += scale * theta[k] * gy[k]
    if f <= 0.0 or push <= 0.0:
        for k in range(M):
            dtheta[k] = gy[k]
        return
    for k in range(M):
        yv[k] = scale * theta[k]        # ∇f
    _apply(gain, matrix, yv, gg)
    den = 0.0
    for k in range(M):
        den += yv[k] * gg[k]
    for k in range(M):
        dtheta[k] = gy[k] - gg[k] * (push * f / den)


def _apply(gain, matrix, v, out):
    """out = Γ v, Γ a scalar or an M x M matrix (row by row)."""
    M = v.size
    if not matrix:
        for k in range(M):
            out[k] = gain[0] * v[k]
        return
    for i in range(M):
        s = 0.0
        for j in range(M):
            s += gain[i * M + j] * v[j]
        out[i] = s


def _papprox_pack(params, *, grid, nx, keys):
    head = _approx_pack(params, grid=grid, nx=nx, keys=keys[:3])
    return np.concatenate((head, [params[keys[3]], params[keys[4]]]))


def _papprox_scratch(params, *, nx, m, size, keys):
    return _approx_scratch(params, nx=nx, m=m, size=size,
                           keys=keys[:3]) + 3 * size


def _papprox_validate(params, *, keys, size):
    Phi, eta, theta0, radius, eps = keys
    spd_gain(Phi, params[Phi], size)
    positive_float(eta, params[eta])
    vector(theta0, params[theta0], size)
    positive_float(radius, params[radius])
    positive_float(eps, params[eps])


def _projected(basis, i, Phi, eta, theta0, theta_max, eps, eps_key, kwargs):
    """`fuzzy_approximator` with ``theta_max``: θ̂_i onto a ball."""
    nx, size = basis.n_inputs, basis.size
    Phi = spd_gain("Phi", Phi, size)
    eta = positive_float("eta", eta)
    theta0 = vector("theta0", theta0, size)
    theta_max = positive_float("theta_max", theta_max)
    eps = positive_float("eps", eps)
    norm = float(np.linalg.norm(theta0))
    if norm >= theta_max:
        raise ValueError(f"theta_max must exceed |theta0| = {norm:.6g} "
                         f"(the estimate starts inside the ball); got "
                         f"{theta_max!r}")
    if not isinstance(eps_key, str) or not eps_key:
        raise TypeError(f"eps_key must be a non-empty str; got {eps_key!r}")
    keys = (param_name('Phi', i), param_name('eta', i),
            param_name('theta0', i), f'theta{i}_max', eps_key)
    static = dict(basis=basis, nx=nx, keys=keys)
    xs = [x_name(j) for j in range(1, nx + 1)]
    kwargs.setdefault('name', f'approx{i}')
    kwargs.setdefault('inputs', xs + [surface_name(i)])
    kwargs.setdefault('outputs', [fhat_name(i)])
    kwargs.setdefault('states', [theta_name(i, k) for k in range(size)])
    kwargs['params'] = {keys[0]: Phi, keys[1]: eta, keys[2]: theta0,
                        keys[3]: theta_max, eps_key: eps,
                        **kwargs.get('params', {})}
    shape = dict(grid=basis._grid, nx=nx, keys=keys)
    kernel = Kernel(_papprox_kernel_output, _papprox_kernel_update,
                    partial(_papprox_pack, **shape),
                    scratch=partial(_papprox_scratch, nx=nx,
                                    m=basis.centers.size, size=size,
                                    keys=keys))
    return Block(partial(_papprox_update, **static),
                 partial(_papprox_output, **static),
                 feedthrough=kwargs['inputs'][:nx],
                 validate=partial(_papprox_validate, keys=keys, size=size),
                 kernel=kernel, **kwargs)
