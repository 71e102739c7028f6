"""The baselines on engine='numba': kernels against their Python.

Parity as for the other blocks (tests/test_engine_numba.py): the same run
on engine='python' and engine='numba' at rtol = atol = 1e-9 agrees within
1e-6 of each output's peak (max(1, peak |y|)); and, pointwise, each
compiled right-hand side and output equals the Python one to rounding,
near the trajectory and far from it.
"""

import numpy as np
import pytest
import sympy as sp

import adsc_control as ac
from adsc_control import baselines as bl
from adsc_control import faults

pytest.importorskip('numba')

from adsc_control.engines import numba as engine        # noqa: E402
from adsc_control.engines.python import Counter, one_pass_system  # noqa

TIGHT = dict(rtol=1e-9, atol=1e-9)


@pytest.fixture(scope='module')
def design():
    return ac.paper_case(1).design


def loop_of(case1, contender, fault=None):
    fault = faults.loss_of_effectiveness(0.6, t1=0.3) if fault is None \
        else fault
    loop = contender.closed_loop(case1.plant, fault, case1.reference)
    # a milder start than the paper's (x1 = 0.2, δ̂ = 1): fewer steps at 1e-9
    x0 = contender.initial_state(loop, [0.2, 0.0, 0.0])
    if 'delta_hat' in loop.state_labels:
        x0[loop.state_labels.index('delta_hat')] = 1.0
    return loop, x0


def assert_parity(rn, rp, tol=1e-6):
    assert rn.success and rp.success
    np.testing.assert_array_equal(rn.time, rp.time)
    scale = np.maximum(1.0, np.abs(rp.outputs).max(axis=1))
    err = np.abs(rn.outputs - rp.outputs).max(axis=1) / scale
    worst = int(err.argmax())
    assert err[worst] <= tol, (f"{rp.output_labels[worst]} differs by "
                               f"{err[worst]:.3g} (relative)")


def assert_pointwise(loop, x_base, params=None, count=30, seed=3):
    fast = one_pass_system(loop, params).system
    compiled = engine.NumbaEngine(loop, None, params, Counter(), {})
    rng = np.random.default_rng(seed)
    for k in range(count):
        scale = 10.0 ** rng.integers(-1, 4) if k % 3 == 2 else 0.3
        x = x_base + rng.normal(scale=scale, size=loop.nstates)
        t = rng.uniform(0.0, 1.0)
        dx = np.empty(loop.nstates)
        compiled.program.rhs(t, x, compiled.p, dx)
        np.testing.assert_allclose(dx, fast.dynamics(t, x, []), rtol=1e-9,
                                   atol=1e-9)
        np.testing.assert_allclose(compiled.output(t, x),
                                   fast.output(t, x, []), rtol=1e-9,
                                   atol=1e-9)


SAT = faults.saturation(-3.0, 3.0, t1=0.3)


def tight(design, delta_max=1.1, theta_max=0.3):
    """Projection active: a small ball and a narrow δ̂ interval."""
    return bl.projection_contender(design, delta_min=0.01,
                                   delta_max=delta_max, theta_max=theta_max,
                                   name='tight')


@pytest.mark.parametrize('key', bl.CASE1_KEYS + bl.CASE1_VARIANT_KEYS
                         + ('tight',))
def test_kernels_pointwise(case1, design, key):
    c = tight(design) if key == 'tight' else \
        bl.case1_contenders(design, SAT, only=[key])[0]
    loop, x0 = loop_of(case1, c, SAT)
    assert bl.has_kernels(loop)
    assert_pointwise(loop, x0)


@pytest.mark.parametrize('key', ['backstepping-gain', 'command-filtered',
                                 'no-compensation', 'saturation-aware',
                                 'tight', 'barrier', 'rbf'])
def test_runs_agree(case1, design, key):
    c = tight(design, 1.05, 0.29) if key == 'tight' else \
        bl.case1_contenders(design, SAT, only=[key])[0]
    loop, x0 = loop_of(case1, c, SAT)
    T = np.linspace(0.0, 0.5, 51)
    rn = ac.simulate(loop, T, x0, engine='numba', solve_ivp_kwargs=TIGHT)
    rp = ac.simulate(loop, T, x0, engine='python', solve_ivp_kwargs=TIGHT)
    assert_parity(rn, rp)
    if key == 'tight':      # the projections were active
        i = rp.output_labels.index('delta_hat')
        assert rp.outputs[i].max() > 1.0
    if key == 'saturation-aware':
        # the command is clipped to the limits from their onset, 0.3 s
        u = rp.outputs[rp.output_labels.index('u')][rp.time >= 0.3]
        assert np.abs(u).max() == pytest.approx(3.0)


