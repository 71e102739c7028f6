"""lyapunov_view: V (46) of the proof of Theorem 1 and its bound (58)."""

import warnings

import control
import numpy as np
import pytest

import adsc_control as ac
from adsc_control.lyapunov import TANH_BOUND, fit_theta_star, lyapunov_view


# -- a hand-made order-2 response ---------------------------------------------

PHI2 = np.diag(np.linspace(1.0, 3.0, 25))


def small_design(**changes):
    args = dict(c=[2.0, 1.0], eps=[1.0], mu=1.0, vartheta=0.1,
                eta=[0.1, 0.2], Phi=[2.0, PHI2], tau=[0.1], pi=1.0,
                theta0=0.0, delta0=0.5)
    args.update(changes)
    return ac.adsc_design(**args)


def hand_response(design, n_points=40, rho=None, f=None, drop=(), seed=0):
    """A TimeResponseData with the signals of an order-2 closed loop."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, n_points)
    sig = {name: rng.normal(size=t.size) for name in
           ('S1', 'S2', 'x1', 'x2', 'y2d', 'psi2d', 'delta_hat')}
    sig['rho'] = np.full(t.size, 0.8) if rho is None else rho
    if f is None:
        sig['f1'] = np.sin(sig['x1'])
        sig['f2'] = sig['x1'] * sig['x2']
    else:
        sig.update(f)
    states = {f'theta1[{k}]': rng.normal(size=t.size) for k in range(5)}
    states.update({f'theta2[{k}]': rng.normal(size=t.size)
                   for k in range(25)})
    outs = [k for k in sig if k not in drop]
    sts = [k for k in states if k not in drop]
    return control.TimeResponseData(
        t, np.array([sig[k] for k in outs]), np.array([states[k] for k in sts]),
        output_labels=outs, state_labels=sts, issiso=False), sig, states


def test_terms_equal_a_hand_computation():
    design = small_design()
    resp, sig, states = hand_response(design)
    rng = np.random.default_rng(1)
    th1, th2 = rng.normal(size=5), rng.normal(size=25)
    view = lyapunov_view(resp, design, phi=0.05,
                         theta_star={1: th1, 2: th2})
    T1 = np.array([states[f'theta1[{k}]'] for k in range(5)]) - th1[:, None]
    T2 = np.array([states[f'theta2[{k}]'] for k in range(25)]) - th2[:, None]
    rho, dhat = sig['rho'], sig['delta_hat']
    hand = {
        'S1': sig['S1'] ** 2 / 2, 'S2': sig['S2'] ** 2 / 2,
        'z2': (sig['y2d'] - sig['psi2d']) ** 2 / 2,
        'theta1': (T1 ** 2).sum(axis=0) / (2 * 2.0),
        'theta2': np.einsum('kt,kl,lt->t', T2, np.linalg.inv(PHI2), T2) / 2,
        'delta': rho / 2 * (dhat - 1 / rho) ** 2,
    }
    assert set(view.terms) == set(hand)
    for k, v in hand.items():
        np.testing.assert_allclose(view.terms[k], v, rtol=1e-12, err_msg=k)
    np.testing.assert_allclose(view.V, sum(hand.values()), rtol=1e-12)
    assert np.all(view.V >= 0)
    df = view.to_pandas()
    np.testing.assert_allclose(df['V_theta2'], hand['theta2'], rtol=1e-12)
    np.testing.assert_allclose(df.index, resp.time)


def test_bound_constants_by_hand():
    """P_0 of (57) and the bound (58) from the measured H_2 = -dpsi2d/dt."""
    design = small_design()
    resp, sig, _ = hand_response(design)
    th1, th2 = np.full(5, 1.0), np.full(25, -2.0)
    phi = 0.05
    view = lyapunov_view(resp, design, phi=phi, theta_star={1: th1, 2: th2})
    h2m = np.abs(np.gradient(sig['psi2d'], resp.time)).max()
    p0 = (0.1 / 2 * 5 * 1.0 + 0.2 / 2 * 25 * 4.0 + h2m ** 2 / 2
          + 1.0 * 0.8 / 2 * (1 / 0.8) ** 2 + TANH_BOUND * 2 * 0.1)
    (seg,) = view.segments
    assert seg['P0'] == pytest.approx(p0, rel=1e-12)
    p1 = p0 / (2 * phi)
    expected = (view.V[0] - p1) * np.exp(-2 * phi * resp.time) + p1
    np.testing.assert_allclose(view.bound, expected, rtol=1e-10)
    np.testing.assert_allclose(view.radius, np.sqrt(2 * expected))
    np.testing.assert_allclose(view.radius_limit, np.sqrt(2 * p1))


# -- θ* -----------------------------------------------------------------------

def test_least_squares_recovers_parameters_in_the_span():
    basis = ac.FuzzyBasis([-4, -2, 0, 2, 4], 1.5, n_inputs=2)
    g = np.linspace(-5, 5, 15)
    pts = np.array([(a, b) for a in g for b in g])
    xi = np.array([basis(p) for p in pts])
    theta = np.random.default_rng(3).normal(size=25)
    got = fit_theta_star(xi, xi @ theta, np.full(25, 0.025), ridge=0)
    np.testing.assert_allclose(got, theta, atol=1e-9)
    # regularized, it is pulled toward theta0 (so the test above can fail)
    pulled = fit_theta_star(xi, xi @ theta, np.zeros(25), ridge=1e-1)
    assert np.abs(pulled - theta).max() > 1e-3


def test_view_fits_theta_star_from_the_states():
    design = small_design()
    g = np.linspace(-5, 5, 12)
    x1, x2 = np.meshgrid(g, g)
    x1, x2 = x1.ravel(), x2.ravel()
    rng = np.random.default_rng(4)
    th1, th2 = rng.normal(size=5), rng.normal(size=25)
    b1, b2 = design.basis(1), design.basis(2)
    f1 = np.array([b1([a]) @ th1 for a in x1])
    f2 = np.array([b2([a, b]) @ th2 for a, b in zip(x1, x2)])
    resp, _, _ = hand_response(design, n_points=x1.size,
                               f={'x1': x1, 'x2': x2, 'f1': f1, 'f2': f2})
    view = lyapunov_view(resp, design, phi=0.05, ridge=0)
    np.testing.assert_allclose(view.theta_star[1], th1, atol=1e-8)
    np.testing.assert_allclose(view.theta_star[2], th2, atol=1e-8)
    assert all(a['measured'] < 1e-8 for a in view.approximation[:1])


# -- coverage -----------------------------------------------------------------

def test_no_bound_where_the_conditions_fail():
    design = small_design()
    resp, _, _ = hand_response(design)
    phi_max = ac.stability_conditions(design, 0.01).phi_max
    view = lyapunov_view(resp, design, phi=2 * phi_max)
    assert not view.has_bound and np.all(np.isnan(view.bound))
    assert np.isnan(view.bound_ratio)
    assert any("(51)-(55) do not hold" in n for n in view.notes)
    assert "do not hold" in "".join(
        t.get_text() for t in view.figure.texts)


def test_no_bound_where_rho_varies():
    design = small_design()
    t = np.linspace(0.0, 2.0, 40)
    rho = np.where(t < 1.0, 1.0, 0.5 + 0.2 * np.sin(t))
    resp, _, _ = hand_response(design, rho=rho)
    view = lyapunov_view(resp, design, phi=0.01)
    np.testing.assert_array_equal(view.covered, t < 1.0)
    assert np.all(np.isnan(view.bound[t >= 1.0]))
    assert np.all(np.isfinite(view.bound[t < 1.0]))
    assert any("rho varies" in n for n in view.notes)


def test_bound_restarts_after_a_step_of_rho():
    design = small_design()
    t = np.linspace(0.0, 2.0, 40)
    rho = np.where(t < 1.0, 1.0, 0.5)
    resp, _, _ = hand_response(design, rho=rho)
    view = lyapunov_view(resp, design, phi=0.01)
    assert view.covered.all() and len(view.segments) == 2
    k = np.flatnonzero(t >= 1.0)[0]
    assert view.bound[k] == pytest.approx(view.V[k])
    assert view.segments[1]['rho'] == 0.5


# -- Case 1 -------------------------------------------------------------------

@pytest.fixture(scope="module")
def case1_short():
    case = ac.paper_case(1, t_final=2.0)
    return case, case.simulate()


def test_case1_stays_below_the_bound(case1_short):
    case, resp = case1_short
    with warnings.catch_warnings():
        warnings.simplefilter('error', ac.AdscWarning)
        view = lyapunov_view(resp, case)
    assert view.phi == pytest.approx(5e-4)         # phi_max of (54), step 2
    assert view.conditions.all_hold and view.covered.all()
    assert np.all(view.V >= 0)
    assert np.all(view.V <= view.bound)
    assert np.all(view.V <= view.bound_pointwise * (1 + 1e-9))
    assert np.all(np.abs(view.e) <= view.radius)
    assert view.bound_ratio > 1 and view.radius_ratio > 1
    assert view.limit_ratio > 1
    # the true f_i are the plant's: f1 = 2 x1^2 sin x1 at x1(0) = 1
    assert view.approximation[0]['allowed'] == 1.2
    # a smaller phi where the conditions hold: still below
    view2 = lyapunov_view(resp, case, phi=1e-4)
    assert np.all(view2.V <= view2.bound)


def test_case1_frame_and_figure(case1_short):
    case, resp = case1_short
    view = lyapunov_view(resp, case)
    df = view.to_pandas()
    for col in ('V', 'V_S1', 'V_z2', 'V_z3', 'V_theta3', 'V_delta', 'bound',
                'bound_pointwise', 'radius', 'radius_limit', 'abs_e',
                'abs_S1', 'norm_S', 'covered'):
        assert col in df.columns
    assert len(df) == resp.time.size
    fig = view.figure
    assert '(46)' in fig._suptitle.get_text()
    assert '(58)' in fig._suptitle.get_text()
    for ax in fig.axes:
        assert ax.get_ylabel() and '(' in ax.get_ylabel()
    assert fig.axes[-1].get_xlabel() == 't (s)'
    assert 'phi = 0.0005' in str(view)


# -- bad input ----------------------------------------------------------------

@pytest.mark.parametrize("phi", [0.0, -1.0])
def test_phi_must_be_positive(phi):
    design = small_design()
    resp, _, _ = hand_response(design)
    with pytest.raises(ValueError, match="phi must be positive"):
        lyapunov_view(resp, design, phi=phi)


@pytest.mark.parametrize("drop", [('S2',), ('psi2d',), ('theta2[7]',),
                                  ('rho',), ('f1',)])
def test_missing_signal_names_the_response(drop):
    design = small_design()
    resp, _, _ = hand_response(design, drop=drop)
    with pytest.raises(ValueError, match=rf"response lacks .*{drop[0][:4]}"):
        lyapunov_view(resp, design, phi=0.01)


def test_not_a_response():
    with pytest.raises(ValueError, match="response must be"):
        lyapunov_view(np.zeros(3), small_design(), phi=0.01)


def test_design_type():
    resp, _, _ = hand_response(small_design())
    with pytest.raises(TypeError, match="design must be"):
        lyapunov_view(resp, "case 1", phi=0.01)


def test_ridge_must_be_nonnegative():
    design = small_design()
    resp, _, _ = hand_response(design)
    with pytest.raises(ValueError, match="ridge"):
        lyapunov_view(resp, design, phi=0.01, ridge=-1.0)
