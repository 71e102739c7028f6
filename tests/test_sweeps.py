"""Sweeps: same numbers everywhere, failed rows, seeds, CLI."""

import argparse
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import pytest

import adsc_control as ac
from adsc_control.metrics import case_metrics
from adsc_control.cli import sweep as sweep_cli
from adsc_control.faults import FAULTS
from adsc_control.sweeps import (ClosedLoop, SerialExecutor, grid,
                                 random_faults, sweep)

T = 1.5          # short horizons: the python engine, seconds per test


@pytest.fixture(scope="module")
def short_case():
    return ac.paper_case(1, t_final=T)


def _scenarios():
    """Run-time params, a design override, faults of three structures."""
    return [{'tau3': 0.03}, {'c': (2.0, 1.5, 1.0), 'x0': (0.8, 0.5, 0.0)},
            {'fault': 'bias', 't1': 0.4, 'f0': 0.05},
            {'fault': 'dead_zone', 't1': 0.5, 'dead_zone_width': 0.3,
             'rho': 0.6, 'rho_amp': 0.2, 'rho_freq': 2.0},
            {'fault': 'reversal', 't1': 0.3}]


def _same(a, b):
    cols = [c for c in a.columns if c not in ('wall_time_s', 'cpu_time_s')]
    pd.testing.assert_frame_equal(a[cols], b[cols])


def test_serial_pool_and_dask_give_the_same_table(short_case):
    distributed = pytest.importorskip("distributed")
    scenarios = _scenarios()
    serial, traces = sweep(short_case, scenarios, engine='python',
                           executor=SerialExecutor(), progress=False,
                           keep=['e', 'u'])
    with ProcessPoolExecutor(2) as pool:
        pooled, pooled_traces = sweep(short_case, scenarios,
                                      engine='python', executor=pool,
                                      progress=False, keep=['e', 'u'],
                                      chunksize=2)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2,
                                  processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dasked = sweep(short_case, scenarios, engine='python',
                       executor=client.get_executor(), progress=False)
    _same(serial, pooled)
    _same(serial, dasked)
    assert traces.equals(pooled_traces)
    assert list(serial.index) == list(range(len(scenarios)))
    assert list(serial['fault'][2:]) == ['bias', 'dead_zone', 'reversal']
    assert serial['c_1'][1] == 2.0 and math.isnan(serial['c_1'][0])
    # the table holds what a direct run gives (the same converged
    # tolerance, the figures of case_metrics)
    direct = short_case.simulate(engine='python', params={'tau3': 0.03})
    e = np.asarray(direct.outputs['e'])
    assert serial['max_abs_e_0_1'][0] == case_metrics(
        direct, windows=[(0.0, 1.0)])['windows'][0]['max_abs_e']
    assert serial['evaluations'][0] == direct.rhs_evaluations
    np.testing.assert_array_equal(traces['e'][0], e)
    assert traces['e'].dims == ('scenario', 'time')
    assert traces['time'][-1] == T


def test_numba_is_the_default_and_matches_a_direct_run(short_case):
    scenarios = grid(tau3=[0.02, 0.04], c1=[2.7])
    serial = sweep(short_case, scenarios, executor=SerialExecutor(),
                   progress=False)
    pooled = sweep(short_case, scenarios, executor=2, progress=False)
    _same(serial, pooled)
    direct = short_case.simulate(engine='numba',
                                 params={'tau3': 0.04, 'c1': 2.7})
    assert serial['evaluations'][1] == direct.rhs_evaluations
    T_end = float(direct.time[-1])
    assert serial['max_abs_e'][1] == case_metrics(
        direct, windows=[(1.0, T_end)])['windows'][0]['max_abs_e']
    loose = sweep(short_case, scenarios[1:], executor=SerialExecutor(),
                  progress=False, tolerance='scipy')
    assert loose['evaluations'][0] == short_case.simulate(
        engine='numba', tolerance='scipy',
        params={'tau3': 0.04, 'c1': 2.7}).rhs_evaluations
    assert loose['evaluations'][0] < direct.rhs_evaluations


def _direct(case, scenario, windows):
    """A scenario run by hand: its loop built here, `simulate` at the
    converged tolerance, `case_metrics` of the response."""
    from adsc_control.cases import TOLERANCES
    from adsc_control.closed_loop import adsc_closed_loop
    from adsc_control.sweeps.fault_model import kind_fault
    loop = adsc_closed_loop(case.plant, kind_fault(scenario['fault']),
                            case.reference, case.design)
    base = dict(zip(case.closed_loop.state_labels, case.initial_state))
    x0 = [base.get(s, 0.0) for s in loop.state_labels]
    params = {k: v for k, v in scenario.items() if k != 'fault'}
    resp = ac.simulate(loop, case.timepts(), x0, params=params,
                       engine='numba', record_steps=True, ignore_errors=True,
                       solve_ivp_kwargs=TOLERANCES['converged'])
    if not resp.success:
        return resp, None
    return resp, case_metrics(resp, windows=windows)


