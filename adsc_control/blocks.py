"""The block protocol, and the one home of the paper's signal names.

A `Block` is a `control.NonlinearIOSystem` that declares, when it is
built, what a simulator needs beyond its callbacks:

- ``feedthrough``: the inputs its outputs depend on directly (True: all,
  False: none, or a list of input names), so that an interconnection can
  be evaluated in one pass in topological order;
- ``breakpoints``: times at which its right-hand side jumps (a number, or
  the name of a parameter such as ``'t1'``, read from ``params`` at run
  time), where the simulator restarts the integration;
- ``resets``: state resets at such times, ``(when, fn)`` with
  ``fn(t, x, u, params)`` the block's new state;
- ``validate``: a check of the block's entries of ``params``, called by
  the simulator before the solver starts;
- ``kernel``: the block's compiled kernel (see `adsc_control.engines`).

Parameters are ordinary python-control ``params``: each block stores its
defaults in ``params`` under the paper's names (``c1``, ``tau3``,
``Phi2``, ``t1``, ...), python-control merges them into the flat namespace
of the interconnected system, and the callbacks read them at call time,
so ``input_output_response(loop, T, 0, x0, params={'tau3': 0.05})``
changes the run without rebuilding anything.

Plain `control.NonlinearIOSystem`, `StateSpace` and `TransferFunction`
blocks work beside Blocks with conservative defaults (see `block_info`).
"""

import copyreg
import dataclasses
import math
import numbers
import sys
import threading

import numpy as np

import control

__all__ = ['Block', 'BlockInfo', 'block_info', 'Kernel', 'KernelFamily',
           'Memo',
           'x_name', 'surface_name', 'virtual_name', 'filtered_name',
           'fhat_name', 'f_name', 'theta_name', 'param_name',
           'reference_derivative_name', 'filtered_rate_name',
           'compensator_name', 'aux_name']


# -- signal and parameter names: formed here and nowhere else ---------------

def x_name(i):
    """Plant state x_i: ``'x1'``."""
    return f'x{i}'


def surface_name(i):
    """Surface S_i (10): ``'S1'``."""
    return f'S{i}'


def virtual_name(i):
    """Virtual law ψ_id (15)/(29), the input of filter i: ``'psi2d'``."""
    return f'psi{i}d'


def filtered_name(i):
    """Filtered virtual law y_id (17)/(31): ``'y2d'``."""
    return f'y{i}d'


def fhat_name(i):
    """Approximator output f̂_i (5): ``'f1_hat'``."""
    return f'f{i}_hat'


def f_name(i):
    """True nonlinearity f_i of the plant: ``'f1'``."""
    return f'f{i}'


def theta_name(i, k=None):
    """Rule consequents θ̂_i: the family ``'theta1'``, entry ``'theta1[k]'``."""
    return f'theta{i}' if k is None else f'theta{i}[{k}]'


def reference_derivative_name(k):
    """k-th derivative of y_d: ``'yd'``, ``'dyd'``, ``'d2yd'``, ..."""
    if k == 0:
        return 'yd'
    if k == 1:
        return 'dyd'
    return f'd{k}yd'


def filtered_rate_name(i):
    """Rate of command filter i (command-filtered baseline): ``'dy2d'``."""
    return f'dy{i}d'


def compensator_name(i):
    """Compensating signal ξ_i of command-filtered backstepping."""
    return f'xi{i}'


def aux_name(i):
    """State λ_i of the saturation-compensating auxiliary system."""
    return f'lambda{i}'


def param_name(symbol, i=None):
    """A design parameter's key in ``params``: ``param_name('tau', 3)``
    is ``'tau3'``, ``param_name('theta0', 2)`` is ``'theta2_0'`` (θ̂_2^0)."""
    if i is None:
        return symbol
    if symbol == 'theta0':
        return f'theta{i}_0'
    return f'{symbol}{i}'


# -- the protocol -------------------------------------------------------------

def _time_entry(what, value):
    """A breakpoint: a finite float >= 0, or the name of a parameter."""
    if isinstance(value, str):
        if not value.isidentifier():
            raise ValueError(f"{what} must be a time or a parameter name; "
                             f"got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        raise TypeError(f"{what} must be a finite time or a parameter name; "
                        f"got {value!r}")
    return float(value)


def _resolve(entry, params, block):
    if isinstance(entry, str):
        if entry not in params:
            raise ValueError(f"block '{block}' has a breakpoint at parameter "
                             f"{entry!r}, which params does not hold")
        return float(params[entry])
    return entry


def _no_update(t, x, u, params):
    return np.zeros(0)


def _state_output(t, x, u, params):
    return x


