"""simulate: run-time params, events and resets, guards, refusals."""

import math
import re
import threading
import warnings

import numpy as np
import pytest

import control
import adsc_control as ac
from adsc_control import simulate


def short_case(**overrides):
    return ac.paper_case(1, **dict(dict(t1=0.5, t_final=1.0), **overrides))


# -- parameters at run time -------------------------------------------------

@pytest.mark.parametrize("params, rebuilt", [
    ({'tau3': 0.05}, dict(tau=(0.02, 0.05))),
    ({'c1': 3.5, 'vartheta': 0.2}, dict(c=(3.5, 1.5, 1.0), vartheta=0.2)),
    ({'Phi2': 2.0, 'eta3': 0.01}, dict(Phi=(85.0, 2.0, 40.0),
                                       eta=(1e-3, 1e-3, 0.01))),
    ({'t1': 0.25}, dict(t1=0.25)),
    ({'pi': 1.0, 'mu': 2.0}, dict(pi=1.0, mu=2.0)),
])
def test_params_change_the_run_as_a_rebuilt_loop(params, rebuilt):
    base = short_case()
    T = base.timepts()
    default = base.simulate()
    changed = base.simulate(params=params)
    again = short_case(**rebuilt).simulate()
    assert np.abs(changed.outputs - default.outputs).max() > 1e-6
    np.testing.assert_allclose(changed.outputs, again.outputs, rtol=0,
                               atol=1e-12)
    assert changed.time.size == T.size


def test_input_output_response_takes_the_same_params():
    base = short_case(t_final=0.6)
    T = base.timepts(0.05)
    direct = control.input_output_response(
        base.closed_loop, T, 0, base.initial_state, params={'tau3': 0.05})
    default = control.input_output_response(
        base.closed_loop, T, 0, base.initial_state)
    rebuilt = short_case(t_final=0.6, tau=(0.02, 0.05))
    ref = control.input_output_response(
        rebuilt.closed_loop, T, 0, rebuilt.initial_state)
    np.testing.assert_allclose(direct.outputs, ref.outputs, atol=1e-12)
    assert np.abs(direct.outputs - default.outputs).max() > 1e-6


def test_loop_params_edited_in_place_are_seen():
    """loop.params['tau3'] = ... : both paths see it, nothing cached."""
    base = short_case()
    loop, T, x0 = base.closed_loop, base.timepts(0.05), base.initial_state
    before = simulate(loop, T, x0).outputs
    loop.params['tau3'] = 0.05
    try:
        fast = simulate(loop, T, x0).outputs
        stock = simulate(loop, T, x0, fast=False).outputs
    finally:
        loop.params['tau3'] = 0.02
    np.testing.assert_array_equal(fast, stock)
    assert np.abs(fast - before).max() > 1e-6


def test_tau_has_one_owner():
    case = ac.paper_case(1)
    with pytest.raises(ValueError, match="both have the parameter 'tau2'"):
        ac.adsc_closed_loop(case.plant, case.fault, case.reference,
                            case.design,
                            filters=[ac.dsc_filter(0.2, index=2),
                                     ac.dsc_filter(0.02, index=3)])


@pytest.mark.parametrize("params, match", [
    ({'tau3': -0.1}, "tau3 must be positive; got -0.1"),
    ({'c2': float('nan')}, "c2 must be finite"),
    ({'Phi1': np.eye(3)}, "Phi1 must be a positive scalar or a 5x5"),
    ({'vartheta': 0.0}, "vartheta must be positive"),
    ({'t1': -1.0}, "t1 must be non-negative"),
    ({'b0': 0.0}, "b0 must be nonzero"),
    ({'theta2_0': [1.0, 2.0]}, "theta2_0 must have 25 entries"),
])
def test_bad_params_are_named_before_the_solver_starts(params, match):
    case = short_case()
    with pytest.raises((ValueError, TypeError), match=match):
        case.simulate(params=params)


# -- refusals -----------------------------------------------------------------

def test_discrete_time_systems_are_refused():
    sys = control.nlsys(lambda t, x, u, p: [0.3 * x[0]], None, inputs=0,
                        states=1, outputs=1, dt=True, name='dt')
    with pytest.raises(ValueError, match="'dt' is a discrete-time system"):
        simulate(sys, [0, 1, 2, 3], [1.0])


