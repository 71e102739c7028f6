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
    r = case1.simulate(timepts=t, solve_ivp_method='RK23')
    np.testing.assert_array_equal(r.time, t)
    assert r.outputs.shape == (case1.closed_loop.noutputs, 13)


def test_overrides():
    case = paper_case(1, tau=0.05, c=[3.0, 2.0, 1.0], t1=2.0, rho=0.7,
                      x0=[0.0, 0.0, 0.0], t_final=3.0)
    assert case.design.tau == (0.05, 0.05) and case.design.c == (3, 2, 1)
    assert case.closed_loop.breakpoints == (2.0,)
    assert case.fault.output(2.0, [], [1.0])[1] == 0.7
    assert case.t_final == 3.0 and list(case.initial_state[:3]) == [0, 0, 0]


@pytest.mark.parametrize("args, kwargs, match", [
    ((4,), {}, "number must be one of"),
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
