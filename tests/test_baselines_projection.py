"""Projection of δ̂ onto an interval and of θ̂_i onto a ball."""

import numpy as np
import pytest

import adsc_control as ac
from adsc_control import baselines as bl, faults


def test_interval_projection_by_hand():
    lo, hi, eps = 1.0, 3.0, 0.1        # m = 2, r = 1, inner r/sqrt(1.1)
    assert bl.project_interval(2.5, 7.0, lo, hi, eps) == 7.0   # inner set
    assert bl.project_interval(3.0, 7.0, lo, hi, eps) == pytest.approx(0.0)
    assert bl.project_interval(1.0, -7.0, lo, hi, eps) == pytest.approx(0.0)
    assert bl.project_interval(3.0, -7.0, lo, hi, eps) == -7.0  # inward
    d = 0.98                            # in the layer: f = (1.1 d² - 1)/0.1
    f = (1.1 * d * d - 1.0) / 0.1
    assert bl.project_interval(2.0 + d, 2.0, lo, hi, eps) == pytest.approx(
        2.0 * (1.0 - f))


def test_ball_projection_keeps_the_lyapunov_inequality():
    rng = np.random.default_rng(5)
    radius, eps = 2.0, 0.2
    inner = radius / np.sqrt(1 + eps)
    A = rng.normal(size=(4, 4))
    for gain in (3.0, A @ A.T + 0.5 * np.eye(4)):
        inv = 1 / gain if np.ndim(gain) == 0 else np.linalg.inv(gain)
        for _ in range(200):
            theta = rng.normal(size=4)
            theta *= rng.uniform(0.5, 1.0) * radius / np.linalg.norm(theta)
            star = rng.normal(size=4)
            star *= rng.uniform(0, 1) * inner / np.linalg.norm(star)
            y = rng.normal(size=4) * 5
            gy = gain * y if np.ndim(gain) == 0 else gain @ y
            p = bl.project_ball(theta, y, radius, eps, gain)
            diff = p - gy
            lhs = (theta - star) @ (inv * diff if np.ndim(gain) == 0
                                    else inv @ diff)
            assert lhs <= 1e-9
            f = ((1 + eps) * theta @ theta - radius ** 2) / (eps * radius ** 2)
            if f >= 1 - 1e-12:          # on the boundary: never outward
                assert theta @ p <= 1e-9
            if f <= 0:
                assert np.array_equal(p, gy)


def test_without_options_it_is_the_paper_law(case1):
    d = case1.design
    o = bl.projection_options(d)
    assert not o.projects_delta and o.theta_max == (None,) * 3
    loop = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference, d,
                               controller=bl.projection_controller(d, o),
                               approximators=bl.projection_approximators(
                                   d, o))
    t = np.linspace(0, 3, 301)
    ivp = dict(rtol=1e-6, atol=1e-9)
    a = ac.simulate(loop, t, case1.initial_state, solve_ivp_kwargs=ivp)
    b = ac.simulate(case1.closed_loop, t, case1.initial_state,
                    solve_ivp_kwargs=ivp)
    assert np.array_equal(a.outputs, b.outputs)


FAULTS = dict(faults.FAULTS, paper=lambda: ac.paper_case(1).fault)
BOUND_ACTIVE = {'paper', 'float_fault', 'lock_in_place', 'rate_limit',
                'reversal'}


@pytest.mark.parametrize("name", sorted(FAULTS))
@pytest.mark.drift
def test_projection_keeps_delta_in_its_bounds_under_every_fault(name, case1):
    # The exact flow never leaves [lo, hi] (the projected field points
    # inward beyond the boundary), so the state's excursion is the
    # solver's local error: assert at a tolerance where that is small,
    # against a bound derived from the tolerance (measured: at most 9x
    # atol + rtol * hi with scipy 1.17), not against one release's steps.
    lo, hi = 0.01, 5.0
    rtol, atol = 1e-6, 1e-8
    contender = bl.projection_contender(case1.design, delta_min=lo,
                                        delta_max=hi, theta_max=20.0)
    res = bl.compare_case(case1, [contender], fault=FAULTS[name](),
                          t_final=7.0, step=0.02, max_evaluations=30_000,
                          windows=[(0.0, 7.0)],
                          solve_ivp_kwargs=dict(rtol=rtol, atol=atol))
    resp = res.responses[contender.name]
    dh = resp.outputs[resp.output_labels.index('delta_hat')]
    assert resp.time[-1] > 5.0
    assert dh.min() >= lo and dh.max() <= hi
    state = resp.states[resp.state_labels.index('delta_hat')]
    slack = 100 * (atol + rtol * hi)
    assert state.min() >= lo - slack
    assert state.max() <= hi + slack
    if name in BOUND_ACTIVE:            # these drive δ̂ to its bound
        assert dh.max() >= 0.99 * hi
    theta = resp.states[[k for k, s in enumerate(resp.state_labels)
                         if s.startswith('theta3[')]]
    assert np.linalg.norm(theta, axis=0).max() <= 20.0 * 1.05


