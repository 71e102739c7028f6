"""Backstepping of a known model, generated with sympy.

Classical backstepping (Krstić, Kanellakopoulos and Kokotović, *Nonlinear
and Adaptive Control Design*, Wiley 1995, ch. 2) for the model (1) with
known f_i and no uncertainty::

    z_1 = x_1 - y_d
    α_1 = -c_1 z_1 - f_1 + dy_d/dt
    z_i = x_i - α_(i-1)                                   i = 2..n
    α_i = -c_i z_i - z_(i-1) - f_i + dα_(i-1)/dt
    u   = α_n / b

with dα_(i-1)/dt = Σ_j ∂α_(i-1)/∂x_j (x_(j+1) + f_j)
+ Σ_k ∂α_(i-1)/∂y_d^(k) y_d^(k+1), formed analytically. Then
dz/dt = -diag(c) z + (skew-symmetric coupling), V = |z|²/2 and
dV/dt = -Σ c_i z_i²: exact exponential tracking. Each α_i carries the
derivatives of all the earlier ones: the size of u grows geometrically
with n (the "explosion of complexity" that DSC avoids, the paper's
motivation). `complexity_table` measures it.

The derivation is done once with sympy, common subexpressions are
eliminated and the law is generated twice from the same eliminated
expressions (`adsc_control.baselines.codegen`): as Python source into
the block, which pickles by it, and as the block's numba `Kernel`
(written to the engine's cache directory when ``engine='numba'`` first
asks for it). `complexity_table` (`adsc_control.baselines.complexity`)
measures the explosion.
"""

import dataclasses
import timeit
from functools import partial

import sympy as sp

from .._validate import positive_float, sequence, finite_float
from ..blocks import Block, Kernel, surface_name, virtual_name, x_name
from ..plant import strict_feedback_plant
from ._common import positive_int, reference_derivative_name
from .codegen import (GeneratedBlock, GeneratedFunction, count_ops,
                      eliminate, function_source, generate, kernel_module,
                      kernel_source)

__all__ = ['StrictFeedbackModel', 'strict_feedback_model', 'chain_model',
           'BacksteppingLaw', 'backstepping_law', 'backstepping_controller',
           'reference_derivatives', 'sympy_reference', 'T']

#: The time symbol of references given as sympy expressions.
T = sp.Symbol('t', real=True)


# -- the model ----------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class StrictFeedbackModel:
    """A known strict-feedback model (1), f_i as sympy expressions.

    Build it with `strict_feedback_model`.

    Attributes
    ----------
    f : tuple of sympy.Expr
        f_1..f_n, f_i in the symbols x_1..x_i only.
    b : float
        Input gain: dx_n/dt = b v + f_n.
    x : tuple of sympy.Symbol
        The state symbols x_1..x_n.
    """

    f: tuple
    b: float
    x: tuple

    @property
    def n(self):
        """Order n."""
        return len(self.f)

    def plant(self, delta=None, **kwargs):
        """The model as a `strict_feedback_plant` block (generated f_i).

        Parameters
        ----------
        delta : callable, optional
            Δ_n(t, x), the uncertain term the model does not know.
        **kwargs
            Keywords of `strict_feedback_plant`.
        """
        funcs = []
        for i, fi in enumerate(self.f):
            gen = generate(f'f{i + 1}', self.x[:i + 1], fi)
            funcs.append(partial(_call_xbar, gen))
        return strict_feedback_plant(funcs, delta=delta, b=self.b, **kwargs)


def _call_xbar(fn, t, xbar):
    return fn(*[float(v) for v in xbar])


