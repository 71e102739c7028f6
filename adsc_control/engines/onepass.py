"""A diagram's blocks evaluated once each per call (the python engine).

`control.InterconnectedSystem` settles its static I/O with a fixed-point
loop: on every right-hand-side call it evaluates all blocks once per pass,
for (longest feedthrough chain + 2) passes. When the blocks declare their
direct feedthrough (`adsc_control.Block`), one pass in topological order
gives the same values. `one_pass_system` builds such an evaluator from a
flattened `Diagram` and wraps it in a plain `control.NonlinearIOSystem`
with the same states and outputs, so that `control.input_output_response`
simulates it exactly as it would the original, with fewer calls.

The evaluator is built for one run: the parameters are merged once, as
python-control merges them, when it is built, and nothing of it is shared
with another run or thread.
"""

from typing import NamedTuple

import numpy as np

import control

from .diagram import flatten
from .segment import BlockFailure

__all__ = ['one_pass_system', 'OnePass']


class OnePass(NamedTuple):
    """A diagram evaluated in one pass: see `one_pass_system`."""

    system: object          #: the NonlinearIOSystem to integrate
    leaf_inputs: object     #: leaf_inputs(t, x): each leaf's input vector
    leaf_params: list       #: each leaf's merged parameters


def _gather(matrix):
    """A fast way to compute ``matrix @ y``: a slice, indices or the matrix.

    Returns a callable of y. Rows that each pick one entry with gain 1
    become an index (a slice where the indices run consecutively); any
    other map stays a product, exactly as the stock loop computes it.
    """
    nz = matrix != 0
    if not matrix.shape[0]:
        return lambda y: y[:0]
    if np.all(nz.sum(axis=1) == 1) and np.all(matrix[nz] == 1):
        idx = nz.argmax(axis=1)
        if np.all(np.diff(idx) == 1):
            window = slice(int(idx[0]), int(idx[-1]) + 1)
            return lambda y: y[window]
        return lambda y: y[idx]
    return lambda y: matrix @ y


def _callbacks(block):
    """The block's update and output callables of (t, x, u, params)."""
    upd = getattr(block, 'updfcn', None)
    out = getattr(block, 'outfcn', None)
    if upd is None or out is None:      # a linear system: public methods
        upd = (lambda t, x, u, params, b=block: b.dynamics(t, x, u, params))
        out = (lambda t, x, u, params, b=block: b.output(t, x, u, params))
    return upd, out


def one_pass_system(sys, params=None, counter=None, diagram=None):
    """Evaluate a diagram's static I/O in one pass, for one run.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The diagram, as built by `control.interconnect` (nested
        interconnections are flattened). It must have no external inputs.
    params : dict, optional
        The run's parameters, merged over the blocks' and the
        interconnections' own as python-control does.
    counter : Counter, optional
        Counts the right-hand-side evaluations and enforces its limit.
    diagram : Diagram, optional
        `flatten(sys)`, if already at hand.

    Returns
    -------
    OnePass or None
        ``system``: a `control.NonlinearIOSystem` with the same states and
        outputs (and no inputs) whose update and output functions evaluate
        each leaf block once per call; ``leaf_inputs(t, x)``; and the
        merged ``leaf_params``. None when the blocks' feedthrough forms a
        loop, in which case the stock fixed-point loop is the right tool.
    """
    if not isinstance(sys, control.InterconnectedSystem):
        raise TypeError(f"sys must be a control.InterconnectedSystem; "
                        f"got {sys!r}")
    d = flatten(sys) if diagram is None else diagram
    if d.order is None:
        return None
    blocks = d.leaves
    nb = len(blocks)
    p = d.leaf_params(params)
    feeds = [_gather(d.inputs[d.input_slices[k]]) for k in range(nb)]
    out_feed = _gather(d.output_map)
    calls = [_callbacks(b) for b in blocks]
    outs, sts = d.outputs, d.states
    n_y = d.inputs.shape[1]
    dynamic = [k for k in range(nb) if blocks[k].nstates]
    # blocks with an input that is not fed through are evaluated before
    # that input's source: their inputs are read again once all is known
    reread = [k for k, b in enumerate(blocks)
              if len(d.feedthrough[k]) < b.ninputs]
    order = d.order

    # one tuple per block, in evaluation order: no indexing in the loop
    plan = [(k, feeds[k], outs[k], calls[k][1], sts[k], p[k])
            for k in order]
    late = [(k, feeds[k]) for k in reread]

    def static_io(t, x):
        """All leaf outputs, and every leaf's settled inputs."""
        y = np.zeros(n_y)
        us = [None] * nb
        for k, feed, out, fn, st, pk in plan:
            u = feed(y)         # final in every fed-through entry
            us[k] = u
            try:
                y[out] = fn(t, x[st], u, pk)
            except Exception as exc:
                raise BlockFailure(exc, t, 0, blocks[k].name,
                                   'outfcn') from exc
        for k, feed in late:
            us[k] = feed(y)
        return y, us

    nx = sys.nstates
    states_plan = [(k, calls[k][0], sts[k], p[k]) for k in dynamic]

    def updfcn(t, x, u, _):
        if counter is not None:
            counter.tick(t)
        x = np.ascontiguousarray(x)
        y, us = static_io(t, x)
        dx = np.empty(nx)
        for k, fn, st, pk in states_plan:
            try:
                dx[st] = fn(t, x[st], us[k], pk)
            except Exception as exc:
                raise BlockFailure(exc, t, 0, blocks[k].name,
                                   'updfcn') from exc
        return dx

    def outfcn(t, x, u, _):
        # input_output_response passes a strided column of the solution
        return out_feed(static_io(t, np.array(x, dtype=float))[0])

    def leaf_inputs(t, x):
        """Each leaf's input vector at (t, x), in `diagram.leaves` order."""
        return static_io(t, np.array(x, dtype=float))[1]

    fused = control.NonlinearIOSystem(
        updfcn, outfcn, inputs=0, outputs=list(sys.output_labels),
        states=list(sys.state_labels), name=sys.name)
    return OnePass(fused, leaf_inputs, p)