def test_fault_rows_on_a_pool_are_direct_runs_to_1e_9(short_case):
    """Random fault scenarios on a process pool (twice: the second sweep
    finds its loops built), against `simulate` run directly."""
    # dead_zone, bias, and a saturation that diverges (a failed row)
    scenarios = random_faults(3, seed=5, t1=(0.2, 1.0),
                              kinds=['dead_zone', 'bias', 'saturation'])
    with ProcessPoolExecutor(2) as pool:
        first = sweep(short_case, scenarios, executor=pool, progress=False,
                      chunksize=1)
        again = sweep(short_case, scenarios[::-1], executor=pool,
                      progress=False, chunksize=2)
    _same(first, again.iloc[::-1].set_axis(first.index)[first.columns])
    windows = [(1.0, T), (0.0, 1.0), (1.0, T)]
    for k, scenario in enumerate(scenarios):
        resp, direct = _direct(short_case, scenario, windows)
        row = first.loc[k]
        assert row['evaluations'] == resp.rhs_evaluations
        assert row['success'] == resp.success == (k != 2)
        if not resp.success:
            assert row['message'] == resp.message
            assert row['t_end'] == resp.time[-1] < T
            continue
        got = [row['max_abs_e'], row['max_abs_e_0_1'], row['rms_e_0_1'],
               row['max_abs_e_1_1.5'], row['rms_e_1_1.5'],
               row['peak_abs_u'], row['control_energy'],
               row['delta_hat_min'], row['delta_hat_max']]
        want = [direct['windows'][0]['max_abs_e'],
                direct['windows'][1]['max_abs_e'],
                direct['windows'][1]['rms_e'],
                direct['windows'][2]['max_abs_e'],
                direct['windows'][2]['rms_e'],
                direct['peak_abs_u'], direct['control_energy'],
                *direct['delta_hat_range']]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def _worker_state():
    """What a process keeps: its tokens, and by structure the engines a
    loop is warm for and the loop's id (a forked child's inherited
    objects keep their parent's ids)."""
    from adsc_control.sweeps import worker
    return (list(worker._TARGETS),
            {key[1]: (sorted(loop.warm), id(loop))
             for key, loop in worker._LOOPS.items()})


def test_workers_keep_the_loops_of_a_case_across_sweeps(short_case):
    scenarios = [{'fault': 'bias', 't1': 0.4, 'f0': 0.05},
                 {'fault': 'dead_zone', 't1': 0.5}]
    other = ac.paper_case(1, t_final=1.0)
    from adsc_control.sweeps import worker
    # a forked worker inherits this process's caches (earlier sweeps on a
    # SerialExecutor in the same test process): start it with none
    worker._LOOPS.clear()
    worker._TARGETS.clear()
    with ProcessPoolExecutor(1) as pool:
        sweep(short_case, scenarios, executor=pool, progress=False)
        tokens, loops = pool.submit(_worker_state).result()
        assert len(tokens) == 1
        assert {s: warm for s, (warm, _) in loops.items()} == {
            ('kind', 'bias'): ['numba'], ('kind', 'dead_zone'): ['numba']}
        # the same case again: the same token, the very same loops
        sweep(short_case, scenarios[:1], executor=pool, progress=False)
        assert pool.submit(_worker_state).result() == (tokens, loops)
        sweep(other, scenarios[:1], executor=pool, progress=False)
        assert len(pool.submit(_worker_state).result()[0]) == 2


def test_a_pool_forked_later_is_born_with_the_loops(short_case):
    import multiprocessing
    from adsc_control.sweeps import driver, worker
    fork = multiprocessing.get_context('fork')
    spawn = multiprocessing.get_context('spawn')
    scenarios = [{'fault': 'bias', 't1': 0.4, 'f0': 0.05}, {'tau3': 0.03}]
    with ProcessPoolExecutor(1, mp_context=spawn) as pool:
        assert not driver._forks_later(pool)
    with ProcessPoolExecutor(1, mp_context=fork) as pool:
        assert driver._forks_later(pool)
        serial = sweep(short_case, scenarios, executor=SerialExecutor(),
                       progress=False)
        worker._LOOPS.clear()
        worker._TARGETS.clear()
        pooled = sweep(short_case, scenarios, executor=pool, progress=False)
        assert not driver._forks_later(pool)        # started now
        # warmed here before the fork: the worker has these very loops
        ours = _worker_state()
        assert {s: warm for s, (warm, _) in ours[1].items()} == {
            ('kind', 'bias'): ['numba'], None: ['numba']}
        assert pool.submit(_worker_state).result() == ours
    _same(serial, pooled)


