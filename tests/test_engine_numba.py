"""engine='numba' against engine='python', block by block.

Parity: at rtol = atol = 1e-9 every output of the compiled engine is
within 1e-6 of the python engine's, relative to max(1, its peak |y|)
(the two differ by rounding only; an adaptive solver turns rounding into
differences of the order of its tolerance). Faults whose right-hand side
jumps or kinks inside a segment (quantization's steps, backlash's
engagement, the dead zone's corners) make the step sequence hinge on
rounding: their trajectories are compared more loosely, and every
kernel pointwise, to rounding.

Compiled programs are shared by the whole session (they are kept per
process by hash, and on disk by numba between runs).
"""

import math
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import control

import adsc_control as ac
from adsc_control import faults, plants

pytest.importorskip('numba')

from adsc_control.engines import numba as engine        # noqa: E402
from adsc_control.engines.python import Counter, one_pass_system  # noqa

TIGHT = dict(rtol=1e-9, atol=1e-9)
SMALL_REF = ac.reference_signal(lambda t: 0.1 * math.sin(t),
                                lambda t: 0.1 * math.cos(t))
#: faults whose right-hand side jumps or kinks inside a segment (see the
#: module docstring), and the parity they keep
JUMPY = {'backlash': 1e-3, 'quantization': 1e-3, 'dead_zone': 1e-4}


def both(loop, T, x0, params=None, **kwargs):
    """The numba and the python responses of one run."""
    kwargs.setdefault('solve_ivp_kwargs', TIGHT)
    rn = ac.simulate(loop, T, x0, engine='numba', params=params, **kwargs)
    rp = ac.simulate(loop, T, x0, engine='python', params=params, **kwargs)
    return rn, rp


def assert_parity(rn, rp, tol=1e-6):
    """Every output within tol, relative to max(1, peak |y|)."""
    assert rn.success and rp.success
    np.testing.assert_array_equal(rn.time, rp.time)
    assert rn.output_labels == rp.output_labels
    assert np.all(np.isfinite(rn.outputs))
    scale = np.maximum(1.0, np.abs(rp.outputs).max(axis=1))
    err = np.abs(rn.outputs - rp.outputs).max(axis=1) / scale
    worst = int(err.argmax())
    assert err[worst] <= tol, (f"{rp.output_labels[worst]} differs by "
                               f"{err[worst]:.3g} (relative)")
    np.testing.assert_allclose(rn.states[:, -1], rp.states[:, -1],
                               rtol=1e-4, atol=1e-6)


def case1_state(loop, **values):
    """A start for Case 1's loop on `loop`'s states (others 0): milder
    than the paper's (x1 = 0.2, δ̂ = 1), for fewer steps at 1e-9."""
    base = dict(x1=0.2, theta1=0.025, theta2=0.025, theta3=0.025,
                delta_hat=1.0)
    base.update(values)
    return ac.state_vector(loop, **base)


@pytest.fixture(scope='module')
def case1():
    return ac.paper_case(1)


# -- the paper's cases --------------------------------------------------------

@pytest.mark.parametrize('number', [1, 2, 3])
def test_paper_cases(number):
    # a short horizon with the fault onset t1 inside it
    case = ac.paper_case(number, **({'fault': True} if number == 3 else {}))
    T = np.linspace(0.0, 0.8, 81)
    rn, rp = both(case.closed_loop, T, case.initial_state, {'t1': 0.5})
    assert_parity(rn, rp)


def test_matrix_adaptation_gain(case1):
    # Φ_1 an SPD matrix instead of a scalar: data, same compiled code
    M = 5
    Phi1 = 85.0 * np.eye(M) + 5.0 * (np.eye(M, k=1) + np.eye(M, k=-1))
    T = np.linspace(0.0, 0.3, 31)
    rn, rp = both(case1.closed_loop, T, case1.initial_state,
                  {'t1': 0.2, 'Phi1': Phi1})
    assert_parity(rn, rp)


# -- the fault library, in Case 1 ---------------------------------------------

def fault_loop(case, name):
    fault = faults.FAULTS[name](t1=0.5)
    loop = ac.adsc_closed_loop(case.plant, fault, case.reference,
                               case.design)
    return loop, case1_state(loop)


