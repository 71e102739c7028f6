"""The source of a diagram's compiled right-hand side.

`generate` writes one Python module for a flattened `Diagram` whose
blocks have kernels (`adsc_control.blocks.Kernel`) or plain callbacks.
The module defines one numba function, compiled for
`adsc_control.engines.dopri5.EVAL_SIG` (the solver's one function type):

- ``evaluate(t, x, p, w, derivative)``: every block's outputs (the
  vector Y), block after block in the diagram's topological order, each
  block's input gathered from Y as the diagram's input matrix says; then
  each block's update into w (``derivative > 0``: dx/dt), or the
  system's outputs into w. ``derivative < 0`` (the solver's call at an
  accepted step, whose last stage evaluated the derivative at the same
  (t, x)) copies the system's outputs from the Y of that call: nothing
  is computed again.

One function, not a right-hand side and an output function that call
it: numba links the kernels into every function that calls them, and
LLVM optimises and emits them again for each, so two more functions
cost a new diagram about 0.9 s of its compile (issue 19).

Nothing in it depends on a parameter value: the parameters, the fault
onset and the initial state are data, in the vector ``p`` (see `Layout`)
and in the solver's arguments. What shapes the code is the wiring, the
kernels and the user's functions, which `adsc_control.engines.cache`
hashes to name the file.

The user's functions (a plain block's callbacks, the functions a kernel
calls) are compiled with bounds checks, and, so that an error they raise
can be traced to its block, ``evaluate`` writes the time into region S
of ``p`` and, before each of them, its number (`Layout.callables`); the
kernels run unchecked and untraced.
"""

import ast
import dataclasses
import functools
import inspect
import math
import numbers

import numpy as np

from .._validate import Constant

__all__ = ['LeafSpec', 'Layout', 'Link', 'NumbaCompileError', 'generate',
           'argument_kinds', 'VERSION', 'STATUS']

#: Bumped when the generated code changes shape: old files are not reused.
VERSION = '11'


class NumbaCompileError(TypeError):
    """A block's callable that engine='numba' cannot compile."""


@dataclasses.dataclass
class LeafSpec:
    """One leaf block as the generator sees it.

    Attributes
    ----------
    name : str
        The block's name (for the comments).
    kernel : Kernel or None
        Its kernel; None for a plain block run by its callbacks
        ``updfcn(t, x, u, None)`` and ``outfcn(t, x, u, None)``.
    updfcn, outfcn : callable or None
        The callbacks of a plain block (outfcn None: y = x).
    """

    name: str
    kernel: object = None
    updfcn: object = None
    outfcn: object = None


@dataclasses.dataclass
class Layout:
    """Where things are in ``p``, a compiled diagram's data vector.

    ``p[int(p[r]):int(p[r + 1])]`` is region r: regions 0..L-1 hold each
    block's packed parameters (`Kernel.pack`), L..2L-1 each block's
    scratch w, 2L the block outputs Y, 2L+1 the gathered inputs U,
    2L+2 the values C of the kernels' calls, 2L+3 the status S
    (``STATUS`` entries: the number, counted from 1, of the user's
    function being evaluated, and the time of the evaluation) and
    2L+4+g the region Z_g shared by the kernels of group g
    (`Kernel.shared`).

    Attributes
    ----------
    nleaves, ny, nu, nc : int
        L, and the sizes of Y, U and C.
    constants : list of (int, float)
        Entries of C that are data: the value of a `Constant` call, the
        numbers a `functools.partial` call binds.
    links : dict
        Name in the module -> `Link`: the functions the code calls,
        bound in the module before it runs.
    callables : list of (str, str)
        The user's functions in the order of their numbers in S: (the
        block's name, the function's name, or ``'updfcn'``/``'outfcn'``
        for a plain block's lambda).
    shared : list of list of int
        Per region Z_g after S (``region('shared', g)``), the leaves
        whose kernels share it (`Kernel.shared`).
    """

    nleaves: int
    ny: int
    nu: int
    nc: int
    constants: list
    links: dict
    callables: list = dataclasses.field(default_factory=list)
    shared: list = dataclasses.field(default_factory=list)

    def region(self, kind, k=0):
        """Index of a region: ('params'|'scratch'|'shared', k), 'Y', 'U',
        'C' or 'S'."""
        L = self.nleaves
        return {'params': k, 'scratch': L + k, 'Y': 2 * L, 'U': 2 * L + 1,
                'C': 2 * L + 2, 'S': 2 * L + 3,
                'shared': 2 * L + 4 + k}[kind]


