"""The method family: one design, options (issue 20).

Each option of `adsc_design` is checked against a hand computation of
its law, its kernel against its Python to rounding, its trajectories on
both engines, the deprecated factories against the option they became,
and the two claims of the new options on Case 1: the Nussbaum gain
recovers from a control reversal, the barrier keeps |e| < k_b.
"""

import math
import warnings

import numpy as np
import pytest

import adsc_control as ac
from adsc_control import faults, metrics
from adsc_control.closed_loop import initial_estimates
from adsc_control.controller import barrier_surface, nussbaum

TIGHT = dict(rtol=1e-9, atol=1e-9)
CONVERGED = dict(rtol=1e-8, atol=1e-11)

#: one design per option, and two combinations the design allows
OPTIONS = {
    'projection': dict(delta_bounds=(0.01, 25.0), theta_max=20.0),
    'saturation': dict(u_limits=(-8.0, 8.0), t_limits=0.5),
    'held': dict(adaptation='held', delta0=1.0),
    'nussbaum': dict(direction='unknown', zeta0=0.5),
    'barrier': dict(output_bound=0.5),
    'projection+saturation': dict(delta_bounds=(0.01, 25.0),
                                  u_limits=(-8.0, 8.0)),
    'nussbaum+barrier': dict(direction='unknown', output_bound=0.5,
                             theta_max=20.0),
}


def design2(**options):
    return ac.default_design(2, **options)


def random_inputs(ctrl, rng, scale=0.3):
    return rng.uniform(-scale, scale, ctrl.ninputs)


# -- the law, by hand ---------------------------------------------------------

def hand_law(u, d, lam=(0.0, 0.0), kb=None):
    """The order-2 law written out (x1, x2, yd, dyd, y2d, f1^, f2^)."""
    x1, x2, yd, dyd, y2d, f1, f2 = u
    (c1, c2), (e1,), (tau2,) = d.c, d.eps, d.tau
    S1, S2 = x1 - yd, x2 - y2d
    q1 = S1 if kb is None else S1 * kb ** 2 / (kb ** 2 - S1 ** 2)
    r1, r2 = q1 - lam[0], S2 - lam[1]
    psi2 = -f1 - e1 * math.tanh(e1 * r1 / d.vartheta) - c1 * q1 + dyd
    dy2 = (psi2 - y2d) / tau2
    alpha = f2 + d.mu * math.tanh(d.mu * r2 / d.vartheta) + c2 * S2 + q1 \
        - dy2
    return S1, S2, q1, r1, r2, psi2, alpha


def test_projection_by_hand():
    d = design2(delta_bounds=(0.5, 2.0), proj_eps=0.2, delta0=1.0)
    ctrl = ac.adsc_controller(d)
    assert ctrl.state_labels == ['delta_hat']
    rng = np.random.default_rng(1)
    for dh in (1.0, 1.9, 2.3):          # inside, in the layer, outside
        u = random_inputs(ctrl, rng)
        S1, S2, q1, r1, r2, psi2, alpha = hand_law(u, d)
        used = min(max(dh, 0.5), 2.0)
        y = ctrl.output(0.0, [dh], u)
        np.testing.assert_allclose(y, [S1, S2, psi2, alpha,
                                       -used * alpha, used], rtol=1e-12)
        rate = S2 * alpha - d.pi * used
        f = (1.2 * (dh - 1.25) ** 2 - 0.75 ** 2) / (0.2 * 0.75 ** 2)
        if f > 0 and rate * (dh - 1.25) > 0:
            rate *= 1 - f
        assert ctrl.dynamics(0.0, [dh], u)[0] == pytest.approx(rate,
                                                               rel=1e-12)


def test_held_by_hand():
    d = design2(adaptation='held', delta0=0.8)
    ctrl = ac.adsc_controller(d)
    assert ctrl.nstates == 0 and 'pi' not in ctrl.params
    u = random_inputs(ctrl, np.random.default_rng(2))
    S1, S2, q1, r1, r2, psi2, alpha = hand_law(u, d)
    np.testing.assert_allclose(ctrl.output(0.0, [], u),
                               [S1, S2, psi2, alpha, -0.8 * alpha, 0.8],
                               rtol=1e-12)


