"""Properties that hold for every input (hypothesis)."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import control
import adsc_control as ac
from adsc_control import FuzzyBasis, actuator_fault, dsc_filter

CENTERS = [-4.0, -2.0, 0.0, 2.0, 4.0]
finite = st.floats(allow_nan=False, allow_infinity=False)
moderate = st.floats(min_value=-10, max_value=10)


@given(st.lists(finite, min_size=1, max_size=3))
def test_basis_nonnegative_and_sums_to_one(x):
    xi = FuzzyBasis(CENTERS, 1.5, len(x))(x)
    assert np.all(np.isfinite(xi)) and np.all(xi >= 0)
    assert abs(xi.sum() - 1.0) <= 1e-12


@given(st.lists(moderate, min_size=1, max_size=3),
       st.floats(min_value=0.5, max_value=3.0))
def test_factorized_basis_equals_definition(x, width):
    products = np.array([
        math.prod(math.exp(-((xj - CENTERS[k]) / width) ** 2)
                  for xj, k in zip(x, rule))
        for rule in itertools.product(range(5), repeat=len(x))])
    np.testing.assert_allclose(FuzzyBasis(CENTERS, width, len(x))(x),
                               products / products.sum(), rtol=1e-10,
                               atol=1e-14)   # the definition underflows


@given(finite, st.floats(min_value=1e-6, max_value=1e6))
def test_lemma_2(b, vt):
    gap = abs(b) - b * math.tanh(b / vt)
    assert 0.0 <= gap <= 0.2785 * vt
    assert b * math.tanh(b / vt) >= 0.0


@given(st.floats(-1e6, 1e6), st.floats(0, 30), st.floats(0.05, 1.0),
       st.floats(-1, 1), st.floats(0, 20))
def test_fault_algebra(u, t, rho, f0, t1):
    fault = actuator_fault(rho=lambda s: rho, f0=lambda s: f0, t1=t1)
    v, r = fault.output(t, [], [u])
    if t < t1:
        assert (v, r) == (u, 1.0)
    else:
        assert v == rho * u + f0 and r == rho


@given(st.floats(1e-3, 10), st.floats(-5, 5), st.floats(-5, 5),
       st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3),
       st.floats(-3, 3))
def test_filter_is_linear(tau, y1, p1, y2, p2, a, b):
    f = dsc_filter(tau)
    lhs = f.dynamics(0, [a * y1 + b * y2], [a * p1 + b * p2])[0]
    rhs = a * f.dynamics(0, [y1], [p1])[0] + b * f.dynamics(0, [y2], [p2])[0]
    assert lhs == pytest.approx(rhs, rel=1e-9, abs=1e-9 / tau)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.01, 1.0), st.floats(-3, 3), st.floats(-3, 3))
def test_filter_exact_step_response(tau, psi, y0):
    t = np.linspace(0, 4 * tau, 9)
    resp = control.input_output_response(
        dsc_filter(tau), t, np.full_like(t, psi), [y0],
        solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    np.testing.assert_allclose(resp.outputs,
                               psi + (y0 - psi) * np.exp(-t / tau),
                               atol=1e-8)


def test_closed_loop_is_bit_for_bit_repeatable():
    python = [ac.paper_case(1, t_final=6.0).simulate(engine='python',
                                                      tolerance='scipy')
              for _ in range(2)]
    python.append(ac.paper_case(1, t_final=6.0).simulate(fast=False,
                                                         tolerance='scipy'))
    numba = [ac.paper_case(1, t_final=6.0).simulate(engine='numba')
             for _ in range(2)]
    for runs in (python, numba):
        for other in runs[1:]:
            np.testing.assert_array_equal(runs[0].outputs, other.outputs)
            np.testing.assert_array_equal(runs[0].states, other.states)
            np.testing.assert_array_equal(runs[0].steps.outputs,
                                          other.steps.outputs)
