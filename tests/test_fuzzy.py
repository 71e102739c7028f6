import itertools

import numpy as np
import pytest

from adsc_control import FuzzyBasis, fuzzy_approximator

CENTERS = [-4.0, -2.0, 0.0, 2.0, 4.0]


def basis_by_definition(x, centers, width):
    """Definition (3)-(4): loop over every rule of the full grid."""
    products = []
    for rule in itertools.product(range(len(centers)), repeat=len(x)):
        mu = 1.0
        for xj, k in zip(x, rule):
            mu *= np.exp(-((xj - centers[k]) / width) ** 2)
        products.append(mu)
    products = np.array(products)
    return products / products.sum()


@pytest.mark.parametrize("n_inputs", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_basis_matches_definition(n_inputs, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-6, 6, n_inputs)
    basis = FuzzyBasis(CENTERS, 1.5, n_inputs)
    xi = basis(x)
    assert xi.shape == (5 ** n_inputs,)
    np.testing.assert_allclose(xi, basis_by_definition(x, CENTERS, 1.5),
                               rtol=1e-12, atol=1e-15)


def test_basis_unequal_centers_and_width():
    centers = [-1.0, 0.5, 3.0]
    basis = FuzzyBasis(centers, 0.7, 2)
    x = [0.2, 2.1]
    np.testing.assert_allclose(basis(x), basis_by_definition(x, centers, 0.7),
                               rtol=1e-12)


@pytest.mark.parametrize("x, corner", [
    ([1e300, -1e300], (4, 0)), ([-50.0, 30.0], (0, 4)),
    ([np.inf, 0.0], (4, 2)), ([2.9, 1e10], (3, 4))])
def test_basis_finite_far_outside(x, corner):
    basis = FuzzyBasis(CENTERS, 1.5, 2)
    xi = basis(x)
    assert np.all(np.isfinite(xi)) and np.all(xi >= 0)
    assert xi.sum() == pytest.approx(1.0, abs=1e-14)
    # the nearest corner rule carries (almost) all of the weight
    k = corner[0] * 5 + corner[1]
    assert xi.argmax() == k
    if abs(x[0]) > 10 and abs(x[1]) > 10:
        assert xi[k] == 1.0


def _row_by_definition(x, centers, width):
    """Normalized memberships of one input, in extended precision and
    shifted by the largest exponent (finite far outside as well)."""
    c = np.asarray(centers, dtype=np.longdouble)
    e = -((np.longdouble(x) - c) / np.longdouble(width)) ** 2
    w = np.exp(e - e.max())
    return (w / w.sum()).astype(float)


_XS = [0.0, 0.3, -1.7, 1.0, -1.0, 2.0, 2.9, 3.0, 3.1, -3.2, 7.5, -40.0,
       1e3, -1e6, 1e300, -1e300, np.inf, -np.inf]


@pytest.mark.parametrize("centers, width, uniform", [
    (CENTERS, 1.5, True),
    (np.linspace(-1.0, 1.0, 7), 0.4, True),      # a spacing of 1/3
    (np.linspace(-3.0, 3.0, 4), 25.0, True),     # Δ << w: all near 1
    (np.linspace(-3.0, 3.0, 4), 0.08, True),     # Δ = 25 w
    (np.linspace(-3.0, 3.0, 4), 0.07, False),    # Δ > 26 w: the direct sum
    (1e6 + np.arange(5.0), 0.8, True),           # far from 0
    ([-3.0, -0.5, 0.0, 2.5], 1.1, False),        # uneven
    ([4.0, 2.0, 0.0, -2.0, -4.0], 1.5, False),   # descending
    ([0.5], 1.0, False)])                        # one centre
def test_kernel_rows_by_recurrence_and_directly(centers, width, uniform):
    """A uniform grid's row is computed by recurrence (two exponentials),
    any other grid's directly; both give the normalized memberships (3)
    at every x, far outside the universe too (no overflow, no 0/0)."""
    from adsc_control import fuzzy
    basis = FuzzyBasis(centers, width, 1)
    grid, m = basis._grid, len(basis.centers)
    assert (grid.step > 0.0) is uniform
    p = np.array([1, m, 0.0, 1e-3, *grid.head()])
    row = np.empty(m)
    lo, hi = min(basis.centers), max(basis.centers)
    for x in _XS + [lo + 0.5 * (hi - lo), lo + 1e-9, hi - 1e-9]:
        fuzzy._kernel_row(float(x), p, row, m)
        clipped = min(max(x, lo - grid.reach), hi + grid.reach)
        np.testing.assert_allclose(
            row, _row_by_definition(clipped, basis.centers, width),
            rtol=1e-12, atol=1e-300, err_msg=f"x = {x}")
        assert row.sum() == pytest.approx(1.0, abs=1e-14)
    fuzzy._kernel_row(np.nan, p, row, m)
    assert np.isnan(row).all()


def test_membership_matches_gaussian():
    basis = FuzzyBasis(CENTERS, 1.5, 1)
    x = np.linspace(-5, 5, 11)
    mu = basis.membership(x)
    assert mu.shape == (11, 5)
    np.testing.assert_allclose(mu[:, 2], np.exp(-(x / 1.5) ** 2))


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(centers=[], width=1.0, n_inputs=1), ValueError, "centers"),
    (dict(centers=[0, 0], width=1.0, n_inputs=1), ValueError, "distinct"),
    (dict(centers=[0, np.nan], width=1.0, n_inputs=1), ValueError, "finite"),
    (dict(centers=CENTERS, width=0.0, n_inputs=1), ValueError, "width"),
    (dict(centers=CENTERS, width=1.0, n_inputs=0), ValueError, "n_inputs"),
])
def test_basis_bad_input(kwargs, err, match):
    with pytest.raises(err, match=match):
        FuzzyBasis(**kwargs)


