"""Code generated from sympy expressions: Python, and numba kernels.

`generate(name, args, exprs)` eliminates common subexpressions
(`sympy.cse`), prints each assignment with sympy's `PythonCodePrinter`
(``math.sin``, ``math.tanh``, ...) and compiles the source once. The
result, a `GeneratedFunction`, keeps its source: it pickles by it and
recompiles on the other side, so blocks that hold one pickle too (a
function made by `sympy.lambdify` does not).

`kernel_source` prints the *same* eliminated expressions as the body of
a block kernel (`adsc_control.blocks.Kernel`) for ``engine='numba'``,
and `kernel_module` writes such source to the engine's cache directory
and imports it, so that numba can compile it and keep the compiled code
on disk beside it (numba caches only functions that live in a file).
A `GeneratedBlock` makes its kernel from such source when an engine
first asks for it, and pickles without it (by its Python source).
"""

import hashlib
import importlib.util
import math
import sys
import threading
import time

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..blocks import Block

__all__ = ['GeneratedFunction', 'generate', 'eliminate', 'count_ops',
           'function_source', 'kernel_source', 'kernel_module',
           'GeneratedBlock']


class GeneratedFunction:
    """A function compiled from generated Python source.

    Attributes
    ----------
    name : str
        The function's name.
    args : tuple of str
        Its positional arguments.
    source : str
        The generated source (one ``def``).
    seconds : float
        How long generating it took (0 when rebuilt, e.g. unpickled).
    ops : int or None
        `sympy.count_ops` of the code after common-subexpression
        elimination: of every assignment and every returned expression
        (None when not counted).
    """

    def __init__(self, name, args, source, seconds=0.0, ops=None):
        self.name, self.args, self.source = name, tuple(args), source
        self.seconds, self.ops = seconds, ops
        namespace = {'math': math}
        exec(compile(source, f'<generated {name}>', 'exec'), namespace)
        self._fn = namespace[name]

    def __call__(self, *args):
        return self._fn(*args)

    def __reduce__(self):
        return (GeneratedFunction, (self.name, self.args, self.source, 0.0,
                                    self.ops))

    def __repr__(self):
        lines = self.source.count('\n')
        return (f"GeneratedFunction({self.name!r}, {len(self.args)} "
                f"arguments, {lines} lines)")


class _Printer(PythonCodePrinter):
    """sympy's Python printer with ``math.`` functions, no mpmath."""

    def __init__(self):
        super().__init__({'fully_qualified_modules': True,
                          'standard': 'python3'})


def _as_list(exprs):
    single = isinstance(exprs, sp.Basic) or not isinstance(
        exprs, (list, tuple))
    return single, ([sp.sympify(exprs)] if single
                    else [sp.sympify(e) for e in exprs])


def eliminate(args, exprs):
    """Common subexpressions of `exprs` eliminated, printed as Python.

    Parameters
    ----------
    args : sequence of sympy.Symbol
        The symbols the expressions read (printed as identifiers).
    exprs : sequence of sympy.Expr

    Returns
    -------
    (names, assignments, values, pieces)
        The printed argument names, the lines ``_t0 = ...`` of the
        temporaries, the printed values of `exprs`, and the eliminated
        expressions themselves (for `count_ops`).
    """
    printer = _Printer()
    names = [printer.doprint(a) for a in args]
    for a, printed in zip(args, names):
        if not printed.isidentifier():
            raise ValueError(f"args must be plain symbols; {a!r} prints as "
                             f"{printed!r}")
    temps = sp.numbered_symbols('_t')
    replacements, reduced = sp.cse(list(exprs), symbols=temps)
    assignments = [f"{printer.doprint(s)} = {printer.doprint(v)}"
                   for s, v in replacements]
    values = [printer.doprint(e) for e in reduced]
    return names, assignments, values, [v for _, v in replacements] + \
        list(reduced)


def count_ops(pieces):
    """`sympy.count_ops` summed over eliminated expressions."""
    return int(sum(sp.count_ops(e) for e in pieces))


def generate(name, args, exprs, count=False):
    """Compile sympy expressions into one Python function.

    Parameters
    ----------
    name : str
        Name of the generated function (an identifier).
    args : sequence of sympy.Symbol
        Its positional arguments, in order.
    exprs : sympy.Expr or sequence of sympy.Expr
        What it returns: one value, or a tuple of values.
    count : bool, optional
        Count the operations of the eliminated code (`GeneratedFunction.
        ops`; not part of ``seconds``).

    Returns
    -------
    GeneratedFunction
        With ``seconds``, the time spent on elimination, printing and
        compiling.

    Examples
    --------
    >>> x, y = sp.symbols('x y')
    >>> f = generate('f', [x, y], [sp.sin(x) * y, sp.sin(x) + y],
    ...              count=True)
    >>> [round(v, 6) for v in f(0.5, 2.0)], f.ops
    ([0.958851, 2.479426], 3)
    """
    if not str(name).isidentifier():
        raise ValueError(f"name must be an identifier; got {name!r}")
    single, exprs = _as_list(exprs)
    start = time.perf_counter()
    eliminated = eliminate(args, exprs)
    return GeneratedFunction(name, eliminated[0],
                             function_source(name, eliminated, single),
                             seconds=time.perf_counter() - start,
                             ops=count_ops(eliminated[3]) if count else None)