@dataclasses.dataclass(frozen=True)
class Kernel:
    """A block's compiled kernel: the same equations, numba-compilable.

    The functions are plain Python in numba's subset (numpy arrays, math,
    loops), written beside the block's Python callbacks; the numba engine
    compiles them and composes them into one right-hand side. They work on
    arrays in place::

        output(t, x, u, p, c, w, y)     # writes the outputs into y
        update(t, x, u, p, c, w, dx)    # writes dx/dt into dx

    with `x` the block's state, `u` its input vector, `p` its packed
    parameters (float64 array, see `pack`), `c` the values of its
    `calls` at (t, x, u) and `w` a scratch array of `scratch(params)`
    entries that `output` may fill for `update` (called after it, with the
    same t, x, u, in the same evaluation).

    Attributes
    ----------
    output : callable
        The output kernel.
    update : callable or None
        The state kernel (None for a block without states).
    pack : callable
        ``pack(params) -> 1-D float array``: the block's parameters as
        data (read at run time, so other values recompile nothing).
    calls : tuple of (callable, str)
        User functions the kernel needs, each with its arguments as a
        Python expression in ``t``, ``x`` and ``u`` (``'t'``,
        ``'t, x[:2]'``); the engine compiles them with numba and puts
        their values in ``c``.
    scratch : callable or int
        Size of ``w``: a number, or ``scratch(params)``.
    key : str
        What the kernel computes, for the engine's cache (the names of
        the functions by default).
    shared : tuple or None
        ``(key, size)``: every block of a diagram whose kernel declares
        an equal (hashable) `key` gets one more array, the same for all
        of them, of the sum of their sizes (a number, or
        ``size(params)``), zero at the start of a run, passed to
        `output` as an eighth argument ``z``: a memo of values that
        depend only on what the key says (the approximators of one rule
        grid share the memberships of their common inputs).
    """

    output: object
    update: object = None
    pack: object = None
    calls: tuple = ()
    scratch: object = 0
    key: str = ''
    shared: object = None


class KernelFamily:
    """Kernels made for one shape at a time, named in their module.

    ``family(*shape)`` returns the kernel functions that ``make(*shape)``
    builds (closures whose sizes are constants of the compiled code), made
    once per shape. Each is named ``<prefix>_<what>_<shape>`` (shape
    ``3x5``) and bound under that name in `module`, whose ``__getattr__``
    is `lookup`: pickle (a sweep's worker processes) and numba's disk
    cache find them by name, and the generated code calls them by it.

    Parameters
    ----------
    module : str
        The defining module's ``__name__``.
    prefix : str
        Start of the names (``'_approx_kernel'``).
    make : callable
        ``make(*shape) -> dict`` of ``what -> function`` (``'output'``,
        ``'update'``); the functions are returned in that order.
    """

    def __init__(self, module, prefix, make):
        self._module, self._prefix, self._make = module, prefix, make
        self._made, self._lock = {}, threading.Lock()

    def __call__(self, *shape):
        shape = tuple(int(k) for k in shape)
        with self._lock:
            fns = self._made.get(shape)
            if fns is None:
                fns = self._make(*shape)
                scope = sys.modules[self._module].__dict__
                for what, fn in fns.items():
                    fn.__name__ = fn.__qualname__ = self._name(what, shape)
                    scope[fn.__name__] = fn
                self._made[shape] = fns
        return tuple(fns.values())

    def _name(self, what, shape):
        return f"{self._prefix}_{what}_{'x'.join(map(str, shape))}"

    def lookup(self, name):
        """The kernel called `name`, made on first use (for a module's
        ``__getattr__``)."""
        head, _, tag = name.rpartition('_')
        parts = tag.split('x')
        if head.startswith(self._prefix + '_') and all(
                k.isdigit() for k in parts):
            self(*parts)
            scope = sys.modules[self._module].__dict__
            if name in scope:
                return scope[name]
        raise AttributeError(f"module {self._module!r} has no attribute "
                             f"{name!r}")