def test_systems_with_inputs_are_refused():
    sys = control.nlsys(lambda t, x, u, p: [-x[0] + u[0]], None, inputs=1,
                        states=1, outputs=1, name='open')
    with pytest.raises(ValueError, match="sys must have no inputs"):
        simulate(sys, [0, 1], [1.0])


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(state_bound=float('nan')), ValueError, "state_bound must be"),
    (dict(state_bound=-1.0), ValueError, "state_bound must be"),
    (dict(max_evaluations=None), ValueError, "max_evaluations must be"),
    (dict(max_evaluations=0), ValueError, "max_evaluations must be"),
    (dict(engine='fortran'), ValueError, "engine must be one of"),
    (dict(params=[1]), TypeError, "params must be a dict"),
    (dict(breakpoints=[float('inf')]), ValueError, "breakpoints must be"),
])
def test_bad_options(kwargs, err, match):
    case = short_case()
    with pytest.raises(err, match=match):
        case.simulate(**kwargs)


def test_complex_time_points_and_states_are_refused():
    case = short_case()
    with pytest.raises(TypeError, match="timepts must be real"):
        case.simulate(timepts=np.array([0, 0.5, 1.0]) + 0j)
    with pytest.raises(TypeError, match="initial_state must be real"):
        simulate(case.closed_loop, case.timepts(), case.initial_state + 1j)


# -- events and resets ----------------------------------------------------------

def lock_loop(t1, **fault):
    case = ac.paper_case(1, t_final=1.0)
    lock = ac.faults.lock_in_place(t1=t1, **fault)
    loop = ac.adsc_closed_loop(case.plant, lock, case.reference, case.design)
    x0 = ac.state_vector(loop, x1=1.0, x2=0.5, theta1=0.025, theta2=0.025,
                         theta3=0.025, delta_hat=0.01)
    return loop, x0


@pytest.mark.parametrize("t1", [0.0, 0.3, 0.3456])
def test_lock_holds_u_at_t1(t1):
    loop, x0 = lock_loop(t1)
    T = np.linspace(0, 0.6, 13)         # a stuck actuator: soon diverges
    r = simulate(loop, T, x0)
    v, u = r.outputs['v'], r.outputs['u']
    held = v[T >= t1]
    assert np.all(held == held[0])
    np.testing.assert_array_equal(v[T < t1], u[T < t1])
    # held value is the command at t1: u(t1) from a run that stops there
    upto = simulate(loop, np.r_[T[T < t1], t1] if t1 > 0 else [0, 1e-9], x0)
    assert held[0] == pytest.approx(upto.outputs['u'][-1 if t1 else 0],
                                    rel=1e-6)


def test_reset_at_the_last_time_point_shows_in_the_last_sample():
    loop, x0 = lock_loop(1.0)
    T = np.linspace(0, 1, 11)
    r = simulate(loop, T, x0)
    assert r.outputs['v'][-1] == r.outputs['u'][-1]
    assert r.states[loop.state_labels.index('hold'), -1] == \
        r.outputs['u'][-1]


def test_reset_before_the_start_is_not_silent():
    loop, x0 = lock_loop(0.2)
    with pytest.warns(UserWarning, match="resets its state at t = 0.2"):
        simulate(loop, np.linspace(0.5, 1, 6), x0)


def test_given_breakpoints_add_to_the_blocks_and_duplicates_merge():
    loop, x0 = lock_loop(0.3)
    T = np.linspace(0, 0.6, 13)
    a = simulate(loop, T, x0)
    b = simulate(loop, T, x0, breakpoints=[0.3, 0.3, 0.45])
    v = b.outputs['v']
    assert np.all(v[T >= 0.3] == v[T >= 0.3][0])        # still reset
    assert v[T >= 0.3][0] == a.outputs['v'][T >= 0.3][0]
    # the same segment [0, 0.3]: the same numbers
    np.testing.assert_array_equal(a.outputs[:, T <= 0.3],
                                  b.outputs[:, T <= 0.3])


