"""`compare`: one case, several controllers, one table and figure."""

import json

import numpy as np
import pytest

import adsc_control as ac
from adsc_control import baselines as bl


@pytest.fixture(scope="module")
def short(case1):
    return bl.compare_case(
        case1, [bl.paper_contender(case1.design),
                bl.no_compensation_contender(case1.design, delta=1.0)],
        t_final=2.0, windows=[(0.0, 1.0), (1.0, 2.0)], title='short')


def test_table_measures_each_run(short, case1):
    """The figures are those of the same run on the fine grid, by hand:
    max over the samples, RMS and ∫u² dt by the trapezoidal rule."""
    from adsc_control.baselines.compare import fine_grid
    paper = short.row('paper (DSC)')
    resp = short.responses['paper (DSC)']
    times, keep = fine_grid(2.0, 0.01)
    ref = ac.simulate(case1.closed_loop, times, case1.initial_state,
                      engine='numba', solve_ivp_kwargs=dict(rtol=1e-6,
                                                            atol=1e-9))
    t = ref.time
    e = ref.outputs[ref.output_labels.index('e')]
    u = ref.outputs[ref.output_labels.index('u')]
    # the response kept is the same run on the 0.01 s output grid
    assert np.array_equal(resp.time, np.linspace(0, 2, 201))
    assert np.array_equal(resp.outputs, ref.outputs[:, keep])
    late = t >= 1.0
    assert paper['windows'][1]['max_abs_e'] == pytest.approx(
        np.abs(e[late]).max())
    tl, el = t[late], e[late]
    rms = np.sqrt(np.sum((el[1:] ** 2 + el[:-1] ** 2) / 2 * np.diff(tl))
                  / (tl[-1] - tl[0]))
    assert paper['windows'][1]['rms_e'] == pytest.approx(rms)
    assert paper['peak_abs_u'] == pytest.approx(np.abs(u).max())
    energy = float(np.sum((u[1:] ** 2 + u[:-1] ** 2) / 2 * np.diff(t)))
    assert paper['energy'] == pytest.approx(energy)
    assert paper['rhs_evaluations'] == ref.rhs_evaluations > 0
    assert paper['us_per_evaluation'] == pytest.approx(
        paper['wall_time_s'] / paper['rhs_evaluations'] * 1e6)
    assert paper['success'] and paper['t_end'] == 2.0
    assert paper['engine'] == 'numba'


def test_table_text_json_and_figure(short):
    text = short.format()
    assert 'short' in text and 'paper (DSC)' in text and 'no compensation' \
        in text and 'max|e| [1,2]' in text
    json.dumps(short.as_dict())
    fig = short.figure()
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert ax.get_ylabel() and '(' in ax.get_ylabel()
    assert fig.axes[1].get_xlabel() == 'time t (s)'
    assert len(fig.axes[0].lines) == 2


def test_a_run_that_stops_is_reported(case1):
    from adsc_control import faults
    res = bl.compare_case(case1, [bl.paper_contender(case1.design)],
                          fault=faults.reversal(t1=1.0), t_final=4.0,
                          windows=[(0.0, 1.0), (3.0, 4.0)])
    row = res.rows[0]
    assert not row['success'] and row['t_end'] < 3.0 and row['message']
    assert np.isnan(row['windows'][1]['max_abs_e'])
    # what it reached when it stopped is kept aside, not as its figures
    assert np.isnan(row['peak_abs_u']) and row['at_stop']['peak_abs_u'] > 0
    assert 'stopped at' in res.format()
    assert json.loads(json.dumps(res.as_dict()))['rows'][0]['windows'][1][
        'max_abs_e'] is None


def test_case1_contenders():
    d = ac.paper_case(1).design
    names = [c.name for c in bl.case1_contenders(d)]
    assert len(names) == 10 and len(set(names)) == 10
    assert 'backstepping, matched gains' in names
    assert 'command-filtered, ω = 67 (= DSC 1/τ 50)' in names
    sat = ac.faults.saturation(-8, 8)
    aware = bl.case1_contenders(d, sat, only=['saturation-aware'])
    assert [c.name for c in aware] == ['saturation-aware']
    assert aware[0].controller.params['t_limits'] == 5.0
    with pytest.raises(ValueError, match="only must name controllers"):
        bl.case1_contenders(d, only=['pid'])
    assert set(bl.case1_scenarios()) == {'paper fault', 'rate limit',
                                         'saturation'}


def test_compare_is_checked(case1):
    d = case1.design
    args = (case1.plant, case1.fault, case1.reference)
    paper = bl.paper_contender(d)
    with pytest.raises(ValueError, match="at least one Contender"):
        bl.compare(*args, [], x0=[1, 0, 0])
    with pytest.raises(TypeError, match=r"controllers\[0\] must be a "
                                        r"Contender"):
        bl.compare(*args, [ac.adsc_controller(d)], x0=[1, 0, 0])
    with pytest.raises(ValueError, match="names must be distinct"):
        bl.compare(*args, [paper, paper], x0=[1, 0, 0])
    with pytest.raises(ValueError, match="x0 must have 3 entries"):
        bl.compare(*args, [paper], x0=[1, 0])
    with pytest.raises(ValueError, match=r"windows\[0\] must satisfy"):
        bl.compare(*args, [paper], x0=[1, 0, 0], t_final=1.0,
                   windows=[(0.0, 2.0)])
    with pytest.raises(ValueError, match="step must be at most"):
        bl.compare(*args, [paper], x0=[1, 0, 0], t_final=1.0, step=0.9)
    with pytest.raises(ValueError, match="t_final must be positive"):
        bl.compare(*args, [paper], x0=[1, 0, 0], t_final=-1.0)
    with pytest.raises(TypeError, match="name must be a non-empty str"):
        bl.paper_contender(d, name=3)
    with pytest.raises(TypeError, match="yd must be a sympy expression"):
        bl.backstepping_contender(bl.chain_model(3), d.c, yd=np.sin)
    with pytest.raises(TypeError, match="give options or its keywords"):
        bl.projection_contender(d, bl.projection_options(d), eps=0.2)
    renamed = bl.compare(*args, {'mine': paper}, x0=[1, 0.5, 0],
                         t_final=0.2)
    assert renamed.rows[0]['name'] == 'mine'
    with pytest.raises(KeyError, match="no controller named"):
        renamed.row('paper (DSC)')


def test_every_contender_pickles_and_runs_the_same(case1):
    import pickle
    from adsc_control import faults
    fault = faults.saturation(-8, 8)
    for c in bl.case1_contenders(case1.design, fault):
        loop = c.closed_loop(case1.plant, fault, case1.reference)
        copy = pickle.loads(pickle.dumps(loop))
        x0 = c.initial_state(loop, [1.0, 0.5, 0.0])
        assert np.array_equal(copy.dynamics(0.3, x0, []),
                              loop.dynamics(0.3, x0, [])), c.name