@pytest.mark.parametrize('name', sorted(set(faults.FAULTS) - {'reversal'}))
def test_fault_library(case1, name):
    loop, x0 = fault_loop(case1, name)
    T = np.linspace(0.0, 0.6 if name in JUMPY else 0.8, 61)
    rn, rp = both(loop, T, x0)
    assert_parity(rn, rp, JUMPY.get(name, 1e-6))


@pytest.mark.parametrize('which', ['rho(t)', 'b(t)', 'chain'])
def test_time_varying_and_chained_faults(case1, which):
    if which == 'rho(t)':
        fault = faults.loss_of_effectiveness(
            rho=lambda t: 0.6 + 0.3 * math.sin(t), t1=0.5)
    elif which == 'b(t)':
        fault = faults.bias(b=lambda t: 0.1 * math.cos(3.0 * t), t1=0.5)
    else:       # two blocks of one kind: the second reads renamed keys
        fault = faults.fault_chain(faults.loss_of_effectiveness(0.6, t1=0.4),
                                   faults.loss_of_effectiveness(0.8, t1=0.6),
                                   faults.bias(0.05, t1=0.5))
        assert 'loss_of_effectiveness_2_t1' in fault.params
    loop = ac.adsc_closed_loop(case1.plant, fault, case1.reference,
                               case1.design)
    T = np.linspace(0.0, 0.8, 81)
    rn, rp = both(loop, T, case1_state(loop))
    assert_parity(rn, rp)
    if which == 'chain':    # a renamed parameter is data too
        params = {'loss_of_effectiveness_2_rho': 0.3}
        rn, rp = both(loop, T, case1_state(loop), params)
        assert_parity(rn, rp)


def test_reversal_diverges_alike(case1):
    loop, x0 = fault_loop(case1, 'reversal')
    T = np.linspace(0.0, 0.8, 81)
    errors = []
    for name in ('numba', 'python'):
        with pytest.raises(ac.SimulationError, match='diverged') as info:
            ac.simulate(loop, T, x0, engine=name)
        errors.append(info.value)
    assert math.isclose(errors[0].t, errors[1].t, rel_tol=1e-3)


