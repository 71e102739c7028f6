"""Gaussian RBF neural network approximator, beside the fuzzy one.

The standard adaptive neural-network design (Ge & Wang, "Direct adaptive
NN control of a class of nonlinear systems", IEEE TNN 13(1), 2002; Ge,
Hang, Lee & Zhang, *Stable Adaptive Neural Network Control*, 2001) puts a
linearly parametrized Gaussian RBF network

    f̂_i = θ̂_iᵀ S_i(x̄_i),   s_k(x̄) = exp(-‖x̄ - c_k‖² / w_k²)

in place of the fuzzy system (3)-(5), with the same σ-modified law
(16)/(30)/(42), θ̂_i' = Φ_i S_i(x̄_i) S_i - η_i Φ_i (θ̂_i - θ̂_i^0) (the
regressor S_i(x̄_i) takes the place of the fuzzy basis ξ_i(x̄_i); the
scalar S_i is the surface (10)). `rbf_approximator` is that block, with
the signal names, state names and parameter keys of `fuzzy_approximator`
of the same step, so it replaces the fuzzy block in any step of
`adsc_closed_loop` (``approximators=rbf_approximators(design)``).

With ``normalize=True`` the regressor is divided by its sum (a
normalized RBF network). On the fuzzy grid with one width that is the
fuzzy basis (4) itself, since a product of Gaussian memberships is a
Gaussian of the distance: the normalized network is the fuzzy system,
and the plain one (the default) is the neural network of Ge & Wang.

Numerics: far outside the centres each input is held at a distance
(``reach``) beyond which, in floating point, the plain regressor is 0
and the normalized one is carried by the nearest centres alone; the
normalized exponents are shifted so that the largest is 0 (log-sum-exp),
so the sum is at least 1 and nothing divides 0/0, for any finite or
infinite state. A NaN input gives NaN (the solver then fails visibly).
"""

import dataclasses
import math
from functools import partial

import numpy as np

from ._validate import finite_float, positive_float, spd_gain
from .blocks import (Block, Kernel, Memo, fhat_name, param_name,
                     surface_name, theta_name, x_name)
from .fuzzy import _kernel_theta_rate, theta_rate

__all__ = ['RBFBasis', 'rbf_approximator', 'rbf_approximators',
           'grid_centers', 'case1_with_rbf']

# Largest magnitude of a centre or width (as for the fuzzy basis).
_LIMIT = 1e100
# Largest |x - c| / w once the inputs are held within reach: its square,
# summed over the inputs, stays far from overflow.
_SPAN_LIMIT = 1e150


def grid_centers(levels, n_inputs):
    """Full grid of centres over `n_inputs` inputs, shape (m**n, n).

    Row ``l`` holds the centre of rule ``l`` of `FuzzyBasis` on the same
    levels (``np.kron`` order: the level of x1 varies slowest).

    Parameters
    ----------
    levels : array_like
        The m centre coordinates of each input (the fuzzy universe's
        membership centres).
    n_inputs : int
        Number of inputs n.

    Returns
    -------
    ndarray, shape (m**n_inputs, n_inputs)

    Examples
    --------
    >>> grid_centers([-1.0, 1.0], 2).tolist()
    [[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]]
    """
    levels = _levels(levels)
    n = _count("n_inputs", n_inputs)
    mesh = np.meshgrid(*([levels] * n), indexing='ij')
    return np.stack([g.reshape(-1) for g in mesh], axis=1)


def _count(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or value < 1:
        raise ValueError(f"{name} must be a positive integer; got {value!r}")
    return int(value)


def _levels(levels):
    if isinstance(levels, (str, bytes)) or np.ndim(levels) != 1:
        raise ValueError(f"centers must be a 1-D sequence of levels or an "
                         f"(N, n_inputs) array; got {levels!r}")
    levels = _real("centers", levels)
    if levels.size == 0:
        raise ValueError("centers must hold at least one centre; got []")
    if np.unique(levels).size != levels.size:
        raise ValueError(f"centers must be distinct; got {levels.tolist()}")
    return levels


def _real(name, value):
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real numbers; got "
                        f"{value!r}") from exc
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got {array.tolist()}")
    if array.size and np.abs(array).max() > _LIMIT:
        raise ValueError(f"{name} must lie within +-{_LIMIT:g}; got "
                         f"{array.tolist()}")
    return array