def test_a_diverging_or_refused_scenario_is_a_failed_row(short_case):
    table = sweep(short_case, [{'fault': 'reversal', 't1': 0.2}, {},
                               {'rho': 0.3, 'rho_amp': 0.5}],
                  engine='python', executor=SerialExecutor(),
                  progress=False)
    assert list(table.success) == [False, True, False]
    assert "diverged" in table.message[0] and table.t_end[0] < T
    assert table.message[1] == '' and table.t_end[1] == T
    assert "rho - |rho_amp| must be positive" in table.message[2]
    assert table.evaluations[2] == 0


def test_a_closed_loop_tuple_is_a_case(short_case):
    loop, x0 = short_case.closed_loop, short_case.initial_state
    pts = np.linspace(0, 1, 101)
    table = sweep((loop, x0, pts), [{'c2': 1.0}, {'delta_hat': 0.5}],
                  engine='python', executor=SerialExecutor(),
                  progress=False)
    x = np.array(x0)
    x[list(loop.state_labels).index('delta_hat')] = 0.5
    direct = ac.simulate(loop, pts, x, record_steps=True,
                         solve_ivp_kwargs=ac.cases.TOLERANCES['converged'])
    assert table.evaluations[1] == direct.rhs_evaluations
    assert table.delta_hat_max[1] == case_metrics(
        direct, windows=[(0.0, 1.0)])['delta_hat_range'][1]
    with pytest.raises(ValueError, match="'fault' needs a PaperCase"):
        sweep(ClosedLoop(loop, x0, pts), [{'fault': 'bias'}],
              executor=SerialExecutor())


def test_random_faults_are_reproducible_from_the_seed():
    first = random_faults(30, seed=3)
    assert first == random_faults(30, seed=3)
    assert first[:5] == random_faults(5, seed=3)   # each has its stream
    other = random_faults(30, seed=4)
    assert other != first and other[0] != first[0]
    kinds = {s['fault'] for s in random_faults(200, seed=0)}
    assert kinds == set(FAULTS)
    for s in random_faults(200, seed=1, rho=(0.2, 0.9)):
        assert 0.2 - 1e-12 <= s['rho'] - abs(s['rho_amp'])
        assert s['rho'] + abs(s['rho_amp']) <= 0.9 + 1e-12 \
            or s['fault'] == 'bias'
        assert 0 <= s['t1'] <= 15
    assert {s['fault'] for s in random_faults(20, kinds=['dead_zone'])} \
        == {'dead_zone'}


def test_grid_is_full_factorial_in_order():
    points = grid(tau3=[0.02, 0.05], c1=[1.0, 2.0, 3.0])
    assert len(points) == 6 and points == grid(tau3=[0.02, 0.05],
                                               c1=[1.0, 2.0, 3.0])
    assert points[0] == {'tau3': 0.02, 'c1': 1.0}
    assert points[3] == {'tau3': 0.05, 'c1': 1.0}
    crossed = grid(random_faults(2, seed=1), tau3=np.array([0.02, 0.05]))
    assert len(crossed) == 4 and crossed[1]['tau3'] == 0.05
    assert type(crossed[1]['tau3']) is float
    assert crossed[0]['fault'] == crossed[1]['fault']


