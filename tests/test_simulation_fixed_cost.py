"""What `simulate` keeps between runs, and the response it hands back.

The fixed cost of a run (issue 19) is cut by keeping what depends on
the parameter values only (the numba engine's data vector, the blocks'
event times) on the flattened diagram, under an exact snapshot of those
values (`Diagram.params_token`), and by handing the engine's own result
arrays to the response. These tests check that nothing kept is served
stale (a value changed in place, a changed system), that nothing kept
is shared as mutable state, that the blocks' checks run once per
parameter snapshot but again after an error or a warning (every call
that should warn, warns), and that the response is the one
`control.TimeResponseData` would build.
"""

import copy
import threading
import warnings

import numpy as np
import pytest

import control

import adsc_control as ac
from adsc_control import faults
from adsc_control.engines.diagram import flatten
from adsc_control.exceptions import ParameterWarning
from adsc_control.simulation import event_times

pytest.importorskip('numba')

T = np.linspace(0.0, 6.0, 61)           # across Case 1's fault onset t1 = 5


@pytest.fixture
def case():
    """A private Case 1 (its loop is changed in place by some tests)."""
    return ac.paper_case(1)


def run(case, loop=None, **kwargs):
    loop = case.closed_loop if loop is None else loop
    return ac.simulate(loop, T, case.initial_state, engine='numba', **kwargs)


def fresh(loop):
    """A copy of `loop`: nothing of `loop` is kept for it."""
    return copy.deepcopy(loop)


# -- the parameter snapshot ---------------------------------------------------

def test_token_tells_values_and_types_apart(case):
    d = flatten(case.closed_loop)
    base = d.params_token()
    assert base == d.params_token() and base is not None
    for params in ({'c1': 2.7}, {'c1': 3}, {'f0': 0.0}, {'f0': -0.0},
                   {'t1': True}, {'t1': 1}, {'t1': 1.0},
                   {'theta1_0': np.full(5, 0.025)},
                   {'theta1_0': np.full(5, 0.025, dtype=np.float32)},
                   {'theta1_0': [0.025] * 5}, {'theta1_0': (0.025,) * 5}):
        assert d.params_token(params) == d.params_token(dict(params))
    tokens = [d.params_token(p) for p in (
        {'f0': 0.0}, {'f0': -0.0}, {'t1': True}, {'t1': 1}, {'t1': 1.0},
        {'theta1_0': np.full(5, 0.025)},
        {'theta1_0': np.full(5, 0.025, dtype=np.float32)},
        {'theta1_0': np.full((5, 1), 0.025)}, {'theta1_0': [0.025] * 5},
        {'theta1_0': (0.025,) * 5})]
    assert all(a != b for i, a in enumerate(tokens) for b in tokens[i + 1:])
    # a value without an exact snapshot: nothing is remembered
    assert d.params_token({'rho': lambda t: 1.0}) is None
    assert d.params_token({'x': np.array([object()])}) is None


def test_token_sees_values_changed_in_place(case):
    loop = case.closed_loop
    d = flatten(loop)
    base = d.params_token()
    loop.params['theta1_0'][2] = 0.03            # an array edited in place
    assert d.params_token() != base
    loop.params['theta1_0'][2] = 0.025
    assert d.params_token() == base
    leaf = next(b for b in d.leaves if 'tau2' in b.params)
    leaf.params['tau2'] = 0.021
    assert d.params_token() != base


# -- nothing kept is served stale ---------------------------------------------

def test_a_loop_changed_in_place_is_not_served_stale(case):
    loop = case.closed_loop
    run(case)                                    # p and events kept
    loop.params['c1'] = 3.1
    loop.params['t1'] = 2.0
    loop.params['theta1_0'][:] = 0.04
    changed = run(case)
    reference = run(case, fresh(loop))
    np.testing.assert_array_equal(changed.outputs, reference.outputs)
    np.testing.assert_array_equal(changed.states, reference.states)
    assert changed.rhs_evaluations == reference.rhs_evaluations
    # and back: the first values again, as a fresh copy runs them
    loop.params.update(c1=2.7, t1=5.0)
    loop.params['theta1_0'][:] = 0.025
    again = run(case)
    np.testing.assert_array_equal(
        again.outputs, run(case, fresh(loop)).outputs)


