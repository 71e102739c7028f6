import math

import numpy as np
import pytest

import control
from adsc_control import strict_feedback_plant


def f1(t, x):
    return 2 * x[0] ** 2 * math.sin(x[0])


def f2(t, x):
    return x[0] ** 2 + x[0] * x[1] + x[1] * math.cos(x[0])


def f3(t, x):
    return x[0] * x[2] + x[1] ** 2 + x[2] * math.sin(x[1])


def test_plant_dynamics_by_hand():
    plant = strict_feedback_plant([f1, f2, f3],
                                  delta=lambda t, x: 0.1 * math.sin(t), b=2.0)
    assert isinstance(plant, control.NonlinearIOSystem)
    assert plant.input_labels == ['v']
    assert plant.state_labels == ['x1', 'x2', 'x3']
    assert plant.output_labels == ['x1', 'x2', 'x3', 'f1', 'f2', 'f3']
    x1, x2, x3, v, t = 0.7, -0.4, 1.1, 0.3, 0.9
    expected = [x2 + 2 * x1 ** 2 * math.sin(x1),
                x3 + x1 ** 2 + x1 * x2 + x2 * math.cos(x1),
                2.0 * v + x1 * x3 + x2 ** 2 + x3 * math.sin(x2)
                + 0.1 * math.sin(t)]
    np.testing.assert_allclose(plant.dynamics(t, [x1, x2, x3], [v]),
                               expected, rtol=1e-14)
    np.testing.assert_allclose(
        plant.output(t, [x1, x2, x3], [v]),
        [x1, x2, x3, f1(t, [x1]), f2(t, [x1, x2]), f3(t, [x1, x2, x3])],
        rtol=1e-14)


def test_plant_passes_xbar_as_1d_array():
    seen = []

    def record(t, xbar):
        seen.append((type(xbar), np.shape(xbar)))
        return 0.0

    plant = strict_feedback_plant([record, record])
    seen.clear()
    plant.dynamics(0.0, [1.0, 2.0], [0.0])
    assert seen == [(np.ndarray, (1,)), (np.ndarray, (2,))]


@pytest.mark.parametrize("n", [1, 2, 4])
@pytest.mark.parametrize("b", [1.0, -0.5])
def test_zero_plant_is_a_chain_of_integrators(n, b):
    plant = strict_feedback_plant([None] * n, b=b)
    A = np.eye(n, k=1)
    B = np.zeros((n, 1))
    B[-1, 0] = b
    chain = control.ss(A, B, np.eye(n), np.zeros((n, 1)))
    t = np.linspace(0, 3, 301)
    u = np.sin(2 * t)
    x0 = np.linspace(0.5, -0.5, n)
    ref = control.forced_response(chain, t, u, x0)
    resp = control.input_output_response(
        plant, t, u, x0, solve_ivp_kwargs=dict(rtol=1e-12, atol=1e-14))
    np.testing.assert_allclose(resp.outputs[:n], ref.outputs.reshape(n, -1),
                               atol=1e-7)
    np.testing.assert_array_equal(resp.outputs[n:], 0.0)


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(f=f1), TypeError, "f must be a sequence"),
    (dict(f=[]), ValueError, "at least one"),
    (dict(f=[f1, 3.0]), TypeError, r"f\[1\] must be callable"),
    (dict(f=[lambda x: x]), TypeError, r"f\[0\] must accept 2"),
    (dict(f=[f1], delta=lambda t: 0), TypeError, "delta must accept 2"),
    (dict(f=[f1], b=0.0), ValueError, "b must be nonzero"),
    (dict(f=[lambda t, x: math.nan]), ValueError, "must be finite"),
])
def test_plant_bad_input(kwargs, err, match):
    with pytest.raises(err, match=match):
        strict_feedback_plant(**kwargs)
