"""Bad input, rule by rule: each raises at build time, naming argument and value."""

import math

import numpy as np
import pytest

import adsc_control as ac

GOOD = dict(c=[2.7, 1.5, 1.0], eps=[1.2, 5.5], mu=4.0, vartheta=0.09,
            eta=1e-3, Phi=[85.0, 1.0, 40.0], tau=0.02, pi=5.0, theta0=0.025,
            delta0=0.01)


def design(**change):
    return ac.adsc_design(**dict(GOOD, **change))


FACTORY_CASES = [
    # non-positive time constants, smoothing, width, gains
    (lambda: ac.dsc_filter(0.0), ValueError, r"tau must be positive; got 0.0"),
    (lambda: design(tau=[0.02, -1.0]), ValueError, r"tau\[1\] must be positive"),
    (lambda: design(vartheta=0.0), ValueError, r"vartheta must be positive"),
    (lambda: design(width=-1.5), ValueError, r"width must be positive"),
    (lambda: ac.FuzzyBasis([0, 1], 0.0, 1), ValueError, "width must be positive"),
    (lambda: design(eta=[1e-3, 0.0, 1e-3]), ValueError, r"eta\[1\] must be positive"),
    (lambda: design(pi=0.0), ValueError, r"pi must be positive; got 0.0"),
    (lambda: design(Phi=[85.0, -1.0, 40.0]), ValueError, r"Phi\[1\] must be positive"),
    (lambda: design(Phi=[-np.eye(5), 1.0, 40.0]), ValueError, "positive definite"),
    (lambda: design(c=[2.7, 0.0, 1.0]), ValueError, r"c\[1\] must be positive; got 0.0"),
    (lambda: design(c=[2.7, -1.0, 1.0]), ValueError, r"c\[1\] must be positive"),
    # NaN or inf anywhere
    (lambda: design(mu=np.nan), ValueError, "mu must be finite; got nan"),
    (lambda: design(theta0=np.inf), ValueError, r"theta0\[0\] must be finite"),
    (lambda: design(eps=[np.inf, 1.0]), ValueError, r"eps\[0\] must be finite"),
    (lambda: ac.actuator_fault(f0=np.nan), ValueError, "f0 must be finite"),
    (lambda: ac.strict_feedback_plant([None], b=np.inf), ValueError, "b must be finite"),
    # wrong lengths for the order n
    (lambda: design(eps=[1.0, 2.0, 3.0]), ValueError, "eps must have 2 entries; got 3"),
    (lambda: design(tau=[0.02]), ValueError, "tau must have 2 entries; got 1"),
    (lambda: design(eta=[1e-3]), ValueError, "eta must have 3 entries; got 1"),
    (lambda: design(Phi=[1.0, 1.0]), ValueError, "Phi must have 3 entries; got 2"),
    (lambda: design(theta0=[0.0, 0.0]), ValueError, "theta0 must have 3 entries"),
    (lambda: design(centers=[[-1, 1], [0, 2]]), ValueError, "centers must be a 1-D"),
    (lambda: ac.paper_case(1, x0=[1.0]), ValueError, "x0 must have 3 entries; got 1"),
    # non-callables and wrong signatures, found by one trial call
    (lambda: ac.strict_feedback_plant([1.0]), TypeError, r"f\[0\] must be callable; got 1.0"),
    (lambda: ac.strict_feedback_plant([lambda t: t]), TypeError, r"f\[0\] must accept 2"),
    (lambda: ac.strict_feedback_plant([None], delta="x"), TypeError, "delta must be callable"),
    (lambda: ac.reference_signal(math.sin, lambda: 1.0), TypeError, "dyd must be a number or a callable"),
    (lambda: ac.actuator_fault(rho=lambda: 1.0), TypeError, "rho must be a number or a callable"),
    (lambda: ac.actuator_fault(rho=lambda t: [1, 2]), TypeError, "rho must return a scalar"),
    # fault onset and effectiveness
    (lambda: ac.actuator_fault(t1=-0.1), ValueError, "t1 must be non-negative; got -0.1"),
    (lambda: ac.actuator_fault(rho=0.0), ValueError, "rho must be positive; got 0.0"),
    (lambda: ac.actuator_fault(rho=-2.0), ValueError, "rho must be positive; got -2.0"),
    # unknown override
    (lambda: ac.paper_case(1, sigma=1.0), ValueError, r"unknown override\(s\) \['sigma'\]; valid names are \['c'"),
    # paper_case passes every override through the same checks
    (lambda: ac.paper_case(2, vartheta=np.nan), ValueError, "vartheta must be finite"),
    (lambda: ac.paper_case(3, t_final=np.inf), ValueError, "t_final must be finite"),
    (lambda: ac.paper_case(1, fault="yes"), TypeError, "fault must be True or False"),
    (lambda: ac.paper_case(1, b0=0.0), ValueError, "b0 must be nonzero"),
]


@pytest.mark.parametrize("build, err, match", FACTORY_CASES,
                         ids=[m[:40] for _, _, m in FACTORY_CASES])
def test_bad_input_is_rejected_at_build_time(build, err, match):
    with pytest.raises(err, match=match):
        build()


def test_rho_above_one_is_allowed_with_a_warning():
    with pytest.warns(UserWarning, match="the paper assumes 0 < rho <= 1"):
        fault = ac.actuator_fault(rho=1.2)
    assert fault.output(1.0, [], [1.0])[0] == pytest.approx(1.2)


@pytest.fixture(scope="module")
def parts():
    case = ac.paper_case(1)
    return case


@pytest.mark.parametrize("change, match", [
    (dict(plant=ac.strict_feedback_plant([None, None])),
     "has order 2 but the design has order 3"),
    (dict(approximators=[]), "approximators must hold 3 blocks"),
    (dict(filters=[ac.dsc_filter(0.02, index=2)]), "filters must hold 2 blocks"),
    (dict(filters=[ac.dsc_filter(0.02, index=2), ac.dsc_filter(0.02, index=4)]),
     r"filters\[1\] 'filter4' lacks the input signal\(s\) \['psi3d'\]"),
    (dict(controller=None, design=ac.adsc_design(
        c=[1.0, 1.0], eps=[1.0], mu=1.0, vartheta=0.1, eta=0.1, Phi=1.0,
        tau=[0.1], pi=1.0, theta0=0.0, delta0=1.0)),
     "has order 3 but the design has order 2"),
])
def test_mismatched_blocks(parts, change, match):
    args = dict(plant=parts.plant, fault=parts.fault,
                reference=parts.reference, design=parts.design)
    args.update(change)
    with pytest.raises(ValueError, match=match):
        ac.adsc_closed_loop(**args)


def test_mismatched_approximator_order(parts):
    d = parts.design
    wrong = [ac.fuzzy_approximator(d.basis(1), 1.0, 0.1, 0.0, step=k)
             for k in (1, 2, 3)]
    with pytest.raises(ValueError, match=r"approximators\[1\] 'approx2' lacks "
                                         r"the input signal\(s\) \['x2'\]"):
        ac.adsc_closed_loop(parts.plant, parts.fault, parts.reference, d,
                            approximators=wrong)
