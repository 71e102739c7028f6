import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

matplotlib.use('Agg')

import adsc_control as ac
from adsc_control.figures import (CASE_FIGURES, FIGURES, fault_onset,
                                  make_figure)


CASE_OF = {k: case for case, ks in CASE_FIGURES.items() for k in ks}
#: The time plots of the cases with a fault (Cases 1 and 2).
FAULTY = [k for k in range(2, 15)]


def _drawn(fig):
    """`fig` drawn on an Agg canvas, so extents are in display pixels."""
    FigureCanvasAgg(fig).draw()
    return fig


def _is_twin(ax):
    """A twin axes (`twinx`): its y axis on the right."""
    return ax.yaxis.get_label_position() == 'right'


def _main_axes(fig):
    return [ax for ax in fig.axes if not _is_twin(ax)]


def _legends(fig):
    return [ax.get_legend() for ax in fig.axes
            if ax.get_legend() is not None] + list(fig.legends)


def _markers(ax):
    """The vertical lines of `ax` labelled as the fault onset t_1."""
    return [line for line in ax.lines if 't_1' in line.get_label()]


def _frame(fig, ax):
    """The boxes (display pixels) of `ax`: its area, its axis labels and
    every tick label it shows."""
    renderer = fig.canvas.get_renderer()
    boxes = [ax.get_window_extent()]
    for text in (ax.xaxis.label, ax.yaxis.label, *ax.get_xticklabels(),
                 *ax.get_yticklabels()):
        if text.get_visible() and text.get_text():
            boxes.append(text.get_window_extent(renderer))
    return boxes


def _display_points(line):
    """The points of `line` drawn, in display pixels, whatever its
    transform (an axvline's y is in axes coordinates): those outside its
    axes are clipped."""
    xy = line.get_transform().transform(line.get_xydata())
    box = line.axes.bbox
    return xy[(xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
              & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)]


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_figures_are_titled_and_labelled(number, responses):
    fig = make_figure(number, responses[CASE_OF[number]])
    assert fig.axes[0].get_title().startswith(f"Figure {number}.")
    for ax in fig.axes:
        if not _is_twin(ax):
            assert '(' in ax.get_xlabel() and ')' in ax.get_xlabel()
        assert '(' in ax.get_ylabel() and ax.get_ylabel().endswith(')')
        assert ax.lines


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_titles_are_centred_over_the_axes(number, responses):
    """Over the axes, not over the axes and their legend (as a figure's
    suptitle is, when the legend sits to the right)."""
    fig = _drawn(make_figure(number, responses[CASE_OF[number]]))
    top = fig.axes[0]
    assert top.get_title().startswith(f"Figure {number}.")
    title = top.title.get_window_extent()
    box = top.get_window_extent()
    assert abs((title.x0 + title.x1) / 2 - (box.x0 + box.x1) / 2) < 2.0
    assert title.y0 >= box.y1 - 1.0


def test_every_paper_figure_has_a_function():
    assert sorted(FIGURES) == list(range(1, 18))
    assert sorted(k for ks in CASE_FIGURES.values() for k in ks) == list(
        range(1, 18))


def test_make_figure_rejects_unknown_number():
    with pytest.raises(ValueError, match="number must be 1..17; got 18"):
        make_figure(18)


# -- the fault onset -----------------------------------------------------------

def test_fault_onset_is_read_from_the_run(responses):
    for case in (1, 2):
        t1 = ac.paper_case(case).fault.params['t1']
        assert fault_onset(responses[case]) == t1
    # Case 3 is fault-free by default: ρ = 1 and v = u throughout
    assert fault_onset(responses[3]) is None


def test_fault_onset_takes_the_runs_t1():
    resp = ac.paper_case(2).simulate(params={'t1': 8.25})
    assert fault_onset(resp) == 8.25
    fig = make_figure(9, resp)
    (marker,) = _markers(fig.axes[0])
    assert list(marker.get_xdata()) == [8.25, 8.25]


@pytest.mark.parametrize("number", FAULTY)
def test_fault_onset_is_marked_on_every_time_plot(number, responses):
    case = CASE_OF[number]
    t1 = ac.paper_case(case).fault.params['t1']
    fig = make_figure(number, responses[case])
    for ax in _main_axes(fig):
        (marker,) = _markers(ax)
        assert list(marker.get_xdata()) == [t1, t1]
        assert f'{t1:g} s' in marker.get_label()
        # the marker is in the legend, which says what it is
        labels = [t.get_text() for legend in _legends(fig)
                  for t in legend.get_texts()]
        assert marker.get_label() in labels


@pytest.mark.parametrize("number", [15, 16, 17])
def test_a_fault_free_run_has_no_marker(number, responses):
    fig = make_figure(number, responses[3])
    assert not any(_markers(ax) for ax in fig.axes)


@pytest.mark.parametrize("number", [15, 16, 17])
def test_case_3_with_a_fault_is_marked(number):
    case = ac.paper_case(3, fault=True, t_final=8.0)
    fig = make_figure(number, case.simulate())
    for ax in _main_axes(fig):
        (marker,) = _markers(ax)
        assert list(marker.get_xdata()) == [case.fault.params['t1']] * 2