def test_basis_wrong_length():
    with pytest.raises(ValueError, match="xbar must have 2 entries"):
        FuzzyBasis(CENTERS, 1.5, 2)([1.0, 2.0, 3.0])


@pytest.mark.parametrize("matrix", [False, True])
def test_approximator_against_hand_computation(matrix):
    basis = FuzzyBasis(CENTERS, 1.5, 2)
    M = basis.size
    rng = np.random.default_rng(3)
    if matrix:
        A = rng.normal(size=(M, M))
        Phi = A @ A.T + M * np.eye(M)
    else:
        Phi = 7.0
    theta0 = rng.normal(size=M)
    approx = fuzzy_approximator(basis, Phi, 0.05, theta0)
    assert approx.input_labels == ['x1', 'x2', 'S2']
    assert approx.output_labels == ['f2_hat']
    assert approx.state_labels[0] == 'theta2[0]' and approx.nstates == M

    theta = rng.normal(size=M)
    x1, x2, S = 0.4, -1.3, 0.25
    xi = basis_by_definition([x1, x2], CENTERS, 1.5)
    gain = Phi * np.eye(M) if not matrix else Phi
    expected = gain @ (xi * S - 0.05 * (theta - theta0))
    np.testing.assert_allclose(approx.dynamics(0.0, theta, [x1, x2, S]),
                               expected, rtol=1e-11)
    np.testing.assert_allclose(approx.output(0.0, theta, [x1, x2, S]),
                               [theta @ xi], rtol=1e-12)


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(Phi=-1.0), ValueError, "Phi must be positive"),
    (dict(Phi=np.eye(3)), ValueError, "Phi must be a positive scalar or a 5x5"),
    (dict(Phi=np.diag([1, 1, 1, 1, -1.0])), ValueError, "positive definite"),
    (dict(Phi=np.triu(np.ones((5, 5)))), ValueError, "symmetric"),
    (dict(eta=0.0), ValueError, "eta must be positive"),
    (dict(theta0=[1.0, 2.0]), ValueError, "theta0 must have 5 entries"),
    (dict(theta0=np.nan), ValueError, "theta0 must be finite"),
])
def test_approximator_bad_input(kwargs, err, match):
    args = dict(Phi=1.0, eta=0.1, theta0=0.0)
    args.update(kwargs)
    with pytest.raises(err, match=match):
        fuzzy_approximator(FuzzyBasis(CENTERS, 1.5, 1), **args)


def test_approximator_needs_basis():
    with pytest.raises(TypeError, match="basis must be a FuzzyBasis"):
        fuzzy_approximator([0, 1], 1.0, 0.1, 0.0)


# -- the projected law (theta_max) --------------------------------------------