def test_saturation_by_hand():
    d = design2(u_limits=(-0.5, 0.5), t_limits=1.0, b0=2.0)
    ctrl = ac.adsc_controller(d)
    assert ctrl.state_labels == ['lambda1', 'lambda2', 'delta_hat']
    assert ctrl.event_times() == (1.0,)
    rng = np.random.default_rng(3)
    lam = (0.05, -0.02)
    u = random_inputs(ctrl, rng)
    u[-1] = 40.0                        # a large f̂_2: a large command
    S1, S2, q1, r1, r2, psi2, alpha = hand_law(u, d, lam)
    uc = -1.5 * alpha / 2.0
    for t, cmd in ((0.5, uc), (2.0, min(max(uc, -0.5), 0.5))):
        x = [*lam, 1.5]
        np.testing.assert_allclose(ctrl.output(t, x, u),
                                   [r1, r2, psi2, alpha, cmd, 1.5],
                                   rtol=1e-12)
        dx = ctrl.dynamics(t, x, u)
        np.testing.assert_allclose(dx, [
            -d.c[0] * lam[0] + lam[1],
            -d.c[1] * lam[1] - lam[0] + 2.0 * (cmd - uc),
            r2 * alpha - d.pi * 1.5], rtol=1e-12)
    assert abs(uc) > 0.5


def test_nussbaum_by_hand():
    d = design2(direction='unknown', gamma_zeta=3.0)
    ctrl = ac.adsc_controller(d)
    assert ctrl.state_labels == ['zeta'] and 'pi' not in ctrl.params
    rng = np.random.default_rng(4)
    for zeta in (0.0, 1.0, 3.5, -7.0):
        u = random_inputs(ctrl, rng)
        S1, S2, q1, r1, r2, psi2, alpha = hand_law(u, d)
        N = zeta ** 2 * math.cos(zeta)
        np.testing.assert_allclose(ctrl.output(0.0, [zeta], u),
                                   [S1, S2, psi2, alpha, -N * alpha, N,
                                    zeta], rtol=1e-12, atol=1e-15)
        assert ctrl.dynamics(0.0, [zeta], u)[0] == pytest.approx(
            3.0 * S2 * alpha, rel=1e-12)
    assert nussbaum(math.pi) == pytest.approx(-math.pi ** 2)


def test_barrier_by_hand():
    d = design2(output_bound=0.4)
    ctrl = ac.adsc_controller(d)
    assert ctrl.output_labels[-1] == 'q1'
    rng = np.random.default_rng(5)
    u = random_inputs(ctrl, rng)
    u[0], u[2] = 0.25, -0.05            # S1 = 0.3 < k_b
    S1, S2, q1, r1, r2, psi2, alpha = hand_law(u, d, kb=0.4)
    assert q1 == pytest.approx(0.3 / (1 - 0.3 ** 2 / 0.16))
    np.testing.assert_allclose(ctrl.output(0.0, [0.7], u),
                               [S1, S2, psi2, alpha, -0.7 * alpha, 0.7,
                                q1], rtol=1e-12)
    assert ctrl.dynamics(0.0, [0.7], u)[0] == pytest.approx(
        S2 * alpha - d.pi * 0.7, rel=1e-12)
    u[0] = 0.36                         # |S1| = 0.41 > k_b: no value
    y = ctrl.output(0.0, [0.7], u)
    assert np.all(np.isnan(y[[2, 3, 4, 6]])) and y[5] == 0.7
    assert math.isnan(barrier_surface(-0.5, 0.4))


