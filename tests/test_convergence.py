"""`adsc_control.convergence`: figures of merit by solver tolerance."""

import math
import subprocess
import sys

import numpy as np
import pytest

import adsc_control as ac
from adsc_control.convergence import (figures_of_merit, flatten_metrics,
                                      format_convergence)


# -- flattening -------------------------------------------------------------

def test_flatten_names_every_number():
    flat = flatten_metrics({
        'windows': [{'window': [0.0, 1.0], 'max_abs_e': 1.0, 'rms_e': 0.5},
                    {'window': [10, 20.0], 'max_abs_e': 2, 'rms_e': 0.25}],
        'peak_abs_u': 3.0, 'control_energy': 9.0,
        'delta_hat_range': [-0.1, 2.0], 'success': True, 'points': 7,
        'steps': True, 'stop_time': None, 'rhs_evaluations': 10,
        'gains': [1.0, 2.0], 'extra': {'a': 1.5, 'b': 'text'},
        'label': 'ignored'})
    assert flat == {'max_abs_e[0,1]': 1.0, 'rms_e[0,1]': 0.5,
                    'max_abs_e[10,20]': 2.0, 'rms_e[10,20]': 0.25,
                    'peak_abs_u': 3.0, 'control_energy': 9.0,
                    'delta_hat_min': -0.1, 'delta_hat_max': 2.0,
                    'gains[0]': 1.0, 'gains[1]': 2.0, 'extra.a': 1.5}
    assert all(type(v) is float for v in flat.values())


def test_flatten_takes_a_dict():
    with pytest.raises(TypeError, match="metrics must be a dict"):
        flatten_metrics([1.0])


# -- the study ----------------------------------------------------------------

@pytest.fixture(scope="module")
def case1_study():
    return ac.convergence(1, rtols=(1e-3, 1e-6, 1e-10))


def test_table_layout(case1_study):
    table = case1_study
    assert table.index.name == 'figure'
    rtols = [1e-3, 1e-6, 1e-10]
    assert list(table['value'].columns) == rtols
    assert list(table['rel_change'].columns) == rtols
    for name in ('max_abs_e[0,1]', 'max_abs_e[10,20]', 'rms_e[10,20]',
                 'peak_abs_u', 'delta_hat_min', 'delta_hat_max', 't_end'):
        assert name in table.index, name
    assert table.index[-1] == 't_end'
    assert (table[('rel_change', 1e-10)] == 0).all()
    assert table['converged'].dtype == bool
    runs = table.attrs['runs']
    assert [r['rtol'] for r in runs] == rtols
    assert [r['atol'] for r in runs] == pytest.approx([1e-6, 1e-9, 1e-13])
    assert all(r['success'] and r['message'] is None for r in runs)
    assert runs[0]['rhs_evaluations'] < runs[-1]['rhs_evaluations']
    assert table.attrs['case'] == 1 and table.attrs['engine'] == 'numba'


def test_loose_tolerance_moves_delta_hat(case1_study):
    """The issue's example: at the default rtol 1e-3, δ̂ dips far below
    its converged minimum; the tracking figures hardly move."""
    table = case1_study
    dmin = table.loc['delta_hat_min', 'value']
    assert dmin[1e-3] < -0.1 and -0.03 < dmin[1e-10] < -0.02
    assert abs(table.loc['delta_hat_min', ('rel_change', 1e-3)]) > 1
    assert table.loc['max_abs_e[10,20]', ('converged', '')]
    assert table.loc['max_abs_e[10,20]', ('converged_at', '')] == 1e-3
    assert table.loc['delta_hat_min', ('converged_at', '')] == 1e-6


def test_relative_change_is_to_the_tightest(case1_study):
    v = case1_study.loc['peak_abs_u', 'value']
    rel = case1_study.loc['peak_abs_u', 'rel_change']
    assert rel[1e-3] == pytest.approx((v[1e-3] - v[1e-10]) / abs(v[1e-10]))


def test_format_shows_every_figure(case1_study):
    text = format_convergence(case1_study)
    assert text.startswith("case 1: figures of merit by solver tolerance")
    for name in case1_study.index:
        assert name in text
    assert "rtol 1e-06, atol 1e-09:" in text and "ok" in text


#: Figures that rtol 1e-6, atol 1e-9 does not bring within 1 % (or 1e-4)
#: of rtol 1e-10. Case 2's δ̂ dips to its minimum in a fast transient:
#: -0.0776 at rtol 1e-6, -0.0807 at 1e-7, -0.0824 from 1e-9 on (5.9 %
#: off at 1e-6; 1e-9 is within 0.03 %).
NOT_CONVERGED_AT_1E_6 = {1: [], 2: ['delta_hat_min'], 3: []}


