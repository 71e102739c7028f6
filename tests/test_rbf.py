"""The Gaussian RBF network approximator (adsc_control.rbf).

By definition against loops over the centres; far outside the centres
(states at 1e3, 1e300, inf); the block's signals, states and parameter
keys against `fuzzy_approximator`'s; build-time errors; its kernel in
plain Python and compiled against its callbacks; python against numba on
Case 1; and Case 1 tracking with RBF networks in place of the fuzzy
systems.
"""

import math
import pickle

import numpy as np
import pytest

import adsc_control as ac
from adsc_control import rbf
from adsc_control.rbf import (RBFBasis, grid_centers, rbf_approximator,
                              rbf_approximators)

LEVELS = [-4.0, -2.0, 0.0, 2.0, 4.0]
TIGHT = dict(rtol=1e-9, atol=1e-9)
FAR = [1e3, -1e3, 1e300, -1e300, math.inf, -math.inf]


def by_definition(x, centers, widths, normalize):
    """s_k = exp(-|x - c_k|^2 / w_k^2), one centre at a time."""
    s = np.array([math.exp(-sum((xj - cj) ** 2 for xj, cj in zip(x, c))
                           / w ** 2) for c, w in zip(centers, widths)])
    return s / s.sum() if normalize else s


# -- the regressor ------------------------------------------------------------

def test_grid_centers_in_fuzzy_rule_order():
    grid = grid_centers(LEVELS, 2)
    assert grid.shape == (25, 2)
    # rule l = 5 a + b: x1 at level a (slowest), x2 at level b
    assert grid[7].tolist() == [LEVELS[1], LEVELS[2]]
    assert grid_centers([1.0, 2.0], 1).tolist() == [[1.0], [2.0]]


