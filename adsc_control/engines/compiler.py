"""Compiling a diagram: kernels, user functions, the program.

`program(sys)` is the compiled form of a closed loop: each leaf's
`LeafSpec` (its `Kernel`, the generic linear kernel, or its plain
callbacks), the module `adsc_control.engines.codegen` writes for them,
loaded from the cache directory (`adsc_control.engines.cache`) and
compiled by numba, or loaded from numba's disk cache. A program is kept
per process by hash (every diagram of the same code shares it) and per
system. `pack` forms a run's data vector p.

Kernels are compiled alone (numba caches them beside their modules), so
a new diagram of known kinds compiles only its own glue, which calls
them; the user's functions are compiled into the glue, with bounds
checks (an index past an array raises IndexError, as in Python), and
those of this package's own modules (the paper's plants) are cached
alone too (`ours`).

A cache entry that fails to load (a damaged file) is discarded and
compiled again, with a `CacheWarning` (`adsc_control.engines.cache`).
"""

import importlib.util
import sys
import threading
import types
import weakref

import numpy as np

import numba
from numba import types as nbtypes
from numba.core.errors import NumbaError

import control

from ..blocks import Block
from .cache import fingerprint, recovering, store
from .codegen import STATUS, LeafSpec, NumbaCompileError, generate
from .diagram import flatten
from .kernels import linear_kernel

__all__ = ['Program', 'program', 'pack']


# -- compiling functions ------------------------------------------------------

_JITTED = {}
_LIBRARIES = ('numpy', 'scipy', 'numba', 'math', 'cmath', 'builtins',
              'llvmlite')


#: The kernels and their helpers are called from compiled code only: no
#: wrapper to call them from Python (``no_cpython_wrapper``) or as a C
#: function pointer (``no_cfunc_wrapper``). numba lowers both for every
#: function it compiles, which is about 2 s of a cold first compile of
#: Case 1 (issue 19). njit's options, kept only where this numba has them.
_NO_WRAPPERS = {name: True for name in ('no_cpython_wrapper',
                                        'no_cfunc_wrapper')
                if hasattr(numba.core.cpu.CPUTargetOptions, name)}