def test_a_leaf_changed_in_place_is_not_served_stale(case):
    loop = case.closed_loop
    first = run(case)
    fault = next(b for b in flatten(loop).leaves if 't1' in b.params)
    loop.params.pop('t1')                        # the fault's own t1 rules
    fault.params['t1'] = 3.0
    moved = run(case)
    assert not np.array_equal(moved.outputs, first.outputs)
    np.testing.assert_array_equal(moved.outputs,
                                  run(case, fresh(loop)).outputs)
    assert event_times(loop) == (3.0,)


def test_other_run_params_are_other_runs(case):
    a = run(case, params={'c1': 2.9})
    b = run(case, params={'c1': 2.9, 't1': 2.0})
    c = run(case, params={'c1': 2.9})
    np.testing.assert_array_equal(a.outputs, c.outputs)
    assert not np.array_equal(a.outputs, b.outputs)
    np.testing.assert_array_equal(
        b.outputs, run(case, fresh(case.closed_loop),
                       params={'c1': 2.9, 't1': 2.0}).outputs)


def test_a_zero_and_a_negative_zero_are_two_runs(case):
    # a bias f0 of 0.0 and of -0.0: the same numbers, kept apart anyway
    loop = ac.adsc_closed_loop(case.plant, faults.actuator_fault(
        rho=0.5, f0=0.0, t1=1.0), case.reference, case.design)
    x0 = np.zeros(loop.nstates)
    for f0 in (0.0, -0.0, 0.0):
        r = ac.simulate(loop, T[:11], x0, engine='numba', params={'f0': f0})
        s = ac.simulate(fresh(loop), T[:11], x0, engine='numba',
                        params={'f0': f0})
        np.testing.assert_array_equal(r.outputs, s.outputs)


def test_the_engines_data_is_its_own(case):
    from adsc_control.engines import numba as engine
    d = flatten(case.closed_loop)
    a = engine.NumbaEngine(case.closed_loop, d, None, None, {})
    b = engine.NumbaEngine(case.closed_loop, d, None, None, {})
    assert a.p is not b.p and a.p.flags.writeable
    np.testing.assert_array_equal(a.p, b.p)
    a.p[:] = np.nan                              # the solver writes there
    c = engine.NumbaEngine(case.closed_loop, d, None, None, {})
    np.testing.assert_array_equal(c.p, b.p)


def test_threads_sharing_a_loop(case):
    loop = case.closed_loop
    values = [{'c1': 2.5 + 0.1 * k, 't1': 1.0 + k} for k in range(4)]
    serial = [run(case, params=p).outputs for p in values]
    results, errors = {}, []

    def work(k):
        try:
            for _ in range(3):
                results.setdefault(k, []).append(
                    run(case, params=values[k]).outputs)
        except Exception as exc:                # pragma: no cover
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k, outs in results.items():
        for out in outs:
            np.testing.assert_array_equal(out, serial[k])
    assert flatten(loop).memo                    # kept, and never stale


# -- the checks ------------------------------------------------------------------

def _counted_decay(calls):
    """x' = -k x, whose check of k counts its calls."""
    def validate(params):
        calls.append(params['k'])
        if not params['k'] > 0:
            raise ValueError(f"k must be positive; got {params['k']!r}")
    return ac.Block(lambda t, x, u, params: [-params['k'] * x[0]], None,
                    states=1, inputs=0, outputs=1, params={'k': 2.0},
                    validate=validate, name='decay')


def test_the_checks_run_once_per_parameter_snapshot():
    calls = []
    loop = _counted_decay(calls)
    runs = [dict(), dict(), dict(k=3.0), dict(k=3.0), dict(), dict(k=2.0)]
    for params in runs:
        ac.simulate(loop, T[:3], [0.0], params=params, engine='python')
    # three snapshots (none given, k = 3 given, k = 2 given), once each
    assert calls == [2.0, 3.0, 2.0]
    for _ in range(2):                  # an error is checked every time
        with pytest.raises(ValueError, match="k must be positive"):
            ac.simulate(loop, T[:3], [0.0], params={'k': -1.0})
    assert calls[3:] == [-1.0, -1.0]


