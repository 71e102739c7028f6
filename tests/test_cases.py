import math

import numpy as np
import pytest

import control
import adsc_control as ac
from adsc_control import actuator_fault, adsc_closed_loop, paper_case

from conftest import signal

TIGHT = dict(rtol=1e-8, atol=1e-8)


@pytest.fixture(scope="module")
def tight_response(case1):
    return case1.simulate(solve_ivp_kwargs=TIGHT)


def test_case1_tracks_as_in_the_paper(case1_response):
    r = case1_response
    assert r.success
    assert np.all(np.isfinite(r.outputs)) and np.all(np.isfinite(r.states))
    t, e = r.time, signal(r, 'e')
    assert np.abs(e[t >= 2]).max() <= 0.05
    assert np.abs(r.states).max() < 1e4          # every signal bounded


def test_case1_signals_are_consistent(case1_response):
    r = case1_response
    t = r.time
    np.testing.assert_allclose(signal(r, 'e'),
                               signal(r, 'y') - signal(r, 'yd'), atol=1e-15)
    np.testing.assert_allclose(signal(r, 'yd'), np.sin(t), atol=1e-15)
    np.testing.assert_allclose(
        signal(r, 'u'), -signal(r, 'delta_hat') * signal(r, 'alpha'),
        rtol=1e-12)
    after = t >= 5.0
    rho = 0.5 + 0.45 * np.sin(t)
    np.testing.assert_allclose(signal(r, 'rho')[after], rho[after])
    np.testing.assert_allclose(
        signal(r, 'v')[after],
        rho[after] * signal(r, 'u')[after] + 0.01 * np.sin(t[after]),
        rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(signal(r, 'v')[~after],
                                  signal(r, 'u')[~after])
    x1, x2 = signal(r, 'x1'), signal(r, 'x2')
    np.testing.assert_allclose(signal(r, 'f1'), 2 * x1 ** 2 * np.sin(x1),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(signal(r, 'S2'), x2 - signal(r, 'y2d'),
                               atol=1e-12)


def test_case1_converges_in_tolerance(case1, tight_response):
    loose = case1.simulate(solve_ivp_kwargs=dict(rtol=1e-6, atol=1e-6))
    dy = np.abs(signal(loose, 'y') - signal(tight_response, 'y')).max()
    assert dy <= 1e-5


def test_direct_call_matches_simulate(case1, tight_response):
    direct = control.input_output_response(
        case1.closed_loop, case1.timepts(), 0, case1.initial_state,
        solve_ivp_kwargs=TIGHT)
    np.testing.assert_allclose(direct.outputs[0],
                               signal(tight_response, 'y'), atol=1e-6)


def test_simulate_forwards_timepts(case1):
    t = np.linspace(0, 6, 13)                # t1 = 5 is on this grid
    r = case1.simulate(timepts=t, solve_ivp_method='RK23', tolerance='scipy')
    np.testing.assert_array_equal(r.time, t)
    assert r.outputs.shape == (case1.closed_loop.noutputs, 13)


def test_overrides():
    case = paper_case(1, tau=0.05, c=[3.0, 2.0, 1.0], t1=2.0, rho=0.7,
                      x0=[0.0, 0.0, 0.0], t_final=3.0)
    assert case.design.tau == (0.05, 0.05) and case.design.c == (3, 2, 1)
    assert ac.simulation.event_times(case.closed_loop) == (2.0,)
    assert case.fault.output(2.0, [], [1.0])[1] == 0.7
    assert case.t_final == 3.0 and list(case.initial_state[:3]) == [0, 0, 0]


@pytest.mark.parametrize("args, kwargs, match", [
    ((4,), {}, "number must be one of"),
    ((0,), {}, "number must be one of"),
    ((1,), dict(fault=False, rho=0.5), "fault=False takes no"),
    ((1,), dict(gamma=1.0), r"unknown override\(s\) \['gamma'\]; valid"),
    ((1,), dict(x0=[1.0, 2.0]), "x0 must have 3 entries"),
    ((1,), dict(t_final=0.0), "t_final must be positive"),
    ((1,), dict(tau=0.0), r"tau\[0\] must be positive"),
    ((1,), dict(t1=-1.0), "t1 must be non-negative"),
])
def test_paper_case_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        paper_case(*args, **kwargs)


def test_swapped_fault_free_loop_tracks(case1):
    cl = adsc_closed_loop(case1.plant, actuator_fault(), case1.reference,
                          case1.design)
    r = ac.simulate(cl, case1.timepts(), case1.initial_state)
    e = signal(r, 'e')
    assert np.abs(e[r.time >= 2]).max() <= 0.05


def test_case2_tracks_as_in_the_paper(responses):
    r = responses[2]
    assert r.success and np.all(np.isfinite(r.states))
    assert np.abs(signal(r, 'e')[r.time >= 2]).max() <= 0.13
    assert np.abs(r.states).max() < 1e4
    t = r.time
    np.testing.assert_allclose(signal(r, 'yd'),
                               np.sin(t) * (1 - np.exp(-0.1 * t ** 2)),
                               atol=1e-15)
    x1, x2 = signal(r, 'x1'), signal(r, 'x2')
    np.testing.assert_allclose(signal(r, 'f2'),
                               -2.2 * np.sin(x1) - x2 + 4 * np.sin(t),
                               atol=1e-12)
    assert 'f1_hat' not in r.output_labels          # f_1 = 0: no approximator


def test_case2_parameters():
    d = paper_case(2).design
    assert d.approximated_steps == (2, 3)
    assert d.vartheta == 0.15 and d.eta[1:] == (0.05, 0.05)
    assert d.tau == (0.01, 0.15) and d.c == (2.7, 1.5, 1.0)


def test_case3_default_tracks(responses):
    r = responses[3]
    assert r.success and r.time[-1] == 30.0
    assert np.abs(signal(r, 'e')[r.time >= 10]).max() <= 0.05
    np.testing.assert_array_equal(signal(r, 'rho'), 1.0)   # fault-free


def test_case3_literal_law_fails():
    case = paper_case(3, b0=1.0)
    r = case.simulate()
    assert np.abs(signal(r, 'e')[r.time >= 10]).max() > 5


def test_case3_gain_is_handled_by_b0():
    case = paper_case(3)
    b = 9.5e-7 * 1.25 ** 2
    assert case.design.b0 == pytest.approx(b)
    # the plant keeps the true gain: x2' = b v + f2
    assert case.plant.dynamics(0, [0.0, 0.0], [1.0])[1] == pytest.approx(b)
    # the controller normalizes its command by b0
    ctrl = [s for s in case.closed_loop.syslist if s.name == 'controller'][0]
    out = ctrl.output(0.0, [2.0], [1.0, 0.5, 0.0, 0.0, 0.0, 0.1])
    alpha, u = out[ctrl.output_labels.index('alpha')], out[
        ctrl.output_labels.index('u')]
    assert u == pytest.approx(-2.0 * alpha / b)


def test_case3_fault_is_selectable():
    case = paper_case(3, fault=True)
    assert ac.simulation.event_times(case.closed_loop) == (5.0,)
    assert case.fault.output(6.0, [], [1.0])[1] == pytest.approx(
        0.5 + 0.45 * math.sin(6.0))