@pytest.mark.parametrize("call, error, match", [
    (lambda c: sweep(c, {'tau3': 0.1}), TypeError, "scenarios must be a "
     "list of dicts"),
    (lambda c: sweep(c, []), ValueError, "at least one scenario"),
    (lambda c: sweep(c, [{'bogus': 1}]), ValueError, "unknown key 'bogus'"),
    (lambda c: sweep(c, [{'dead_zone_width': 1}]), ValueError,
     "fault='dead_zone'"),
    (lambda c: sweep(c, [{'tau3': 'x'}]), TypeError, r"\['tau3'\]"),
    (lambda c: sweep(c, [{'tau3': math.nan}]), ValueError, "finite"),
    (lambda c: sweep(c, [{'rho': math.sin}]), TypeError, "rho_amp"),
    (lambda c: sweep(c, [{'fault': 'melt'}]), ValueError, "'melt'"),
    (lambda c: sweep(c, [{'c': (1.0, 2.0)}]), ValueError, "c must have 3"),
    (lambda c: sweep(c, [{}], engine='fortran'), ValueError, "engine"),
    (lambda c: sweep(c, [{}], executor='pool'), TypeError, "executor"),
    (lambda c: sweep(c, [{}], executor=0), ValueError, "executor"),
    (lambda c: sweep(c, [{}], keep=['nope']), ValueError, "keep"),
    (lambda c: sweep(c, [{}], progress='yes'), TypeError, "progress"),
    (lambda c: sweep(c, [{}], chunksize=0), ValueError, "chunksize"),
    (lambda c: sweep(c, [{}], windows=[(2, 1)]), ValueError, "windows"),
    (lambda c: sweep(object(), [{}]), TypeError, "case must be"),
    (lambda c: random_faults(0), ValueError, "n must be"),
    (lambda c: random_faults(3, seed=-1), ValueError, "seed must be"),
    (lambda c: random_faults(3, kinds=['melt']), ValueError, "kinds"),
    (lambda c: random_faults(3, rho=(0.0, 1.0)), ValueError, "rho"),
    (lambda c: grid(), ValueError, "at least one axis"),
    (lambda c: grid(tau3=0.1), TypeError, "tau3"),
    (lambda c: grid(tau3=[]), ValueError, "tau3"),
])
def test_bad_arguments_raise_naming_them(short_case, call, error, match):
    with pytest.raises(error, match=match):
        call(short_case)


def test_progress_bar_counts_scenarios(short_case, capsys):
    sweep(short_case, [{}], engine='python', executor=SerialExecutor(),
          progress=True)
    assert "1/1" in capsys.readouterr().err


def _parser():
    parser = argparse.ArgumentParser(prog='adsc-control')
    sweep_cli.add_parser(parser.add_subparsers(dest='command'))
    return parser


def test_cli_writes_table_and_figure(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = _parser().parse_args(
        ['sweep', '--case', '1', '--scenarios', '2', '--seed', '1',
         '--out', str(out), '--workers', '1', '--engine', 'python',
         '--t-final', str(T), '--no-progress'])
    assert sweep_cli.run(args) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        'sweep.csv', 'sweep.parquet', 'sweep.png']
    table = pd.read_parquet(out / 'sweep.parquet')
    assert list(table.fault) == [s['fault'] for s in
                                 random_faults(2, seed=1)]
    assert len(pd.read_csv(out / 'sweep.csv')) == 2
    assert "1 of 2 ran to 1.5 s" in capsys.readouterr().out


@pytest.mark.parametrize("argv, names", [
    (['--scenarios', '0'], ["argument --scenarios", "'0'"]),
    (['--case', '4'], ["argument --case", "'4'"]),
    (['--workers', 'two'], ["argument --workers", "'two'"]),
    (['--t-final', '-1'], ["argument --t-final", "'-1'"]),
    (['--t-final', '500000'], ["argument --t-final", "'500000'",
                               "at most 100,", "budget"]),
    (['--scenarios', '10000000000'], ["argument --scenarios",
                                      "'10000000000'", "at most",
                                      "available"]),
    (['--engine', 'fortran'], ["argument --engine", "'fortran'"]),
])
def test_cli_bad_arguments_exit_2(argv, names, capsys):
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(['sweep', *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert all(name in err for name in names), err


def test_cli_sweep_beyond_the_memory_exits_2_before_simulating(
        tmp_path, capsys, monkeypatch):
    from adsc_control.sweeps import limits
    out = tmp_path / "sweep"
    args = _parser().parse_args(['sweep', '--scenarios', '5', '--out',
                                 str(out), '--no-progress'])
    free = 5 * limits.SCENARIO_BYTES - 1
    monkeypatch.setattr(limits, 'available_memory', lambda: free)
    with pytest.raises(SystemExit) as exc:
        sweep_cli.run(args)
    assert exc.value.code == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert "argument --scenarios: n = 5 scenarios need about" in err, err
    assert f"more than the {limits.size(free)}" in err, err
    assert not any(out.iterdir())


def test_cli_bad_out_exits_2_before_simulating(tmp_path, capsys):
    afile = tmp_path / "file"
    afile.write_text("x")
    args = _parser().parse_args(['sweep', '--out', str(afile)])
    with pytest.raises(SystemExit) as exc:
        sweep_cli.run(args)
    assert exc.value.code == 2
    assert "argument --out" in capsys.readouterr().err