def test_the_blocks_checks_run_on_every_call_that_warns(case):
    loop = ac.adsc_closed_loop(case.plant, faults.actuator_fault(
        rho=0.5, t1=1.0), case.reference, case.design)
    x0 = np.zeros(loop.nstates)
    for _ in range(3):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            ac.simulate(loop, T[:3], x0, engine='numba',
                        params={'rho': 1.5})
        assert any(issubclass(w.category, ParameterWarning)
                   for w in caught)
    for _ in range(2):
        with pytest.raises(ValueError, match='tau3'):
            run(case, params={'tau3': -1.0})
        with pytest.raises(ValueError, match="unknown key 'tau_3'"):
            run(case, params={'tau_3': 0.05})


def test_a_non_finite_output_is_still_reported(case):
    for _ in range(2):
        with pytest.raises(ac.SimulationError):
            ac.simulate(case.closed_loop, T, case.initial_state * 1e5,
                        engine='numba', state_bound=1e6)
        r = ac.simulate(case.closed_loop, T, case.initial_state * 1e5,
                        engine='numba', state_bound=1e6, ignore_errors=True)
        assert not r.success
        assert np.isfinite(r.states).all() and np.isfinite(r.outputs).all()


# -- the response -------------------------------------------------------------

def built_by_the_constructor(r):
    """`r` as `control.TimeResponseData` builds it from copies."""
    return ac.SimulationResponse(
        r.time.copy(), r.y.copy(), r.x.copy(), None, issiso=False,
        output_labels=list(r.output_labels),
        state_labels=list(r.state_labels), input_labels=[],
        sysname=r.sysname, title=r.title, params=r.params,
        success=r.success, message=r.message, plot_inputs=False,
        rhs_evaluations=r.rhs_evaluations, steps=r.steps)


@pytest.mark.parametrize('engine', ['numba', 'python'])
def test_the_response_is_the_constructors(case, engine):
    r = ac.simulate(case.closed_loop, T[:21], case.initial_state,
                    engine=engine)
    ref = built_by_the_constructor(r)
    assert type(r) is type(ref)
    mine, theirs = vars(r), vars(ref)
    assert mine.keys() == theirs.keys()
    for key, value in theirs.items():
        if isinstance(value, np.ndarray):
            assert isinstance(mine[key], np.ndarray), key
            assert mine[key].shape == value.shape, key
            assert mine[key].dtype == value.dtype, key
            np.testing.assert_array_equal(mine[key], value)
        else:
            assert mine[key] == value, key
    np.testing.assert_array_equal(r.outputs, ref.outputs)
    np.testing.assert_array_equal(r.states, ref.states)
    assert r.to_pandas().equals(ref.to_pandas())
    t, y, x = r(return_x=True)
    np.testing.assert_array_equal(x, ref.x)
    # the arrays are the run's own: writable, shared with nothing else
    assert r.y.flags.writeable and r.x.flags.writeable
    r2 = ac.simulate(case.closed_loop, T[:21], case.initial_state,
                     engine=engine)
    assert not np.shares_memory(r.y, r2.y)
    assert not np.shares_memory(r.x, r2.x)


def test_a_failed_response_keeps_the_sound_rows(case):
    with pytest.raises(ac.SimulationError) as info:
        ac.simulate(case.closed_loop, T, case.initial_state * 1e5,
                    engine='numba', state_bound=1e6)
    r = info.value.response
    n = r.time.size
    assert r.y.shape == (case.closed_loop.noutputs, n)
    assert r.x.shape == (case.closed_loop.nstates, n)
    ref = built_by_the_constructor(r)
    np.testing.assert_array_equal(r.outputs, ref.outputs)
    assert r.nstates == ref.nstates and r.noutputs == ref.noutputs
    assert r.message == ref.message and not r.success


def test_a_mimo_response_plots_as_before(case):
    r = run(case)
    assert isinstance(r, control.TimeResponseData)
    assert r.outputs.shape == (case.closed_loop.noutputs, T.size)
    assert r.states.shape == (case.closed_loop.nstates, T.size)
    assert r.inputs is None and r.ninputs == 0 and r.ntraces == 0