class RBFBasis:
    """Gaussian RBF regressor S(x̄) of a neural network.

    ``s_k(x̄) = exp(-‖x̄ - c_k‖² / w_k²)``, k = 1..N (plain), or
    ``s_k / Σ_l s_l`` (``normalize=True``).

    Parameters
    ----------
    centers : array_like
        An (N, n_inputs) array of centres c_k, or a 1-D sequence of m
        levels: the full grid of ``N = m**n_inputs`` centres over them
        (`grid_centers`, the fuzzy rule grid).
    width : float or array_like
        Width w > 0 of every centre, or N widths, one per centre.
    n_inputs : int, optional
        Number of inputs; needed with 1-D `centers`, else it must equal
        the number of columns.
    normalize : bool, optional
        Divide the regressor by its sum (default False: the plain network
        of Ge & Wang).

    Attributes
    ----------
    centers : ndarray, shape (N, n_inputs)
    widths : ndarray, shape (N,)
    size : int
        N, the number of neurons (and of weights θ̂).
    lower, upper : ndarray, shape (n_inputs,)
        Where each input is held: beyond them, the regressor does not
        change in floating point (exactly so for a plain network, and for
        a normalized one on a grid of one width).

    Examples
    --------
    >>> basis = RBFBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=2)
    >>> basis.size, basis([0.3, -1.0]).shape
    (25, (25,))
    >>> nbasis = RBFBasis([-4, -2, 0, 2, 4], 1.5, 2, normalize=True)
    >>> round(float(nbasis([1e300, -1e300]).sum()), 12)
    1.0
    """

    def __init__(self, centers, width, n_inputs=None, normalize=False):
        if isinstance(centers, (str, bytes)):
            raise TypeError(f"centers must be an array of centres; got "
                            f"{centers!r}")
        ndim = np.ndim(centers)
        if ndim == 1:
            if n_inputs is None:
                raise ValueError("n_inputs must be given with 1-D centers "
                                 "(the levels of a grid); got None")
            grid = grid_centers(centers, n_inputs)
        elif ndim == 2:
            grid = _real("centers", centers)
            if grid.shape[0] == 0 or grid.shape[1] == 0:
                raise ValueError(f"centers must hold at least one centre "
                                 f"of at least one input; got shape "
                                 f"{grid.shape}")
            if n_inputs is not None and \
                    _count("n_inputs", n_inputs) != grid.shape[1]:
                raise ValueError(f"n_inputs must equal the {grid.shape[1]} "
                                 f"columns of centers; got {n_inputs!r}")
        else:
            raise ValueError(f"centers must be a 1-D sequence of levels or "
                             f"an (N, n_inputs) array; got an array of "
                             f"shape {np.shape(centers)}")
        if not isinstance(normalize, (bool, np.bool_)):
            raise TypeError(f"normalize must be True or False; got "
                            f"{normalize!r}")
        N, n = grid.shape
        if np.ndim(width) == 0:
            widths = np.full(N, positive_float("width", width))
        else:
            widths = np.array(width, dtype=float) if not isinstance(
                width, (str, bytes)) else None
            if widths is None or widths.shape != (N,):
                raise ValueError(f"width must be a positive number or {N} "
                                 f"widths, one per centre; got {width!r}")
            for k, wk in enumerate(widths.tolist()):
                positive_float(f"width[{k}]", wk)
        if widths.min() < 1 / _LIMIT or widths.max() > _LIMIT:
            raise ValueError(f"width must lie in [{1 / _LIMIT:g}, "
                             f"{_LIMIT:g}]; got {np.unique(widths).tolist()}")
        self.centers, self.widths = grid, widths
        self.centers.setflags(write=False)
        self.widths.setflags(write=False)
        self.n_inputs, self.size = n, N
        self.normalize = bool(normalize)
        # beyond `reach` from the outer centres of an input, the centres
        # of the outer level carry all the weight (normalized, equal
        # widths: exp(-2 reach gap / w^2) underflows) and a plain
        # Gaussian is 0: holding the input there changes no result
        wmax = float(widths.max())
        lower, upper = [], []
        for j in range(n):
            col = np.unique(grid[:, j])
            gap = float(np.diff(col).min()) if col.size > 1 else wmax
            reach = 1000.0 * wmax * (1.0 + wmax / gap)
            lower.append(col[0] - reach)
            upper.append(col[-1] + reach)
        self.lower, self.upper = np.array(lower), np.array(upper)
        span = float((self.upper - self.lower).max() / widths.min())
        if not span <= _SPAN_LIMIT:
            raise ValueError(f"centers and width span too many orders of "
                             f"magnitude (held inputs reach {span:.3g} "
                             f"widths from a centre, more than "
                             f"{_SPAN_LIMIT:g}); rescale the inputs")
        self.inv_widths = 1.0 / widths

    def __repr__(self):
        w = self.widths
        width = float(w[0]) if np.all(w == w[0]) else w.tolist()
        return (f"RBFBasis(<{self.size} centres in {self.n_inputs}-D>, "
                f"width={width}, normalize={self.normalize})")

    def __call__(self, xbar):
        """Return S(x̄), the regressor of length N (a new array)."""
        x = np.asarray(xbar, dtype=float).reshape(-1)
        if x.size != self.n_inputs:
            raise ValueError(
                f"xbar must have {self.n_inputs} entries; got {x.size}")
        return _regressor(x, self.centers, self.inv_widths, self.lower,
                          self.upper, self.normalize)