def _global_names(code, names):
    names.update(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            _global_names(const, names)
    return names


def _with_jitted_helpers(fn, cache, nrt, busy, check):
    """`fn`, or a copy whose plain-function globals are compiled too."""
    helpers = {}
    for name in _global_names(fn.__code__, set()):
        value = fn.__globals__.get(name)
        if isinstance(value, types.FunctionType) and value is not fn \
                and not (value.__module__ or '').split('.')[0] in _LIBRARIES:
            helpers[name] = value
    if not helpers:
        return fn
    scope = dict(fn.__globals__)
    scope.update({name: _jit(h, cache, nrt, busy, check)
                  for name, h in helpers.items()})
    return _clone(fn, scope, fn.__qualname__)


def _clone(fn, scope, qualname):
    clone = types.FunctionType(fn.__code__, scope, fn.__name__,
                               fn.__defaults__, fn.__closure__)
    clone.__kwdefaults__ = fn.__kwdefaults__
    clone.__qualname__, clone.__module__ = qualname, fn.__module__
    clone.__doc__ = fn.__doc__
    return clone


def ours(fn, busy=frozenset()):
    """Whether numba may cache the user's function `fn` on disk.

    True for a plain function of one of this package's modules (the
    paper's plants, say) that is no closure and calls only such
    functions: numba's disk cache knows a function by its bytecode and
    its file's time stamp, not by the values of its globals or of what
    it calls, so a function of the user's (redefined in a notebook, or
    reading a global the user changes) is compiled in each process
    instead.
    """
    if isinstance(fn, numba.core.dispatcher.Dispatcher):
        fn = fn.py_func
    module = sys.modules.get(getattr(fn, '__module__', None) or '')
    if not isinstance(fn, types.FunctionType) or fn.__closure__ \
            or module is None or not getattr(module, '__file__', None) \
            or module.__name__.split('.')[0] != __name__.split('.')[0]:
        return False
    for name in _global_names(fn.__code__, set()):
        value = fn.__globals__.get(name)
        if isinstance(value, numba.core.dispatcher.Dispatcher):
            value = value.py_func
        if isinstance(value, types.FunctionType) and value is not fn \
                and value not in busy and not (value.__module__ or '') \
                .split('.')[0] in _LIBRARIES \
                and not ours(value, busy | {fn}):
            return False
    return True


def _jit(fn, cache, nrt=True, busy=frozenset(), check=False, python=False):
    """A numba dispatcher of `fn` (and of the functions it calls).

    Kernels are compiled without reference counting (``nrt=False``: they
    allocate nothing), bounds checks or wrappers (`_NO_WRAPPERS`: they
    are called from compiled code only), and cached on disk by numba; the
    user's functions (``check=True``) keep reference counting (they may
    allocate) and get bounds checks; they are cached on disk only if
    `ours` (under a name of their own, ``<qualname>__checked``, so that
    the checked code and a kernel's unchecked one are two entries), else
    compiled in each process into the program that calls them (which is
    cached). ``python=True`` keeps the wrapper that calls `fn` itself
    from Python (a test's call of a kernel), not cached.
    """
    if isinstance(fn, numba.core.dispatcher.Dispatcher):
        options = fn.targetoptions
        if ('nrt' in options or '_nrt' in options) and (
                not check or 'boundscheck' in options):
            return fn
        fn = fn.py_func     # else it would inherit the caller's _nrt=False
    key = (fn, cache, nrt, check, python)
    disp = _JITTED.get(key)
    if disp is None:
        if fn in busy:
            raise NumbaCompileError(f"{fn.__qualname__} is recursive")
        target = _with_jitted_helpers(fn, cache, nrt, busy | {fn}, check)
        if check and cache:
            target = _clone(target, target.__globals__,
                            fn.__qualname__ + '__checked')
        # explicit either way: a callee inherits the caller's setting
        options = dict(cache=cache, error_model='numpy', _nrt=nrt)
        if python:
            options['cache'] = False
        elif not check:
            options.update(_NO_WRAPPERS)
        elif 'no_cfunc_wrapper' in _NO_WRAPPERS:   # called by its name
            options['no_cfunc_wrapper'] = True
        if check:
            options['boundscheck'] = True
        disp = _JITTED[key] = numba.njit(**options)(target)
    return disp


def _compilable(fn):
    return isinstance(fn, (types.FunctionType,
                           numba.core.dispatcher.Dispatcher))


def _suggestion():
    return ("write it as a plain function in numba's subset (math, numpy "
            "arrays, loops; a plain block's callbacks get params=None), "
            "give the block a Kernel, or simulate with engine='python'")


# -- the leaves ---------------------------------------------------------------

def _spec(leaf):
    """The generator's view of one leaf: its kernel or its callbacks."""
    if isinstance(leaf, Block) and leaf.kernel is not None:
        return LeafSpec(leaf.name, leaf.kernel)
    if isinstance(leaf, (control.StateSpace, control.TransferFunction)):
        return LeafSpec(leaf.name, linear_kernel(leaf))
    if isinstance(leaf, control.InterconnectedSystem) or not isinstance(
            leaf, control.NonlinearIOSystem):
        raise NumbaCompileError(f"block '{leaf.name}' "
                                f"({type(leaf).__name__}) has no kernel; "
                                f"simulate with engine='python'")
    updfcn = getattr(leaf, 'updfcn', None) if leaf.nstates else None
    outfcn = getattr(leaf, 'outfcn', None)
    for what, fn in (('updfcn', updfcn), ('outfcn', outfcn)):
        if fn is not None and not _compilable(fn):
            raise NumbaCompileError(
                f"engine='numba' cannot compile the {what} of block "
                f"'{leaf.name}': {fn!r} is not a plain Python function; "
                + _suggestion())
    if leaf.nstates and updfcn is None:
        raise NumbaCompileError(f"block '{leaf.name}' has states but no "
                                f"updfcn; simulate with engine='python'")
    return LeafSpec(leaf.name, None, updfcn, outfcn)


_TYPES = {'scalar': nbtypes.float64, 'array': nbtypes.float64[::1],
          'none': nbtypes.none}


def _reason(exc):
    """The informative lines of a numba error, on one line."""
    keep = []
    for line in str(exc).splitlines():
        line = line.strip()
        if line and not line.startswith(('Failed in', 'During:', 'File "',
                                         '<source', '^')):
            keep.append(line)
    return ' '.join(keep[:3])


def _explain(layout, error):
    """Raise a NumbaCompileError naming the user callable that fails."""
    for link in layout.links.values():
        if link.role != 'user':
            continue
        try:
            _jit(link.obj, ours(link.obj), check=True).compile(
                tuple(_TYPES[k] for k in link.kinds))
        except NumbaError as exc:
            reason = _reason(exc)
            hint = ''
            if link.kinds[-1:] == ('none',) and '(none' in reason:
                hint = (" (it reads its params: engine='numba' calls a "
                        "plain block's callbacks with params=None)")
            raise NumbaCompileError(
                f"engine='numba' cannot compile {link.where}{hint}: numba "
                f"says: {reason}. To run it, " + _suggestion()) from exc
    raise error


# -- programs: the generated module, loaded once per hash ---------------------

class Program:
    """A loaded generated module: its functions and its layout."""

    def __init__(self, module, layout, digest):
        self.module, self.layout, self.digest = module, layout, digest
        #: The module's ``evaluate``, the function of
        #: `dopri5.EVAL_SIG` the solver calls.
        self.f = module.evaluate

    def evaluate(self, t, x, p, w, derivative):
        """``f(t, x, p, w, derivative)``, called from Python."""
        return recovering(lambda: self.f(t, x, p, w, derivative))

    def rhs(self, t, x, p, dx):
        """dx/dt at (t, x) into `dx`, called from Python."""
        self.f(t, x, p, dx, 1.0)

    def out(self, t, x, p, y):
        """The system's outputs at (t, x) into `y`, called from Python."""
        self.f(t, x, p, y, 0.0)

    def culprit(self, p):
        """(block, callable) of the user's function that was under way
        in the last evaluation with data `p`, or (None, None)."""
        r = self.layout.region('S')
        k = int(p[int(p[r])])
        if 0 < k <= len(self.layout.callables):
            return self.layout.callables[k - 1]
        return None, None

    def status_time(self, p):
        """The time of the last evaluation that called a user's
        function with data `p` (NaN if none)."""
        r = self.layout.region('S')
        return float(p[int(p[r]) + 1])

    def clear_status(self, p):
        """Mark no user's function under way and no time, in `p`."""
        r = self.layout.region('S')
        p[int(p[r])] = 0.0
        p[int(p[r]) + 1] = np.nan


_PROGRAMS = {}
_LOCK = threading.RLock()
_BY_SYSTEM = weakref.WeakKeyDictionary()


def _execute(source, path, layout, name):
    """The generated module, run from `source` (the text of `path`):
    its decorator compiles ``evaluate``, or loads it."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    for key, link in layout.links.items():
        if link.role == 'kernel':
            module.__dict__[key] = _jit(link.obj, True, nrt=False)
        elif _compilable(link.obj):
            module.__dict__[key] = _jit(link.obj, ours(link.obj),
                                        check=True)
    sys.modules[name] = module
    try:
        # from the text, not through a .pyc: one file less to go bad
        exec(compile(source, path, 'exec'), module.__dict__)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _load(source, layout, digest):
    path = store(f'adsc_{digest}.py', source)
    name = f'adsc_control_numba_{digest}'
    try:
        module = recovering(lambda: _execute(source, path, layout, name))
    except (NumbaError, NameError) as exc:
        _explain(layout, exc)
    return Program(module, layout, digest)


def program(sys_, diagram=None):
    """The compiled program of a diagram, loaded or built.

    Returns
    -------
    (Program, specs, layout)
        The program, shared by every diagram of the same code; the
        leaves' `LeafSpec` (whose kernels pack this diagram's data); and
        this diagram's `codegen.Layout`.
    """
    d = flatten(sys_) if diagram is None else diagram
    with _LOCK:
        known = _BY_SYSTEM.get(sys_)
        if known is not None and known[0] is d:
            return known[1]
        if d.order is None:
            raise ValueError(
                f"engine='numba' evaluates the blocks of '{sys_.name}' in "
                f"one pass, but their feedthrough forms a loop (an "
                f"algebraic loop, or a plain block whose feedthrough is "
                f"not declared); simulate with engine='python'")
        specs = [_spec(leaf) for leaf in d.leaves]
        source, layout = generate(d, specs, sys_.name)
        for link in layout.links.values():
            if link.role == 'user' and not _compilable(link.obj):
                raise NumbaCompileError(
                    f"engine='numba' cannot compile {link.where}: "
                    f"{link.obj!r} is not a plain Python function; "
                    + _suggestion())
        digest = fingerprint(source, layout.links)
        prog = _PROGRAMS.get(digest)
        if prog is None:
            prog = _PROGRAMS[digest] = _load(source, layout, digest)
        result = (prog, specs, layout)
        # kept while `flatten` gives the same diagram (the system did not
        # change)
        _BY_SYSTEM[sys_] = (d, result)
        return result


def pack(layout, specs, leaves, leaf_params):
    """The data vector p of one run (see `codegen.Layout`)."""
    parts, scratch = [], []
    for spec, leaf, merged in zip(specs, leaves, leaf_params):
        kern = spec.kernel
        local = leaf.local_params(merged) if isinstance(leaf, Block) \
            else merged
        if kern is None or kern.pack is None:
            parts.append(np.zeros(0))
        else:
            parts.append(np.asarray(kern.pack(local), dtype=float)
                         .reshape(-1))
        size = 0 if kern is None else kern.scratch
        scratch.append(int(size(local) if callable(size) else size))
    shared = []
    for members in layout.shared:           # a shared region: the sum
        total = 0
        for k in members:
            size = specs[k].kernel.shared[1]
            leaf, merged = leaves[k], leaf_params[k]
            local = leaf.local_params(merged) if isinstance(leaf, Block) \
                else merged
            total += int(size(local) if callable(size) else size)
        shared.append(total)
    sizes = [a.size for a in parts] + scratch + [layout.ny, layout.nu,
                                                 layout.nc, STATUS] + shared
    head = len(sizes) + 1
    offsets = head + np.concatenate(([0], np.cumsum(sizes)))
    p = np.zeros(int(offsets[-1]))
    p[:head] = offsets
    for k, a in enumerate(parts):
        p[offsets[k]:offsets[k] + a.size] = a
    c0 = offsets[layout.region('C')]
    for j, value in layout.constants:
        p[c0 + j] = value
    return p