def test_an_explicit_t1_is_marked(responses):
    fig = make_figure(3, responses[1], t1=7.5)
    (marker,) = _markers(fig.axes[0])
    assert list(marker.get_xdata()) == [7.5, 7.5]


# -- legends -------------------------------------------------------------------

@pytest.mark.parametrize("number", sorted(FIGURES))
def test_legends_hide_no_data(number, responses):
    """No plotted point lies under a legend (Figure 7's legend used to
    cover the δ3 peak near t = 17 s), and no legend overlaps an axes, its
    tick labels or its axis labels."""
    fig = _drawn(make_figure(number, responses[CASE_OF[number]]))
    legends = _legends(fig)
    assert legends
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            for part in _frame(fig, ax):
                assert not box.overlaps(part), (
                    f"figure {number}: a legend overlaps an axes or its "
                    f"labels")
            for line in ax.lines:
                xy = _display_points(line)
                under = ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1)
                         & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1))
                assert not under.any(), (
                    f"figure {number}: legend covers {under.sum()} points "
                    f"of {line.get_label()}")


def test_figure_7_legend_clear_of_the_delta_peak(responses):
    fig = _drawn(make_figure(7, responses[1]))
    (ax,) = fig.axes
    delta = ax.lines[0].get_xydata()           # δ3 = 1/ρ
    peak = delta[(delta[:, 0] > 16) & (delta[:, 0] < 18)]
    peak = peak[peak[:, 1] > 0.5 * peak[:, 1].max()]
    assert peak[:, 1].max() > 15               # the peak near t = 17 s
    box = ax.get_legend().get_window_extent()
    assert not box.count_contains(ax.transData.transform(peak))


# -- the control figures ---------------------------------------------------------

@pytest.mark.parametrize("number, case", [(8, 1), (14, 2), (17, 3)])
def test_control_figures_add_the_view_after_1_s(number, case, responses):
    fig = make_figure(number, responses[case])
    top, bottom = fig.axes
    t = responses[case].time
    assert top.lines[0].get_xdata()[0] == t[0]
    assert bottom.get_xlim()[0] == 1.0
    assert bottom.get_xlim()[1] == pytest.approx(t[-1])
    assert bottom.lines[0].get_xdata().min() >= 1.0
    for ax in (top, bottom):
        assert ax.get_xlabel() == 'time t (s)'
    unit = {1: 'dimensionless', 2: 'V', 3: 'model input units'}[case]
    assert top.get_ylabel().endswith(f'({unit})')
    assert bottom.get_ylabel() == top.get_ylabel()


def _texts(fig):
    return ' '.join([t.get_text() for t in fig.texts] + [
        ax.get_title() for ax in fig.axes] + [
        t.get_text() for ax in fig.axes for t in ax.texts])


def test_figure_17_says_u_s_is_not_a_rudder_angle(responses):
    resp = responses[3]
    fig = make_figure(17, resp)
    u = np.asarray(resp.outputs[resp.output_labels.index('u')])
    # values no rudder (nor any angle) takes: the axis must not say deg
    assert np.abs(u).max() > 360
    for ax in fig.axes:
        label = ax.get_ylabel()
        assert 'deg' not in label and 'rudder' not in label
        assert label.startswith('command $u_s$')
    note = _texts(fig)
    assert 'not a physical rudder angle' in note
    assert r'\alpha_2/b_0' in note and 'initial transient' in note
    assert 'deg/s$^2$' in note             # the unit b0 u_s has
    assert f"{np.abs(u[resp.time < 1]).max():.1e}" in note
    assert f"{np.abs(u[resp.time >= 1]).max():.1e}" in note


# -- f̂_2 at its own scale (figures 5 and 11) --------------------------------------

@pytest.mark.parametrize("number, case", [(5, 1), (11, 2)])
def test_f2_hat_has_its_own_scale(number, case, responses):
    resp = responses[case]
    f = np.asarray(resp.outputs[resp.output_labels.index('f2')])
    f_hat = np.asarray(resp.outputs[resp.output_labels.index('f2_hat')])
    fig = _drawn(make_figure(number, resp))
    main, twin = _main_axes(fig)[0], [ax for ax in fig.axes if _is_twin(ax)]
    (twin,) = twin
    assert twin.get_position().bounds == pytest.approx(
        main.get_position().bounds)
    # the twin draws f̂_2 itself, and its ylabel says so, with a unit
    (line,) = twin.lines
    assert np.array_equal(line.get_ydata(), f_hat)
    assert r'\hat f_2' in twin.get_ylabel() and 'own scale' in \
        twin.get_ylabel()
    # its own scale: f̂_2 spans most of the twin's axis, a sliver of f_2's
    lo, hi = twin.get_ylim()
    span = f_hat.max() - f_hat.min()
    assert span > 0.5 * (hi - lo)
    main_lo, main_hi = main.get_ylim()
    assert span < 0.2 * (main_hi - main_lo)
    assert f.max() - f.min() > 0.8 * (main_hi - main_lo)
    # the caption says what f̂_2 learns and how small it stays
    note = _texts(fig)
    assert 'learns' in note and r'\Phi_2\xi_2S_2' in note
    assert f"{np.abs(f_hat).max():.2g}" in note
    assert f"{np.abs(f).max():.3g}" in note