@pytest.mark.parametrize('name', sorted(faults.FAULTS) + ['paper'])
def test_kernels_pointwise(case1, name):
    """The compiled right-hand side and outputs equal the python ones
    to rounding, at states near and far outside the fuzzy universe; the
    outputs copied after a derivative (derivative < 0, as the solver
    asks for them at an accepted step) are those computed afresh."""
    if name == 'paper':
        loop, params = case1.closed_loop, {'t1': 0.5}
    else:
        loop, params = fault_loop(case1, name)[0], None
    fast = one_pass_system(loop, params).system
    compiled = engine.NumbaEngine(loop, None, params, Counter(), {})
    rng = np.random.default_rng(7)
    base = case1_state(loop)
    for k in range(40):
        scale = 10.0 ** rng.integers(-1, 9) if k % 4 == 3 else 0.5
        x = base + rng.normal(scale=scale, size=loop.nstates)
        t = rng.uniform(0.0, 1.0)
        dx = np.empty(loop.nstates)
        compiled.program.rhs(t, x, compiled.p, dx)
        copied = np.full(loop.noutputs, np.nan)
        compiled.program.f(t, x, compiled.p, copied, -1.0)
        want = fast.dynamics(t, x, [])
        np.testing.assert_allclose(dx, want, rtol=1e-9, atol=1e-12)
        y = compiled.output(t, x)
        np.testing.assert_allclose(y, fast.output(t, x, []), rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_array_equal(copied, y)
        assert np.all(np.isfinite(dx))


# -- plants and orders --------------------------------------------------------

#: b0, the approximated steps, design changes and x1(0) for each plant of
#: adsc_control.plants
PLANT_DESIGNS = {
    'case1_plant': (1.0, None, {}, 0.1),
    'manipulator_plant': (1.0, [False, True, True], {}, 0.1),
    'ship_plant': (plants.SHIP_GAIN, [False, True], {}, 0.1),
    # τ = 0.02 is stiff for this fourth-order plant, and a larger start
    # makes it sensitive enough for the two engines to part at 1e-6
    'flexible_joint_robot': (40.0, [False, True, False, True],
                             {'tau': 0.1}, 0.02),
    'moore_greitzer_surge': (1.0, [True, False], {}, 0.1),
    'inverted_pendulum': (1.0, [False, True], {}, 0.1),
}


def adaptive_state(loop, design, **values):
    thetas = {f'theta{i}': 0.025 for i in design.approximated_steps}
    return ac.state_vector(loop, delta_hat=1.0, **thetas, **values)


def test_every_plant_is_listed():
    assert set(PLANT_DESIGNS) == set(plants.PLANTS)


@pytest.mark.parametrize('name', sorted(PLANT_DESIGNS))
def test_plants(name):
    b0, approximate, changes, x1 = PLANT_DESIGNS[name]
    plant = plants.PLANTS[name]()
    design = ac.default_design(plant.nstates, b0=b0, approximate=approximate,
                               **changes)
    fault = ac.actuator_fault(rho=0.8, f0=0.01, t1=0.1)
    loop = ac.adsc_closed_loop(plant, fault, SMALL_REF, design)
    T = np.linspace(0.0, 0.3, 31)
    rn, rp = both(loop, T, adaptive_state(loop, design, x1=x1))
    assert_parity(rn, rp)


@pytest.mark.parametrize('n', [1, 2, 3, 4, 5])
def test_orders(n):
    plant = ac.strict_feedback_plant(
        [(lambda t, x, i=i: 0.5 * math.sin(x[i])) for i in range(n)])
    # gentler than the default (τ = 0.02 makes n = 5 stiff)
    design = ac.default_design(n, eps=0.5, mu=0.5, vartheta=1.0, tau=0.1)
    fault = ac.actuator_fault(rho=0.8, f0=0.01, t1=0.1)
    loop = ac.adsc_closed_loop(plant, fault, SMALL_REF, design)
    T = np.linspace(0.0, 0.2, 21)
    rn, rp = both(loop, T, adaptive_state(loop, design, x1=0.2))
    assert_parity(rn, rp)


# -- blocks that are not Blocks -----------------------------------------------

def test_users_nonlinear_blocks(case1):
    # a static block in the loop (u -> u_act), and a monitor with a state
    gain = control.nlsys(None, lambda t, x, u, p: [u[0]], inputs=['u'],
                         outputs=['u_act'], name='actuator')
    monitor = control.nlsys(lambda t, x, u, p: [u[0] * u[0]],
                            lambda t, x, u, p: x, inputs=['S1'],
                            outputs=['J'], states=['J'], name='monitor')
    loop = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference,
                               case1.design, extra=[gain, monitor],
                               connections=[['fault.u', 'actuator.u_act']])
    T = np.linspace(0.0, 0.6, 61)
    rn, rp = both(loop, T, case1_state(loop), {'t1': 0.3})
    assert_parity(rn, rp)
    assert 'J' in rn.output_labels


def test_linear_blocks(case1):
    # a control.ss gain in the loop and a control.tf2io filter on x1
    gain = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                      [[1.0]], inputs=['u'], outputs=['u_act'],
                      name='actuator')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', FutureWarning)
        sensor = control.tf2io(control.tf([1.0], [0.1, 1.0]), inputs='x1',
                               outputs='x1_f', name='sensor')
    loop = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference,
                               case1.design, extra=[gain, sensor],
                               connections=[['fault.u', 'actuator.u_act']])
    T = np.linspace(0.0, 0.6, 61)
    rn, rp = both(loop, T, case1_state(loop), {'t1': 0.3})
    assert_parity(rn, rp)


def test_single_plain_block():
    solo = control.nlsys(lambda t, x, u, p: [-x[0] + math.sin(t), x[0]],
                         None, inputs=0, states=2, outputs=2, name='solo')
    rn, rp = both(solo, np.linspace(0.0, 2.0, 21), [1.0, 0.0])
    assert_parity(rn, rp)


# -- failures alike -----------------------------------------------------------

