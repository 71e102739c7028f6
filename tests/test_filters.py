import numpy as np
import pytest

import control
from adsc_control import dsc_filter


@pytest.mark.parametrize("tau, psi, y0", [(0.02, 1.0, 0.0), (0.15, -2.0, 0.5),
                                          (1.0, 0.3, -0.7)])
def test_filter_exact_step_response(tau, psi, y0):
    filt = dsc_filter(tau, index=3)
    assert isinstance(filt, control.NonlinearIOSystem)
    t = np.linspace(0, 5 * tau, 51)
    resp = control.input_output_response(
        filt, t, psi * np.ones_like(t), [y0],
        solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12))
    exact = psi + (y0 - psi) * np.exp(-t / tau)
    np.testing.assert_allclose(resp.outputs, exact, atol=1e-8)


def test_filter_dynamics_and_names():
    filt = dsc_filter(0.5, index=2, name='f2')
    assert filt.name == 'f2'
    assert filt.input_labels == ['psi2d']
    assert filt.output_labels == ['y2d'] and filt.state_labels == ['y2d']
    assert filt.dynamics(0, [1.0], [3.0])[0] == pytest.approx((3 - 1) / 0.5)
    assert filt.output(0, [1.25], [3.0])[0] == 1.25   # no feedthrough


@pytest.mark.parametrize("tau", [0.0, -0.1, np.inf, np.nan])
def test_filter_bad_tau(tau):
    with pytest.raises(ValueError, match="tau must be"):
        dsc_filter(tau)