# -- the generator ------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Link:
    """A function the generated code calls.

    Attributes
    ----------
    obj : callable
        The function (a kernel, a user's function or a numba dispatcher).
    role : str
        ``'kernel'`` (compiled and cached on disk by numba) or ``'user'``.
    where : str
        Which block and callable it is, for error messages.
    kinds : tuple of str or None
        Its arguments, 'scalar' or 'array' each (None: a kernel).
    """

    obj: object
    role: str
    where: str
    kinds: tuple = None


class _Names:
    """Unique module-level names for the functions the code calls."""

    def __init__(self):
        self.links, self._by_id = {}, {}

    def bind(self, obj, name, role, where='', kinds=None):
        key = (id(obj), role, kinds)
        if key in self._by_id:
            return self._by_id[key]
        base, k = name, 2
        while name in self.links:
            name, k = f'{base}_{k}', k + 1
        self.links[name] = Link(obj, role, where, kinds)
        self._by_id[key] = name
        return name


_CALLBACK = ('scalar', 'array', 'array', 'none')

#: Entries of region S: the number of the user's function under way (0:
#: none), and the time of the evaluation.
STATUS = 2


def _builtin(fn):
    """``'math.sin'`` for a math function or numpy ufunc, else None."""
    name = getattr(fn, '__name__', None)
    if name is None:
        return None
    if getattr(math, name, None) is fn:
        return f'math.{name}'
    if isinstance(fn, np.ufunc) and getattr(np, name, None) is fn:
        return f'np.{name}'
    return None


class _Rename(ast.NodeTransformer):
    def __init__(self, names):
        self.names = names

    def visit_Name(self, node):
        if node.id in self.names:
            return ast.copy_location(ast.Name(self.names[node.id],
                                              node.ctx), node)
        return node


def _arguments(expr, where, b):
    """A call's argument expression in the block's local names."""
    try:
        tree = ast.parse(expr, mode='eval')
    except SyntaxError as exc:
        raise ValueError(f"{where}: the call arguments {expr!r} are not a "
                         f"Python expression") from exc
    body = _Rename({'x': f'{b}x', 'u': f'{b}u'}).visit(tree).body
    elts = body.elts if isinstance(body, ast.Tuple) else [body]
    return ', '.join(ast.unparse(e) for e in elts)


def argument_kinds(expr):
    """'scalar' or 'array' for each argument of a call expression.

    ``t``, ``x[0]`` and numbers are scalars; ``x``, ``u`` and slices such
    as ``x[:2]`` are arrays.
    """
    body = ast.parse(expr, mode='eval').body
    kinds = []
    for e in body.elts if isinstance(body, ast.Tuple) else [body]:
        if isinstance(e, ast.Name):
            kinds.append('scalar' if e.id == 't' else 'array')
        elif isinstance(e, ast.Subscript):
            kinds.append('array' if isinstance(e.slice, ast.Slice)
                         else 'scalar')
        else:
            kinds.append('scalar')
    return kinds


def _linear(row, var):
    """Source of ``row @ var`` with the nonzero entries of row only."""
    terms = []
    for j in np.nonzero(row)[0]:
        a = float(row[j])
        term = f'{var}[{j}]' if a == 1.0 else (
            f'-{var}[{j}]' if a == -1.0 else f'{a!r} * {var}[{j}]')
        terms.append(term)
    if not terms:
        return '0.0'
    return ' + '.join(terms).replace('+ -', '- ')


def _view(rows):
    """'a:b' if `rows` pick Y[a], ..., Y[b-1] with gain 1, else None."""
    if not rows.shape[0]:
        return '0:0'
    nz = rows != 0
    if not (np.all(nz.sum(axis=1) == 1) and np.all(rows[nz] == 1)):
        return None
    idx = nz.argmax(axis=1)
    if np.all(np.diff(idx) == 1):
        return f'{idx[0]}:{idx[-1] + 1}'
    return None


