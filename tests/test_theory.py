import numpy as np
import pytest

from adsc_control import adsc_design, paper_case, stability_conditions


def test_case1_conditions_by_hand():
    report = stability_conditions(paper_case(1).design, phi=1e-4)
    bounds = [c.phi_bound for c in report.conditions]
    # (51) c1 - 1/2, c2 - 1/2; (52) c3; (53) 1/tau - 1 twice;
    # (54) eta * Phi / 2 for Phi = 85, 1, 40; (55) pi / 2
    np.testing.assert_allclose(
        bounds, [2.2, 1.0, 1.0, 49.0, 49.0, 0.0425, 5e-4, 0.02, 2.5])
    assert report.all_hold and report.phi_max == pytest.approx(5e-4)
    assert [c.equation for c in report.conditions] == [
        '(51)', '(51)', '(52)', '(53)', '(53)', '(54)', '(54)', '(54)', '(55)']
    assert "largest phi for which all hold: 0.0005" in str(report)


def test_conditions_fail_past_phi_max():
    report = stability_conditions(paper_case(1).design, phi=0.01)
    failing = [c.text for c in report.conditions if not c.holds]
    assert failing == ['eta_2 >= 2 phi lmax(Phi_2^-1)']
    assert not report.all_hold


def test_matrix_gain_uses_largest_eigenvalue_of_inverse():
    Phi = np.diag([2.0, 4.0, 4.0, 4.0, 8.0])
    d = adsc_design(c=[1.0], eps=[], mu=1.0, vartheta=0.1, eta=0.1,
                    Phi=[Phi], tau=[], pi=1.0, theta0=0.0, delta0=1.0)
    cond = [c for c in stability_conditions(d, 0.1).conditions
            if c.equation == '(54)'][0]
    assert cond.rhs == pytest.approx(2 * 0.1 * 0.5)    # lmax(Phi^-1) = 1/2
    assert cond.phi_bound == pytest.approx(0.1 / (2 * 0.5))


def test_no_positive_phi():
    d = adsc_design(c=[0.4, 1.0], eps=[1.0], mu=1.0, vartheta=0.1, eta=0.1,
                    Phi=1.0, tau=[0.02], pi=1.0, theta0=0.0, delta0=1.0)
    assert stability_conditions(d, 0.1).phi_max is None


def test_step_without_approximator_has_no_eta_condition():
    d = paper_case(2).design
    texts = [c.text for c in stability_conditions(d, 1e-3).conditions]
    assert not any('eta_1' in t for t in texts)
    assert any('eta_2' in t for t in texts)


@pytest.mark.parametrize("args, err, match", [
    (("design", 0.1), TypeError, "design must be an ADSCDesign"),
    ((None, 0.0), ValueError, "phi must be positive"),
    ((None, np.nan), ValueError, "phi must be finite"),
])
def test_stability_conditions_bad_input(args, err, match):
    design = paper_case(1).design if args[0] is None else args[0]
    with pytest.raises(err, match=match):
        stability_conditions(design, args[1])


def test_options_say_what_they_change():
    import adsc_control as ac
    d = ac.default_design(3)
    assert stability_conditions(d, 1e-4).notes == ()
    held = stability_conditions(d.replace(adaptation='held'), 1e-4)
    assert '(55)' not in [c.equation for c in held.conditions]
    assert any('not covered' in n for n in held.notes)
    blf = stability_conditions(d.replace(output_bound=0.5), 1e-4)
    assert [c.lhs for c in blf.conditions] == [
        c.lhs for c in stability_conditions(d, 1e-4).conditions]
    assert 'k_b' in str(blf)
    nuss = stability_conditions(d.replace(direction='unknown'), 1e-4)
    assert '(55)' not in [c.equation for c in nuss.conditions]
    assert any('Nussbaum' in n for n in nuss.notes)
