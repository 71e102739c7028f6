"""A block diagram flattened to its leaf blocks, for the engines.

`control.interconnect` may nest: a `fault_chain` is an interconnection
inside the closed loop. The engines want one flat list of leaf blocks,
each with its slice of the state vector, its input vector as a linear
function of all leaf outputs, and the top-level outputs likewise. That
is computed here once, from the interconnections' public description
(`syslist`, `connect_map`, `input_map`, `output_map`, `state_offset`), with
the direct-feedthrough graph and a topological order of the leaves.

`flatten` keeps its result per system (weakly: it goes with the
system), with a token of everything the result depends on (the
interconnections' maps and offsets, their subsystems, each leaf's sizes
and declared feedthrough): a system changed since (``set_connect_map``,
say) is flattened again. The parameters are not part of it: a
`Diagram` reads them when asked (`Diagram.leaf_params`).

What a run derives from the parameter values alone (the numba engine's
data vector, the blocks' event times) may be kept on the `Diagram` with
`Diagram.remember`, under `Diagram.params_token`: an exact snapshot of
every value `leaf_params` reads (types included; arrays by their
bytes), taken again on every run, so that a value changed in place
(``loop.params['c1'] = 3.0``, an array edited) is never served stale.
What is kept there is immutable (tuples, read-only arrays): callers copy
what they write to.
"""

import dataclasses
import struct
import threading
import weakref

import numpy as np

import control

from ..blocks import block_info

__all__ = ['Diagram', 'flatten', 'leaves']


@dataclasses.dataclass
class Diagram:
    """Leaf blocks of a system and how their signals connect.

    Attributes
    ----------
    system : control.NonlinearIOSystem
        The system flattened.
    leaves : list
        The leaf blocks (not interconnections), in state order.
    parents : list of tuple
        The interconnections around each leaf, outermost first.
    states : list of slice
        Each leaf's slice of the system's state vector.
    outputs : list of slice
        Each leaf's slice of the vector Y of all leaf outputs.
    inputs : ndarray
        The leaf inputs (concatenated) as ``inputs @ Y``.
    input_slices : list of slice
        Each leaf's rows of `inputs`.
    output_map : ndarray
        The system's outputs as ``output_map @ Y``.
    feedthrough : list of tuple
        Per leaf, the indices of its inputs fed through to its outputs.
    order : list of int or None
        A topological order of the leaves along direct feedthrough (None
        when it loops: an algebraic loop or undeclared feedthrough).
    """

    system: object
    leaves: list
    parents: list
    states: list
    outputs: list
    inputs: np.ndarray
    input_slices: list
    output_map: np.ndarray
    feedthrough: list
    order: object
    #: what `remember` keeps (not part of the diagram's value)
    memo: dict = dataclasses.field(default_factory=dict, repr=False,
                                   compare=False)

    def leaf_params(self, params=None):
        """Each leaf's parameters, merged as python-control merges them.

        A leaf sees its own ``params``, overridden by those of each
        interconnection around it (outermost last), then by `params`.
        """
        merged = []
        for leaf, path in zip(self.leaves, self.parents):
            local = dict(leaf.params)
            for sys in reversed(path):
                local.update(sys.params)
            if params:
                local.update(params)
            merged.append(local)
        return merged

    def params_token(self, params=None):
        """An exact snapshot of the values `leaf_params(params)` merges:
        each leaf's ``params``, each interconnection's around them, and
        `params`, in merge order (a tuple, compared with ``==``).

        Two equal tokens mean equal merged parameters, value for value
        and type for type (``-0.0`` is not ``0.0``, ``1`` not ``1.0``,
        an array is its type, dtype, shape and bytes, so an array edited
        in place is another value). None when a value has no exact
        snapshot (an object, a function, an array of objects): such
        parameters are not to be remembered.
        """
        sources = self.memo.get('sources')
        if sources is None:
            outer, seen = [], set()
            for path in self.parents:
                for sys in path:
                    if id(sys) not in seen:
                        seen.add(id(sys))
                        outer.append(sys)
            sources = tuple(self.leaves) + tuple(outer)
            with _LOCK:
                self.memo['sources'] = sources
        flat = []
        try:
            for source in sources:
                _snapshot(flat, source.params)
            _snapshot(flat, params)
        except (_NoSnapshot, RecursionError):
            return None
        return tuple(flat)

    def remember(self, kind, token, compute, size=8):
        """``compute()``, kept under `kind` and `token` (a
        `params_token`) for the `size` tokens of that kind used last;
        computed every time if `token` is None.

        What `compute` returns is shared by every run with an equal
        token: it must be immutable (callers copy what they write to).
        An exception is not kept.
        """
        if token is None:
            return compute()
        with _LOCK:
            kept = self.memo.setdefault(kind, [])
            for k, (known, value) in enumerate(kept):
                if known == token:
                    if k:                   # most recent first
                        kept.insert(0, kept.pop(k))
                    return value
        value = compute()
        with _LOCK:
            kept.insert(0, (token, value))
            del kept[size:]
        return value