def test_onset_param_moves_the_reset():
    loop, x0 = lock_loop(0.3)
    T = np.linspace(0, 1, 11)
    r = simulate(loop, T, x0, params={'t1': 0.6})
    v, u = r.outputs['v'], r.outputs['u']
    np.testing.assert_array_equal(v[T < 0.6], u[T < 0.6])
    assert np.all(v[T >= 0.6] == v[T >= 0.6][0])


# -- guards ---------------------------------------------------------------------

def test_exceptions_in_blocks_become_simulation_errors():
    case = ac.paper_case(1, x0=(1e200, 0.5, 0.0), t_final=1.0)
    with pytest.raises(ValueError, match=r"x1 = 1e\+200, beyond "
                       r"state_bound = 1e\+12"):
        case.simulate()
    with pytest.raises(ac.SimulationError, match="raised|diverged"):
        case.simulate(state_bound=math.inf)
    plant = ac.strict_feedback_plant(
        [lambda t, x: math.exp(x[0]), None, None])
    loop = ac.adsc_closed_loop(plant, case.fault, case.reference, case.design)
    x0 = ac.state_vector(loop, x1=800.0)
    r = simulate(loop, [0.0, 0.5, 1.0], x0, ignore_errors=True)
    assert r.success is False and "OverflowError" in r.message


def test_budget_keeps_what_was_computed():
    case = ac.paper_case(3)
    with pytest.raises(ac.SimulationError, match="more than 20000") as info:
        case.simulate(max_evaluations=20_000)
    partial = info.value.response
    assert partial is not None and partial.time.size > 10
    assert partial.success is False
    r = case.simulate(max_evaluations=20_000, ignore_errors=True)
    assert r.time.size == partial.time.size and not r.success
    assert np.all(np.isfinite(r.outputs))


def test_non_finite_outputs_are_caught():
    """A reference that is NaN at one output time only: the solver never
    sees it, the outputs do."""
    T = np.linspace(0, 1, 101)
    ref = ac.reference_signal(lambda t: math.nan if t == T[43] else 0.0, 0.0)
    case = short_case()
    loop = ac.adsc_closed_loop(case.plant, case.fault, ref, case.design)
    with pytest.raises(ac.SimulationError, match="output yd = nan"):
        simulate(loop, T, case.initial_state)
    r = simulate(loop, T, case.initial_state, ignore_errors=True)
    assert not r.success and np.all(np.isfinite(r.outputs))
    assert r.time[-1] < T[43]


def test_a_user_terminal_event_is_not_a_divergence():
    case = short_case()

    def reach(t, x):
        return t - 0.3
    reach.terminal = True
    r = case.simulate(solve_ivp_kwargs=dict(events=reach))
    assert r.success and "diverged" not in (r.message or "")
    assert r.time[-1] <= 0.3 + 1e-9


def test_a_stalled_run_fails_fast_with_the_reason():
    """Case 1 with tau = 0.05 chatters (Note 6) at scipy's default
    tolerance: the step size collapses against the run's own, and it
    must say so early."""
    case = ac.paper_case(1, tau=0.05)
    with pytest.raises(ac.SimulationError, match="stalled.*step size "
                       "collapsed") as info:
        case.simulate(tolerance='scipy', engine='numba')
    # well before the million of its budget
    assert info.value.response.rhs_evaluations < 400_000


@pytest.mark.parametrize("engine", ['numba'])
def test_a_run_that_would_exhaust_its_budget_says_so_early(engine):
    """At the converged tolerance the same loop needs about 2e6
    evaluations for 20 s: it stops once a tenth of the run shows that,
    with the budget it would need, not after spending a million."""
    case = ac.paper_case(1, tau=0.05)
    with pytest.raises(ac.SimulationError, match=r"more than 1000000 "
                       r"right-hand-side evaluations.*needs about "
                       r"[\d.e+]+: pass max_evaluations=\d+") as info:
        case.simulate(engine=engine)
    need = int(re.search(r"max_evaluations=(\d+)", str(info.value))[1])
    assert need > 2_000_000
    assert info.value.response.rhs_evaluations < 500_000
    assert 2.0 <= info.value.t < 10.0