@pytest.mark.drift
@pytest.mark.parametrize("number", [1, 2, 3])
def test_converged_default_is_within_one_percent(number):
    """Part 1's acceptance: at rtol 1e-6, atol 1e-9 every figure is within
    1 % (or 1e-4) of its value at rtol 1e-10 (numba engine), but for the
    known exceptions, which rtol 1e-9 does bring within."""
    table = ac.convergence(number, rtols=(1e-6, 1e-9, 1e-10))
    late = table.index[~table[('rel_change', 1e-6)].abs().le(0.01)
                       & ~(table[('value', 1e-6)] - table[('value', 1e-10)])
                       .abs().le(1e-4)].tolist()
    assert late == NOT_CONVERGED_AT_1E_6[number], table.loc[late, 'value']
    assert table['converged'].all(), table.loc[~table['converged'], 'value']


def test_python_engine_agrees_at_the_converged_default(case1_study):
    """Whichever engine runs: the python engine at rtol 1e-6 against the
    numba engine at 1e-10."""
    run = figures_of_merit(1, rtol=1e-6, atol=1e-9, engine='python')
    ref = case1_study[('value', 1e-10)]
    for name, value in run['figures'].items():
        assert abs(value - ref[name]) <= max(0.01 * abs(ref[name]), 1e-4), \
            (name, value, ref[name])


def test_figures_do_not_depend_on_the_output_points(case1_study):
    """Part 1: the same figures every 0.01 s and every 0.1 s."""
    case = ac.paper_case(1)
    coarse = figures_of_merit(case, rtol=1e-10, atol=1e-13,
                              timepts=case.timepts(0.1))['figures']
    ref = case1_study[('value', 1e-10)]
    for name, value in coarse.items():
        assert abs(value - ref[name]) <= max(0.01 * abs(ref[name]), 1e-4), \
            (name, value, ref[name])


def test_a_failed_run_is_a_column_not_an_error():
    """A run that stops (here: out of its budget at the tight tolerance)
    keeps its message and the time it stopped; the windows it did not
    reach are NaN and nothing can be said to have converged."""
    table = ac.convergence(1, rtols=(1e-3, 1e-9), max_evaluations=20_000)
    loose, tight = table.attrs['runs']
    assert loose['success'] and not tight['success']
    assert "20000" in tight['message']
    assert "max_evaluations" in tight['message']
    assert 0 < tight['t_end'] < 20
    assert table.loc['t_end', ('value', 1e-9)] == tight['t_end']
    assert math.isnan(table.loc['max_abs_e[10,20]', ('value', 1e-9)])
    assert not table['converged'].any()
    assert np.isnan(table[('converged_at', '')]).all()
    assert "stopped at t =" in format_convergence(table)


def test_a_run_that_diverges_at_every_tolerance():
    from adsc_control import faults
    from adsc_control.report import with_fault
    case = with_fault(ac.paper_case(1), faults.float_fault())
    table = ac.convergence(case, rtols=(1e-4, 1e-6))
    runs = table.attrs['runs']
    assert not any(r['success'] for r in runs)
    assert all("diverged" in r['message'] for r in runs)
    assert all(5 < r['t_end'] < 20 for r in runs)
    assert table.loc['max_abs_e[0,1]', ('value', 1e-6)] > 0.5
    assert table.loc['t_end', ('converged', '')]


def test_figures_of_merit_run():
    run = figures_of_merit(1, rtol=1e-6, atol=1e-9)
    assert run['success'] and run['message'] is None
    assert run['t_end'] == 20.0 and run['figures']['t_end'] == 20.0
    assert run['engine'] == 'numba' and run['rtol'] == 1e-6
    assert 0.03 < run['figures']['max_abs_e[10,20]'] < 0.04


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(rtols=(1e-3,)), ValueError, "rtols must hold at least two"),
    (dict(rtols=(1e-3, 1e-3)), ValueError, "rtols must hold at least two"),
    (dict(rtols=(1e-3, 1e-5, 1e-3)), ValueError, "rtols must be distinct"),
    (dict(rtols=(1e-3, -1.0)), ValueError, r"rtols\[1\] must be positive"),
    (dict(rtols='1e-3'), TypeError, "rtols must be a sequence"),
    (dict(rtols=(1e-3, 'a')), TypeError, r"rtols\[1\] must be a real"),
    (dict(atol_ratio=0.0), ValueError, "atol_ratio must be positive"),
    (dict(rel_tol=-1.0), ValueError, "rel_tol must be positive"),
    (dict(abs_tol=math.nan), ValueError, "abs_tol must be finite"),
])
def test_bad_arguments(kwargs, err, match):
    with pytest.raises(err, match=match):
        ac.convergence(1, **kwargs)


@pytest.mark.parametrize("case", [0, 4, True, 'case1', 1.0])
def test_bad_case(case):
    with pytest.raises((TypeError, ValueError), match="case must be|number"):
        ac.convergence(case)


def test_import_does_not_load_pandas():
    code = ("import sys, adsc_control; "
            "assert 'pandas' not in sys.modules, 'pandas imported'; "
            "adsc_control.convergence")
    subprocess.run([sys.executable, '-c', code], check=True)