def _regressor(x, centers, inv_widths, lower, upper, normalize):
    """S(x): the python twin of `_rbf_kernel_output`'s loop."""
    z = (np.clip(x, lower, upper) - centers) * inv_widths[:, None]
    a = -np.einsum('kj,kj->k', z, z)
    if not normalize:
        return np.exp(a)
    s = np.exp(a - a.max())         # the largest is exp(0) = 1: sum >= 1
    s /= s.sum()
    return s


class _Network:
    """The callbacks of one RBF approximator (picklable methods)."""

    def __init__(self, basis, keys):
        self.basis, self.keys = basis, keys
        self.nx = basis.n_inputs
        self._memo = Memo()

    def regressor(self, u):
        """S_i(x̄_i) from the block input (memoized: output and update
        are called in turn at the same input)."""
        key = tuple(u[:self.nx].tolist())
        s = self._memo.get(key)
        if s is None:
            b = self.basis
            s = self._memo.put(key, _regressor(
                np.array(key), b.centers, b.inv_widths, b.lower, b.upper,
                b.normalize))
        return s

    def update(self, t, theta, u, params):
        """dθ̂_i/dt = Φ_i S_i(x̄_i) S_i - η_i Φ_i (θ̂_i - θ̂_i^0)."""
        Phi_key, eta_key, theta0_key = self.keys
        gain, eta = params[Phi_key], params[eta_key]
        return theta_rate(self.regressor(u), u[self.nx], theta,
                          params[theta0_key], gain, eta)

    def output(self, t, theta, u, params):
        """f̂_i = θ̂_iᵀ S_i(x̄_i)."""
        return [float(np.einsum('i,i->', self.regressor(u), theta))]


# -- kernel (engine='numba') --------------------------------------------------
#
# p = [n_x, N, normalize, matrix, η_i, lower (n_x), upper (n_x),
#      centres (N*n_x, row by row), 1/w_k (N), θ̂_i^0 (N),
#      Φ_i (1, or N*N row by row)]
# w = [S_i(x̄_i) (N), Φ_i's operand (N, if matrix)]

def _rbf_kernel_output(t, theta, u, p, c, w, y):
    """f̂_i = θ̂_iᵀ S_i(x̄_i); S_i stays in w for the update."""
    nx, N = int(p[0]), int(p[1])
    c0 = 5 + 2 * nx
    w0 = c0 + N * nx
    s = w[:N]
    for j in range(nx):
        if u[j] != u[j]:
            for k in range(N):
                s[k] = math.nan
            y[0] = math.nan
            return
    top = -math.inf
    for k in range(N):
        a = 0.0
        iw = p[w0 + k]
        for j in range(nx):
            xj = min(max(u[j], p[5 + j]), p[5 + nx + j])
            z = (xj - p[c0 + k * nx + j]) * iw
            a -= z * z
        s[k] = a
        if a > top:
            top = a
    if p[2] != 0.0:             # shifted: the largest is exp(0), sum >= 1
        total = 0.0
        for k in range(N):
            s[k] = math.exp(s[k] - top)
            total += s[k]
        for k in range(N):
            s[k] = s[k] / total
    else:
        for k in range(N):
            s[k] = math.exp(s[k])
    acc = 0.0
    for k in range(N):
        acc += theta[k] * s[k]
    y[0] = acc


def _rbf_kernel_update(t, theta, u, p, c, w, dtheta):
    """dθ̂_i/dt = Φ_i S_i(x̄_i) S_i - η_i Φ_i (θ̂_i - θ̂_i^0)."""
    nx, N = int(p[0]), int(p[1])
    t0 = 5 + 2 * nx + N * nx + N
    theta0 = p[t0:t0 + N]
    gain = p[t0 + N:]
    _kernel_theta_rate(w[:N], u[nx], p[4], theta, theta0, gain, p[3] != 0.0,
                       w[N:2 * N], dtheta)


