"""One-pass evaluation of an interconnected system.

`control.InterconnectedSystem` settles its static I/O (every subsystem's
output function) with a fixed-point loop: on every right-hand-side call it
evaluates all blocks once per pass, for (longest feedthrough chain + 2)
passes. When the blocks say which of them have direct feedthrough, one pass
in topological order gives the same values. `one_pass_system` builds such an
evaluator from the interconnection's public description (`syslist`,
`connect_map`, `output_map`, offsets) and wraps it in a plain
`control.NonlinearIOSystem` with the same states and outputs, so that
`control.input_output_response` simulates it exactly as it would the
original, only with fewer calls.
"""

import numpy as np

import control

__all__ = ['one_pass_system', 'feedthrough_inputs']


def feedthrough_inputs(block):
    """Indices of the inputs that a block's outputs depend on directly.

    A block built by this package lists them by name in
    ``block.feedthrough`` (for instance an approximator's outputs depend
    on ``x1..xi`` but not on ``Si``); True means all inputs, False none.
    A linear system feeds through the inputs with a nonzero column of D;
    any other block is assumed to feed through all of them (the safe
    choice).
    """
    declared = getattr(block, 'feedthrough', None)
    if declared is None and isinstance(block, control.StateSpace):
        return np.nonzero(np.any(np.asarray(block.D) != 0, axis=0))[0].tolist()
    if declared is None or declared is True:
        return list(range(block.ninputs))
    if declared is False:
        return []
    labels = list(block.input_labels)
    return sorted(labels.index(name) for name in declared)


def _order(deps):
    """Topological order of the blocks; None if their feedthrough loops."""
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


def _gather(matrix):
    """A fast way to compute ``matrix @ y``: a slice, indices or the matrix.

    Returns a callable of y. Rows that each pick one entry with gain 1
    become an index (a slice where the indices run consecutively); any
    other map stays a product, exactly as the stock loop computes it.
    """
    nz = matrix != 0
    if matrix.shape[0] and np.all(nz.sum(axis=1) == 1) \
            and np.all(matrix[nz] == 1):
        idx = nz.argmax(axis=1)
        if np.all(np.diff(idx) == 1):
            window = slice(int(idx[0]), int(idx[-1]) + 1)
            return lambda y: y[window]
        return lambda y: y[idx]
    if not matrix.shape[0]:
        return lambda y: y[:0]
    cols = matrix.shape[1]
    return lambda y: matrix @ y[:cols]