def test_barrier_of_a_first_order_loop_adapts_on_q1():
    d = ac.adsc_design(c=[2.0], eps=[], mu=1.0, vartheta=0.1, eta=0.1,
                       Phi=1.0, tau=[], pi=1.0, theta0=0.0, delta0=1.0,
                       output_bound=2.0)
    ctrl = ac.adsc_controller(d)
    x1, yd, dyd, f1 = 1.0, 0.0, 0.5, 0.2
    q1 = 1.0 / (1 - 0.25)
    alpha = f1 + math.tanh(q1 / 0.1) + 2.0 * q1 - dyd
    np.testing.assert_allclose(ctrl.output(0.0, [1.5], [x1, yd, dyd, f1]),
                               [1.0, alpha, -1.5 * alpha, 1.5, q1],
                               rtol=1e-12)
    assert ctrl.dynamics(0.0, [1.5], [x1, yd, dyd, f1])[0] == \
        pytest.approx(q1 * alpha - 1.5, rel=1e-12)


def test_a_far_bound_is_the_paper_law():
    paper = ac.adsc_controller(design2())
    far = ac.adsc_controller(design2(output_bound=1e7))
    rng = np.random.default_rng(6)
    for _ in range(5):
        u = random_inputs(paper, rng)
        np.testing.assert_allclose(far.output(0.0, [0.9], u)[:-1],
                                   paper.output(0.0, [0.9], u), rtol=1e-11)


def test_barrier_loop_feeds_q1_to_approximator_1():
    case = ac.paper_case(1, output_bound=0.5, x0=(0.3, 0.5, 0.0))
    loop = case.closed_loop
    x = case.initial_state.copy()
    x[loop.state_labels.index('x1')] = 0.4        # S1 = 0.4, q1 = S1/0.36
    dx = dict(zip(loop.state_labels, loop.dynamics(0.0, x, [])))
    y = dict(zip(loop.output_labels, loop.output(0.0, x, [])))
    assert y['e'] == pytest.approx(0.4) and y['q1'] == pytest.approx(
        0.4 / (1 - 0.64))
    xi = case.design.basis(1)(np.array([0.4]))
    want = 85.0 * (xi * y['q1'] - 1e-3 * 0.0)     # θ̂_1 = θ̂_1^0
    got = [dx[f'theta1[{k}]'] for k in range(5)]
    np.testing.assert_allclose(got, want, rtol=1e-12)


# -- the options checked ------------------------------------------------------

@pytest.mark.parametrize('kwargs, error, match', [
    (dict(delta_bounds=(2.0, 1.0)), ValueError, r"delta_bounds must satisfy"),
    (dict(delta_bounds=1.0), TypeError, r"delta_bounds must be a pair"),
    (dict(delta_bounds=(0.5, 2.0)), ValueError, r"must hold delta0 = 0.01"),
    (dict(delta_bounds=(0.0, 1.0), adaptation='held'), ValueError,
     r"adaptation='held' removes"),
    (dict(delta_bounds=(0.0, 1.0), direction='unknown'), ValueError,
     r"direction='unknown' replaces"),
    (dict(u_limits=(1.0, -1.0)), ValueError, r"u_limits must satisfy"),
    (dict(u_limits=(-1.0, 1.0), output_bound=0.5), ValueError,
     r"does not combine with output_bound"),
    (dict(u_limits=(-1.0, 1.0), direction='unknown'), ValueError,
     r"does not combine with direction='unknown'"),
    (dict(adaptation='none'), ValueError, r"adaptation must be one of"),
    (dict(direction='negative'), ValueError, r"direction must be one of"),
    (dict(direction='unknown', adaptation='held'), ValueError,
     r"does not combine with adaptation='held'"),
    (dict(gamma_zeta=0.0), ValueError, r"gamma_zeta must be positive"),
    (dict(output_bound=-1.0), ValueError, r"output_bound must be positive"),
    (dict(output_bound='1'), TypeError, r"output_bound must be a real"),
    (dict(theta_max=0.01), ValueError, r"theta_max\[0\] must exceed"),
    (dict(proj_eps=0.0), ValueError, r"proj_eps must be positive"),
    (dict(t_limits=-1.0), ValueError, r"t_limits must be non-negative"),
])
def test_options_are_checked(kwargs, error, match):
    with pytest.raises(error, match=match):
        ac.default_design(3, **kwargs)


