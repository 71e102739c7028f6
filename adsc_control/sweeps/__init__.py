"""Sweeps: many scenarios of one case, in parallel, as a table.

``sweep(case, scenarios)`` simulates each scenario (a dict of parameter
values, `paper_case` overrides, initial-state entries or a fault) of a
case on a process pool, a dask cluster or any
`concurrent.futures.Executor`, and returns a pandas table with one row
per scenario. `grid` and `random_faults` make scenario lists;
`fault_model` is the fault block whose every number is a run-time
parameter, so that one compiled loop serves all scenarios of a kind.
A sweep that would not fit in memory is refused up front with a
`SweepSizeError`; a worker process that dies costs only its scenario.
"""

from .driver import SerialExecutor, sweep
from .fault_model import KINDS, MODEL_KEYS, fault_model, kind_fault
from .limits import SweepSizeError
from .plan import ClosedLoop
from .scenarios import RANGES, grid, random_faults

__all__ = ['sweep', 'grid', 'random_faults', 'ClosedLoop',
           'SerialExecutor', 'fault_model', 'kind_fault', 'KINDS',
           'MODEL_KEYS', 'RANGES', 'SweepSizeError']