def _rbf_pack(params, *, basis, keys):
    Phi_key, eta_key, theta0_key = keys
    gain = np.asarray(params[Phi_key], dtype=float)
    theta0 = np.asarray(params[theta0_key], dtype=float).reshape(-1)
    N = basis.size
    head = [basis.n_inputs, N, float(basis.normalize), float(gain.ndim > 0),
            params[eta_key]]
    return np.concatenate((head, basis.lower, basis.upper,
                           basis.centers.reshape(-1), basis.inv_widths,
                           np.broadcast_to(theta0, (N,)), gain.reshape(-1)))


def _rbf_scratch(params, *, keys, size):
    return size * (2 if np.ndim(params[keys[0]]) > 0 else 1)


def _theta0(name, value, size):
    """θ̂_i^0: a finite scalar (filling N entries) or N entries."""
    if np.ndim(value) == 0:
        return np.full(size, finite_float(name, value))
    array = np.array(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name} must be a number or a vector of {size} "
                         f"entries (one per centre); got shape "
                         f"{array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got {array.tolist()}")
    return array


def _rbf_validate(params, *, keys, size):
    Phi_key, eta_key, theta0_key = keys
    spd_gain(Phi_key, params[Phi_key], size)
    positive_float(eta_key, params[eta_key])
    _theta0(theta0_key, params[theta0_key], size)


def rbf_approximator(centers, width, Phi, eta, theta0, *, n_inputs=None,
                     normalize=False, step=None, **kwargs):
    """Adaptive RBF network f̂_i = θ̂_iᵀ S_i(x̄_i) of step i.

    The Gaussian RBF network of the standard adaptive neural design (Ge &
    Wang 2002) with the σ-modified law of the fuzzy approximator
    (16)/(30)/(42), the regressor S_i(x̄_i) in place of ξ_i(x̄_i)::

        s_k(x̄_i)  = exp(-‖x̄_i - c_k‖² / w_k²)     (÷ Σ_l s_l if normalize)
        dθ̂_i/dt  = Φ_i S_i(x̄_i) S_i - η_i Φ_i (θ̂_i - θ̂_i^0)
        f̂_i      = θ̂_iᵀ S_i(x̄_i)

    Signals, states and parameter keys are those of `fuzzy_approximator`
    of step i, so the block takes its place in `adsc_closed_loop`.

    ============  ===========================  ==========================
    signal        names (step i)               meaning
    ============  ===========================  ==========================
    inputs        ``x1 .. xi``, ``Si``         x̄_i and the surface S_i
    outputs       ``fi_hat``                   the estimate f̂_i
    states        ``thetai[0] .. [N-1]``       θ̂_i, one weight a centre
    params        ``Phii``, ``etai``,          Φ_i, η_i, θ̂_i^0 (read at
                  ``thetai_0``                 call time)
    ============  ===========================  ==========================

    Parameters
    ----------
    centers : array_like
        An (N, i) array of centres, or a 1-D sequence of levels whose
        full grid over the `n_inputs` inputs gives N = m**i centres (the
        fuzzy rule grid: the same number of weights as the fuzzy system).
    width : float or array_like
        Width w > 0 of every centre, or N widths.
    Phi : float or array_like
        Adaptation gain Φ_i: a positive scalar (Φ_i = Phi·I) or a
        symmetric positive definite N x N matrix.
    eta : float
        σ-modification gain η_i > 0.
    theta0 : float or array_like
        θ̂_i^0, the vector the leak pulls toward (a scalar fills it).
    n_inputs : int, optional
        Number of x inputs (default: the columns of `centers`; with 1-D
        `centers`, `step`).
    normalize : bool, optional
        Normalized RBF network (default False: plain Gaussians).
    step : int, optional
        Step index i of the signal names (default `n_inputs`).
    **kwargs
        `name`, `inputs`, `outputs`, `states` and other keywords of
        `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        With a compiled kernel, for ``engine='numba'``; its attribute
        ``basis`` is the `RBFBasis` (not kept by `Block.rename_params`).

    Raises
    ------
    ValueError, TypeError
        Bad centres (non-finite, empty, wrong shape), widths (<= 0),
        gains (Φ_i not positive or not SPD, η_i <= 0) or θ̂_i^0 (not N
        entries), naming the argument.

    Examples
    --------
    >>> net = rbf_approximator([-4, -2, 0, 2, 4], 1.5, Phi=85, eta=1e-3,
    ...                        theta0=0.025, n_inputs=1)
    >>> net.input_labels, net.output_labels, net.nstates
    (['x1', 'S1'], ['f1_hat'], 5)
    >>> sorted(net.params)
    ['Phi1', 'eta1', 'theta1_0']
    >>> f = net.output(0, net.nstates * [0.0], [1e300, 0.0])[0]
    >>> float(f)
    0.0
    """
    if n_inputs is None and np.ndim(centers) == 1 and step is not None:
        n_inputs = step
    basis = RBFBasis(centers, width, n_inputs, normalize)
    nx, size = basis.n_inputs, basis.size
    i = nx if step is None else _step_index(step, nx)
    keys = (param_name('Phi', i), param_name('eta', i),
            param_name('theta0', i))
    defaults = dict(zip(keys, (spd_gain("Phi", Phi, size),
                               positive_float("eta", eta),
                               _theta0("theta0", theta0, size))))
    xs = [x_name(j) for j in range(1, nx + 1)]
    kwargs.setdefault('name', f'approx{i}')
    kwargs.setdefault('inputs', xs + [surface_name(i)])
    kwargs.setdefault('outputs', [fhat_name(i)])
    kwargs.setdefault('states', [theta_name(i, k) for k in range(size)])
    kwargs['params'] = {**defaults, **kwargs.get('params', {})}
    law = _Network(basis, keys)
    return Block(law.update, law.output,
                 feedthrough=kwargs['inputs'][:nx],   # f̂_i: x̄_i, not S_i
                 validate=partial(_rbf_validate, keys=keys, size=size),
                 kernel=Kernel(_rbf_kernel_output, _rbf_kernel_update,
                               partial(_rbf_pack, basis=basis, keys=keys),
                               scratch=partial(_rbf_scratch, keys=keys,
                                               size=size)),
                 **kwargs)