def test_projected_approximator_against_project_ball():
    """The update is `project_ball` of the paper's law; the output uses
    θ̂ scaled back onto the ball beyond it."""
    from adsc_control.fuzzy import project_ball
    basis = FuzzyBasis(CENTERS, 1.5, 2)
    radius, eps = 0.5, 0.2
    a = fuzzy_approximator(basis, 3.0, 0.01, 0.02, step=3, theta_max=radius,
                           eps=eps, eps_key='theta3_eps')
    assert a.input_labels == ['x1', 'x2', 'S3']
    assert sorted(a.params) == ['Phi3', 'eta3', 'theta3_0', 'theta3_eps',
                                'theta3_max']
    rng = np.random.default_rng(4)
    active = 0
    for _ in range(20):
        theta = rng.normal(size=25)
        theta *= rng.uniform(0.8, 1.1) * radius / np.linalg.norm(theta)
        u = np.array([*rng.uniform(-3, 3, 2), rng.normal(scale=5)])
        xi = basis(u[:2])
        y = xi * u[2] - 0.01 * (theta - 0.02)
        want = project_ball(theta, y, radius, eps, 3.0)
        active += not np.allclose(want, 3.0 * y)
        np.testing.assert_allclose(a.dynamics(0.0, theta, u), want,
                                   rtol=1e-12, atol=1e-15)
        norm = np.linalg.norm(theta)
        value = xi @ theta * (radius / norm if norm > radius else 1.0)
        assert a.output(0.0, theta, u)[0] == pytest.approx(value, rel=1e-12)
    assert active > 0                       # the projection did something


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(theta_max=0.02), ValueError, "theta_max must exceed"),
    (dict(theta_max=-1.0), ValueError, "theta_max"),
    (dict(theta_max=1.0, eps=0.0), ValueError, "eps"),
    (dict(theta_max=1.0, eps_key=''), TypeError, "eps_key"),
])
def test_projected_approximator_bad_input(kwargs, err, match):
    basis = FuzzyBasis(CENTERS, 1.5, 1)
    with pytest.raises(err, match=match):
        fuzzy_approximator(basis, 85, 1e-3, 0.025, **kwargs)