@pytest.mark.parametrize("t_final", [2e3, 1e4])
def test_the_stall_rule_does_not_depend_on_the_horizon(t_final):
    """A long run at a normal step is not 'stalled' (it stopped at 42 s
    of 1e4 s with a normal 0.022 s step): it runs, or says that it would
    exhaust its budget, with the budget it needs."""
    case = ac.paper_case(1, t_final=t_final)
    T = np.linspace(0.0, t_final, 2001)
    try:
        resp = case.simulate(T, engine='numba', tolerance='scipy',
                             record_steps=False)
    except ac.SimulationError as exc:
        assert "stalled" not in str(exc)
        assert "pass max_evaluations=" in str(exc)
        assert exc.t > 0.1 * t_final
    else:
        assert resp.success and resp.time[-1] == t_final


# -- the response ---------------------------------------------------------------

def test_response_plot_shows_the_main_signals():
    import matplotlib
    matplotlib.use('Agg')
    r = short_case().simulate()
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        cplt = r.plot()
    labels = [ax.get_ylabel() for ax in np.ravel(cplt.axes)]
    assert len(labels) == 5
    assert r.outputs['e'].shape == r.time.shape
    with pytest.raises(ValueError, match=r"signals \['nope'\]"):
        r.plot(signals=['nope'])


def test_a_swapped_in_controller_keeps_budget_and_count():
    """The count is the simulator's: a user's own controller block (here
    the paper's law as a plain NonlinearIOSystem) is counted and limited."""
    case = short_case()
    mine = ac.adsc_controller(case.design)
    plain = control.nlsys(mine.updfcn, mine.outfcn, inputs=mine.input_labels,
                          outputs=mine.output_labels,
                          states=mine.state_labels, params=mine.params,
                          name='controller')
    loop = ac.adsc_closed_loop(case.plant, case.fault, case.reference,
                               case.design, controller=plain)
    r = simulate(loop, case.timepts(), case.initial_state)
    assert r.rhs_evaluations == simulate(
        case.closed_loop, case.timepts(), case.initial_state
    ).rhs_evaluations > 0
    with pytest.raises(ac.SimulationError, match="more than 50 right-hand"):
        simulate(loop, case.timepts(), case.initial_state, max_evaluations=50)