def test_divergence_alike():
    # x1' = x2 + 10 x1^2 from x1 = 2: blows up near t = 0.05
    plant = ac.strict_feedback_plant([lambda t, x: 10.0 * x[0] ** 2, None])
    design = ac.default_design(2, approximate=[False, False])
    loop = ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(0.0, 0.0), design)
    x0 = ac.state_vector(loop, x1=2.0, delta_hat=0.01)
    errors = []
    for name in ('numba', 'python'):
        with pytest.raises(ac.SimulationError, match='diverged') as info:
            ac.simulate(loop, np.linspace(0, 0.2, 21), x0, engine=name)
        errors.append(info.value)
    assert 0.04 < errors[0].t < 0.06
    assert math.isclose(errors[0].t, errors[1].t, rel_tol=1e-3)
    assert str(errors[0]).split(' near t')[0] == \
        str(errors[1]).split(' near t')[0]


def test_budget_alike(case1):
    errors = []
    for name in ('numba', 'python'):
        with pytest.raises(ac.SimulationError,
                           match='more than 500 right-hand-side') as info:
            case1.simulate(engine=name, max_evaluations=500)
        errors.append(info.value)
    assert math.isclose(errors[0].t, errors[1].t, rel_tol=0.2)


# -- compilation --------------------------------------------------------------

def compiled_counts(prog):
    """How many compiled versions each dispatcher of a program has."""
    module = prog.module
    names = ['evaluate'] + list(prog.layout.links)
    return {name: len(getattr(module, name).overloads) for name in names}


def test_other_parameters_recompile_nothing(case1):
    T = np.linspace(0.0, 0.2, 21)
    case1.simulate(T, engine='numba')
    prog = engine.program(case1.closed_loop)[0]
    before = compiled_counts(prog)
    assert before['evaluate'] == 1               # one signature
    params = {'c1': 3.0, 'tau3': 0.03, 't1': 0.1,
              'Phi3': 40.0 * np.eye(125)}
    resp = case1.simulate(T, engine='numba', params=params)
    assert resp.success
    assert engine.program(case1.closed_loop)[0] is prog
    assert compiled_counts(prog) == before
    # another case built with other design values has the same code
    other = ac.paper_case(1, c=[3.0, 2.0, 1.0], tau=0.03, t1=2.0)
    assert engine.program(other.closed_loop)[0] is prog


def test_fresh_process_loads_from_disk(case1, tmp_path):
    case1.simulate(np.linspace(0.0, 0.05, 6), engine='numba')
    script = textwrap.dedent("""
        import numpy as np
        import adsc_control as ac
        from adsc_control.engines import numba as engine
        case = ac.paper_case(1)
        case.simulate(np.linspace(0.0, 0.05, 6), engine='numba')
        prog = engine.program(case.closed_loop)[0]
        print(sum(prog.f.stats.cache_hits.values()),
              sum(prog.f.stats.cache_misses.values()))
    """)
    done = subprocess.run([sys.executable, '-c', script], check=True,
                          capture_output=True, text=True, env=os.environ)
    hits, misses = map(int, done.stdout.split())
    assert (hits, misses) == (1, 0)


def test_uncompilable_function_is_named():
    class Gains:
        k = 2.0

    gains = Gains()

    def stiffness(t, x):
        return gains.k * x[0]

    plant = ac.strict_feedback_plant([stiffness, None])
    design = ac.default_design(2, approximate=[False, False])
    loop = ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(0.0, 0.0), design)
    with pytest.raises(engine.NumbaCompileError) as info:
        ac.simulate(loop, [0.0, 0.1], np.zeros(loop.nstates),
                    engine='numba')
    message = str(info.value)
    assert "stiffness" in message and "block 'plant'" in message
    assert "engine='python'" in message


def test_callback_reading_params_is_named(case1):
    monitor = control.nlsys(lambda t, x, u, p: [p['k'] * u[0]],
                            lambda t, x, u, p: x, inputs=['S1'],
                            outputs=['J'], states=['J'], params={'k': 1.0},
                            name='monitor')
    loop = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference,
                               case1.design, extra=[monitor])
    with pytest.raises(engine.NumbaCompileError,
                       match=r"(?s)updfcn of block 'monitor'.*params=None"):
        ac.simulate(loop, [0.0, 0.1], case1_state(loop), engine='numba')


def test_python_engine_still_runs_it():
    class Gains:
        k = 2.0

    gains = Gains()
    plant = ac.strict_feedback_plant([lambda t, x: -gains.k * x[0], None])
    design = ac.default_design(2, approximate=[False, False])
    loop = ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(0.0, 0.0), design)
    assert ac.simulate(loop, [0.0, 0.1], np.zeros(loop.nstates)).success