def test_paper_case_takes_the_options():
    case = ac.paper_case(1, direction='unknown', gamma_zeta=2.0)
    assert case.design.direction == 'unknown'
    assert case.closed_loop.params['gamma_zeta'] == 2.0
    assert 'zeta' in case.closed_loop.state_labels
    assert 'delta_hat' not in case.closed_loop.state_labels
    case = ac.paper_case(1, delta_bounds=(0.01, 5.0), theta_max=20.0)
    assert case.closed_loop.params['theta3_max'] == 20.0
    assert ac.paper_case(1, output_bound=2.0).closed_loop.params['k_b'] == 2.0
    with pytest.raises(ValueError, match=r"output_bound must exceed \|e\(0\)"
                                         r"\| = \|x1\(0\) - yd\(0\)\| = 1"):
        ac.paper_case(1, output_bound=0.5)
    with pytest.raises(ValueError, match="direction must be one of"):
        ac.paper_case(1, direction=-1)


def test_one_key_per_block():
    """No option's key is shared by two blocks (the controller's δ̂
    layer and each approximator's θ̂ layer have their own; τ_i is the
    paper's one shared fact, read by filter and controller)."""
    case = ac.paper_case(1, delta_bounds=(0.01, 5.0), theta_max=20.0)
    options = set(case.design.option_params)
    owners = {}
    from adsc_control.engines.diagram import flatten
    for leaf in flatten(case.closed_loop).leaves:
        for key in set(leaf.params) & options:
            assert key not in owners, (key, owners.get(key), leaf.name)
            owners[key] = leaf.name
    assert set(owners) == options
    assert owners['delta_eps'] == 'controller'
    assert owners['theta2_eps'] == 'approx2'


def test_run_params_are_checked():
    ctrl = ac.adsc_controller(design2(direction='unknown', output_bound=1.0))
    with pytest.raises(ValueError, match="gamma_zeta must be positive"):
        ctrl.check_params(dict(ctrl.params, gamma_zeta=-1.0))
    with pytest.raises(ValueError, match="k_b must be positive"):
        ctrl.check_params(dict(ctrl.params, k_b=0.0))


# -- engines ------------------------------------------------------------------

def variant_loop(name, t_final=1.0):
    case = ac.paper_case(1, t_final=t_final, x0=(0.2, 0.0, 0.0),
                         **OPTIONS[name])
    x0 = ac.state_vector(case.closed_loop, x1=0.2,
                         **initial_estimates(case.design))
    return case, x0