def test_the_python_engine_works_without_numba():
    import subprocess
    import sys
    code = ("import sys; sys.modules['numba'] = None\n"
            "import adsc_control as ac\n"
            "r = ac.paper_case(1, t_final=0.5).simulate()\n"
            "assert r.success and 'numba' not in [m for m in sys.modules "
            "if sys.modules[m] is not None]\n"
            "try:\n"
            "    ac.paper_case(1, t_final=0.5).simulate(engine='numba')\n"
            "except ImportError as exc:\n"
            "    print('refused:', exc)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "refused: engine='numba' needs numba" in out.stdout


# -- nothing silently wrong -------------------------------------------------

@pytest.mark.parametrize("key, closest", [
    ('tau_3', 'tau3'), ('C1', 'c1'), ('tau4', 'tau3'), ('eps3', 'eps2'),
    ('rho', None), ('f0', None)])
def test_an_unknown_params_key_is_an_error(key, closest):
    case = short_case()             # its ρ and f0 are functions of time
    with pytest.raises(ValueError, match=f"unknown key '{key}'") as info:
        case.simulate(params={key: 0.05})
    message = str(info.value)
    assert "adsc_control.PARAMETERS" in message
    if closest is not None:
        assert f"'{closest}'" in message.split("closest:")[1]
    with pytest.raises(ValueError, match=f"unknown key '{key}'"):
        simulate(case.closed_loop, case.timepts(), case.initial_state,
                 params={key: 0.05}, engine='numba')


def test_params_keys_are_those_of_the_blocks():
    case = short_case()
    keys = ac.param_keys(case.closed_loop)
    assert {'c1', 'tau3', 't1', 'Phi3', 'theta1_0', 'pi'} <= set(keys)
    assert 'rho' not in keys
    ac.check_param_keys(case.closed_loop, {k: None for k in keys})


@pytest.mark.parametrize("engine", ['python', 'numba'])
def test_a_block_error_keeps_the_rows_computed(engine):
    case = ac.paper_case(1, t_final=0.6)

    def f1(t, x):
        if t > 0.347:
            raise ValueError("f1 left its domain")
        return 2.0 * x[0] ** 2 * np.sin(x[0])

    def f2(t, x):
        return x[0] ** 2 + x[0] * x[1] + x[1] * np.cos(x[0])

    def f3(t, x):
        return x[0] * x[2] + x[1] ** 2 + x[2] * np.sin(x[1])

    plant = ac.strict_feedback_plant(
        [f1, f2, f3], delta=lambda t, x: 0.1 * np.sin(t))
    loop = ac.adsc_closed_loop(plant, case.fault, case.reference,
                               case.design)
    T = case.timepts()
    tight = dict(rtol=1e-9, atol=1e-12)
    resp = simulate(loop, T, case.initial_state, engine=engine,
                    ignore_errors=True, solve_ivp_kwargs=tight)
    assert not resp.success
    assert re.search(r"failed at t = 0\.347\d* s: block 'plant' raised "
                     r"ValueError in f1: f1 left its domain", resp.message)
    # every output time before the failure, as a run that ends there
    # gives them (to the solver's tolerance: its last step is cut short)
    assert resp.time[-1] == T[T <= 0.347][-1]
    whole = simulate(loop, T[T <= 0.347], case.initial_state,
                     engine=engine, solve_ivp_kwargs=tight)
    np.testing.assert_allclose(resp.outputs, whole.outputs, rtol=1e-6,
                               atol=1e-6)
    with pytest.raises(ac.SimulationError, match="block 'plant'") as info:
        simulate(loop, T, case.initial_state, engine=engine,
                 solve_ivp_kwargs=tight)
    assert info.value.t == pytest.approx(0.347, abs=0.01)
    assert info.value.response.time.size == resp.time.size


def test_threads_sharing_a_loop_on_the_stock_path_agree_with_serial():
    case = ac.paper_case(1, t_final=0.3, t1=0.1)
    T = np.linspace(0.0, 0.3, 31)
    values = [{'c1': c, 'tau3': tau} for c, tau in
              [(2.7, 0.02), (4.0, 0.03), (1.5, 0.05), (3.0, 0.01)]]
    serial = [case.simulate(T, params=p, fast=False,
                            tolerance='scipy').outputs for p in values]
    results = [None] * len(values)

    def work(k):
        for _ in range(3):
            results[k] = case.simulate(T, params=values[k], fast=False,
                                       tolerance='scipy').outputs

    threads = [threading.Thread(target=work, args=(k,))
               for k in range(len(values))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for got, want in zip(results, serial):
        np.testing.assert_array_equal(got, want)


def _nan_reference_loop(case):
    ref = ac.reference_signal(
        lambda t: math.sin(t) if t < 0.5 else math.nan, math.cos)
    return ac.adsc_closed_loop(case.plant, case.fault, ref, case.design)


def _log_plant_loop(case):
    plant = ac.strict_feedback_plant([
        lambda t, x: 2.0 * x[0] ** 2 * math.sin(x[0]),
        lambda t, x: math.log(x[1] + 0.4) + x[0] ** 2,
        lambda t, x: x[0] * x[2] + x[1] ** 2 + x[2] * math.sin(x[1])])
    return ac.adsc_closed_loop(plant, case.fault, case.reference,
                               case.design)


@pytest.mark.parametrize("build, params, ivp, pattern", [
    (_nan_reference_loop, {}, {},
     r"diverged near t = 0\.5\d* s: output yd = nan at t = 0\.5"),
    (_log_plant_loop, {}, {},
     r"failed at t = 0\.0(19|20)\d* s: block 'plant' raised ValueError in "
     r"<lambda>: math domain error"),
    (None, {'b0': -1.0}, {},
     r"diverged near t = 0\.0013\d* s: \|delta_hat\| passed 1e\+12"),
    (None, {}, {'max_step': 1e-4},
     r"stopped at t = [\d.]+ s of 1 s: it needed more than 5000 "
     r"right-hand-side evaluations"),
], ids=['yd-nan', 'log-domain', 'b0-negative', 'budget'])
def test_both_engines_fail_the_same_way(build, params, ivp, pattern):
    case = ac.paper_case(1, t_final=1.0)
    loop = case.closed_loop if build is None else build(case)
    errors = {}
    for engine in ('python', 'numba'):
        with pytest.raises(ac.SimulationError) as info:
            simulate(loop, case.timepts(), case.initial_state,
                     engine=engine, params=params, solve_ivp_kwargs=ivp,
                     max_evaluations=5000)
        errors[engine] = info.value
        assert re.search(pattern, str(info.value)), (engine, info.value)
    py, nb = errors['python'], errors['numba']
    # the same message but for the time, which agrees to the tolerance
    number = r"-?\d+(\.\d+)?(e[+-]?\d+)?"
    assert re.sub(number, "#", str(py)) == re.sub(number, "#", str(nb))
    assert nb.t == pytest.approx(py.t, abs=2e-3)


@pytest.mark.parametrize("option, value", [
    ('rtol', 0.0), ('rtol', -1e-3), ('rtol', math.nan), ('atol', -1.0),
    ('atol', 0.0), ('max_step', 0.0), ('max_step', math.nan),
    ('first_step', -1.0)])
@pytest.mark.parametrize("engine", ['python', 'numba'])
def test_bad_solver_options_are_named_before_the_solver_starts(
        option, value, engine):
    case = short_case()
    with pytest.raises(ValueError, match=rf"solve_ivp_kwargs\['{option}'\] "
                       rf"must be positive; got"):
        case.simulate(engine=engine, solve_ivp_kwargs={option: value})


@pytest.mark.parametrize("engine", ['python', 'numba'])
def test_a_bogus_method_is_named(engine):
    with pytest.raises(ValueError, match="solve_ivp_method must be one of "
                       r".*got 'bogus'"):
        short_case().simulate(engine=engine, solve_ivp_method='bogus')


def test_list_params_run_on_both_engines_as_arrays():
    case = ac.paper_case(1, t_final=0.2, t1=0.1)
    T = np.linspace(0.0, 0.2, 21)
    as_lists = {'theta1_0': [0.0] * 5, 'Phi1': (85.0 * np.eye(5)).tolist()}
    as_arrays = {k: np.array(v) for k, v in as_lists.items()}
    want = case.simulate(T, params=as_arrays).outputs
    for engine in ('python', 'numba'):
        got = case.simulate(T, params=as_lists, engine=engine).outputs
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-8)


def test_a_result_too_large_is_refused_with_its_size():
    case = ac.paper_case(1, t_final=1e5)
    with pytest.raises(ValueError, match=r"timepts has 10000001 points: .* "
                       r"need about 27\.\d GiB, more than the 4 GiB .* pass "
                       r"fewer output points"):
        case.simulate()


def test_a_run_time_rho_above_one_warns_as_at_build_time():
    case = ac.paper_case(1, t_final=0.1, rho=0.5, f0=0.0)
    with pytest.warns(UserWarning, match=r"rho = 1\.5 > 1"):
        case.simulate(params={'rho': 1.5})
    with pytest.warns(UserWarning, match=r"rho = 1\.5 > 1"):
        ac.actuator_fault(rho=1.5)


@pytest.mark.parametrize("factory", [
    lambda: ac.strict_feedback_plant([None], dt=0.1),
    lambda: ac.dsc_filter(0.02, dt=0.1),
    lambda: ac.actuator_fault(dt=True),
    lambda: ac.Block(None, lambda t, x, u, p: u, inputs=1, outputs=1,
                     dt=None)])
def test_discrete_time_blocks_are_refused_when_built(factory):
    with pytest.raises(ValueError, match=r"dt must be 0: .*continuous-time"):
        factory()


def test_simulate_refuses_discrete_time_without_recommending_iterating():
    sys = control.NonlinearIOSystem(lambda t, x, u, p: -x, None, states=1,
                                    inputs=0, outputs=1, dt=0.1)
    with pytest.raises(ValueError, match="discrete-time") as info:
        simulate(sys, [0.0, 1.0], [1.0])
    assert "input_output_response" not in str(info.value)