def _partial(fn, kinds, where, nc, constants):
    """A functools.partial call: its bound numbers become C entries.

    Returns ((leading arguments, keyword arguments) as source, the kinds
    of all positional arguments of the function, the new size of C).
    """
    values = list(fn.args) + list(fn.keywords.values())
    for v in values:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise NumbaCompileError(f"{where}: engine='numba' takes a "
                            f"functools.partial whose bound arguments are "
                            f"numbers (they become data); got {v!r}")
    slots = list(range(nc, nc + len(values)))
    constants += [(k, float(v)) for k, v in zip(slots, values)]
    lead = ', '.join(f'C[{k}]' for k in slots[:len(fn.args)])
    keys = ', '.join(f'{name}=C[{k}]' for name, k in
                     zip(fn.keywords, slots[len(fn.args):]))
    try:
        bound = inspect.signature(fn.func).bind(
            *(['scalar'] * len(fn.args)), *kinds,
            **{name: 'scalar' for name in fn.keywords})
    except (TypeError, ValueError) as exc:
        raise NumbaCompileError(f"{where}: the partial does not fit its "
                        f"function: {exc}") from exc
    return (lead, keys), tuple(bound.args), nc + len(values)


def _adapter(fn, block, what):
    """A function that copies a plain callback's result into an array
    (it keeps reference counting: the callback may allocate; and checks
    the result's length)."""
    wrong = (f"the {what} of block {_comment(block)!r} returned the wrong "
             f"number of values")
    return (f'\n\n@njit(**JIT_USER)\ndef {fn}_into(t, x, u, out):\n'
            f'    """{fn}(t, x, u, None) of block {_comment(block)!r}, '
            f'into out."""\n'
            f'    r = {fn}(t, x, u, None)\n'
            f'    if len(r) != out.size:\n'
            f'        raise ValueError({wrong!r})\n'
            f'    for j in range(out.size):\n'
            f'        out[j] = r[j]\n')


def _label(fn, role):
    """A plain callback's name for the errors: its own, or its role
    (``'updfcn'``) for a lambda."""
    fn = getattr(fn, 'py_func', fn)             # a numba dispatcher
    name = getattr(fn, '__name__', '')
    return role if not name.isidentifier() else name


def _regions(L):
    """The table of regions of p, for the module's docstring."""
    rows = [(f'regions 0..{L - 1}', f'the packed parameters of blocks '
             f'0..{L - 1}'),
            (f'regions {L}..{2 * L - 1}', 'their scratch, block by block'),
            (f'region {2 * L}', "Y, every block's outputs"),
            (f'region {2 * L + 1}', 'U, the gathered inputs of blocks '
             'not read from Y'),
            (f'region {2 * L + 2}', "C, the values of the kernels' calls "
             "and other data"),
            (f'region {2 * L + 3}', "S, the user's function under way and "
             "the time"),
            (f'regions {2 * L + 4}..', "Z, shared by the kernels of a group "
             "(if any)")]
    return '\n'.join(f'    {a:16s}{b}' for a, b in rows)


def _region(r):
    """Source of region r of p (inline: a call with a literal argument
    would be compiled once per value). ``np.intp(v)`` is a cast, where
    ``int(v)`` compiles numba's overload of int."""
    return f'p[np.intp(p[{r}]):np.intp(p[{r + 1}])]'


def _part(array, a, b):
    """Source of ``array[a:b]``, or of the module's empty array ``E`` if
    it is empty: each slice is a couple of hundred lines of LLVM IR to
    compile, whatever its size (issue 19)."""
    return f'{array}[{a}:{b}]' if b > a else 'E'


def _comment(text):
    return ' '.join(str(text).split())


