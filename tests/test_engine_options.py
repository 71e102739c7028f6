"""Solver options refused before any solver starts, naming the option.

`check_solver_options` serves both engines; the numba engine applies it,
then its own rules (RK45, a scalar rtol, its four options).
"""

import math
import re

import numpy as np
import pytest
from scipy.integrate import RK23, RK45

import adsc_control as ac
from adsc_control.engines.options import METHODS, check_solver_options

NSTATES = 3

#: (option, value, what the message says after "must be")
BAD = [
    ('rtol', 0, 'positive; got 0'),
    ('rtol', -1e-3, 'positive; got -0.001'),
    ('rtol', math.nan, 'positive; got nan'),
    ('rtol', math.inf, 'finite; got inf'),
    ('rtol', [1e-3, 0.0, 1e-3], r'positive; got \[0.001, 0.0, 0.001\]'),
    ('atol', -1e-6, 'positive; got -1e-06'),
    ('atol', math.nan, 'positive; got nan'),
    ('atol', 0, 'positive; got 0 '),
    ('atol', 0.0, 'positive; got 0.0 '),
    ('atol', np.array([1e-6, 0.0, 1e-6]),
     r'positive; got \[1e-06, 0.0, 1e-06\]'),
    ('max_step', 0, 'positive; got 0$'),
    ('max_step', -0.1, 'positive; got -0.1$'),
    ('max_step', math.nan, 'positive; got nan$'),
    ('max_step', np.float64(0.0), 'positive; got 0.0$'),
    ('first_step', 0, 'positive; got 0$'),
    ('first_step', -1e-3, 'positive; got -0.001$'),
    ('first_step', math.nan, 'positive; got nan$'),
    ('first_step', math.inf, 'finite; got inf$'),
]


def message(key, says):
    return rf"^solve_ivp_kwargs\['{key}'\] must be {says}"


@pytest.mark.parametrize('key, value, says', BAD)
@pytest.mark.parametrize('method', ['RK45', 'LSODA', 'Radau'])
def test_bad_values_are_named(key, value, says, method):
    with pytest.raises(ValueError, match=message(key, says)):
        check_solver_options({key: value}, method, NSTATES)


def test_zero_atol_says_why():
    with pytest.raises(ValueError, match=r"atol'\] must be positive; got 0 "
                       r"\(an absolute tolerance of 0 .* collapse\)"):
        check_solver_options({'atol': 0}, 'RK45', NSTATES)


@pytest.mark.parametrize('key, value', [('rtol', [1e-3, 1e-3]),
                                        ('atol', np.ones((3, 1)))])
def test_tolerance_shapes(key, value):
    with pytest.raises(ValueError, match=rf"\['{key}'\] must be a number or "
                       rf"an array of one per state \(3\); got shape"):
        check_solver_options({key: value}, 'RK45', NSTATES)


@pytest.mark.parametrize('key, value', [('rtol', 'tight'), ('atol', True),
                                        ('max_step', None),
                                        ('first_step', [0.1, 'a'])])
def test_values_that_are_not_numbers(key, value):
    with pytest.raises(TypeError, match=rf"\['{key}'\] must be a real "
                       rf"number or an array of them; got "):
        check_solver_options({key: value}, 'RK45', NSTATES)


@pytest.mark.parametrize('method', ['bogus', 'rk45', 3, object])
def test_unknown_methods_are_named(method):
    with pytest.raises(ValueError, match=(
            r"^solve_ivp_method must be one of \['RK45', 'RK23', 'DOP853', "
            r"'Radau', 'BDF', 'LSODA'\] or a scipy.integrate.OdeSolver "
            r"subclass; got " + re.escape(repr(method)))):
        check_solver_options({}, method, NSTATES)


@pytest.mark.parametrize('method', list(METHODS) + [RK23, RK45])
def test_good_options_pass(method):
    good = {'rtol': 1e-6, 'atol': [1e-8, 1e-9, 1e-7], 'max_step': math.inf,
            'first_step': None, 'events': None, 'dense_output': False}
    assert check_solver_options(good, method, NSTATES) is None
    assert check_solver_options({'max_step': 0.01, 'first_step': 1e-4,
                                 'rtol': np.float64(1e-3)},
                                method, NSTATES) is None
    assert check_solver_options(None, method, NSTATES) is None


def test_not_a_dict():
    with pytest.raises(TypeError, match=r"solve_ivp_kwargs must be a dict; "
                       r"got \[\('rtol', 0.001\)\]"):
        check_solver_options([('rtol', 1e-3)], 'RK45', NSTATES)


# -- the numba engine -----------------------------------------------------------

numba_engine = pytest.importorskip('adsc_control.engines.numba')
from adsc_control.engines.python import Counter     # noqa: E402


@pytest.fixture(scope='module')
def loop():
    return ac.paper_case(1).closed_loop


def refuse_to_compile(*args, **kwargs):
    raise AssertionError("the options must be refused before compiling")


@pytest.mark.parametrize('key, value, says', BAD)
def test_numba_engine_refuses_before_compiling(loop, monkeypatch, key,
                                               value, says):
    monkeypatch.setattr(numba_engine, 'program', refuse_to_compile)
    if key in ('rtol', 'atol') and np.ndim(value):
        value = np.resize(value, loop.nstates)      # one per state
        says = r'positive; got \['
    with pytest.raises(ValueError, match=message(key, says)):
        numba_engine.NumbaEngine(loop, None, None, Counter(), {key: value})


def test_numba_engine_refuses_a_bogus_method(loop, monkeypatch):
    monkeypatch.setattr(numba_engine, 'program', refuse_to_compile)
    with pytest.raises(ValueError, match=r"solve_ivp_method must be one "
                       r"of .* got 'bogus'"):
        numba_engine.NumbaEngine(loop, None, None, Counter(), {},
                                 method='bogus')


def test_zero_atol_fails_at_once_through_simulate():
    # it used to run for minutes: the error scale is 0 where x = 0
    case = ac.paper_case(1)
    with pytest.raises(ValueError, match=r"\['atol'\] must be positive; "
                       r"got 0"):
        case.simulate([0.0, 0.1], engine='numba',
                      solve_ivp_kwargs={'atol': 0})


def test_numba_rules_after_the_common_ones(loop, monkeypatch):
    monkeypatch.setattr(numba_engine, 'program', refuse_to_compile)
    with pytest.raises(ValueError, match=r"engine='numba' integrates with "
                       r"RK45 .* got solve_ivp_method='RK23'"):
        numba_engine.NumbaEngine(loop, None, None, Counter(), {},
                                 method='RK23')
    with pytest.raises(ValueError, match=r"engine='numba' takes a scalar "
                       r"rtol"):
        numba_engine.NumbaEngine(loop, None, None, Counter(),
                                 {'rtol': np.full(loop.nstates, 1e-6)})


def test_numba_engine_takes_scipys_rk45_class(loop):
    eng = numba_engine.NumbaEngine(loop, None, None, Counter(),
                                   {'atol': np.full(loop.nstates, 1e-7),
                                    'first_step': 1e-4}, method=RK45)
    assert eng.rtol == 1e-3 and eng.first_step == 1e-4
    np.testing.assert_array_equal(eng.atol, np.full(loop.nstates, 1e-7))