class Block(control.NonlinearIOSystem):
    """A NonlinearIOSystem that declares what simulators need.

    Parameters
    ----------
    updfcn, outfcn : callable or None
        ``f(t, x, u, params)``, as for `control.NonlinearIOSystem`.
    feedthrough : bool or sequence of str, optional
        The inputs the outputs depend on directly: True (all, the
        default), False (none: the outputs depend on t and x only) or the
        input names.
    breakpoints : sequence of (float or str), optional
        Times where the right-hand side jumps; a str names a parameter
        (``'t1'``) read from the run's ``params``.
    resets : sequence of (float or str, callable), optional
        ``(when, fn)``: at time `when` the block's state becomes
        ``fn(t, x, u, params)``.
    validate : callable, optional
        ``validate(params)`` raises ValueError or TypeError naming the
        key when the block's parameters in `params` are bad.
    kernel : object, optional
        The block's compiled kernel, for ``engine='numba'``.
    **kwargs
        `name`, `inputs`, `outputs`, `states`, `params` and the other
        keywords of `control.NonlinearIOSystem`.

    Examples
    --------
    >>> gain = Block(None, lambda t, x, u, params: params['k'] * u,
    ...              inputs=['a'], outputs=['b'], params={'k': 2.0})
    >>> float(gain.output(0.0, [], [3.0])[0])
    6.0
    >>> float(gain.output(0.0, [], [3.0], params={'k': 5.0})[0])
    15.0
    """

    def __init__(self, updfcn, outfcn, *, feedthrough=True, breakpoints=(),
                 resets=(), validate=None, kernel=None, **kwargs):
        dt = kwargs.get('dt', 0)
        if isinstance(dt, bool) or not isinstance(dt, numbers.Real) \
                or dt != 0:
            raise ValueError(f"dt must be 0: the blocks of adsc_control are "
                             f"continuous-time (their update function is a "
                             f"derivative, not a map); got dt={dt!r}")
        self._spec = (updfcn, outfcn, dict(kwargs))
        # module-level stand-ins for python-control's lambdas: picklable
        if updfcn is None and not kwargs.get('states'):
            updfcn, kwargs['states'] = _no_update, 0
        if outfcn is None:
            outfcn = _state_output
        super().__init__(updfcn, outfcn, **kwargs)
        if feedthrough is True or feedthrough is False:
            self._feedthrough = feedthrough
        else:
            names = tuple(feedthrough)
            unknown = [s for s in names if s not in self.input_labels]
            if unknown:
                raise ValueError(f"feedthrough names {unknown}, which are "
                                 f"not inputs of '{self.name}'; its inputs "
                                 f"are {self.input_labels}")
            self._feedthrough = names
        self._breakpoints = tuple(
            _time_entry("breakpoints", b) for b in breakpoints)
        checked = []
        for entry in resets:
            when, fn = entry
            if not callable(fn):
                raise TypeError(f"resets entries must be (time, callable); "
                                f"got {entry!r}")
            checked.append((_time_entry("resets time", when), fn))
        self._resets = tuple(checked)
        if validate is not None and not callable(validate):
            raise TypeError(f"validate must be callable; got {validate!r}")
        self._validate = validate
        self._kernel = kernel

    @property
    def feedthrough(self):
        """Declared direct feedthrough: True, False or input names."""
        return self._feedthrough

    @property
    def kernel(self):
        """The compiled kernel (None: the block runs in Python only)."""
        return self._kernel

    def event_times(self, params=None):
        """Breakpoint times, parameter names resolved from `params`."""
        params = self.params if params is None else params
        return tuple(_resolve(b, params, self.name)
                     for b in self._breakpoints)

    def reset_list(self, params=None):
        """``(time, fn)`` pairs of the state resets, times resolved."""
        params = self.params if params is None else params
        return tuple((_resolve(w, params, self.name), fn)
                     for w, fn in self._resets)

    def check_params(self, params):
        """Raise a clear error if this block's entries of `params` are bad."""
        if self._validate is not None:
            self._validate(params)

    def local_params(self, params):
        """`params` as this block's callbacks see them (after renames)."""
        for fn in self._spec[:2]:
            if isinstance(fn, _Renamed):
                return fn.local(params)
        return params

    def rename_params(self, mapping, name=None):
        """A copy whose parameters have other keys, e.g. to chain two
        blocks of one kind: ``lock.rename_params({'t1': 'lock2_t1'})``.

        The callbacks still read the old keys: they see the new keys'
        values under them. `name` renames the copy as well.
        """
        mapping = {old: new for old, new in mapping.items()
                   if old in self.params and new != old}
        if not mapping:
            return self.copy(name=name) if name else self
        clash = sorted(set(mapping.values()) & set(self.params))
        if clash:
            raise ValueError(f"cannot rename to {clash}: '{self.name}' has "
                             f"such parameters already")
        pairs = tuple(mapping.items())
        updfcn, outfcn, kwargs = self._spec

        def key(entry):
            return mapping.get(entry, entry) if isinstance(entry, str) \
                else entry

        kwargs = dict(kwargs, name=name or self.name,
                      inputs=list(self.input_labels),
                      outputs=list(self.output_labels),
                      states=list(self.state_labels) or None,
                      params={key(k): v for k, v in self.params.items()})
        return Block(
            _Renamed(updfcn, pairs) if updfcn is not None else None,
            _Renamed(outfcn, pairs) if outfcn is not None else None,
            feedthrough=self._feedthrough,
            breakpoints=[key(b) for b in self._breakpoints],
            resets=[(key(w), _Renamed(fn, pairs)) for w, fn in self._resets],
            validate=(_Renamed(self._validate, pairs, validate=True)
                      if self._validate is not None else None),
            kernel=self._kernel, **kwargs)


