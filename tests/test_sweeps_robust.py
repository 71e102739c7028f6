"""Sweeps that survive: dead workers, sys.exit, onsets at 0, bad keys,
sizes beyond the memory, windows beyond the horizon."""

import math
import os
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import pytest

import adsc_control as ac
from adsc_control.blocks import Block
from adsc_control.sweeps import (ClosedLoop, SerialExecutor, SweepSizeError,
                                 grid, random_faults, sweep)
from adsc_control.sweeps import limits

T = 0.3                     # python engine, short horizons
EXIT, KILL, SYS_EXIT = 1.0, 2.0, 3.0


def _dying_output(t, x, u, params):
    """v = u; scenario parameter ``die`` ends the process at t > 0.1 s."""
    how = params['die']
    if how and t > 0.1:
        if how == EXIT:
            os._exit(3)
        if how == KILL:
            os.kill(os.getpid(), signal.SIGKILL)
        if how == SYS_EXIT:
            sys.exit(3)
    return [u[0]]


def _killer():
    """A fault block (input u, output v) that dies when told to."""
    return Block(None, _dying_output, feedthrough=True, inputs=['u'],
                 outputs=['v'], params={'die': 0.0}, name='killer')


@pytest.fixture(scope="module")
def case():
    return ac.paper_case(1, t_final=T)


def _scenarios(deaths, count=4):
    """Scenarios of the killer block, `deaths` {index: how}."""
    block = _killer()
    return [{'fault': block, 'die': deaths.get(k, 0.0),
             'tau3': 0.02 + 0.002 * k} for k in range(count)]


def _figures(table):
    return table.drop(columns=['wall_time_s', 'cpu_time_s', 'die'])


@pytest.fixture(scope="module")
def reference(case):
    """The same scenarios, nobody dying, in this process."""
    return sweep(case, _scenarios({}), engine='python',
                 executor=SerialExecutor(), progress=False, keep=['e'])


class Recording(SerialExecutor):
    """A SerialExecutor that counts the tasks it was given."""

    def __init__(self):
        self.tasks = 0

    def submit(self, fn, /, *args, **kwargs):
        self.tasks += 1
        return super().submit(fn, *args, **kwargs)


# -- 1. a worker that dies ----------------------------------------------------

@pytest.mark.parametrize("own_pool", [True, False])
def test_a_killed_worker_is_a_failed_row_and_the_pool_is_rebuilt(
        case, reference, own_pool):
    deaths = {0: EXIT, 3: KILL}
    scenarios = _scenarios(deaths)
    if own_pool:
        table, traces = sweep(case, scenarios, engine='python', executor=2,
                              progress=False, chunksize=2, keep=['e'])
    else:
        with ProcessPoolExecutor(2) as pool:
            table, traces = sweep(case, scenarios, engine='python',
                                  executor=pool, progress=False,
                                  chunksize=2, keep=['e'])
    assert list(table.index) == list(range(4))
    assert list(~table.success) == [k in deaths for k in range(4)]
    assert "worker died" in table.message[0]
    assert "exit code 3" in table.message[0]
    assert "signal 9 (SIGKILL)" in table.message[3]
    assert "BrokenProcessPool" in table.message[3]
    assert table.evaluations[0] == 0 and math.isnan(table.max_abs_e[3])
    # every other scenario's row and trace: as when nobody dies
    survivors = [1, 2]
    pd.testing.assert_frame_equal(_figures(table).loc[survivors],
                                  _figures(reference[0]).loc[survivors])
    np.testing.assert_array_equal(traces['e'][survivors],
                                  reference[1]['e'][survivors])
    assert np.isnan(traces['e'][[0, 3]]).all()


@pytest.mark.parametrize("executor", ['serial', 'pool'])
def test_sys_exit_in_a_scenario_is_a_failed_row(case, reference,
                                                executor):
    scenarios = _scenarios({1: SYS_EXIT}, count=3)
    where = SerialExecutor() if executor == 'serial' else 2
    table = sweep(case, scenarios, engine='python', executor=where,
                  progress=False, chunksize=2)
    assert list(table.success) == [True, False, True]
    assert "SystemExit" in table.message[1]
    assert "sys.exit(3)" in table.message[1]
    pd.testing.assert_frame_equal(_figures(table).loc[[0, 2]],
                                  _figures(reference[0]).loc[[0, 2]])