@pytest.mark.parametrize('name', sorted(OPTIONS))
def test_kernels_pointwise(name):
    """Compiled right-hand side and outputs equal the Python's to
    rounding, at states near and far from the reference."""
    pytest.importorskip('numba')
    from adsc_control.engines import numba as engine
    from adsc_control.engines.python import Counter, one_pass_system
    case, base = variant_loop(name)
    loop = case.closed_loop
    fast = one_pass_system(loop, {'t1': 0.5}).system
    compiled = engine.NumbaEngine(loop, None, {'t1': 0.5}, Counter(), {})
    rng = np.random.default_rng(7)
    checked = 0
    for k in range(40):
        scale = 10.0 ** rng.integers(-2, 3) if k % 4 == 3 else 0.1
        x = base + rng.normal(scale=scale, size=loop.nstates)
        t = rng.uniform(0.0, 1.0)
        want = fast.dynamics(t, x, [])
        dx = np.empty(loop.nstates)
        compiled.program.rhs(t, x, compiled.p, dx)
        np.testing.assert_allclose(dx, want, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(compiled.output(t, x),
                                   fast.output(t, x, []), rtol=1e-9,
                                   atol=1e-12)
        checked += bool(np.all(np.isfinite(want)))
    assert checked >= 20


@pytest.mark.parametrize('name, tol', [('projection', 1e-11),
                                       ('saturation', 1e-9), ('held', 1e-9),
                                       ('barrier', 1e-9)])
def test_engines_agree(name, tol):
    """At rtol = atol = `tol` the numba run is the python run to 1e-6
    (relative to max(1, peak |y|)), as in tests/test_engine_numba.py.

    The comparison is made where the solver's own error is well below
    1e-6, or it measures the solver, not the engines:

    - the projected loop at 1e-11: at 1e-9 its run moves by 1.2e-6
      between rtol 1e-9 and 1e-11 (measured, python against python), and
      the last bit of a membership decides which steps are accepted once
      the projection switches on; at 1e-11 the engines agree to 4e-8;
    - the Nussbaum loop pointwise only (`test_kernels_pointwise`): its
      high gain N(ζ) makes the run itself move by 4.5e-4 between rtol
      1e-9 and 1e-11 (measured, numba against numba)."""
    pytest.importorskip('numba')
    case, x0 = variant_loop(name, t_final=0.6)
    T = case.timepts(0.01)
    runs = [ac.simulate(case.closed_loop, T, x0, engine=e,
                        solve_ivp_kwargs=dict(rtol=tol, atol=tol))
            for e in ('numba', 'python')]
    rn, rp = runs
    assert rn.success and rp.success
    scale = np.maximum(1.0, np.abs(rp.outputs).max(axis=1))
    err = np.abs(rn.outputs - rp.outputs).max(axis=1) / scale
    assert err.max() <= 1e-6, rp.output_labels[int(err.argmax())]


# -- the deprecated factories -------------------------------------------------

def alias_runs():
    from adsc_control import baselines as bl
    d = ac.paper_case(1).design
    with pytest.warns(DeprecationWarning, match="use adsc_controller"):
        proj = bl.projection_controller(
            d, bl.projection_options(d, 0.01, 25.0, theta_max=20.0))
    with pytest.warns(DeprecationWarning, match="adsc_approximators"):
        approx = bl.projection_approximators(
            d, bl.projection_options(d, 0.01, 25.0, theta_max=20.0))
    with pytest.warns(DeprecationWarning, match="u_limits"):
        sat = bl.saturation_aware_controller(d, -20.0, 20.0, t_limits=1.0)
    with pytest.warns(DeprecationWarning, match="adaptation='held'"):
        held = bl.no_compensation_controller(d, delta=1.0)
    return {
        'projection': (dict(controller=proj, approximators=approx),
                       dict(delta_bounds=(0.01, 25.0), theta_max=20.0)),
        'saturation': (dict(controller=sat),
                       dict(u_limits=(-20.0, 20.0), t_limits=1.0)),
        'held': (dict(controller=held), dict(adaptation='held',
                                             delta0=1.0)),
    }


def test_deprecated_factories_are_the_options():
    pytest.importorskip('numba')
    for name, (blocks, options) in alias_runs().items():
        case = ac.paper_case(1, t_final=2.0, **options)
        old = ac.adsc_closed_loop(case.plant, case.fault, case.reference,
                                  ac.paper_case(1).design, **blocks)
        assert old.state_labels == case.closed_loop.state_labels
        x0 = ac.state_vector(old, **dict(zip(
            case.closed_loop.state_labels, case.initial_state)))
        a = ac.simulate(old, case.timepts(), x0, engine='numba',
                        solve_ivp_kwargs=CONVERGED)
        b = case.simulate(engine='numba')
        np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-9,
                                   atol=0.0)


def test_common_law_is_the_controllers():
    from adsc_control.baselines import _common
    from adsc_control import controller
    assert _common.dsc_law is controller.dsc_law
    from adsc_control import baselines as bl
    assert bl.project_interval is controller.project_interval


# -- the claims on Case 1 -----------------------------------------------------

def last_error(response, seconds=5.0):
    t, v = metrics.merged_points(response, ['e'])
    e = np.abs(v['e'])
    return e[t >= t[-1] - seconds].max(), e