@pytest.mark.parametrize('normalize', [False, True])
@pytest.mark.parametrize('seed', [0, 1])
def test_basis_matches_definition(normalize, seed):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-3, 3, size=(7, 2))
    widths = rng.uniform(0.5, 2.0, size=7)
    basis = RBFBasis(centers, widths, normalize=normalize)
    assert (basis.size, basis.n_inputs) == (7, 2)
    for _ in range(5):
        x = rng.uniform(-4, 4, 2)
        np.testing.assert_allclose(
            basis(x), by_definition(x, centers, widths, normalize),
            rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize('n_inputs', [1, 2, 3])
def test_normalized_grid_network_is_the_fuzzy_basis(n_inputs):
    # a product of Gaussian memberships is a Gaussian of the distance
    rng = np.random.default_rng(n_inputs)
    nbasis = RBFBasis(LEVELS, 1.5, n_inputs, normalize=True)
    fuzzy = ac.FuzzyBasis(LEVELS, 1.5, n_inputs)
    for scale in (1.0, 5.0, 1e3, 1e300):
        x = rng.normal(size=n_inputs) * scale
        np.testing.assert_allclose(nbasis(x), fuzzy(x), rtol=1e-12,
                                   atol=1e-15)


@pytest.mark.parametrize('normalize', [False, True])
@pytest.mark.parametrize('widths', ['one', 'each'])
def test_finite_far_outside_the_centres(normalize, widths):
    rng = np.random.default_rng(5)
    centers = grid_centers(LEVELS, 3)
    width = 1.5 if widths == 'one' else rng.uniform(0.8, 2.0, 125)
    basis = RBFBasis(centers, width, normalize=normalize)
    for far in FAR:
        for x in ([far, 0.3, -0.2], [far, -far, far], [0.1, far, 2.0]):
            s = basis(x)
            assert np.all(np.isfinite(s)) and np.all(s >= 0), x
            if normalize:
                assert s.sum() == pytest.approx(1.0, abs=1e-14)
            else:
                assert np.all(s == 0.0)
    # 1e300 is held where 1e3 already was: the same regressor
    if widths == 'one':
        np.testing.assert_array_equal(basis([1e4, -2e4, 0.5]),
                                      basis([1e300, -1e300, 0.5]))


def test_normalized_far_corner_carries_the_weight():
    basis = RBFBasis(LEVELS, 1.5, 2, normalize=True)
    s = basis([1e300, -1e300])
    corner = 4 * 5 + 0              # x1 at +4, x2 at -4
    assert s[corner] == 1.0 and s.sum() == 1.0


def test_nan_gives_nan():
    for normalize in (False, True):
        assert np.all(np.isnan(RBFBasis(LEVELS, 1.5, 2, normalize)(
            [math.nan, 0.0])))


# -- the block ----------------------------------------------------------------

@pytest.mark.parametrize('step', [1, 2, 3])
def test_same_signals_states_and_keys_as_the_fuzzy_block(step):
    fuzzy = ac.fuzzy_approximator(ac.FuzzyBasis(LEVELS, 1.5, step), 40.0,
                                  1e-3, 0.025)
    net = rbf_approximator(LEVELS, 1.5, 40.0, 1e-3, 0.025, n_inputs=step)
    assert net.name == fuzzy.name
    assert net.input_labels == fuzzy.input_labels
    assert net.output_labels == fuzzy.output_labels
    assert net.state_labels == fuzzy.state_labels
    assert sorted(net.params) == sorted(fuzzy.params)
    assert net.feedthrough == fuzzy.feedthrough
    assert isinstance(net, ac.Block) and net.kernel is not None


@pytest.mark.parametrize('normalize', [False, True])
@pytest.mark.parametrize('matrix', [False, True])
def test_law_against_hand_computation(normalize, matrix):
    rng = np.random.default_rng(3)
    centers = rng.uniform(-2, 2, size=(9, 2))
    widths = rng.uniform(0.7, 1.5, size=9)
    N = 9
    if matrix:
        A = rng.normal(size=(N, N))
        Phi = A @ A.T + N * np.eye(N)
    else:
        Phi = 7.0
    theta0 = rng.normal(size=N)
    net = rbf_approximator(centers, widths, Phi, 0.05, theta0,
                           normalize=normalize)
    theta = rng.normal(size=N)
    x1, x2, S = 0.4, -1.3, 0.25
    s = by_definition([x1, x2], centers, widths, normalize)
    gain = Phi if matrix else Phi * np.eye(N)
    np.testing.assert_allclose(net.dynamics(0.0, theta, [x1, x2, S]),
                               gain @ (s * S - 0.05 * (theta - theta0)),
                               rtol=1e-11)
    np.testing.assert_allclose(net.output(0.0, theta, [x1, x2, S]),
                               [theta @ s], rtol=1e-12)


def test_params_are_read_at_call_time():
    net = rbf_approximator(LEVELS, 1.5, 2.0, 0.1, 0.0, n_inputs=1)
    theta, u = np.zeros(5), [0.5, 1.0]
    s = RBFBasis(LEVELS, 1.5, 1)([0.5])
    np.testing.assert_allclose(net.dynamics(0.0, theta, u), 2.0 * s)
    got = net.dynamics(0.0, theta, u, params={'Phi1': 3.0, 'theta1_0': 1.0})
    np.testing.assert_allclose(got, 3.0 * s + 3.0 * 0.1 * 1.0)


def test_step_names_and_one_dimensional_centres():
    net = rbf_approximator(LEVELS, 1.5, 1.0, 0.1, 0.0, step=2)
    assert net.input_labels == ['x1', 'x2', 'S2'] and net.nstates == 25
    wide = rbf_approximator(grid_centers(LEVELS, 1), 1.5, 1.0, 0.1, 0.0,
                            step=3)
    assert wide.input_labels == ['x1', 'S3']
    assert wide.state_labels[0] == 'theta3[0]' and 'Phi3' in wide.params


@pytest.mark.parametrize('normalize', [False, True])
def test_block_finite_far_outside(normalize):
    net = rbf_approximator(LEVELS, 1.5, 85.0, 1e-3, 0.025, n_inputs=3,
                           normalize=normalize)
    theta = np.full(125, 0.025)
    for far in FAR:
        u = [far, -far, 0.5, 2.0]
        assert np.all(np.isfinite(net.dynamics(0.0, theta, u)))
        f = net.output(0.0, theta, u)[0]
        assert math.isfinite(f)
        assert f == pytest.approx(0.025 if normalize else 0.0, abs=1e-15)


def test_pickles():
    net = rbf_approximator(LEVELS, 1.5, 85.0, 1e-3, 0.025, n_inputs=2)
    again = pickle.loads(pickle.dumps(net))
    theta, u = np.linspace(0, 1, 25), [0.3, -0.7, 0.2]
    np.testing.assert_array_equal(again.output(0, theta, u),
                                  net.output(0, theta, u))
    np.testing.assert_array_equal(again.dynamics(0, theta, u),
                                  net.dynamics(0, theta, u))


# -- bad input ----------------------------------------------------------------

GOOD = dict(centers=LEVELS, width=1.5, Phi=1.0, eta=0.1, theta0=0.0,
            n_inputs=1)


@pytest.mark.parametrize('changes, err, match', [
    (dict(centers=[0.0, math.nan]), ValueError,
     r"centers must be finite; got \[0.0, nan\]"),
    (dict(centers=[[0.0, math.inf]], n_inputs=None), ValueError,
     "centers must be finite"),
    (dict(centers=[]), ValueError, "centers must hold at least one"),
    (dict(centers=[0.0, 0.0]), ValueError, "centers must be distinct"),
    (dict(centers=np.zeros((2, 2, 2))), ValueError,
     r"centers must be .* shape \(2, 2, 2\)"),
    (dict(centers='abc'), TypeError, "centers must be an array"),
    (dict(centers=[['a']], n_inputs=None), TypeError,
     "centers must be an array of real numbers"),
    (dict(centers=[[0.0, 1.0]], n_inputs=3), ValueError,
     "n_inputs must equal the 2 columns of centers; got 3"),
    (dict(n_inputs=None), ValueError, "n_inputs must be given"),
    (dict(n_inputs=0), ValueError, "n_inputs must be a positive integer"),
    (dict(width=0.0), ValueError, "width must be positive; got 0.0"),
    (dict(width=-1.5), ValueError, "width must be positive; got -1.5"),
    (dict(width=math.nan), ValueError, "width must be finite"),
    (dict(width=[1.0, 2.0]), ValueError,
     "width must be a positive number or 5 widths"),
    (dict(width=[1.0, 1.0, -2.0, 1.0, 1.0]), ValueError,
     r"width\[2\] must be positive; got -2.0"),
    (dict(width='wide'), TypeError, "width must be a real number"),
    (dict(Phi=-1.0), ValueError, "Phi must be positive; got -1.0"),
    (dict(Phi=np.eye(3)), ValueError, "Phi must be a positive scalar or a "
     "5x5"),
    (dict(Phi=np.diag([1, 1, 1, 1, -1.0])), ValueError, "positive definite"),
    (dict(eta=-0.1), ValueError, "eta must be positive; got -0.1"),
    (dict(eta=0.0), ValueError, "eta must be positive; got 0.0"),
    (dict(theta0=[1.0, 2.0]), ValueError,
     r"theta0 must be a number or a vector of 5 entries .* shape \(2,\)"),
    (dict(theta0=np.zeros((5, 1))), ValueError, r"shape \(5, 1\)"),
    (dict(theta0=math.nan), ValueError, "theta0 must be finite"),
    (dict(step=0), ValueError, "step must be an integer >= 1"),
    (dict(normalize='yes'), TypeError, "normalize must be True or False"),
])
def test_bad_input(changes, err, match):
    args = dict(GOOD, **changes)
    with pytest.raises(err, match=match):
        rbf_approximator(args.pop('centers'), args.pop('width'),
                         args.pop('Phi'), args.pop('eta'), args.pop('theta0'),
                         **args)


def test_bad_params_at_run_time_name_the_key():
    net = rbf_approximator(LEVELS, 1.5, 1.0, 0.1, 0.0, n_inputs=1)
    net.check_params(net.params)
    for key, value, match in (('Phi1', -2.0, "Phi1 must be positive"),
                              ('eta1', 0.0, "eta1 must be positive"),
                              ('theta1_0', [1.0], "theta1_0 must be")):
        with pytest.raises(ValueError, match=match):
            net.check_params(dict(net.params, **{key: value}))


def test_rbf_approximators_needs_a_design():
    with pytest.raises(TypeError, match="design must be an ADSCDesign"):
        rbf_approximators({'c': 1})


# -- the kernel ---------------------------------------------------------------

def kernel_call(net, t, theta, u, params=None):
    """The kernel's output and update, as plain Python or compiled."""
    params = net.params if params is None else params
    kern = net.kernel
    p = kern.pack(params)
    w = np.zeros(kern.scratch(params))
    y, dx = np.zeros(1), np.zeros(net.nstates)
    args = (float(t), np.asarray(theta, float), np.asarray(u, float), p,
            np.zeros(0), w)
    return args, y, dx


STATES = [[0.3, -0.7, 0.2, 1.5], [1e3, -1e3, 0.5, 2.0],
          [1e300, -1e300, 1e300, -3.0], [math.inf, 0.0, -math.inf, 0.1],
          [12.0, 3.9, -4.1, 0.0]]


@pytest.mark.parametrize('compiled', [False, True])
@pytest.mark.parametrize('normalize', [False, True])
@pytest.mark.parametrize('matrix', [False, True])
def test_kernel_equals_callbacks_pointwise(compiled, normalize, matrix):
    output, update = rbf._rbf_kernel_output, rbf._rbf_kernel_update
    if compiled:
        pytest.importorskip('numba')
        # as the engine compiles a kernel: with the helpers it calls
        from adsc_control.engines.compiler import _jit
        output, update = (_jit(f, cache=False, python=True)
                          for f in (output, update))
    n = 2 if matrix else 3          # N = 25 or 125 weights
    N = 5 ** n
    Phi = (40.0 * np.eye(N) + np.eye(N, k=1) + np.eye(N, k=-1)) if matrix \
        else 40.0
    net = rbf_approximator(LEVELS, 1.5, Phi, 1e-3, 0.025, n_inputs=n,
                           normalize=normalize)
    rng = np.random.default_rng(11)
    for u in STATES:
        u = u[:n] + u[-1:]
        theta = rng.normal(size=N)
        args, y, dx = kernel_call(net, 0.0, theta, u)
        output(*args, y)
        update(*args, dx)
        want_y = net.output(0.0, theta, u)
        want_dx = net.dynamics(0.0, theta, u)
        assert np.all(np.isfinite(y)) and np.all(np.isfinite(dx))
        np.testing.assert_allclose(y, want_y, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(dx, want_dx, rtol=1e-12, atol=1e-14)


def test_kernel_nan_input():
    net = rbf_approximator(LEVELS, 1.5, 1.0, 0.1, 0.0, n_inputs=2)
    args, y, dx = kernel_call(net, 0.0, np.zeros(25), [math.nan, 0.0, 1.0])
    rbf._rbf_kernel_output(*args, y)
    assert math.isnan(y[0])


# -- in the closed loop -------------------------------------------------------

@pytest.fixture(scope='module')
def case1():
    return ac.paper_case(1)


def rbf_loop(case, **kwargs):
    nets = rbf_approximators(case.design, **kwargs)
    return ac.adsc_closed_loop(case.plant, case.fault, case.reference,
                               case.design, approximators=nets)


def test_drops_into_the_closed_loop(case1):
    loop = rbf_loop(case1)
    assert loop.state_labels == case1.closed_loop.state_labels
    assert loop.output_labels == case1.closed_loop.output_labels
    assert sorted(loop.params) == sorted(case1.closed_loop.params)
    # another grid: 3 levels per input, 3, 9 and 27 weights
    small = rbf_loop(case1, centers=[-3.0, 0.0, 3.0], width=2.0)
    assert small.nstates == case1.closed_loop.nstates - (5 + 25 + 125) \
        + (3 + 9 + 27)


def assert_parity(rn, rp, tol=1e-6):
    """Every output within tol, relative to max(1, peak |y|) (as in
    tests/test_engine_numba.py)."""
    assert rn.success and rp.success
    np.testing.assert_array_equal(rn.time, rp.time)
    assert np.all(np.isfinite(rn.outputs))
    scale = np.maximum(1.0, np.abs(rp.outputs).max(axis=1))
    err = np.abs(rn.outputs - rp.outputs).max(axis=1) / scale
    worst = int(err.argmax())
    assert err[worst] <= tol, (f"{rp.output_labels[worst]} differs by "
                               f"{err[worst]:.3g} (relative)")


@pytest.mark.parametrize('normalize', [False, True])
def test_numba_parity_case1(case1, normalize):
    pytest.importorskip('numba')
    loop = rbf_loop(case1, normalize=normalize)
    x0 = ac.state_vector(loop, x1=0.2, theta1=0.025, theta2=0.025,
                         theta3=0.025, delta_hat=1.0)
    T = np.linspace(0.0, 0.8, 81)
    runs = [ac.simulate(loop, T, x0, engine=name, params={'t1': 0.5},
                        solve_ivp_kwargs=TIGHT)
            for name in ('numba', 'python')]
    assert_parity(*runs)


def test_numba_parity_matrix_gain(case1):
    pytest.importorskip('numba')
    loop = rbf_loop(case1)
    x0 = ac.state_vector(loop, x1=0.2, theta1=0.025, theta2=0.025,
                         theta3=0.025, delta_hat=1.0)
    M = 5
    Phi1 = 85.0 * np.eye(M) + 5.0 * (np.eye(M, k=1) + np.eye(M, k=-1))
    T = np.linspace(0.0, 0.3, 31)
    runs = [ac.simulate(loop, T, x0, engine=name,
                        params={'t1': 0.2, 'Phi1': Phi1},
                        solve_ivp_kwargs=TIGHT)
            for name in ('numba', 'python')]
    assert_parity(*runs)


def test_case1_tracks_with_rbf_networks():
    """Converged Case 1: plain RBF networks track like the fuzzy ones.

    On the fuzzy grid (5, 25, 125 centres), max|e| on [10, 20] s within
    3x the fuzzy system's (0.021 against 0.037 when written)."""
    pytest.importorskip('numba')
    out = rbf.case1_with_rbf()
    fuzzy, net = out['fuzzy'], out['rbf']
    assert fuzzy['metrics']['success'] and net['metrics']['success']
    assert net['metrics']['steps']
    assert math.isfinite(net['max_abs_e'])
    assert net['max_abs_e'] <= 3.0 * fuzzy['max_abs_e']
    assert out['ratio'] == net['max_abs_e'] / fuzzy['max_abs_e']


def test_case1_normalized_network_is_the_fuzzy_system():
    pytest.importorskip('numba')
    out = rbf.case1_with_rbf(normalize=True)
    assert out['ratio'] == pytest.approx(1.0, rel=1e-6)
    assert out['rbf']['rms_e'] == pytest.approx(out['fuzzy']['rms_e'],
                                                rel=1e-6)