class _Renamed:
    """A callback that reads parameter `old` from key `new` (picklable)."""

    def __init__(self, fn, pairs, validate=False):
        self.fn, self.pairs, self.validate = fn, pairs, validate

    def local(self, params):
        local = dict(params)
        for old, new in self.pairs:
            local[old] = params[new]
        return local

    def __call__(self, *args):
        if self.validate:
            return self.fn(self.local(args[0]))
        t, x, u, params = args
        return self.fn(t, x, u, self.local(params))


@dataclasses.dataclass(frozen=True)
class BlockInfo:
    """What a simulator knows of one leaf block of a diagram."""

    feedthrough: tuple      #: indices of the inputs fed through
    breakpoints: tuple      #: declared breakpoint entries (float or str)
    resets: tuple           #: ((float or str, fn), ...)


def block_info(block):
    """The simulator's view of any python-control block.

    A `Block` says what it declared. A linear `StateSpace` (or a
    `TransferFunction`, as a state space) feeds through the inputs with a
    nonzero column of D. Any other system is taken to feed all its inputs
    through and to have no events: the safe defaults.
    """
    if isinstance(block, Block):
        ft = block._feedthrough
        if ft is True:
            idx = tuple(range(block.ninputs))
        elif ft is False:
            idx = ()
        else:
            labels = list(block.input_labels)
            idx = tuple(sorted(labels.index(s) for s in ft))
        return BlockInfo(idx, block._breakpoints, block._resets)
    if isinstance(block, control.TransferFunction):
        block = control.ss(block)
    if isinstance(block, control.StateSpace):
        D = np.asarray(block.D)
        return BlockInfo(tuple(np.nonzero(np.any(D != 0, axis=0))[0]
                               .tolist()), (), ())
    return BlockInfo(tuple(range(block.ninputs)), (), ())


class Memo:
    """The latest value of a computation, one slot per thread.

    Output and update functions of a block are called in turn with the
    same arguments; a Memo lets the second call reuse the first's work.
    Each thread has its own slot, and a copy or an unpickled block starts
    with an empty one, so no state is shared between threads or copies.
    """

    def __init__(self):
        self._local = threading.local()

    def get(self, key):
        """The value stored under `key`, or None."""
        entry = getattr(self._local, 'entry', None)
        if entry is not None and entry[0] == key:
            return entry[1]
        return None

    def put(self, key, value):
        """Remember `value` under `key` (forgetting the previous one)."""
        self._local.entry = (key, value)
        return value

    def __reduce__(self):
        return (Memo, ())

    def __deepcopy__(self, memo):
        return Memo()


# -- pickling an interconnection ---------------------------------------------

def _rebuild_interconnect(syslist, connections, inplist, outlist, labels,
                          name, params):
    inputs, outputs, states = labels
    return control.interconnect(
        syslist, connections=connections, inplist=inplist, outlist=outlist,
        inputs=inputs, outputs=outputs, states=states, name=name,
        params=params, check_unused=False)


def _reduce_interconnect(sys):
    """Pickle an interconnection by its public description.

    python-control's `InterconnectedSystem` holds closures, which the
    standard pickle cannot store; it is rebuilt from its subsystems and
    its connection, input and output maps instead (copyreg).
    """
    cm = np.asarray(sys.connect_map)
    im, om = np.asarray(sys.input_map), np.asarray(sys.output_map)
    n_out = cm.shape[1]
    in_spec, out_spec = [], []
    for k, sub in enumerate(sys.syslist):
        in_spec += [(k, j) for j in range(sub.ninputs)]
        out_spec += [(k, j) for j in range(sub.noutputs)]
    connections = [[in_spec[i]] + [(*out_spec[j], float(cm[i, j]))
                                   for j in np.flatnonzero(cm[i])]
                   for i in range(cm.shape[0]) if np.any(cm[i])]
    inplist = [[(*in_spec[i], float(im[i, e])) if im[i, e] != 1
                else in_spec[i] for i in np.flatnonzero(im[:, e])]
               for e in range(im.shape[1])]
    if np.any(om[:, n_out:]):
        raise TypeError(f"cannot pickle '{sys.name}': its outputs read "
                        f"subsystem inputs")
    outlist = [[(*out_spec[j], float(om[o, j]))
                for j in np.flatnonzero(om[o, :n_out])]
               for o in range(om.shape[0])]
    labels = (list(sys.input_labels), list(sys.output_labels),
              list(sys.state_labels))
    return (_rebuild_interconnect,
            (list(sys.syslist), connections, inplist, outlist, labels,
             sys.name, dict(sys.params)))


copyreg.pickle(control.InterconnectedSystem, _reduce_interconnect)