def test_theta_max_needs_no_sympy():
    """adsc_approximators of a design with theta_max builds and runs where
    sympy cannot be imported, without importing the baselines."""
    import subprocess
    import sys
    import textwrap
    script = textwrap.dedent("""
        import sys
        sys.modules['sympy'] = None          # import sympy: ImportError
        import numpy as np
        import adsc_control as ac
        from adsc_control.closed_loop import adsc_approximators
        case = ac.paper_case(1)
        design = case.design.replace(theta_max=20)
        blocks = adsc_approximators(design)
        assert [b.params['theta%d_max' % i] for i, b in
                zip(design.approximated_steps, blocks)] == [20.0] * 3
        loop = ac.adsc_closed_loop(case.plant, case.fault, case.reference,
                                   design)
        r = ac.simulate(loop, np.linspace(0, 0.05, 6), case.initial_state)
        assert r.success
        assert 'adsc_control.baselines' not in sys.modules
        print('ok')
    """)
    done = subprocess.run([sys.executable, '-c', script],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ['ok']


@pytest.fixture(scope='module')
def projected_loop():
    """Case 1 with a ball small enough to be reached in 0.5 s."""
    import adsc_control as ac
    from adsc_control import faults
    case = ac.paper_case(1)
    design = case.design.replace(theta_max=0.3)
    loop = ac.adsc_closed_loop(
        case.plant, faults.loss_of_effectiveness(0.6, t1=0.3),
        case.reference, design)
    x0 = ac.state_vector(loop, x1=0.2, theta1=0.025, theta2=0.025,
                         theta3=0.025, delta_hat=1.0)
    return loop, x0


def test_projected_runs_agree_on_both_engines(projected_loop):
    """Parity as tests/test_engine_numba.py: at rtol = atol = 1e-9 every
    output within 1e-6 of its peak (max(1, peak |y|)); and the ball was
    reached, so the projection was exercised."""
    pytest.importorskip('numba')
    import adsc_control as ac
    loop, x0 = projected_loop
    T = np.linspace(0.0, 0.5, 51)
    tight = dict(rtol=1e-9, atol=1e-9)
    rn = ac.simulate(loop, T, x0, engine='numba', solve_ivp_kwargs=tight)
    rp = ac.simulate(loop, T, x0, engine='python', solve_ivp_kwargs=tight)
    assert rn.success and rp.success
    scale = np.maximum(1.0, np.abs(rp.outputs).max(axis=1))
    err = np.abs(rn.outputs - rp.outputs).max(axis=1) / scale
    assert err.max() <= 1e-6, rp.output_labels[int(err.argmax())]
    idx = [k for k, s in enumerate(loop.state_labels)
           if s.startswith('theta1[')]
    norm = np.linalg.norm(rp.states[idx], axis=0)
    assert norm.max() > 0.3 / np.sqrt(1.1)          # past the inner ball
    assert norm.max() <= 0.3 + 1e-6                 # and kept in the ball


def test_projected_kernels_pointwise(projected_loop):
    """The compiled right-hand side and outputs equal the python ones to
    rounding, inside, in the layer of and outside the ball."""
    pytest.importorskip('numba')
    from adsc_control.engines import numba as engine
    from adsc_control.engines.python import Counter, one_pass_system
    loop, x0 = projected_loop
    fast = one_pass_system(loop, None).system
    compiled = engine.NumbaEngine(loop, None, None, Counter(), {})
    rng = np.random.default_rng(11)
    for k in range(30):
        scale = 10.0 ** rng.integers(-1, 4) if k % 3 == 2 else 0.1
        x = x0 + rng.normal(scale=scale, size=loop.nstates)
        t = rng.uniform(0.0, 1.0)
        dx = np.empty(loop.nstates)
        compiled.program.rhs(t, x, compiled.p, dx)
        np.testing.assert_allclose(dx, fast.dynamics(t, x, []), rtol=1e-9,
                                   atol=1e-12)
        np.testing.assert_allclose(compiled.output(t, x),
                                   fast.output(t, x, []), rtol=1e-9,
                                   atol=1e-12)


@pytest.mark.parametrize("n_inputs, centers", [
    (1, [-1.0, 0.5, 2.0]), (2, CENTERS), (3, [-3.0, -1.0, 1.0, 3.0]),
    (4, [-2.0, 0.0, 2.0]), (2, [-3.0, -0.5, 0.0, 2.5])])
@pytest.mark.parametrize("matrix", [False, True])
def test_shaped_kernels_against_definition(n_inputs, centers, matrix):
    """The kernel compiled for one grid shape (n_x and m constants of the
    code) gives the definition (3)-(5) and the law (16), memo or none,
    far outside the universe too; one kernel pair per shape."""
    pytest.importorskip('numba')
    from adsc_control import fuzzy
    from adsc_control.engines.compiler import _jit
    basis = FuzzyBasis(centers, 1.2, n_inputs)
    M, m = basis.size, len(centers)
    rng = np.random.default_rng(n_inputs)
    A = rng.normal(size=(M, M))
    Phi = A @ A.T + M * np.eye(M) if matrix else 3.0
    theta0 = rng.normal(size=M)
    approx = fuzzy_approximator(basis, Phi, 0.05, theta0)
    kern = approx.kernel
    assert (kern.output, kern.update) == fuzzy._shaped_kernels(n_inputs, m)
    assert kern.output.__name__ == f'_approx_kernel_output_{n_inputs}x{m}'
    output, update = (_jit(f, False, nrt=False, python=True)
                      for f in (kern.output, kern.update))
    p = np.asarray(kern.pack(approx.params), dtype=float)
    w = np.zeros(kern.scratch(approx.params))
    for k, z in enumerate([np.zeros(0), np.zeros(kern.shared[1])] * 3):
        scale = 1e3 if k >= 4 else 2.0
        theta = rng.normal(size=M)
        x = rng.normal(scale=scale, size=n_inputs)
        S = rng.normal()
        u = np.concatenate((x, [S]))
        y, dtheta = np.empty(1), np.empty(M)
        output(0.0, theta, u, p, np.zeros(0), w, y, z)
        update(0.0, theta, u, p, np.zeros(0), w, dtheta)
        xi = basis_by_definition(x, centers, 1.2) if scale < 10 else \
            basis(x)
        gain = Phi * np.eye(M) if not matrix else Phi
        np.testing.assert_allclose(y, [theta @ xi], rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(
            dtheta, gain @ (xi * S - 0.05 * (theta - theta0)), rtol=1e-10,
            atol=1e-12 * np.abs(gain).max())