def strict_feedback_model(f, b=1.0):
    """Check a known strict-feedback model and return it.

    Parameters
    ----------
    f : sequence of (sympy.Expr, str or number)
        f_1..f_n in the symbols ``x1..xn`` (a str is parsed by sympy);
        f_i may depend on x_1..x_i only (strict feedback).
    b : float, optional
        Input gain, nonzero (default 1).

    Returns
    -------
    StrictFeedbackModel

    Examples
    --------
    >>> m = strict_feedback_model(['2*x1**2*sin(x1)', 'x1*x2'])
    >>> m.n, m.f[1]
    (2, x1*x2)
    """
    if isinstance(f, (str, bytes)) or not isinstance(f, (list, tuple)):
        raise TypeError(f"f must be a sequence of n expressions f_i(x1..xi); "
                        f"got {f!r}")
    n = len(f)
    if n < 1:
        raise ValueError("f must hold at least one expression; got []")
    x = sp.symbols(f'x1:{n + 1}', real=True)
    local = {str(s): s for s in x}
    exprs = []
    for i, fi in enumerate(f):
        try:
            e = sp.sympify(fi, locals=local)
        except (sp.SympifyError, TypeError, SyntaxError) as exc:
            raise TypeError(f"f[{i}] must be a sympy expression in x1..x{n}; "
                            f"got {fi!r}") from exc
        if not isinstance(e, sp.Expr):
            raise TypeError(f"f[{i}] must be a sympy expression in "
                            f"x1..x{n}; got {fi!r}")
        e = e.xreplace({sp.Symbol(str(s)): s for s in x})
        extra = sorted(str(s) for s in e.free_symbols if s not in x[:i + 1])
        if extra:
            raise ValueError(f"f[{i}] (f_{i + 1}) may depend on x1..x{i + 1} "
                             f"only (strict feedback); got {fi!r}, which has "
                             f"{extra}")
        exprs.append(e)
    b = finite_float("b", b)
    if b == 0:
        raise ValueError("b must be nonzero; got 0.0")
    return StrictFeedbackModel(f=tuple(exprs), b=b, x=x)


def chain_model(n):
    """The family of (61) for any order n >= 1 (Case 1's at n = 3).

    ::

        f_1 = 2 x_1² sin x_1
        f_i = x_(i-1)² + x_1 x_i + x_i cos x_(i-1)     i even
        f_i = x_(i-1)² + x_1 x_i + x_i sin x_(i-1)     i odd, i >= 3

    Examples
    --------
    >>> chain_model(3).f[2]
    x1*x3 + x2**2 + x3*sin(x2)
    """
    n = positive_int("n", n)
    x = sp.symbols(f'x1:{n + 1}', real=True)
    f = [2 * x[0] ** 2 * sp.sin(x[0])]
    for i in range(2, n + 1):
        trig = sp.cos if i % 2 == 0 else sp.sin
        f.append(x[i - 2] ** 2 + x[0] * x[i - 1] + x[i - 1] * trig(x[i - 2]))
    return StrictFeedbackModel(f=tuple(f), b=1.0, x=x)


# -- the law ------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class BacksteppingLaw:
    """Backstepping law of a known model, derived and generated.

    Attributes
    ----------
    model : StrictFeedbackModel
    z : tuple of sympy.Expr
        Error coordinates z_1..z_n.
    alpha : tuple of sympy.Expr
        α_1..α_n (α_n = b u).
    u : sympy.Expr
        The control law u = α_n / b0.
    args : tuple of sympy.Symbol
        x_1..x_n, y_d, dy_d/dt, ..., d^n y_d/dt^n, c_1..c_n, b0: the
        arguments of `function`.
    function : GeneratedFunction
        Returns (z_1..z_n, α_1..α_n) at the arguments.
    derive_seconds, generate_seconds : float
        Time of the symbolic derivation and of the code generation.
    kernel : str
        The source of the numba output kernel: the same eliminated
        expressions as `function`, read from the block's input and
        parameters, written as the block's outputs.
    """

    model: StrictFeedbackModel
    z: tuple
    alpha: tuple
    u: sp.Expr
    args: tuple
    function: GeneratedFunction
    derive_seconds: float
    generate_seconds: float
    kernel: str = ''

    @property
    def n(self):
        """Order n."""
        return self.model.n

    def count_ops(self):
        """Size of u: `sympy.count_ops` of the expression tree."""
        return int(sp.count_ops(self.u))


def _reference_symbols(n):
    return sp.symbols([reference_derivative_name(k) for k in range(n + 1)],
                      real=True)