def test_nussbaum_runs_on_both_engines(case1, design):
    """The Nussbaum contender runs on both engines; its kernels are
    checked pointwise (`test_kernels_pointwise`), not by a trajectory:
    its high gain N(ζ) makes this run move by 0.40 (relative to its
    peaks) between rtol = atol 1e-9 and 1e-11, and by 0.03 between 1e-10
    and 1e-11 (measured, numba against numba), so a comparison at 1e-9
    measures the solver, not the engines (as tests/test_method_family.py
    finds for the option itself)."""
    c = bl.case1_contenders(design, SAT, only=['nussbaum'])[0]
    loop, x0 = loop_of(case1, c, SAT)
    assert 'zeta' in loop.state_labels
    T = np.linspace(0.0, 0.5, 51)
    runs = [ac.simulate(loop, T, x0, engine=e, solve_ivp_kwargs=TIGHT)
            for e in ('numba', 'python')]
    for r in runs:
        assert r.success and np.all(np.isfinite(r.outputs))
        np.testing.assert_array_equal(r.time, T)
    zeta = [r.states[loop.state_labels.index('zeta')] for r in runs]
    assert zeta[0][0] == zeta[1][0] == 0.0 and min(zeta[0][-1],
                                                    zeta[1][-1]) > 1.0


def test_backstepping_kernel_is_the_generated_law():
    """The kernel's source holds the same eliminated expressions as the
    Python function, and computes the same values."""
    law = bl.backstepping_law(bl.chain_model(3))
    body = [line.strip() for line in law.function.source.splitlines()
            if line.strip().startswith('_t')]
    kernel = [line.strip() for line in law.kernel.splitlines()
              if line.strip().startswith('_t')]
    assert body and body == kernel
    ctrl = bl.backstepping_controller(law, [2.0, 3.0, 4.0])
    kern = ctrl.kernel
    rng = np.random.default_rng(5)
    for _ in range(10):
        u = rng.uniform(-2, 2, ctrl.ninputs)
        y = np.empty(ctrl.noutputs)
        p = np.asarray(kern.pack(ctrl.params), dtype=float)
        kern.output(0.0, np.zeros(0), u, p, np.zeros(0), np.zeros(0), y)
        np.testing.assert_allclose(y, ctrl.output(0.0, [], u), rtol=1e-12)


def test_generated_blocks_pickle_without_their_kernel():
    import pickle
    ctrl = bl.backstepping_controller(bl.chain_model(2), [1.0, 2.0])
    assert ctrl.kernel is not None
    copy = pickle.loads(pickle.dumps(ctrl))
    assert copy._kernel is None and copy.kernel is not None
    ref, more = bl.sympy_reference(sp.sin(bl.T) * 2, 3)
    for block in (ref, more):
        again = pickle.loads(pickle.dumps(block))
        assert np.allclose(again.output(0.4, [], []),
                           block.output(0.4, [], []))


def test_sympy_reference_runs_compiled():
    # Case 1's plant with the sympy reference and its derivatives
    case = ac.paper_case(1)
    ref, more = bl.sympy_reference(sp.sin(bl.T), 3)
    c = [3.0, 3.0, 3.0]
    design = ac.default_design(3, approximate=[False] * 3, c=c)
    loop = ac.adsc_closed_loop(
        case.plant, faults.loss_of_effectiveness(0.8, t1=0.3), ref, design,
        controller=bl.backstepping_controller(bl.chain_model(3), c),
        approximators=[], extra=[more])
    assert bl.has_kernels(loop)
    x0 = ac.state_vector(loop, x1=0.3)
    T = np.linspace(0.0, 1.0, 101)
    rn = ac.simulate(loop, T, x0, engine='numba', solve_ivp_kwargs=TIGHT)
    rp = ac.simulate(loop, T, x0, engine='python', solve_ivp_kwargs=TIGHT)
    assert_parity(rn, rp)
    yd = rn.outputs[rn.output_labels.index('yd')]
    assert np.allclose(yd, np.sin(T), atol=1e-12)


@pytest.mark.parametrize('kind', ['command-filtered', 'saturation-aware',
                                  'projection', 'no-compensation'])
def test_kernels_pointwise_at_order_two(kind):
    """n = 2, step 1 without an approximator: other index arithmetic."""
    from adsc_control import plants
    plant = plants.inverted_pendulum()
    design = ac.default_design(2, approximate=[False, True])
    make = {
        'command-filtered': lambda: bl.command_filtered_contender(design,
                                                                  80.0),
        'saturation-aware': lambda: bl.saturation_aware_contender(
            design, -2.0, 2.0, 0.2),
        'projection': lambda: bl.projection_contender(
            design, delta_min=0.01, delta_max=1.1, theta_max=[None, 0.3]),
        'no-compensation': lambda: bl.no_compensation_contender(design, 1.0),
    }
    c = make[kind]()
    ref = ac.reference_signal(lambda t: 0.1 * np.sin(t),
                              lambda t: 0.1 * np.cos(t))
    loop = c.closed_loop(plant, faults.loss_of_effectiveness(0.6, t1=0.3),
                         ref)
    x0 = c.initial_state(loop, [0.1, 0.0])
    assert bl.has_kernels(loop)
    assert_pointwise(loop, x0)