@pytest.mark.parametrize('options, what', [
    ({'events': [lambda t, x: x[0]]}, 'events'),
    ({'dense_output': True}, 'dense_output'),
])
def test_refuses_other_solver_options(case1, options, what):
    with pytest.raises(ValueError, match=f"(?s){what}.*engine='python'"):
        case1.simulate([0.0, 0.1], engine='numba', solve_ivp_kwargs=options)


def test_refuses_other_methods(case1):
    with pytest.raises(ValueError, match="(?s)LSODA.*engine='python'"):
        engine.NumbaEngine(case1.closed_loop, None, None, Counter(), {},
                           method='LSODA')


def test_solver_options_are_honoured(case1):
    T = np.linspace(0.0, 0.2, 21)
    coarse = case1.simulate(T, engine='numba',      # scipy's defaults
                            solve_ivp_kwargs={'rtol': 1e-3, 'atol': 1e-6})
    capped = case1.simulate(T, engine='numba',
                            solve_ivp_kwargs={'max_step': 1e-3,
                                              'first_step': 1e-4})
    assert capped.rhs_evaluations >= 6 * 200 > coarse.rhs_evaluations
    py = case1.simulate(T, solve_ivp_kwargs={'max_step': 1e-3,
                                             'first_step': 1e-4})
    assert abs(capped.rhs_evaluations - py.rhs_evaluations) <= 2


# -- errors in the user's functions ---------------------------------------------

def _solo_update(t, x, u, params):
    """x1' = x1, x2' = 1; reads past x once x1 > 1.2 (at t = ln 1.2)."""
    if x[0] > 1.2:
        return np.array([x[50], 1.0])
    return np.array([x[0], 1.0])


def solo_block(update=_solo_update):
    return control.nlsys(update, None, inputs=0, states=2, outputs=2,
                         name='solo')