def test_nussbaum_recovers_from_a_reversal():
    """Case 1, v = -u from t = 5 s: the paper's law diverges; with the
    Nussbaum gain the signals stay bounded and it tracks again."""
    pytest.importorskip('numba')
    paper = ac.paper_case(1)
    loop = ac.adsc_closed_loop(paper.plant, faults.reversal(t1=5.0),
                               paper.reference, paper.design)
    with pytest.raises(ac.SimulationError, match="diverged near t = 5.0"):
        ac.simulate(loop, paper.timepts(), paper.initial_state,
                    engine='numba', solve_ivp_kwargs=CONVERGED)
    case = ac.paper_case(1, direction='unknown')
    loop = ac.adsc_closed_loop(case.plant, faults.reversal(t1=5.0),
                               case.reference, case.design)
    runs = [ac.simulate(loop, case.timepts(), case.initial_state,
                        engine='numba', record_steps=True,
                        solve_ivp_kwargs=tol)
            for tol in (CONVERGED, dict(rtol=1e-9, atol=1e-12))]
    for r in runs:
        assert r.success and r.time[-1] == 20.0
        assert np.all(np.abs(r.states) < 1e4)
    late = [last_error(r)[0] for r in runs]
    # measured 0.0376 (the paper's law without the fault: 0.037)
    assert late[0] < 0.05
    assert late[0] == pytest.approx(late[1], rel=1e-2)
    zeta = runs[0].outputs[runs[0].output_labels.index('zeta')]
    t = runs[0].time
    # ζ moved on to a lobe where N(ζ) < 0: the gain's new sign found
    assert nussbaum(zeta[-1]) < 0 < nussbaum(zeta[t == 5.0][0])


def test_barrier_keeps_the_error_inside_the_bound():
    pytest.importorskip('numba')
    runs = {}
    for name, extra in (('paper', {}), ('barrier', dict(output_bound=0.5))):
        case = ac.paper_case(1, x0=(0.3, 0.5, 0.0), **extra)
        runs[name] = case.simulate()
    r = runs['barrier']
    assert r.success and r.time[-1] == 20.0
    peak = last_error(r, seconds=20.0)[1].max()
    assert peak < 0.5
    assert peak == pytest.approx(0.3, abs=1e-12)   # measured: e(0)
    # the paper's law from this start stays inside too (measured 0.3)
    assert last_error(runs['paper'], seconds=20.0)[1].max() < 0.5


def test_barrier_crossed_fails_loudly():
    """With the actuator floating (v = 0 from 5 s) nothing holds the
    error: the run must stop with a SimulationError, not return values
    computed past the barrier."""
    pytest.importorskip('numba')
    case = ac.paper_case(1, x0=(0.3, 0.5, 0.0), output_bound=0.5)
    loop = ac.adsc_closed_loop(case.plant, faults.float_fault(t1=5.0),
                               case.reference, case.design)
    with pytest.raises(ac.SimulationError):
        ac.simulate(loop, case.timepts(), case.initial_state,
                    engine='numba', solve_ivp_kwargs=CONVERGED)


@pytest.mark.parametrize("overrides, key, values", [
    (dict(direction='unknown'), 'gamma_zeta', (0.5, 2.0)),
    (dict(output_bound=1.5), 'k_b', (1.5, 3.0))])
def test_sweep_takes_a_variant_case_and_sweeps_its_parameters(
        overrides, key, values):
    """A variant's case sweeps as any case: each scenario's run is the
    direct converged run with the same parameter value."""
    case = ac.paper_case(1, t_final=1.0, **overrides)
    table = ac.sweep(case, [{key: v} for v in values],
                     executor=ac.SerialExecutor(), progress=False)
    direct = [case.simulate(params={key: v}) for v in values]
    assert list(table['success']) == [True, True]
    assert list(table['evaluations']) == [r.rhs_evaluations for r in direct]
    assert direct[0].rhs_evaluations != direct[1].rhs_evaluations