def generate(diagram, specs, title=''):
    """The module source of a diagram, and its `Layout`.

    Parameters
    ----------
    diagram : Diagram
        From `adsc_control.engines.diagram.flatten`, with an order.
    specs : list of LeafSpec
        One per leaf, in `diagram.leaves` order.
    title : str, optional
        The system's name, for the docstring.

    Returns
    -------
    source : str
    layout : Layout
    """
    L = len(specs)
    names = _Names()
    ny = diagram.inputs.shape[1]
    sig, upd = [], []           # lines of the outputs and of the updates
    adapters = []               # functions around a plain block's callbacks
    nu = nc = 0
    constants = []
    callables = []              # the user's functions, numbered from 1
    groups = {}                 # Kernel.shared key -> (g, [leaves])

    def traced(block, what):
        """The store that marks a user's function as under way."""
        callables.append((block, what))
        return f'S[0] = {float(len(callables))!r}'

    for k in diagram.order:
        spec, leaf = specs[k], diagram.leaves[k]
        xs, ys = diagram.states[k], diagram.outputs[k]
        rows = diagram.inputs[diagram.input_slices[k]]
        view = _view(rows)
        fed = set(diagram.feedthrough[k])
        b = f'b{k}'                             # the block's local names
        if view is not None:
            lo, hi = map(int, view.split(':'))
            u_expr, reread = _part('Y', lo, hi), []
        else:
            a = nu
            nu += rows.shape[0]
            u_expr = _part('U', a, nu)
            reread = [f'        U[{a + j}] = {_linear(row, "Y")}'
                      f'   # not fed through: read again'
                      for j, row in enumerate(rows) if j not in fed]
        kind = (spec.kernel.output.__module__ if spec.kernel is not None
                else 'its own callbacks')
        head = f'# -- block {k} {_comment(spec.name)!r} ({kind})'
        sig.append('    ' + head)
        if view is None:
            sig += [f'    U[{a + j}] = {_linear(row, "Y")}'
                    for j, row in enumerate(rows)]
        sig.append(f'    {b}x, {b}u = {_part("x", xs.start, xs.stop)}, '
                   f'{u_expr}')
        if leaf.nstates:
            upd.append('        ' + head)
            upd += reread
        if spec.kernel is None:
            if spec.outfcn is None:
                sig += [f'    Y[{ys.start + j}] = {b}x[{j}]'
                        for j in range(leaf.noutputs)]
            else:
                fn = names.bind(spec.outfcn, f'{b}_outfcn', 'user',
                                f"the outfcn of block '{spec.name}'",
                                _CALLBACK)
                adapters.append(_adapter(fn, spec.name, 'outfcn'))
                sig.append('    ' + traced(spec.name,
                                          _label(spec.outfcn, 'outfcn')))
                sig.append(f'    {fn}_into(t, {b}x, {b}u, '
                           f'{_part("Y", ys.start, ys.stop)})')
            if leaf.nstates:
                fn = names.bind(spec.updfcn, f'{b}_updfcn', 'user',
                                f"the updfcn of block '{spec.name}'",
                                _CALLBACK)
                adapters.append(_adapter(fn, spec.name, 'updfcn'))
                upd.append('        ' + traced(spec.name,
                                              _label(spec.updfcn, 'updfcn')))
                upd.append(f'        {fn}_into(t, {b}x, {b}u, '
                           f'w[{xs.start}:{xs.stop}])')
            continue
        kern = spec.kernel
        c0, nc = nc, nc + len(kern.calls)
        sig.append(f'    {b}p, {b}w = {_region(k)}, {_region(L + k)}')
        sig.append(f'    {b}c = {_part("C", c0, nc)}')
        for j, (fn, expr) in enumerate(kern.calls):
            base = fn.func if isinstance(fn, functools.partial) else fn
            label = getattr(base, '__name__', repr(base))
            where = (f"the function {label} that block '{spec.name}' "
                     f"calls as {label}({expr})")
            if isinstance(fn, Constant):
                constants.append((c0 + j, float(fn.value)))
                sig.append(f'    # {b}c[{j}]: a constant, set in p')
                continue
            args = _arguments(expr, where, b)
            kinds = tuple(argument_kinds(expr))
            if isinstance(fn, functools.partial):
                # its bound numbers are data: C entries after the calls'
                first, kinds, nc = _partial(fn, kinds, where, nc, constants)
                args = ', '.join(a for a in (first[0], args, first[1]) if a)
            call = _builtin(base)
            if call is None:
                call = names.bind(base, f'{b}_call{j}', 'user', where, kinds)
                sig.append('    ' + traced(spec.name, label))
            sig.append(f'    {b}c[{j}] = {call}({args})')
        out = names.bind(kern.output, kern.output.__name__.lstrip('_'),
                         'kernel', f"the output kernel of '{spec.name}'")
        memo = ''
        if kern.shared is not None:
            g, members = groups.setdefault(kern.shared[0], (len(groups), []))
            members.append(k)
            memo = f', Z{g}'
        sig.append(f'    {out}(t, {b}x, {b}u, {b}p, {b}c, {b}w, '
                   f'{_part("Y", ys.start, ys.stop)}{memo})')
        if leaf.nstates:
            fn = names.bind(kern.update, kern.update.__name__.lstrip('_'),
                            'kernel', f"the update kernel of '{spec.name}'")
            upd.append(f'        {fn}(t, {b}x, {b}u, {b}p, {b}c, {b}w, '
                       f'w[{xs.start}:{xs.stop}])')
    outs = [f'        w[{i}] = {_linear(row, "Y")}'
            for i, row in enumerate(diagram.output_map)]
    status = (f'    S = {_region(2 * L + 3)}\n    S[1] = t   # for the '
              f'errors of the user\'s functions\n' if callables else '')
    status += ''.join(f'    Z{g} = {_region(2 * L + 4 + g)}\n'
                      for g, _ in groups.values())
    source = _TEMPLATE.format(
        title=_comment(title), L=L, nx=diagram.system.nstates,
        version=VERSION, regions=_regions(L),
        Y=_region(2 * L), U=_region(2 * L + 1), C=_region(2 * L + 2),
        status=status, adapters=''.join(adapters),
        outputs='\n'.join(sig) or '    pass',
        updates='\n'.join(upd) or '        pass',
        map='\n'.join(outs) or '        pass')
    return source, Layout(nleaves=L, ny=ny, nu=nu, nc=nc,
                          constants=constants, links=names.links,
                          callables=callables,
                          shared=[members for _, members in groups.values()])