def test_paper_law_leaves_the_bounds_the_projection_keeps(case1_response):
    dh = case1_response.outputs[case1_response.output_labels.index(
        'delta_hat')]
    assert dh.min() < 0.0               # δ̂ < 0 while δ = 1/ρ > 0


def test_projection_options_are_checked():
    d = ac.default_design(3)
    with pytest.raises(ValueError, match="delta_min and delta_max go"):
        bl.projection_options(d, delta_min=0.0)
    with pytest.raises(ValueError, match="delta_min must be below"):
        bl.projection_options(d, 2.0, 1.0)
    with pytest.raises(ValueError, match="delta0 = 0.01"):
        bl.projection_options(d, 0.5, 2.0)
    with pytest.raises(ValueError, match="eps must be positive"):
        bl.projection_options(d, 0.0, 2.0, eps=0.0)
    with pytest.raises(ValueError, match=r"theta_max\[0\] must exceed"):
        bl.projection_options(d, theta_max=0.01)
    with pytest.raises(ValueError, match="theta_max must have 3 entries"):
        bl.projection_options(d, theta_max=[1.0, 2.0])
    with pytest.raises(TypeError, match="delta_max must be a real number"):
        bl.projection_options(d, 0.0, 'x')
    with pytest.raises(TypeError, match="options must be ProjectionOptions"):
        bl.projection_controller(d, {'delta_min': 0})
    basis = d.basis(1)
    with pytest.raises(ValueError, match="theta_max must exceed"):
        bl.projected_approximator(basis, 1.0, 0.1, 1.0, theta_max=1.0)
    with pytest.raises(TypeError, match="basis must be a FuzzyBasis"):
        bl.projected_approximator(None, 1.0, 0.1, 0.0, theta_max=1.0)
    ctrl = bl.projection_controller(d, bl.projection_options(d, 0.0, 2.0))
    with pytest.raises(ValueError, match="delta_min must be below"):
        ctrl.check_params(dict(ctrl.params, delta_max=-1.0))


def test_projected_approximator_is_fuzzy_approximators_option(case1):
    """The former name builds the same block: the same parameters, the
    same trajectory (to the bit) as ``fuzzy_approximator(theta_max=)``,
    which `adsc_approximators` uses."""
    d = case1.design.replace(theta_max=0.3)
    assert bl.project_ball is ac.fuzzy.project_ball
    alias = [bl.projected_approximator(d.basis(i), d.Phi[i - 1],
                                       d.eta[i - 1], d.theta0[i - 1], 0.3,
                                       d.proj_eps, eps_key=f'theta{i}_eps')
             for i in d.approximated_steps]
    own = ac.closed_loop.adsc_approximators(d)
    assert [a.params.keys() for a in alias] == [a.params.keys() for a in own]
    fault = faults.loss_of_effectiveness(0.6, t1=0.3)
    t = np.linspace(0, 0.5, 51)
    runs = []
    for approx in (alias, own):
        loop = ac.adsc_closed_loop(case1.plant, fault, case1.reference, d,
                                   approximators=approx)
        x0 = ac.state_vector(loop, x1=0.2, theta1=0.025, theta2=0.025,
                             theta3=0.025, delta_hat=1.0)
        runs.append(ac.simulate(loop, t, x0,
                                solve_ivp_kwargs=dict(rtol=1e-6, atol=1e-9)))
    assert np.array_equal(runs[0].states, runs[1].states)
    with pytest.raises(TypeError, match="theta_max"):
        bl.projected_approximator(d.basis(1), 1.0, 1e-3, 0.0, None)