def one_pass_system(sys, name=None):
    """Evaluate an interconnected system's static I/O in one pass.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The diagram, as built by `control.interconnect`. It must have no
        external inputs.
    name : str, optional
        Name of the returned system (default ``sys.name``).

    Returns
    -------
    control.NonlinearIOSystem or None
        A system with the same states, outputs and parameters whose
        update and output functions evaluate each subsystem once per call,
        in topological order of the direct-feedthrough graph; None when
        the blocks' feedthrough forms a loop (an algebraic loop, or blocks
        that do not declare their feedthrough), in which case the stock
        fixed-point loop is the right tool.
    """
    if not isinstance(sys, control.InterconnectedSystem):
        raise TypeError(f"sys must be a control.InterconnectedSystem; "
                        f"got {sys!r}")
    if sys.ninputs:
        raise ValueError(f"sys must have no external inputs; "
                         f"'{sys.name}' has {sys.ninputs}")
    blocks = list(sys.syslist)
    nb = len(blocks)
    cmap = np.asarray(sys.connect_map, dtype=float)
    n_out = cmap.shape[1]
    out_of = np.concatenate(
        [np.full(b.noutputs, k) for k, b in enumerate(blocks)]).astype(int) \
        if n_out else np.zeros(0, int)
    ins = [slice(sys.input_offset[k], sys.input_offset[k] + b.ninputs)
           for k, b in enumerate(blocks)]
    outs = [slice(sys.output_offset[k], sys.output_offset[k] + b.noutputs)
            for k, b in enumerate(blocks)]
    sts = [slice(sys.state_offset[k], sys.state_offset[k] + b.nstates)
           for k, b in enumerate(blocks)]
    deps = []
    for k, b in enumerate(blocks):
        rows = cmap[ins[k]][feedthrough_inputs(b)]
        deps.append(sorted(set(out_of[np.nonzero(rows.any(axis=0))[0]]
                               .tolist())))
    if any(k in deps[k] for k in range(nb)):
        return None                     # a block feeding itself directly
    order = _order(deps)
    if order is None:
        return None

    feeds = [_gather(cmap[ins[k]]) for k in range(nb)]
    omap = np.asarray(sys.output_map, dtype=float)
    if np.any(omap[:, n_out:]):
        # outputs read subsystem inputs: append them to the output vector
        collect_inputs = True
    else:
        collect_inputs, omap = False, omap[:, :n_out]
    out_feed = _gather(omap)
    n_in = cmap.shape[0]

    def call(fcn, method):
        # a NonlinearIOSystem's own callback, or (a linear block) its
        # public dynamics/output method
        if fcn is not None:
            return fcn
        return lambda t, x, u, params: method(t, x, u, params)

    outfcns = [call(getattr(b, 'outfcn', None), b.output) for b in blocks]
    updfcns = [call(getattr(b, 'updfcn', None), b.dynamics) for b in blocks]
    dynamic = [k for k in range(nb) if blocks[k].nstates]
    cache = {'key': None, 'params': None}
    # no reference to `sys` itself: simulate caches this system in a
    # WeakKeyDictionary keyed by `sys`, which a reference would keep alive
    loop_params = dict(sys.params)

    def block_params(params):
        # python-control's precedence: block < interconnect < call
        if params is not cache['key']:
            merged = []
            for b in blocks:
                local = dict(b.params)
                local.update(loop_params)
                if params:
                    local.update(params)
                merged.append(local)
            cache['key'], cache['params'] = params, merged
        return cache['params']

    # blocks with an input that is not fed through are evaluated before
    # that input's source: their inputs are read again once all is known
    reread = [k for k, b in enumerate(blocks)
              if len(feedthrough_inputs(b)) < b.ninputs]

    def static_io(t, x, params):
        """All subsystem outputs, and every subsystem's settled inputs."""
        y = np.zeros(n_out + (n_in if collect_inputs else 0))
        us = [None] * nb
        p = block_params(params)
        for k in order:
            u = feeds[k](y)     # final in every fed-through entry
            us[k] = u
            y[outs[k]] = outfcns[k](t, x[sts[k]], u, p[k])
        for k in reread:
            us[k] = feeds[k](y)
        if collect_inputs:
            for k in range(nb):
                y[n_out + ins[k].start:n_out + ins[k].stop] = us[k]
        return y, us, p

    nx = sys.nstates

    def updfcn(t, x, u, params):
        x = np.ascontiguousarray(x)     # as the stock loop's copy: same sums
        y, us, p = static_io(t, x, params)
        dx = np.empty(nx)
        for k in dynamic:
            dx[sts[k]] = updfcns[k](t, x[sts[k]], us[k], p[k])
        return dx

    def outfcn(t, x, u, params):
        # input_output_response passes a strided column of the solution;
        # the stock loop copies it, and so must we for identical rounding
        y = static_io(t, np.array(x, dtype=float), params)[0]
        return out_feed(y)

    fused = control.NonlinearIOSystem(
        updfcn, outfcn, inputs=0, outputs=list(sys.output_labels),
        states=list(sys.state_labels), params=dict(sys.params),
        name=name or sys.name)

    def subsystem_inputs(t, x, params=None):
        """Each subsystem's input vector at (t, x), in `syslist` order."""
        return static_io(t, np.array(x, dtype=float), params)[1]

    fused.subsystem_inputs = subsystem_inputs
    for attr in ('breakpoints', 'evaluations', 'design'):
        if hasattr(sys, attr):
            setattr(fused, attr, getattr(sys, attr))
    return fused