def function_source(name, eliminated, single=False):
    """The ``def`` of a Python function returning eliminated values.

    `eliminated` is what `eliminate` returns; the function returns the
    one value (`single`) or a tuple of them.
    """
    names, assignments, values, _ = eliminated
    lines = [f"def {name}({', '.join(names)}):"]
    lines += [f"    {a}" for a in assignments]
    if single:
        lines.append(f"    return {values[0]}")
    else:
        lines.append(f"    return ({', '.join(values)},)")
    return "\n".join(lines) + "\n"


def kernel_source(name, eliminated, sources, tail, doc=''):
    """A block kernel's ``def`` computing eliminated expressions.

    Parameters
    ----------
    name : str
        The kernel's name.
    eliminated : tuple
        What `eliminate` returns (the same temporaries as the Python
        function `function_source` prints from it).
    sources : sequence of str
        Where each argument is read, in the kernel's arrays: ``'u[0]'``,
        ``'p[3]'``, ``'t'``.
    tail : sequence of str
        The kernel's last lines (without indent), which read the values
        as locals ``r0, r1, ...``, e.g. ``'y[0] = r0'``.
    doc : str, optional
        The kernel's docstring.

    Returns
    -------
    str
        One ``def name(t, x, u, p, c, w, y):`` (the signature of an
        output kernel).
    """
    names, assignments, values, _ = eliminated
    if len(sources) != len(names):
        raise ValueError(f"sources must give one place per argument "
                         f"({len(names)}); got {len(sources)}")
    lines = [f"def {name}(t, x, u, p, c, w, y):"]
    if doc:
        lines.append(f'    """{doc}"""')
    lines += [f"    {n} = {s}" for n, s in zip(names, sources) if n != s]
    lines += [f"    {a}" for a in assignments]
    lines += [f"    r{k} = {v}" for k, v in enumerate(values)]
    lines += [f"    {line}" for line in tail]
    return "\n".join(lines) + "\n"


_MODULES = {}
_LOCK = threading.Lock()


def kernel_module(source):
    """The module of generated kernel `source`, written and imported.

    The file is ``adsc_baseline_<hash>.py`` in the engine's cache
    directory (`adsc_control.engines.cache.store`, which never rewrites
    a file, as numba's cache wants); it is imported once per process.
    """
    from ..engines.cache import store
    text = '"""Kernels generated by adsc_control.baselines."""\n\n' \
        'import math\n\n\n' + source
    digest = hashlib.sha256(text.encode()).hexdigest()[:24]
    with _LOCK:
        module = _MODULES.get(digest)
        if module is not None:
            return module
        path = store(f'adsc_baseline_{digest}.py', text)
        name = f'adsc_control_baseline_{digest}'
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        # from the text, as the engine does: no .pyc to go stale
        exec(compile(text, path, 'exec'), module.__dict__)
        _MODULES[digest] = module
        return module


class GeneratedBlock(Block):
    """A `Block` whose kernel is generated when an engine asks for it.

    Parameters
    ----------
    updfcn, outfcn
        As `Block`.
    kernel_factory : callable
        ``kernel_factory() -> Kernel``, picklable (e.g. a
        `functools.partial` of a module-level function of the source).
    **kwargs
        Keywords of `Block`.

    Notes
    -----
    Its kernel's functions live in a module made at run time
    (`kernel_module`), which another process does not have: the block
    pickles without its kernel, and makes it again where it is needed.
    """

    def __init__(self, updfcn, outfcn, *, kernel_factory, **kwargs):
        if not callable(kernel_factory):
            raise TypeError(f"kernel_factory must be callable; got "
                            f"{kernel_factory!r}")
        super().__init__(updfcn, outfcn, **kwargs)
        self._kernel_factory = kernel_factory

    @property
    def kernel(self):
        """The compiled kernel, made from its source on first use."""
        if self._kernel is None:
            self._kernel = self._kernel_factory()
        return self._kernel

    def __getstate__(self):
        state = dict(self.__dict__)
        state['_kernel'] = None
        return state