def _derive(model):
    """(z, α, u, args) of the backstepping law, symbolically."""
    n, x, f = model.n, model.x, model.f
    yd = _reference_symbols(n)
    c = sp.symbols(f'c1:{n + 1}', positive=True)
    b0 = sp.Symbol('b0', real=True, nonzero=True)
    z = [x[0] - yd[0]]
    alpha = [-c[0] * z[0] - f[0] + yd[1]]
    for i in range(2, n + 1):
        a = alpha[-1]
        # one Add of all the terms: summing them one by one re-flattens
        # a growing Add each time (the same expression, slower)
        terms = [sp.diff(a, x[j]) * (x[j + 1] + f[j]) for j in range(i - 1)]
        terms += [sp.diff(a, yd[k]) * yd[k + 1] for k in range(i)]
        da = sp.Add(*terms)
        z.append(x[i - 1] - a)
        alpha.append(-c[i - 1] * z[-1] - z[-2] - f[i - 1] + da)
    u = alpha[-1] / b0
    return tuple(z), tuple(alpha), u, tuple(x) + tuple(yd) + tuple(c) + (b0,)


def backstepping_law(model, count=False):
    """Derive the backstepping law of `model` and generate its code.

    Parameters
    ----------
    model : StrictFeedbackModel
        From `strict_feedback_model` or `chain_model`.
    count : bool, optional
        Count the operations of the eliminated code (``function.ops``).

    Returns
    -------
    BacksteppingLaw

    Examples
    --------
    >>> law = backstepping_law(strict_feedback_model(['0', '0']))
    >>> b0 = law.args[-1]
    >>> sp.expand(law.u * b0)          # a double integrator
    -c1*c2*x1 + c1*c2*yd + c1*dyd - c1*x2 + c2*dyd - c2*x2 + d2yd - x1 + yd
    """
    if not isinstance(model, StrictFeedbackModel):
        raise TypeError(f"model must be a StrictFeedbackModel (see "
                        f"strict_feedback_model); got {model!r}")
    start = timeit.default_timer()
    z, alpha, u, args = _derive(model)
    derived = timeit.default_timer() - start
    n = model.n
    name = f'backstepping{n}'
    start = timeit.default_timer()
    eliminated = eliminate(args, list(z) + list(alpha))
    source = function_source(name, eliminated)
    # the kernel: arguments from u = (x_1..x_n, y_d..y_d^(n)) and
    # p = (c_1..c_n, b0); outputs as `_bs_output`
    sources = ([f'u[{k}]' for k in range(2 * n + 1)]
               + [f'p[{k}]' for k in range(n + 1)])
    tail = ([f'y[{k}] = r{k}' for k in range(2 * n - 1)]
            + [f'y[{2 * n - 1}] = -r{2 * n - 1}',
               f'y[{2 * n}] = r{2 * n - 1} / b0',
               f'y[{2 * n + 1}] = 1.0 / b0'])
    kernel = kernel_source(
        f'{name}_kernel_output', eliminated, sources, tail,
        doc=f'z_1..z_{n}, alpha_1..alpha_{n - 1}, -alpha_{n}, '
            f'u = alpha_{n} / b0, 1 / b0: backstepping of order {n}.')
    fn = GeneratedFunction(name, eliminated[0], source,
                           seconds=timeit.default_timer() - start,
                           ops=count_ops(eliminated[3]) if count else None)
    return BacksteppingLaw(model=model, z=z, alpha=alpha, u=u, args=args,
                           function=fn, derive_seconds=derived,
                           generate_seconds=fn.seconds, kernel=kernel)


def _bs_output(t, x, u, params, *, law, n, keys):
    """z_1..z_n, α_1..α_(n-1), -α_n, u = α_n / b0, 1/b0."""
    b0 = params['b0']
    values = law(*[float(v) for v in u], *[params[k] for k in keys], b0)
    z, alpha = list(values[:n]), list(values[n:])
    an = alpha[-1]
    return z + alpha[:-1] + [-an, an / b0, 1.0 / b0]


def _bs_pack(params, *, keys):
    # p = [c_1..c_n, b0]
    return [params[k] for k in keys] + [params['b0']]


def _generated_kernel(source, name, pack=None):
    """The `Kernel` of a stateless block whose output kernel is the
    generated function `name` of `source`."""
    module = kernel_module(source)
    return Kernel(getattr(module, name), None, pack)


