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
