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
    assert fig.axes[0].get_title() == 'short'


# -- the figures' layout ---------------------------------------------------------

def _drawn(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig).draw()
    return fig


def _boxes(fig, ax):
    """The area of `ax`, its axis labels and its tick labels (pixels)."""
    renderer = fig.canvas.get_renderer()
    return [ax.get_window_extent()] + [
        t.get_window_extent(renderer)
        for t in (ax.xaxis.label, ax.yaxis.label, *ax.get_xticklabels(),
                  *ax.get_yticklabels())
        if t.get_visible() and t.get_text()]


def _check_layout(fig):
    """Each y-label within its own axes' height and clear of the other
    axes; legends clear of every axes and its labels; the title centred
    over the axes it names."""
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        label = ax.yaxis.label.get_window_extent(renderer)
        box = ax.get_window_extent()
        assert label.y0 >= box.y0 - 1 and label.y1 <= box.y1 + 1, \
            ax.get_ylabel()
        for other in fig.axes:
            if other is not ax:
                for part in _boxes(fig, other):
                    assert not label.overlaps(part), ax.get_ylabel()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes
                                   if ax.get_legend() is not None]
    assert legends
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            for part in _boxes(fig, ax):
                assert not box.overlaps(part)
            for line in ax.lines:
                # the points drawn: those outside the axes are clipped
                xy = line.get_transform().transform(line.get_xydata())
                assert not box.count_contains(xy[_inside(ax.bbox, xy)]), \
                    line.get_label()


def _inside(box, xy):
    return ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
            & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1))


def _marker(ax):
    return [line for line in ax.lines if 't_1' in line.get_label()]


def test_comparison_figure_layout(short):
    fig = _drawn(short.figure())
    _check_layout(fig)
    top = fig.axes[0]
    title, box = top.title.get_window_extent(), top.get_window_extent()
    assert abs((title.x0 + title.x1) / 2 - (box.x0 + box.x1) / 2) < 2.0
    # a 2 s run of Case 1 ends before its fault: no marker
    assert not any(_marker(ax) for ax in fig.axes)


def test_comparison_figure_marks_the_fault(case1, case1_response):
    res = bl.Comparison(
        rows=(dict(name='paper', success=True, t_end=case1.t_final),),
        responses={'paper': case1_response}, title='Case 1')
    t1 = case1.fault.params['t1']
    for given, expected in ((None, t1), (7.5, 7.5)):
        fig = _drawn(res.figure(t1=given))
        _check_layout(fig)
        for ax in fig.axes:
            (marker,) = _marker(ax)
            assert list(marker.get_xdata()) == [expected, expected]
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert f'fault at $t_1$ = {expected:g} s' in labels


def test_bandwidth_sweep_figure_layout():
    rows = tuple(dict(law=law, bandwidth=w, parameter=p, max_abs_e=e,
                      rhs_evaluations=n, success=True)
                 for law, w, p, e, n in (
                     ('paper', 50.0, 0.02, 0.010, 1000),
                     ('paper', 100.0, 0.01, 0.012, 1500),
                     ('command-filtered', 50.0, 67.0, 0.10, 2000),
                     ('command-filtered', 100.0, 134.0, 0.07, 3000)))
    sweep = bl.BandwidthSweep(bandwidths=(50.0, 100.0), window=(2.0, 20.0),
                              rows=rows)
    _check_layout(_drawn(sweep.figure()))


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


def test_case1_variant_contenders_are_opt_in(case1):
    """The unknown-direction, barrier and RBF contenders: named, each the
    variant it says, on request only (CASE1_KEYS, which `compare --case 1`
    and the README's table run, is unchanged)."""
    d = case1.design
    assert not set(bl.CASE1_VARIANT_KEYS) & set(bl.CASE1_KEYS)
    assert len(bl.case1_contenders(d)) == 10
    nus, bar, rbf = bl.case1_contenders(
        d, only=list(reversed(bl.CASE1_VARIANT_KEYS)))   # listed in order
    assert [c.name for c in (nus, bar, rbf)] == [
        'Nussbaum (unknown direction)', 'barrier, k_b = 1.5', 'RBF networks']
    loops = {c.name: c.closed_loop(case1.plant, case1.fault,
                                   case1.reference) for c in (nus, bar, rbf)}
    states = loops[nus.name].state_labels
    assert 'zeta' in states and 'delta_hat' not in states
    assert nus.initial['zeta'] == 0.0
    assert bar.controller.params['k_b'] == bl.CASE1_OUTPUT_BOUND
    assert abs(float(case1.initial_state[0])) < bl.CASE1_OUTPUT_BOUND
    # networks, not the fuzzy systems: with θ = 1 a normalized fuzzy
    # basis sums to f^ = 1, the (unnormalized) RBF network does not
    assert [a.nstates for a in rbf.approximators] == [5, 25, 125]
    for a in rbf.approximators:
        u = np.zeros(a.ninputs)
        u[0] = 0.3
        assert abs(a.output(0.0, np.ones(a.nstates), u)[0] - 1.0) > 1e-3
    for c in (nus, bar, rbf):
        assert bl.has_kernels(loops[c.name]), c.name
    with pytest.raises(ValueError, match="output_bound"):
        bl.barrier_contender(d, 0.0)
    with pytest.raises(ValueError, match="gamma_zeta"):
        bl.nussbaum_contender(d, gamma_zeta=-1.0)


def test_case1_variants_run_in_compare(case1):
    """Each runs Case 1 to 20 s under the paper's fault on engine='numba'
    and tracks; the barrier keeps |e| below k_b."""
    pytest.importorskip('numba')
    variants = bl.case1_contenders(case1.design,
                                   only=bl.CASE1_VARIANT_KEYS)
    res = bl.compare_case(case1, variants, engine='numba', fine=False)
    for row in res.rows:
        assert row['success'], row['name']
        assert row['windows'][-1]['max_abs_e'] < 0.1, row['name']
    bar = res.responses['barrier, k_b = 1.5']
    e = bar.outputs[bar.output_labels.index('e')] if 'e' in \
        bar.output_labels else bar.outputs[bar.output_labels.index('y')] \
        - bar.outputs[bar.output_labels.index('yd')]
    assert np.abs(e).max() < bl.CASE1_OUTPUT_BOUND