def _bs_validate(params, *, keys):
    for k in keys:
        positive_float(k, params[k])
    b0 = finite_float('b0', params['b0'])
    if b0 == 0:
        raise ValueError("b0 must be nonzero; got 0.0")


def backstepping_controller(law, c, **kwargs):
    """Backstepping law of a known model as a controller block.

    Drops into `adsc_closed_loop` in place of `adsc_controller`; the
    signals of the diagram then mean::

        S_i        z_i, the backstepping errors (S_1 = e = x_1 - y_d)
        psi(i+1)d  α_i, the exact virtual controls (i = 1..n-1)
        alpha      -α_n, so that u = -delta_hat * alpha as in (41)
        u          α_n / b0
        delta_hat  1 / b0: the known inverse gain, never adapted

    It needs the reference's derivatives up to order n: the inputs
    ``d2yd..dnyd`` come from `reference_derivatives` (give it to
    `adsc_closed_loop` in `extra`). It reads no filter and no f̂_i.

    ==========  =========================================  ==============
    signal      names                                      meaning
    ==========  =========================================  ==============
    inputs      ``x1..xn``, ``yd``, ``dyd``, ``d2yd..``    state, y_d^(k)
    outputs     ``S1..Sn``, ``psi2d..psind``, ``alpha``,   as above
                ``u``, ``delta_hat``
    states      (none)
    ==========  =========================================  ==============

    Parameters
    ----------
    law : BacksteppingLaw or StrictFeedbackModel
        The derived law (a model is derived here).
    c : sequence of n floats
        Gains c_i > 0 (the parameters ``c1..cn``).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    GeneratedBlock
        Parameters ``c1..cn`` and ``b0`` (the model's b), read at call
        time (data for the kernel too). Its kernel is the law generated
        for numba from the same eliminated expressions.

    Examples
    --------
    >>> ctrl = backstepping_controller(chain_model(2), c=[2.0, 2.0])
    >>> ctrl.input_labels
    ['x1', 'x2', 'yd', 'dyd', 'd2yd']
    >>> ctrl.output_labels
    ['S1', 'S2', 'psi2d', 'alpha', 'u', 'delta_hat']
    """
    if isinstance(law, StrictFeedbackModel):
        law = backstepping_law(law)
    if not isinstance(law, BacksteppingLaw):
        raise TypeError(f"law must be a BacksteppingLaw or a "
                        f"StrictFeedbackModel; got {law!r}")
    n = law.n
    c = sequence("c", c, n, positive_float)
    keys = tuple(f'c{i}' for i in range(1, n + 1))
    kwargs.setdefault('name', 'controller')
    kwargs.setdefault('inputs', [x_name(i) for i in range(1, n + 1)]
                      + [reference_derivative_name(k)
                         for k in range(n + 1)])
    kwargs.setdefault('outputs', [surface_name(i) for i in range(1, n + 1)]
                      + [virtual_name(i) for i in range(2, n + 1)]
                      + ['alpha', 'u', 'delta_hat'])
    kwargs['params'] = {**dict(zip(keys, c)), 'b0': law.model.b,
                        **kwargs.get('params', {})}
    factory = partial(_generated_kernel, law.kernel,
                      f'backstepping{n}_kernel_output',
                      partial(_bs_pack, keys=keys))
    return GeneratedBlock(
        None, partial(_bs_output, law=law.function, n=n, keys=keys),
        kernel_factory=factory, feedthrough=True,
        validate=partial(_bs_validate, keys=keys), **kwargs)


# -- the reference's derivatives ----------------------------------------------

def _derivatives_output(t, x, u, params, *, funcs):
    return [fn(t) for fn in funcs]


def _derivatives_kernel_output(t, x, u, p, c, w, y):
    """The values c of the block's functions of t, as its outputs."""
    for k in range(y.size):
        y[k] = c[k]