def test_out_of_bounds_in_a_plain_block_raises_block_failure():
    from adsc_control.engines.segment import BlockFailure
    solo = solo_block()
    T = np.linspace(0.0, 1.0, 101)
    Y = np.full((T.size, 2), -7.0)
    X = np.full((T.size, 2), -7.0)
    counter = Counter()
    eng = engine.NumbaEngine(solo, None, None, counter, {})
    with pytest.raises(BlockFailure) as info:
        eng.run(0.0, 1.0, T, np.array([1.0, 0.0]), Y, X, 1e12, 10**6, 1.0)
    fail = info.value
    assert isinstance(fail.cause, IndexError)
    assert (fail.block, fail.where) == ('solo', '_solo_update')
    # the failing evaluation has x1 > 1.2 at a stage of a step that
    # begins below it: t near ln 1.2 (steps of about 0.1 at rtol 1e-3)
    assert math.log(1.2) - 0.2 < fail.t < math.log(1.2) + 0.2
    assert counter.t == fail.t and counter.count > 0
    # rows up to the last accepted step (before t) are written, and right
    k = fail.filled
    assert 1 < k <= np.count_nonzero(T < fail.t)
    np.testing.assert_allclose(X[:k, 0], np.exp(T[:k]), rtol=1e-3)
    np.testing.assert_allclose(X[:k, 1], T[:k], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(Y[:k], X[:k])
    assert np.all(X[k:] == -7.0) and np.all(Y[k:] == -7.0)


def test_out_of_bounds_time_as_the_python_engine():
    T = np.linspace(0.0, 1.0, 101)
    errors = []
    for name in ('numba', 'python'):
        with pytest.raises(ac.SimulationError) as info:
            ac.simulate(solo_block(), T, [1.0, 0.0], engine=name)
        errors.append(info.value)
    numba_error, python_error = errors
    assert math.isclose(numba_error.t, python_error.t, rel_tol=1e-9)
    assert "IndexError" in str(numba_error) and "'solo'" in str(numba_error)
    assert f"t = {numba_error.t:.6g} s" in str(numba_error)


def test_block_failure_keeps_the_rows_through_simulate():
    T = np.linspace(0.0, 1.0, 101)
    resp = ac.simulate(solo_block(), T, [1.0, 0.0], engine='numba',
                       ignore_errors=True)
    assert not resp.success and 'IndexError' in resp.message
    k = resp.time.size
    assert k > 1 and resp.time[-1] < math.log(1.2)
    np.testing.assert_array_equal(resp.time, T[:k])
    np.testing.assert_allclose(resp.states[0], np.exp(T[:k]), rtol=1e-3)


def _late(t, x):
    """A plant nonlinearity that reads past x̄_1 after t = 0.05."""
    return x[3] if t > 0.05 else 0.0


def _never(t, x):
    return x[3] if t > 1e9 else 0.0


def late_loop(f1):
    plant = ac.strict_feedback_plant([f1, None])
    design = ac.default_design(2, approximate=[False, False])
    return ac.adsc_closed_loop(plant, ac.actuator_fault(),
                               ac.reference_signal(0.0, 0.0), design)


def test_out_of_bounds_in_a_kernels_user_function():
    from adsc_control.engines.segment import BlockFailure
    loop = late_loop(_late)
    x0 = ac.state_vector(loop, x1=0.5, delta_hat=0.01)
    T = np.linspace(0.0, 0.2, 41)
    # the twin that does not fail: same steps up to t = 0.05
    twin = ac.simulate(late_loop(_never), T, x0, engine='numba')
    Y = np.full((T.size, loop.noutputs), -7.0)
    X = np.full((T.size, loop.nstates), -7.0)
    eng = engine.NumbaEngine(loop, None, None, Counter(), {})
    with pytest.raises(BlockFailure) as info:
        eng.run(0.0, 0.2, T, x0, Y, X, 1e12, 10**6, 0.2)
    fail = info.value
    assert isinstance(fail.cause, IndexError)
    assert (fail.block, fail.where) == ('plant', '_late')
    assert fail.t > 0.05
    k = fail.filled
    assert 0 < k <= np.count_nonzero(T <= 0.05)
    np.testing.assert_allclose(X[:k], twin.states[:, :k].T, rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(Y[:k], twin.outputs[:, :k].T, rtol=1e-12,
                               atol=1e-15)
    assert np.all(X[k:] == -7.0)
    with pytest.raises(ac.SimulationError) as info:
        ac.simulate(loop, T, x0, engine='python')
    assert math.isclose(fail.t, info.value.t, rel_tol=1e-9)


def test_outfcn_errors_are_named_and_python_calls_unaffected(case1):
    def reading(t, x, u, params):
        return [u[7] if t > 0.3 else u[0]]

    gain = control.nlsys(None, reading, inputs=['u'], outputs=['u_act'],
                         name='actuator')
    loop = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference,
                               case1.design, extra=[gain],
                               connections=[['fault.u', 'actuator.u_act']])
    from adsc_control.engines.segment import BlockFailure
    eng = engine.NumbaEngine(loop, None, None, Counter(), {})
    x0 = case1_state(loop)
    T = np.linspace(0.0, 0.5, 51)
    Y, X = np.empty((51, loop.noutputs)), np.empty((51, loop.nstates))
    with pytest.raises(BlockFailure) as info:
        eng.run(0.0, 0.5, T, x0, Y, X, 1e12, 10**6, 0.5)
    assert (info.value.block, info.value.where) == ('actuator', 'reading')
    assert info.value.t > 0.3
    assert info.value.filled <= np.count_nonzero(T <= 0.3)
    # called from Python, the error is the function's own
    with pytest.raises(IndexError, match='out of bounds'):
        eng.output(0.4, x0)
    assert np.all(np.isfinite(eng.output(0.2, x0)))


def test_wrong_length_from_a_callback_is_an_error():
    solo = solo_block(lambda t, x, u, params: np.array([x[0]]))
    with pytest.raises(ac.SimulationError, match=r"(?s)'solo'.*ValueError"
                       r".*updfcn of block 'solo' returned the wrong number"):
        ac.simulate(solo, [0.0, 0.1], [1.0, 0.0], engine='numba')


def test_only_the_users_functions_are_bounds_checked(case1):
    prog = engine.program(case1.closed_loop)[0]
    checked = {name: bool(getattr(prog.module, name).targetoptions
                          .get('boundscheck'))
               for name in prog.layout.links}
    roles = {name: link.role for name, link in prog.layout.links.items()}
    assert {n for n, c in checked.items() if c} == \
        {n for n, r in roles.items() if r == 'user'}
    assert 'kernel' in roles.values() and 'user' in roles.values()