def test_a_worker_killed_on_dask_is_a_failed_row(case, reference):
    distributed = pytest.importorskip("distributed")
    import dask
    scenarios = _scenarios({1: KILL}, count=3)
    start = time.perf_counter()
    # KilledWorker once a task's workers died more often than allowed:
    # here at once (the default, 3 retries, costs a worker start each)
    with dask.config.set({'distributed.scheduler.allowed-failures': 0}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1,
                                     processes=True, dashboard_address=None,
                                     silence_logs=50) as cluster, \
            distributed.Client(cluster) as client:
        table = sweep(case, scenarios, engine='python',
                      executor=client.get_executor(), progress=False,
                      chunksize=1)
    assert time.perf_counter() - start < 60
    assert list(table.success) == [True, False, True]
    assert "KilledWorker" in table.message[1]
    assert "signal 9 (SIGKILL)" in table.message[1]
    pd.testing.assert_frame_equal(_figures(table).loc[[0, 2]],
                                  _figures(reference[0]).loc[[0, 2]])


# -- 2. a case's onset t1 = 0 -------------------------------------------------

def test_a_case_onset_at_zero_starts_a_swapped_in_fault_at_zero():
    case = ac.paper_case(1, t_final=T, t1=0.0)
    table = sweep(case, [{'fault': 'float_fault'},
                         {'fault': 'float_fault', 't1': 0.0},
                         {'fault': 'float_fault', 't1': 5.0}],
                  engine='python', executor=SerialExecutor(), progress=False)
    figures = table.drop(columns=['t1', 'wall_time_s', 'cpu_time_s'])
    pd.testing.assert_series_equal(figures.loc[0], figures.loc[1],
                                   check_names=False)
    assert table.max_abs_e[0] != table.max_abs_e[2]


def test_a_case_without_fault_starts_a_swapped_in_fault_at_5_s():
    case = ac.paper_case(1, t_final=5.2, fault=False)   # its t1 is 0
    table = sweep(case, [{'fault': 'bias', 'f0': 0.5},
                         {'fault': 'bias', 'f0': 0.5, 't1': 5.0},
                         {'fault': 'bias', 'f0': 0.5, 't1': 0.0,
                          't_final': 1.0}],
                  engine='python', executor=SerialExecutor(), progress=False)
    figures = table.drop(columns=['t1', 't_final', 'wall_time_s',
                                  'cpu_time_s'])
    pd.testing.assert_series_equal(figures.loc[0], figures.loc[1],
                                   check_names=False)
    assert table.max_abs_e_0_1[0] != table.max_abs_e_0_1[2]


# -- 3. unknown keys, refused before anything runs ---------------------------

@pytest.mark.parametrize("scenario, match", [
    ({'tau_3': 0.05}, r"scenarios\[1\] has unknown key 'tau_3' "
     r"\(closest: 'tau3'"),
    ({'fault': 'bias', 'tau_3': 0.05}, r"unknown key 'tau_3' \(closest: "
     r"'tau3'"),
    ({'params': {'tau_3': 0.05}}, r"scenarios\[1\]\['params'\] has unknown "
     r"key 'tau_3' \(closest: 'tau3'"),
    ({'fualt': 'bias'}, r"unknown key 'fualt'.*\(closest: 'fault'\)"),
    ({'t_finale': 2.0}, r"unknown key 't_finale'.*\(closest: 't_final'\)"),
    ({'params': {'x0': (1.0, 0.0, 0.0)}}, r"\['params'\] has unknown key "
     r"'x0'"),
    ({'backlash_width': 0.1}, r"'backlash_width' is a constant of "
     r"fault='backlash'"),
])
def test_an_unknown_key_is_refused_before_any_run(case, scenario, match):
    executor = Recording()
    with pytest.raises(ValueError, match=match):
        sweep(case, [{}, scenario], engine='python', executor=executor,
              progress=False)
    assert executor.tasks == 0


def test_an_unknown_key_of_a_closed_loop_names_the_closest(case):
    loop = ClosedLoop(case.closed_loop, case.initial_state,
                      np.linspace(0, 0.5, 51))
    with pytest.raises(ValueError, match=r"unknown key 'c_1' \(closest: "
                       r"'c1'.*no block of 'adsc' reads it"):
        sweep(loop, [{'c_1': 2.0}], engine='python', executor=Recording(),
              progress=False)