class _NoSnapshot(Exception):
    """A parameter value without an exact snapshot."""


_DOUBLE = struct.Struct('<d').pack
_COMPLEX = struct.Struct('<dd').pack


def _snapshot(flat, value):
    """Append `value`'s exact snapshot to the list `flat`: its type, then
    what tells its value exactly (a container's length, then its items),
    so that two snapshots are equal only for equal values of the same
    types. A float stands for itself (equal floats are the same number)
    but for a zero, whose sign its bytes keep (NaN never equals itself:
    a parameter set with a NaN is another one each time, unless it is
    the same object)."""
    kind = type(value)
    if kind is float:
        flat += (kind, value if value else _DOUBLE(value))
    elif kind is str or kind is int or kind is bool or value is None:
        flat += (kind, value)
    elif kind is dict:
        flat += (kind, len(value))
        for key, item in value.items():
            if type(key) is str:        # a str key stands for itself
                flat.append(key)
            else:
                _snapshot(flat, key)
            if type(item) is float and item:    # the common case, inline
                flat += (float, item)
            else:
                _snapshot(flat, item)
    elif kind is tuple or kind is list:
        flat += (kind, len(value))
        for item in value:
            _snapshot(flat, item)
    # an ndarray itself (a subclass, a masked array say, may hold more)
    elif kind is np.ndarray or isinstance(value, np.generic):
        if value.dtype.hasobject:
            raise _NoSnapshot
        flat += (kind, value.dtype, value.shape, value.tobytes())
    elif kind is complex:
        flat += (kind, _COMPLEX(value.real, value.imag))
    else:
        raise _NoSnapshot


def leaves(sys, params=None):
    """Each leaf block of `sys` with its parameters, merged as
    python-control merges them (see `Diagram.leaf_params`)."""
    def walk(s, outer):
        if isinstance(s, control.InterconnectedSystem):
            for sub in s.syslist:
                local = dict(sub.params)
                local.update(s.params)
                local.update(outer)
                yield from walk(sub, local)
        else:
            yield s, outer

    top = dict(sys.params)
    top.update(params or {})
    yield from walk(sys, top)


_CACHE = weakref.WeakKeyDictionary()        # system -> (token, Diagram)
_LOCK = threading.Lock()                    # also guards Diagram.memo


def _token(sys):
    """What the flattening of `sys` depends on (None: not to be kept)."""
    if isinstance(sys, control.InterconnectedSystem):
        parts = [id(sys), sys.ninputs, tuple(sys.state_offset),
                 tuple(sys.input_offset)]
        for M in (sys.connect_map, sys.input_map, sys.output_map):
            M = np.asarray(M)
            parts += [M.shape, M.tobytes()]
        for sub in sys.syslist:
            sub_token = _token(sub)
            if sub_token is None:
                return None
            parts.append(sub_token)
        return tuple(parts)
    sizes = (id(sys), type(sys), sys.nstates, sys.ninputs, sys.noutputs)
    if isinstance(sys, control.TransferFunction):   # its realization's D
        return sizes + tuple(np.asarray(c, dtype=float).tobytes()
                             for c in sys.num_array.flat) + tuple(
            np.asarray(c, dtype=float).tobytes() for c in sys.den_array.flat)
    if isinstance(sys, control.StateSpace):
        return sizes + (np.asarray(sys.D).tobytes(),)
    return sizes + (getattr(sys, '_feedthrough', None),)


def flatten(sys):
    """Flatten `sys` (a leaf block or an interconnection) to a `Diagram`.

    The result is kept for the system while it does not change (see the
    module's notes) and shared: treat it as read-only.

    Raises
    ------
    ValueError
        If an interconnection's outputs read the inputs of a nested
        interconnection (not supported), or its feedthrough is implicit.
    """
    token = _token(sys)
    if token is None:
        return _flatten(sys)
    try:
        known = _CACHE.get(sys)
    except TypeError:                   # not weakly referable
        return _flatten(sys)
    if known is not None and known[0] == token:
        return known[1]
    diagram = _flatten(sys)
    diagram.inputs.setflags(write=False)
    diagram.output_map.setflags(write=False)
    with _LOCK:
        _CACHE[sys] = (token, diagram)
    return diagram