def _step_index(step, n_inputs):
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) \
            or step < n_inputs:
        raise ValueError(f"step must be an integer >= {n_inputs} (the "
                         f"network's inputs); got {step!r}")
    return int(step)


def rbf_approximators(design, *, centers=None, width=None, normalize=False):
    """RBF networks for every approximated step of `design`.

    Step i gets `rbf_approximator` with the design's Φ_i, η_i, θ̂_i^0
    and, by default, the centres of the fuzzy rule grid (the design's
    membership centres over x̄_i: as many weights as the fuzzy system)
    and its width; pass the list as ``approximators=`` of
    `adsc_closed_loop`.

    Parameters
    ----------
    design : ADSCDesign
    centers : array_like or sequence, optional
        Levels of the grid of every step (1-D), or one (N_i, i) array per
        approximated step.
    width : float or sequence, optional
        One width for every step (default ``design.width``), or one entry
        (a width or N_i widths) per approximated step.
    normalize : bool, optional
        Normalized networks (default False).

    Returns
    -------
    list of Block

    Examples
    --------
    >>> import adsc_control as ac
    >>> case = ac.paper_case(1)
    >>> nets = rbf_approximators(case.design)
    >>> [net.nstates for net in nets]
    [5, 25, 125]
    >>> loop = ac.adsc_closed_loop(case.plant, case.fault, case.reference,
    ...                            case.design, approximators=nets)
    >>> loop.state_labels == case.closed_loop.state_labels
    True
    """
    from .design import ADSCDesign
    if not isinstance(design, ADSCDesign):
        raise TypeError(f"design must be an ADSCDesign (see adsc_design); "
                        f"got {design!r}")
    steps = design.approximated_steps
    if centers is None:
        centers = design.centers
    if np.ndim(centers) == 1 and not (
            isinstance(centers, (list, tuple)) and centers
            and np.ndim(centers[0]) == 2):
        per_step = [centers] * len(steps)
    else:
        per_step = list(centers)
        if len(per_step) != len(steps):
            raise ValueError(f"centers must be 1-D levels or hold one "
                             f"array per approximated step {steps}; got "
                             f"{len(per_step)}")
    if width is None:
        width = design.width
    if np.ndim(width) == 0:
        widths = [width] * len(steps)
    else:
        widths = list(width)
        if len(widths) != len(steps):
            raise ValueError(f"width must be a number or hold one entry per "
                             f"approximated step {steps}; got "
                             f"{len(widths)}")
    nets = []
    for i, c, w in zip(steps, per_step, widths):
        size = RBFBasis(c, w, i).size
        Phi, theta0 = design.Phi[i - 1], design.theta0[i - 1]
        nets.append(rbf_approximator(
            c, w, _resized(f"Phi[{i - 1}]", Phi, size, matrix=True),
            design.eta[i - 1], _resized(f"theta0[{i - 1}]", theta0, size),
            n_inputs=i, normalize=normalize, step=i))
    return nets


