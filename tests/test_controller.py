import math

import numpy as np
import pytest

import control
from adsc_control import adsc_controller, adsc_design

TH = math.tanh


def design(n, approximate=None):
    return adsc_design(c=[2.7, 1.5, 1.0, 0.8][:n], eps=[1.2, 5.5, 2.0][:n - 1],
                       mu=4.0, vartheta=0.09, eta=1e-3, Phi=1.0,
                       tau=[0.02, 0.05, 0.1][:n - 1], pi=5.0, theta0=0.0,
                       delta0=0.01, approximate=approximate)


def test_third_order_laws_by_hand():
    d = design(3)
    ctrl = adsc_controller(d)
    assert isinstance(ctrl, control.NonlinearIOSystem)
    assert ctrl.input_labels == ['x1', 'x2', 'x3', 'yd', 'dyd', 'y2d', 'y3d',
                                 'f1_hat', 'f2_hat', 'f3_hat']
    assert ctrl.output_labels == ['S1', 'S2', 'S3', 'psi2d', 'psi3d',
                                  'alpha', 'u', 'delta_hat']
    x1, x2, x3, yd, dyd, y2d, y3d, fh1, fh2, fh3 = \
        0.3, -0.2, 0.5, 0.1, 0.9, -0.4, 0.7, 0.05, -0.3, 0.2
    dh = 1.7
    # (10), (15), (17), (29), (31), (40), (41), (43) written out for n = 3
    S1 = x1 - yd
    psi2 = -fh1 - 1.2 * TH(1.2 * S1 / 0.09) - 2.7 * S1 + dyd
    dy2 = (psi2 - y2d) / 0.02
    S2 = x2 - y2d
    psi3 = -fh2 - 5.5 * TH(5.5 * S2 / 0.09) - 1.5 * S2 - S1 + dy2
    dy3 = (psi3 - y3d) / 0.05
    S3 = x3 - y3d
    alpha = fh3 + 4.0 * TH(4.0 * S3 / 0.09) + 1.0 * S3 + S2 - dy3
    u = [x1, x2, x3, yd, dyd, y2d, y3d, fh1, fh2, fh3]
    np.testing.assert_allclose(
        ctrl.output(0.0, [dh], u),
        [S1, S2, S3, psi2, psi3, alpha, -dh * alpha, dh], rtol=1e-13)
    np.testing.assert_allclose(ctrl.dynamics(0.0, [dh], u),
                               [S3 * alpha - 5.0 * dh], rtol=1e-13)


def test_second_order_has_plus_s1():
    ctrl = adsc_controller(design(2))
    x1, x2, yd, dyd, y2d, fh1, fh2, dh = 0.3, -0.2, 0.1, 0.9, -0.4, 0.05, \
        -0.3, 2.0
    S1 = x1 - yd
    psi2 = -fh1 - 1.2 * TH(1.2 * S1 / 0.09) - 2.7 * S1 + dyd
    S2 = x2 - y2d
    alpha = fh2 + 4 * TH(4 * S2 / 0.09) + 1.5 * S2 + S1 - (psi2 - y2d) / 0.02
    out = ctrl.output(0.0, [dh], [x1, x2, yd, dyd, y2d, fh1, fh2])
    np.testing.assert_allclose(out, [S1, S2, psi2, alpha, -dh * alpha, dh],
                               rtol=1e-13)


def test_first_order_has_no_virtual_law():
    ctrl = adsc_controller(design(1))
    assert ctrl.input_labels == ['x1', 'yd', 'dyd', 'f1_hat']
    assert ctrl.output_labels == ['S1', 'alpha', 'u', 'delta_hat']
    x1, yd, dyd, fh1, dh = 0.3, 0.1, 0.9, 0.05, 0.5
    S1 = x1 - yd
    alpha = fh1 + 4 * TH(4 * S1 / 0.09) + 2.7 * S1 - dyd
    np.testing.assert_allclose(ctrl.output(0.0, [dh], [x1, yd, dyd, fh1]),
                               [S1, alpha, -dh * alpha, dh], rtol=1e-13)


def test_step_without_approximator_uses_zero():
    d = design(3, approximate=[False, True, True])
    ctrl = adsc_controller(d)
    assert 'f1_hat' not in ctrl.input_labels
    full = adsc_controller(design(3))
    u = [0.3, -0.2, 0.5, 0.1, 0.9, -0.4, 0.7, -0.3, 0.2]
    np.testing.assert_allclose(ctrl.output(0, [1.0], u),
                               full.output(0, [1.0], u[:7] + [0.0] + u[7:]))


def test_controller_needs_design():
    with pytest.raises(TypeError, match="design must be an ADSCDesign"):
        adsc_controller({'c': [1.0]})


def test_controller_finite_for_huge_surfaces():
    ctrl = adsc_controller(design(3))
    out = ctrl.output(0.0, [1.0], [1e150, -1e150, 1e150, 0, 0, 0, 0, 0, 0, 0])
    assert np.all(np.isfinite(out))