def _time_block(exprs, names, **kwargs):
    """A source block of sympy expressions of t, outputs `names`.

    Python callbacks and numba kernel from the same eliminated
    expressions (one generated function per output in Python).
    """
    funcs = tuple(generate(name, [T], e) for name, e in zip(names, exprs))
    fname = f"{'_'.join(names)}_kernel_output"
    source = kernel_source(fname, eliminate([T], list(exprs)), ['t'],
                           [f'y[{k}] = r{k}' for k in range(len(exprs))],
                           doc=f"{', '.join(names)} at time t.")
    kwargs.setdefault('inputs', 0)
    kwargs.setdefault('outputs', list(names))
    return GeneratedBlock(None, partial(_derivatives_output, funcs=funcs),
                          kernel_factory=partial(_generated_kernel, source,
                                                 fname),
                          feedthrough=False, **kwargs)


def _in_t(name, yd):
    extra = sorted(str(s) for s in yd.free_symbols if s != T)
    if extra:
        raise ValueError(f"{name} must be an expression in t only; got "
                         f"{yd!r}, which has {extra}")


def reference_derivatives(yd, order, **kwargs):
    """Source block of y_d's derivatives of order 2..`order`.

    Backstepping needs y_d up to its n-th derivative; the diagram's
    `reference_signal` gives y_d and dy_d/dt only.

    Parameters
    ----------
    yd : sympy.Expr or sequence of callables
        y_d as an expression in `T` (the symbol ``t``), differentiated
        here (its kernel is generated); or the functions d²y_d/dt² ..
        d^order y_d/dt^order of t (for ``engine='numba'`` they must be
        plain functions numba compiles).
    order : int
        Highest derivative, >= 2 (the plant's order n).
    **kwargs
        `name` and other keywords of `control.NonlinearIOSystem`.

    Returns
    -------
    Block
        No inputs, outputs ``d2yd .. d{order}yd``.

    Examples
    --------
    >>> ref = reference_derivatives(sp.sin(T), 3)
    >>> ref.output_labels, [float(v) for v in ref.output(0.0, [], [])]
    (['d2yd', 'd3yd'], [-0.0, -1.0])
    """
    order = positive_int("order", order, minimum=2)
    kwargs.setdefault('name', 'reference_derivatives')
    names = [reference_derivative_name(k) for k in range(2, order + 1)]
    if isinstance(yd, sp.Basic):
        _in_t("yd", yd)
        return _time_block([sp.diff(yd, T, k) for k in range(2, order + 1)],
                           names, **kwargs)
    if isinstance(yd, (list, tuple)):
        if len(yd) != order - 1:
            raise ValueError(f"yd must hold the {order - 1} functions "
                             f"d2yd..d{order}yd; got {len(yd)}")
        for k, fn in enumerate(yd):
            if not callable(fn):
                raise TypeError(f"yd[{k}] must be callable; got {fn!r}")
        funcs = tuple(yd)
    else:
        raise TypeError(f"yd must be a sympy expression in t or a sequence "
                        f"of callables; got {yd!r}")
    kwargs.setdefault('inputs', 0)
    kwargs.setdefault('outputs', names)
    return Block(None, partial(_derivatives_output, funcs=funcs),
                 feedthrough=False,
                 kernel=Kernel(_derivatives_kernel_output,
                               calls=tuple((fn, 't') for fn in funcs)),
                 **kwargs)


def sympy_reference(yd, order):
    """The reference blocks of one sympy expression of t.

    y_d, dy_d/dt as the diagram's reference block (as
    `reference_signal` makes it, with a generated kernel) and
    `reference_derivatives` of `yd`.

    Returns ``(reference, derivatives)``: the reference block and
    d²y_d/dt²..d^order y_d as a block for `extra` (None when order < 2).

    Examples
    --------
    >>> ref, more = sympy_reference(sp.sin(T), 3)
    >>> ref.output_labels, more.output_labels
    (['yd', 'dyd'], ['d2yd', 'd3yd'])
    """
    if not isinstance(yd, sp.Basic):
        raise TypeError(f"yd must be a sympy expression in t; got {yd!r}")
    order = positive_int("order", order)
    _in_t("yd", yd)
    ref = _time_block([yd, sp.diff(yd, T)], ['yd', 'dyd'], name='reference')
    return ref, (reference_derivatives(yd, order) if order >= 2 else None)


def __getattr__(name):
    # the complexity table moved to its own module; old imports still work
    if name in ('dsc_law_expression', 'ComplexityTable', 'complexity_table'):
        from . import complexity
        return getattr(complexity, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