def _resized(name, value, size, matrix=False):
    """A design's Φ_i or θ̂_i^0 resized to a network of `size` weights.

    As it is if it fits, else its one value (of a multiple of I, of a
    constant vector)."""
    if np.ndim(value) == 0:
        return value
    value = np.asarray(value, dtype=float)
    if value.shape[0] == size:
        return value
    first = float(value.flat[0])
    uniform = np.array_equal(value, first * np.eye(value.shape[0])) \
        if matrix else bool(np.all(value == first))
    if not uniform:
        raise ValueError(f"design {name} has {value.shape[0]} entries per "
                         f"axis, not one per centre ({size}), and is not "
                         f"uniform; give the networks the fuzzy grid's "
                         f"size or a design with a scalar {name}")
    return first


# -- Case 1 with neural networks ----------------------------------------------

def case1_with_rbf(*, normalize=False, engine='numba',
                   tolerance='converged', window=(10.0, 20.0),
                   centers=None, width=None, **overrides):
    """Case 1 with RBF networks in place of the fuzzy systems.

    Runs `adsc_control.paper_case` (1, `overrides`) twice, once as built
    (fuzzy approximators) and once with `rbf_approximators` of its design
    (by default on the fuzzy rule grid, 5, 25 and 125 centres of width
    1.5), at the same tolerance and initial state (θ̂_i(0) = θ̂_i^0), and
    takes the figures with `adsc_control.metrics.case_metrics`.

    Parameters
    ----------
    normalize : bool, optional
        Normalized networks (default False: plain Gaussian RBFs).
    engine : {'numba', 'python'}, optional
        Engine of both runs.
    tolerance : {'converged', 'scipy'}, optional
        Solver tolerances (`adsc_control.cases.TOLERANCES`).
    window : (float, float), optional
        Window of the max|e| and RMS e figures (default [10, 20] s).
    centers, width : optional
        As in `rbf_approximators`.
    **overrides
        Passed to `paper_case` (``t_final``, ``tau``, ...).

    Returns
    -------
    dict
        ``'fuzzy'`` and ``'rbf'``: each a dict with ``max_abs_e`` and
        ``rms_e`` on `window`, ``rhs_evaluations``, ``metrics`` (the whole
        `case_metrics`) and ``response``; ``'ratio'``: RBF max|e| over
        fuzzy max|e|.

    Examples
    --------
    A short run (the comparison of the docs is ``case1_with_rbf()``, the
    converged 20 s on the compiled engine):

    >>> out = case1_with_rbf(engine='python', tolerance='scipy',
    ...                      t_final=0.5, window=(0.0, 0.5))
    >>> sorted(out), out['rbf']['metrics']['success']
    (['fuzzy', 'ratio', 'rbf'], True)
    """
    from .cases import paper_case
    from .closed_loop import adsc_closed_loop, state_vector
    from .metrics import case_metrics

    case = paper_case(1, **overrides)
    nets = rbf_approximators(case.design, centers=centers, width=width,
                             normalize=normalize)
    loop = adsc_closed_loop(case.plant, case.fault, case.reference,
                            case.design, approximators=nets,
                            name='adsc_rbf')
    labels = list(case.closed_loop.state_labels)
    values = dict(zip(labels, case.initial_state))
    x0 = state_vector(loop, **{s: values[s] for s in loop.state_labels
                               if s in values})
    rbf_case = dataclasses.replace(case, closed_loop=loop, initial_state=x0)
    window = (float(window[0]), float(window[1]))
    out = {}
    for label, run in (('fuzzy', case), ('rbf', rbf_case)):
        resp = run.simulate(tolerance=tolerance, engine=engine)
        figures = case_metrics(resp, windows=[window])
        out[label] = dict(max_abs_e=figures['windows'][0]['max_abs_e'],
                          rms_e=figures['windows'][0]['rms_e'],
                          rhs_evaluations=int(resp.rhs_evaluations),
                          metrics=figures, response=resp)
    out['ratio'] = out['rbf']['max_abs_e'] / out['fuzzy']['max_abs_e']
    return out