_TEMPLATE = '''\
"""Compiled right-hand side of {title!r}: {L} blocks, {nx} states.

Generated by adsc_control.engines.codegen (version {version}); the name of
this file is a hash of what shapes the code (the wiring, the kernels, the
user's functions), never of parameter values, so it is written once and
reused. A kernel called here as plant_kernel_output is the function
_plant_kernel_output of the block's module (named in the comment), next
to its Python callbacks. Block k's arrays are bkx (its state), bku (its
input), bkp (its packed parameters), bkc (the values of its calls) and
bkw (its scratch).

p, the data vector: region r is p[int(p[r]):int(p[r + 1])], with
{regions}
"""

import math

import numpy as np
from numba import njit

from adsc_control.engines.dopri5 import EVAL_SIG

# The kernels and the user's functions called below are bound in this
# module by adsc_control.engines.compiler before it runs.

# Nothing here allocates, and every array view lives only while the
# function that made it runs: no reference counting (_nrt=False), which
# is most of the cost of passing views to the kernels. The adapters of
# the user's callbacks keep it, and check their bounds, as the callbacks.
JIT = dict(cache=True, error_model='numpy', _nrt=False)
JIT_USER = dict(cache=True, error_model='numpy', _nrt=True,
                boundscheck=True)
{adapters}

@njit(EVAL_SIG, **JIT)
def evaluate(t, x, p, w, derivative):
    """Every block's outputs Y at (t, x), in topological order; then
    dx/dt into w (derivative > 0) or the system's outputs into w.

    derivative is a float: a literal True or False would compile this
    function once for each. derivative < 0: (t, x) is the point of the
    last call, a derivative, whose Y is still in p: the outputs are
    copied from it.
    """
    Y = {Y}
    if derivative < 0.0:
{map}
        return
    U = {U}
    C = {C}
    E = C[0:0]          # the empty x, u or c of a block: one slice less
{status}{outputs}
    if derivative > 0.0:
{updates}
    else:
{map}
'''