def test_sweep_options_in_a_scenario_stay_accepted(case):
    table = sweep(case, [{'fault': 'dead_zone', 'dead_zone_width': 0.1,
                          'c': (2.0, 1.5, 1.0), 'x0': (0.5, 0.0, 0.0),
                          't_final': 0.2, 'delta_hat': 0.2,
                          'params': {'tau3': 0.03}}],
                  engine='python', executor=SerialExecutor(), progress=False)
    assert bool(table.success[0]), table.message[0]
    assert table.t_end[0] == 0.2


# -- 4. sizes -----------------------------------------------------------------

def test_traces_beyond_the_memory_are_refused_with_the_estimate(case):
    free = limits.available_memory()
    if free is None:
        pytest.skip("no estimate of the memory available here")
    points = 1_000_001                  # t_final 10 000 s every 0.01 s
    count = free // (limits.TRACE_BYTES * points) + 2
    scenarios = [{}] * (count - 1) + [{'t_final': 1e4}]
    executor, start = Recording(), time.perf_counter()
    with pytest.raises(SweepSizeError, match=rf"sweep needs about .* for "
                       rf"{count} scenarios .*keep=\['e'\] over {points} "
                       rf"output points.*memory available.*fewer output "
                       rf"points.*keep= fewer signals"):
        sweep(case, scenarios, keep=['e'], executor=executor,
              progress=False)
    assert executor.tasks == 0 and time.perf_counter() - start < 10
    assert issubclass(SweepSizeError, ValueError)
    assert issubclass(SweepSizeError, MemoryError)


def test_rows_beyond_the_memory_are_refused(case, monkeypatch):
    free = 3 * limits.ROW_BYTES - 1
    monkeypatch.setattr(limits, 'available_memory', lambda: free)
    executor = Recording()
    with pytest.raises(SweepSizeError, match=rf"for 3 scenarios \(.* of "
                       rf"table rows\), more than the {limits.size(free)}"):
        sweep(case, [{}] * 3, executor=executor, progress=False)
    assert executor.tasks == 0
    # what fits goes on
    sweep(case, [{'t_final': 0.05}] * 2, engine='python', executor=executor,
          progress=False)
    assert executor.tasks > 0


def test_random_faults_and_grid_refuse_more_than_the_memory_at_once():
    start = time.perf_counter()
    with pytest.raises(SweepSizeError, match=r"n = 10000000000 scenarios "
                       r"need about 15 TB .*ask for at most \d+"):
        random_faults(10 ** 10)
    with pytest.raises(SweepSizeError, match=r"grid = 10000000000 "
                       r"scenarios need about"):
        grid(tau3=range(10 ** 5), c1=range(10 ** 5))
    assert time.perf_counter() - start < 2


# -- 5. windows beyond the horizon --------------------------------------------

@pytest.mark.parametrize("scenarios, windows, match", [
    ([{}], [(10.0, 20.0)], r"\[10, 20\] s, beyond the horizon \[0, 0.3\] "
     r"s of the runs"),
    ([{}], [(0.0, 0.2), (0.2, 2.0)], r"\[0.2, 2\] s, beyond the horizon"),
    ([{}, {'t_final': 0.2}], [(0.0, 0.25)], r"\[0, 0.25\] s, beyond the "
     r"horizon \[0, 0.2\] s of the shortest scenario"),
    ([{}], [(0.101, 0.109)], r"\[0.101, 0.109\] s, which holds no output "
     r"point"),
])
def test_a_window_beyond_the_horizon_is_refused(case, scenarios, windows,
                                                match):
    executor = Recording()
    with pytest.raises(ValueError, match=match):
        sweep(case, scenarios, windows=windows, engine='python',
              executor=executor, progress=False)
    assert executor.tasks == 0


def test_default_windows_stop_at_the_shortest_horizon():
    case = ac.paper_case(1, t_final=1.2)        # windows [0, 1], [1, 1.2]
    table = sweep(case, [{'t_final': 0.5}, {}], engine='python',
                  executor=SerialExecutor(), progress=False)
    assert table.success.all()
    figures = table.drop(columns=['message', 't_final'])
    assert np.isfinite(figures.to_numpy(dtype=float)).all()
    assert 'max_abs_e_0_0.5' in table and 'max_abs_e_1_1.2' not in table
