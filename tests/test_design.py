import numpy as np
import pytest

from adsc_control import adsc_design, ADSCDesign

PAPER = dict(c=[2.7, 1.5, 1.0], eps=[1.2, 5.5], mu=4.0, vartheta=0.09,
             eta=1e-3, Phi=[85.0, 1.0, 40.0], tau=0.02, pi=5.0, theta0=0.025,
             delta0=0.01)


def test_design_broadcasts_and_sizes():
    d = adsc_design(**PAPER)
    assert isinstance(d, ADSCDesign)
    assert d.n == 3 and d.tau == (0.02, 0.02) and d.eta == (1e-3,) * 3
    assert [th.size for th in d.theta0] == [5, 25, 125]
    assert d.approximated_steps == (1, 2, 3)
    assert d.basis(2).size == 25


def test_design_without_step_one_approximator():
    d = adsc_design(**dict(PAPER, eta=[None, 0.05, 0.05],
                           Phi=[None, 1.0, 40.0]),
                    approximate=[False, True, True])
    assert d.approximated_steps == (2, 3)
    assert d.Phi[0] is None and d.theta0[0] is None


def test_design_replace_revalidates():
    d = adsc_design(**PAPER)
    assert d.replace(tau=0.05).tau == (0.05, 0.05)
    with pytest.raises(ValueError, match="tau"):
        d.replace(tau=-1.0)


def test_design_matrix_gain():
    d = adsc_design(**dict(PAPER, Phi=[85.0, np.eye(25), 40.0]))
    assert d.Phi[1].shape == (25, 25)


@pytest.mark.parametrize("change, err, match", [
    (dict(c=[2.7, 0.0, 1.0]), ValueError, r"c\[1\] must be positive"),
    (dict(c=2.0), ValueError, "c must be a sequence"),
    (dict(eps=[1.0]), ValueError, "eps must have 2 entries"),
    (dict(tau=[0.02, 0.0]), ValueError, r"tau\[1\] must be positive"),
    (dict(vartheta=0.0), ValueError, "vartheta must be positive"),
    (dict(mu=np.inf), ValueError, "mu must be finite"),
    (dict(pi=-5.0), ValueError, "pi must be positive"),
    (dict(eta=[1e-3, 1e-3]), ValueError, "eta must have 3 entries"),
    (dict(Phi=[85.0, np.eye(5), 40.0]), ValueError, r"Phi\[1\] must be"),
    (dict(theta0=[0.0, 0.0, np.zeros(3)]), ValueError,
     r"theta0\[2\] must have 125"),
    (dict(delta0=np.nan), ValueError, "delta0 must be finite"),
    (dict(width=0.0), ValueError, "width must be positive"),
    (dict(c=["a", 1, 1]), TypeError, r"c\[0\] must be a real number"),
])
def test_design_bad_input(change, err, match):
    with pytest.raises(err, match=match):
        adsc_design(**dict(PAPER, **change))
