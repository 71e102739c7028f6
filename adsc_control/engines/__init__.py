"""The simulation engines, and the registry `simulate` picks them from.

Importing this package imports nothing heavy: each engine lives in its
own module (`adsc_control.engines.python`, `adsc_control.engines.numba`,
...), imported by `runner` the first time that engine is asked for; the
numba engine imports numba and compiles, or loads from the disk cache,
only then.

Every engine is a runner class with the same small interface, which
`adsc_control.simulation.simulate` uses and nothing else:

- ``Runner(sys, diagram, params, counter, *, ivp, method, fast,
  record_steps)`` sets up one run of the closed loop `sys` (`diagram` its
  `flatten(sys)`), counting evaluations on `counter`
  (`adsc_control.engines.segment.Counter`);
- ``run(t0, t1, tout, x0, Y, X, state_bound, budget, horizon)`` integrates
  one segment, writing the outputs and states at the times `tout` into the
  rows of `Y` and `X`, and returns a `segment.Segment`, or raises
  `segment.BlockFailure` (with the rows up to the last accepted step
  written);
- ``output(t, x)``, ``leaf_inputs(t, x)``, ``leaf_params`` and
  ``step_outputs()`` give one output vector, every leaf's input, the merged
  parameters, and the outputs at the accepted steps recorded.

No engine module imports `adsc_control.simulation`.
"""

import importlib

__all__ = ['ENGINES', 'runner']

#: Engine name -> (module, runner class), imported on first use.
_REGISTRY = {
    'python': ('adsc_control.engines.python', 'PythonEngine'),
    'numba': ('adsc_control.engines.numba', 'NumbaEngine'),
}

#: The engines `simulate` knows.
ENGINES = tuple(_REGISTRY)


def runner(name):
    """The runner class of engine `name` (its module imported now).

    Raises
    ------
    KeyError
        If `name` is not in `ENGINES`.
    ImportError
        If the engine's dependencies (numba) are missing.
    """
    module, cls = _REGISTRY[name]
    return getattr(importlib.import_module(module), cls)
