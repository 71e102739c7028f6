"""Fuzzy logic system (3)-(5) and its adaptive approximator block (16).

The rule base is the full grid of Gaussian memberships over the inputs
with the product t-norm, so the normalized basis (4) factorizes into the
Kronecker product of one normalized membership vector per input. That is
how it is evaluated here: ``n_inputs * m`` exponentials instead of
``m**n_inputs`` products, and no 0/0 far outside the universe.
"""

import math

import numpy as np

import control

from ._validate import positive_float, spd_gain, vector

__all__ = ['FuzzyBasis', 'fuzzy_approximator']

# Inputs are clipped to this magnitude before evaluation so that the
# shifted exponent below cannot overflow; at this distance from any
# centre the nearest membership already carries all of the weight.
_CLIP = 1e150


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
        if isinstance(n_inputs, bool) or not isinstance(
                n_inputs, (int, np.integer)) or n_inputs < 1:
            raise ValueError(
                f"n_inputs must be a positive integer; got {n_inputs!r}")
        self.centers = centers
        self.width = positive_float("width", width)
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
    """Memoized memberships and basis products of one set of centres."""

    _shared = {}

    @classmethod
    def shared(cls, centers, width):
        key = (tuple(centers), width)
        if key not in cls._shared:
            if len(cls._shared) >= 16:      # a sweep over widths: forget
                cls._shared.clear()         # (bases keep their own grid)
            cls._shared[key] = cls(*key)
        return cls._shared[key]

    def __init__(self, centers, width):
        self.centers = [float(c) for c in centers]
        self.cmin, self.cmax = min(self.centers), max(self.centers)
        self.inv_w2 = 1.0 / width ** 2
        self.rows, self.products = {}, {}

    def row(self, x):
        """Normalized memberships of one variable at x (read-only)."""
        r = self.rows.get(x)
        if r is not None:
            return r
        key = x
        if x != x:
            r = np.full(len(self.centers), math.nan)
        else:
            # plain floats: for m ~ 5 several times faster than numpy
            x = min(max(x, -_CLIP), _CLIP)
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
        if len(self.rows) >= 64:
            self.rows.clear()
        self.rows[key] = r
        return r

    def basis(self, key):
        """ξ at the point `key` (a tuple): kron of the rows, memoized."""
        if len(key) == 1:
            return self.row(key[0])
        xi = self.products.get(key)
        if xi is None:
            xi = (self.basis(key[:-1])[:, None]
                  * self.row(key[-1])).reshape(-1)
            xi.setflags(write=False)
            if len(self.products) >= 64:
                self.products.clear()
            self.products[key] = xi
        return xi


def fuzzy_approximator(basis, Phi, eta, theta0, *, step=None, **kwargs):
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
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    control.NonlinearIOSystem

    Examples
    --------
    >>> basis = FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=1)
    >>> approx = fuzzy_approximator(basis, Phi=85, eta=1e-3, theta0=0.025)
    >>> approx.input_labels, approx.output_labels
    (['x1', 'S1'], ['f1_hat'])
    >>> float(approx.output(0, approx.nstates * [0.025], [0.3, 0.0])[0])
    0.025
    """
    if not isinstance(basis, FuzzyBasis):
        raise TypeError(f"basis must be a FuzzyBasis; got {basis!r}")
    i = basis.n_inputs if step is None else int(step)
    nx, size = basis.n_inputs, basis.size
    gain = spd_gain("Phi", Phi, size)
    eta = positive_float("eta", eta)
    target = vector("theta0", theta0, size)

    grid = basis._grid

    def xi_at(u):
        # ξ(x̄_i) from the block input, memoized in the shared grid
        return grid.basis(tuple(u[:nx].tolist()))

    if np.ndim(gain) == 0:
        # Φ ξ S - η Φ (θ - θ0) with the constant parts folded
        leak, offset = gain * eta, gain * eta * target

        def updfcn(t, theta, u, params):
            return xi_at(u) * (gain * u[nx]) - leak * theta + offset
    else:
        def updfcn(t, theta, u, params):
            return gain @ (xi_at(u) * u[nx] - eta * (theta - target))

    def outfcn(t, theta, u, params):
        return [xi_at(u) @ theta]

    kwargs.setdefault('name', f'approx{i}')
    kwargs.setdefault('inputs', [f'x{j}' for j in range(1, nx + 1)]
                      + [f'S{i}'])
    kwargs.setdefault('outputs', [f'f{i}_hat'])
    kwargs.setdefault('states', [f'theta{i}[{k}]' for k in range(size)])
    sys = control.NonlinearIOSystem(updfcn, outfcn, **kwargs)
    sys.feedthrough = sys.input_labels[:nx]     # f̂_i depends on x̄_i, not S_i
    sys.basis = basis
    return sys