def _flatten(sys):
    """`flatten`, computed."""
    leaves, parents, states, outs, ins = [], [], [], [], []
    counts = dict(y=0, u=0)

    def leaf_index(block, path, state_start):
        leaves.append(block)
        parents.append(tuple(path))
        states.append(slice(state_start, state_start + block.nstates))
        outs.append(slice(counts['y'], counts['y'] + block.noutputs))
        ins.append(slice(counts['u'], counts['u'] + block.ninputs))
        counts['y'] += block.noutputs
        counts['u'] += block.ninputs

    # first pass: number every leaf output and input
    def number(s, path, state_start):
        if isinstance(s, control.InterconnectedSystem):
            for k, sub in enumerate(s.syslist):
                number(sub, path + [s], state_start + s.state_offset[k])
        else:
            leaf_index(s, path, state_start)

    number(sys, [], 0)
    ny, nu = counts['y'], counts['u']
    leaf_of = {id(b): k for k, b in enumerate(leaves)}
    A = np.zeros((nu, ny))          # leaf inputs = A @ Y + B @ Ul
    B = np.zeros((nu, nu))

    def output_expr(s):
        """(O, P): the outputs of `s` as O @ Y + P @ Ul."""
        if not isinstance(s, control.InterconnectedSystem):
            k = leaf_of[id(s)]
            O = np.zeros((s.noutputs, ny))
            O[:, outs[k]] = np.eye(s.noutputs)
            return O, np.zeros((s.noutputs, nu))
        subs = [output_expr(sub) for sub in s.syslist]
        O_int = np.vstack([o for o, _ in subs]) if subs else np.zeros((0, ny))
        P_int = np.vstack([p for _, p in subs]) if subs else np.zeros((0, nu))
        om = np.asarray(s.output_map, dtype=float)
        n_int = O_int.shape[0]
        om_y, om_u = om[:, :n_int], om[:, n_int:]
        O, P = om_y @ O_int, om_y @ P_int
        if np.any(om_u):
            for k, sub in enumerate(s.syslist):
                cols = om_u[:, s.input_offset[k]:
                            s.input_offset[k] + sub.ninputs]
                if not np.any(cols):
                    continue
                if isinstance(sub, control.InterconnectedSystem):
                    raise ValueError(
                        f"'{s.name}' has outputs that read the inputs of "
                        f"the interconnection '{sub.name}', which cannot "
                        f"be flattened")
                P[:, ins[leaf_of[id(sub)]]] += cols
        return O, P

    def feed(s, inA, inB):
        """Record the leaf inputs of `s`, whose inputs are inA@Y + inB@Ul."""
        if not isinstance(s, control.InterconnectedSystem):
            k = leaf_of[id(s)]
            A[ins[k]], B[ins[k]] = inA, inB
            return
        subs = [output_expr(sub) for sub in s.syslist]
        O_int = np.vstack([o for o, _ in subs]) if subs else np.zeros((0, ny))
        P_int = np.vstack([p for _, p in subs]) if subs else np.zeros((0, nu))
        cm = np.asarray(s.connect_map, dtype=float)
        im = np.asarray(s.input_map, dtype=float)
        for k, sub in enumerate(s.syslist):
            rows = slice(s.input_offset[k], s.input_offset[k] + sub.ninputs)
            feed(sub, cm[rows] @ O_int + im[rows] @ inA,
                 cm[rows] @ P_int + im[rows] @ inB)

    if sys.ninputs:
        raise ValueError(f"sys must have no external inputs; '{sys.name}' "
                         f"has {sys.ninputs}: connect them inside the "
                         f"diagram (e.g. with a source block)")
    feed(sys, np.zeros((0, ny)), np.zeros((0, nu)))
    if np.any(B):
        A = np.linalg.solve(np.eye(nu) - B, A)
    O, P = output_expr(sys)
    output_map = O + P @ A

    feedthrough = [block_info(b).feedthrough for b in leaves]
    owner = np.concatenate([np.full(b.noutputs, k)
                            for k, b in enumerate(leaves)]).astype(int) \
        if ny else np.zeros(0, int)
    deps = []
    for k in range(len(leaves)):
        rows = A[ins[k]][list(feedthrough[k])]
        deps.append(sorted(set(owner[np.nonzero(rows.any(axis=0))[0]]
                               .tolist())))
    return Diagram(system=sys, leaves=leaves, parents=parents, states=states,
                   outputs=outs, inputs=A, input_slices=ins,
                   output_map=output_map, feedthrough=feedthrough,
                   order=_order(deps))


def _order(deps):
    """Topological order of the leaves; None if their feedthrough loops."""
    order, state = [], [0] * len(deps)      # 0 new, 1 open, 2 done

    def visit(k):
        if state[k] == 1:
            return False
        if state[k] == 0:
            state[k] = 1
            if not all(visit(d) for d in deps[k]):
                return False
            state[k] = 2
            order.append(k)
        return True

    # blocks with no direct dependence first, then the rest as listed
    for k in sorted(range(len(deps)), key=lambda k: bool(deps[k])):
        if not visit(k):
            return None
    return order
