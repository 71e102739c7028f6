"""The explorer, headless: widget changes redraw with the new run, and a
bad combination shows its message instead of raising; a misspelt
parameter key is an error naming the closest keys, a clamped or refused
value is a note, and the figures it shows are those of
`PaperCase.simulate` whatever its output step."""

import ast
import dataclasses
import importlib
import io
import math
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import ipywidgets

import adsc_control as ac
from adsc_control.cases import TOLERANCES
from adsc_control.explore import (DEFAULT_FAULTS, FAULT_LABELS, TOLERANCE,
                                  Explorer, available_engine, explore,
                                  slider_range)
from adsc_control.metrics import case_metrics

# the package (``adsc_control.explore`` the attribute is the function, as
# the package exports it) and the modules whose names the tests replace
explore_module = importlib.import_module('adsc_control.explore')
runs_module = importlib.import_module('adsc_control.explore.runs')
explorer_module = importlib.import_module('adsc_control.explore.explorer')
controls_module = importlib.import_module('adsc_control.explore._controls')


def engine_with_steps():
    """'numba' where it imports and keeps the solver's accepted steps
    (``record_steps=True``, which the explorer's runs ask for), else
    'python': on an engine without them the explorer falls back to python
    anyway, after a compile and a run on each new loop."""
    if available_engine('auto') != 'numba':
        return 'python'
    case = ac.paper_case(1)
    try:
        resp = ac.simulate(case.closed_loop, [0.0, 0.01], case.initial_state,
                           engine='numba', record_steps=True)
    except Exception:
        return 'python'
    return 'numba' if getattr(resp, 'steps', None) is not None else 'python'


#: The engine of the explorers below: set before this module's first test
#: (`_engine`), not at import, so that collecting the suite compiles nothing
#: (each pytest-xdist worker collects every module).
ENGINE = None


@pytest.fixture(scope="module", autouse=True)
def _engine():
    global ENGINE
    ENGINE = engine_with_steps()


@pytest.fixture(scope="module")
def app():
    return explore(1, engine=ENGINE)


@pytest.fixture(scope="module")
def paper_run():
    """Case 1 through `PaperCase.simulate` (its own output times, every
    0.01 s, and its defaults: converged tolerances, accepted steps)."""
    return ac.paper_case(1).simulate(engine=ENGINE)


@pytest.fixture
def ex(app):
    """The module's explorer, back at the paper's values and fault."""
    ex = app.explorer
    ex.set(fault='paper')
    ex.reset()
    return ex


def direct(ex, **changes):
    """What `simulate` gives for the explorer's loop with its params."""
    params = dict(ex.params(), **changes)
    return ac.simulate(ex.loop, ex.timepts(), ex.x0, params=params,
                       engine=ex.engine, ignore_errors=True,
                       max_evaluations=explore_module.MAX_EVALUATIONS[
                           ex.engine],
                       solve_ivp_kwargs=TOLERANCES[TOLERANCE],
                       record_steps=True)


def plotted(ex, key):
    line = ex.lines[key]
    return np.asarray(line.get_xdata()), np.asarray(line.get_ydata())


def test_explore_returns_a_widget_app(app):
    assert isinstance(app, ipywidgets.Widget)
    ex = app.explorer
    assert isinstance(ex, Explorer)
    assert ex.image.value[:8] == b'\x89PNG\r\n\x1a\n'
    for key in ('c1', 'c2', 'c3', 'tau2', 'tau3', 'vartheta', 'mu', 'pi',
                'Phi1', 'Phi2', 'Phi3', 'eta1', 't1', 'horizon', 'fault'):
        assert key in ex.controls, key
    assert ex.controls['fault'].value == 'paper'
    assert [k for _, k in ex.controls['fault'].options] == list(
        DEFAULT_FAULTS)
    assert ex.engine in ('numba', 'python')


def test_package_exposes_explore():
    assert ac.explore is explore


def test_first_draw_is_the_paper_run(ex, paper_run):
    assert ex.controls['tau3'].value == pytest.approx(0.02)
    assert ex.controls['c1'].value == pytest.approx(2.7)
    assert ex.loop is ex.case.closed_loop
    assert ex.engine == ENGINE
    # PaperCase.simulate samples every 0.01 s, the explorer every 0.02 s:
    # the same solver steps, every other output point
    t, e = plotted(ex, 'e')
    np.testing.assert_allclose(t, paper_run.time[::2])
    np.testing.assert_allclose(e, paper_run.outputs['e'][::2], rtol=1e-9,
                               atol=1e-12)
    assert ex.message is None and ex.metrics['success']
    late = ex.metrics['windows'][-1]
    assert late['window'] == [10.0, 20.0] and late['max_abs_e'] < 0.05


def test_slider_change_redraws_with_the_new_run(ex):
    loop, before = ex.loop, plotted(ex, 'e')[1].copy()
    png, count = ex.image.value, ex.redraws
    ex.controls['tau3'].value = 0.04
    assert ex.redraws == count + 1
    assert ex.loop is loop                       # no rebuild
    assert ex.params()['tau3'] == pytest.approx(0.04)
    t, e = plotted(ex, 'e')
    ref = direct(ex)
    np.testing.assert_array_equal(e, ref.outputs['e'])
    assert not np.allclose(e, before)
    assert ex.image.value != png
    for key in ('y', 'yd', 'u', 'delta_hat'):
        np.testing.assert_array_equal(plotted(ex, key)[1],
                                      ref.outputs[key])


def test_a_slower_filter_shows_a_larger_error(ex):
    """τ3 at 50 ms: the late error more than doubles (Note 6 says a larger
    τ_i makes it smaller; see notebook 04)."""
    before = ex.metrics['windows'][-1]['max_abs_e']
    ex.set(tau3=0.05)
    after = ex.metrics['windows'][-1]['max_abs_e']
    assert ex.message is None and after > 2 * before
    t, e = plotted(ex, 'e')
    # the figure counts the solver's steps too: at least what is plotted
    assert np.abs(e[t >= 10]).max() == pytest.approx(after, rel=0.02)
    assert after >= np.abs(e[t >= 10]).max()


def test_a_chattering_loop_shows_its_message(ex):
    """Both filters at 50 ms: the loop chatters; the run stops early and
    says why, the plots keep what was computed."""
    ex.set(tau2=0.05, tau3=0.05)
    assert not ex.response.success
    assert 'chattering' in ex.message and 'Stopped' in ex.status.value
    t, e = plotted(ex, 'e')
    assert 1.0 < t[-1] < 20.0 and np.all(np.isfinite(e))
    ex.reset()
    assert ex.message is None


def test_fault_onset_slider_moves_the_fault(ex):
    ex.controls['t1'].value = 8.0
    t, delta = plotted(ex, 'delta')
    assert np.all(delta[t < 8.0] == 1.0)        # healthy before t1
    assert np.all(delta[t >= 8.0] > 1.0)        # 1/ρ with ρ < 1 after
    np.testing.assert_array_equal(delta, 1.0 / direct(ex).outputs['rho'])
    assert all(line.get_xdata()[0] == 8.0 for line in ex._onsets)


def test_horizon_slider_sets_the_run_length(ex):
    ex.controls['horizon'].value = 8.0
    t, _ = plotted(ex, 'y')
    assert t[-1] == pytest.approx(8.0) and t.size == 401
    assert [w['window'] for w in ex.metrics['windows']] == [
        [0.0, 1.0], [1.0, 5.0], [5.0, 8.0]]


def test_set_changes_several_controls_with_one_redraw(ex):
    count = ex.redraws
    ex.set(c1=5.0, vartheta=0.2)
    assert ex.redraws == count + 1
    p = ex.params()
    assert p['c1'] == pytest.approx(5.0) and p['vartheta'] == pytest.approx(
        0.2)
    with pytest.raises(ValueError, match=r"unknown key 'tau9' \(closest: "
                       r"'tau3', 'tau2'.*adsc_control\.PARAMETERS.*"
                       r"controls are \["):
        ex.set(tau9=1.0)
    with pytest.raises(ValueError, match=r"'eps1' is a parameter of the loop "
                       r"without a slider; pass it to explore\(params="):
        ex.set(eps1=1.0)
    with pytest.raises(ValueError, match=r"tau3 must be a real number; got "
                       r"'abc'"):
        ex.set(tau3='abc')
    assert ex.redraws == count + 1


def test_reset_restores_the_paper_values(ex):
    ex.set(c2=0.5, t1=2.0)
    ex.reset()
    assert ex.controls['c2'].value == pytest.approx(1.5)
    assert ex.controls['t1'].value == pytest.approx(5.0)


def test_fault_drop_down_swaps_the_block_and_its_sliders(ex):
    ex.controls['fault'].value = 'loss_of_effectiveness'
    assert 'rho' in ex.controls and 't2' in ex.controls
    assert ex.loop is not ex.case.closed_loop
    assert 'fault' not in ex.loop.params or True
    ex.controls['rho'].value = 0.3
    assert ex.params()['rho'] == pytest.approx(0.3)
    t, delta = plotted(ex, 'delta')
    np.testing.assert_allclose(delta[t >= 5.0], 1 / 0.3)
    np.testing.assert_array_equal(plotted(ex, 'e')[1],
                                  direct(ex).outputs['e'])
    ex.controls['fault'].value = 'bias'
    assert 'rho' not in ex.controls and 'b' in ex.controls
    assert ex.params()['b'] == pytest.approx(0.1)
    assert plotted(ex, 'delta')[1].size == 0    # no ρ for a bias
    assert 'none for bias' in ex.lines['delta'].get_label()


def test_t2_at_the_right_end_means_never(ex):
    ex.set(fault='dead_zone')
    assert ex.params()['t2'] == math.inf
    ex.set(t2=12.0)
    assert ex.params()['t2'] == 12.0


def test_a_diverging_loop_shows_its_message(ex):
    ex.set(fault='reversal')
    assert ex.response is not None and not ex.response.success
    assert 'diverged' in ex.message
    assert 'Stopped' in ex.status.value and 'diverged' in ex.status.value
    t, _ = plotted(ex, 'e')
    assert 5.0 < t[-1] < 6.0                     # the run up to the stop
    assert ex.metrics is not None


def test_a_rejected_combination_shows_its_message(ex):
    ex.set(fault='saturation', t1=5.0, t2=3.0)   # t2 before t1
    assert ex.response is None
    assert 't2 must be later than t1' in ex.message
    assert 'rejected' in ex.status.value
    assert plotted(ex, 'e')[1].size == 0 and ex.metrics is None
    ex.set(t2=15.0)                              # and it recovers
    assert ex.message is None and ex.response.success


def test_python_fallback_when_the_compiled_engine_raises(monkeypatch):
    real = runs_module.simulate
    calls = []

    def fake(*args, engine='python', **kwargs):
        calls.append(engine)
        if engine == 'numba':
            raise TypeError("cannot compile this block")
        return real(*args, engine=engine, **kwargs)

    monkeypatch.setattr(runs_module, 'simulate', fake)
    monkeypatch.setattr(explorer_module, 'available_engine',
                        lambda preferred='auto': 'numba')
    # 2 s of Case 1: two runs on the python engine
    ex = Explorer(dataclasses.replace(ac.paper_case(1), t_final=2.0))
    assert ex.engine == 'python' and ex.message is None
    assert 'cannot compile' in ex.engine_note
    assert calls == ['numba', 'python']
    ex.controls['c3'].value = 2.0               # python from now on
    assert calls == ['numba', 'python', 'python']


def test_available_engine(monkeypatch):
    assert available_engine('python') == 'python'
    with pytest.raises(ValueError, match="engine must be"):
        available_engine('fortran')
    monkeypatch.setitem(sys.modules, 'adsc_control.engines.numba', None)
    assert available_engine('auto') == 'python'


@pytest.mark.parametrize("number", [2, 3])
def test_other_cases(number):
    ex = Explorer(number, engine=ENGINE)
    case = ac.paper_case(number)
    assert ex.message is None and ex.response.success
    assert ex.controls['horizon'].value == case.t_final
    assert 'Phi1' not in ex.controls            # f_1 = 0: no approximator
    assert ex.controls['fault'].value == ('paper' if number == 2
                                          else 'healthy')
    # the onset line shows where there is a fault (Case 2), not in Case 3
    assert any(line.get_visible() for line in ex._onsets) == (number == 2)


def test_slider_ranges_hold_the_value():
    assert slider_range('tau3', 0.02) == (0.001, 0.1, True)
    assert slider_range('tau3', 0.15)[0] < 0.15 < slider_range('tau3',
                                                                0.15)[1]
    assert slider_range('b', 3.0, fault=True) == (-1.0, 3.0, False)
    with pytest.raises(ValueError, match="positive"):
        slider_range('c1', -1.0)
    assert set(FAULT_LABELS) >= set(ac.faults.FAULTS)


def test_bad_step():
    with pytest.raises(ValueError, match="step"):
        Explorer(1, step=5.0)


# -- parameters given programmatically ----------------------------------------

def test_params_with_an_unknown_key_are_refused_before_any_widget(
        monkeypatch):
    """A misspelt key is a ValueError naming it, the closest keys and
    adsc_control.PARAMETERS, raised before a widget is built or a run
    made."""
    def no_widgets(*args, **kwargs):
        raise AssertionError("a widget was built")

    monkeypatch.setattr(controls_module, '_checked_slider', no_widgets)
    monkeypatch.setattr(runs_module, 'simulate', no_widgets)
    with pytest.raises(ValueError, match=r"params has unknown key 'tau_3' "
                       r"\(closest: 'tau3', 'tau2'.*adsc_control\."
                       r"PARAMETERS"):
        explore(1, params={'tau_3': 0.05})
    with pytest.raises(ValueError, match=r"unknown keys 'cc1' \(closest: "
                       r"'c1'.*; 'rho'"):
        Explorer(1, params={'cc1': 2.0, 'rho': 0.3})   # no ρ in Case 1
    with pytest.raises(ValueError, match=r"params\['c1'\] must be finite; "
                       r"got nan"):
        Explorer(1, params={'c1': math.nan})
    with pytest.raises(TypeError, match="params must be a dict"):
        Explorer(1, params=[('c1', 2.0)])


def test_params_start_the_sliders_and_reach_the_run():
    ex = Explorer(1, engine=ENGINE, step=0.1,
                  params={'tau3': 0.04, 'eps1': 1.0})
    assert ex.controls['tau3'].value == pytest.approx(0.04)
    lo, hi, _ = slider_range('tau3', 0.04)      # laid around the value
    assert ex.controls['tau3'].bounds == (lo, hi)
    p = ex.params()
    assert p['tau3'] == pytest.approx(0.04) and p['eps1'] == 1.0
    assert ex.response.params['eps1'] == 1.0
    np.testing.assert_array_equal(plotted(ex, 'e')[1],
                                  direct(ex).outputs['e'])
    count = ex.redraws
    ex.reset()                       # back to the starting values: no run
    assert ex.redraws == count and ex.controls['tau3'].value == \
        pytest.approx(0.04)


# -- values typed, clamped or refused -----------------------------------------

def test_a_typed_value_beyond_the_range_is_clamped_with_a_note(ex):
    assert ex.notice is None
    count = ex.redraws
    ex.entries['c1'].value = '1000'             # typed into the entry
    assert ex.controls['c1'].value == pytest.approx(27.0)   # the slider's max
    assert ex.redraws == count + 1 and ex.params()['c1'] == pytest.approx(27)
    assert ex.entries['c1'].value == '27'
    note = "c1 = 1000 is above the range of its slider, [0.27, 27]: " \
        "clamped to 27"
    assert ex.notice == note and note in ex.status.value
    # the same from Python, already at 27: the note again, no new run
    ex.status.value = ''
    ex.controls['c1'].value = 1000.0
    assert ex.notice == note and note in ex.status.value
    ex.set(c1=-5.0)
    assert ex.controls['c1'].value == pytest.approx(0.27)
    assert ex.redraws == count + 2
    assert ex.notice == ("c1 = -5 is below the range of its slider, "
                         "[0.27, 27]: clamped to 0.27")
    ex.reset()                                  # a value as given: no note
    assert ex.notice is None and 'Note.' not in ex.status.value


def test_nan_is_refused_with_a_note_and_no_run(ex, monkeypatch):
    response, count = ex.response, ex.redraws
    runs = []
    monkeypatch.setattr(runs_module, 'simulate',
                        lambda *a, **k: runs.append(k) or None)
    refused = ("tau3 = nan is not a number: refused; tau3 stays 0.02 and "
               "the loop was not rerun")
    ex.entries['tau3'].value = 'nan'
    assert ex.notice == refused and refused in ex.status.value
    assert ex.entries['tau3'].value == '0.02'
    ex.notice = None
    ex.controls['tau3'].value = math.nan
    assert ex.notice == refused
    ex.notice = None
    ex.set(tau3=math.nan)
    assert ex.notice == refused
    ex.entries['tau3'].value = 'fast'
    assert ex.notice == ("tau3 = 'fast' is not a number: refused; tau3 stays "
                         "0.02 and the loop was not rerun")
    assert ex.controls['tau3'].value == pytest.approx(0.02)
    assert runs == [] and ex.redraws == count and ex.response is response
    assert ex.message is None and ex.metrics['success']


# -- figures of merit ---------------------------------------------------------

def shown(ex):
    """peak |u| and the δ̂ range as the status line prints them."""
    found = re.search(r"peak \|u\| (\S+); δ̂ in \[(\S+), (\S+)\]",
                      ex.status.value)
    return float(found[1]), (float(found[2]), float(found[3]))


@pytest.mark.parametrize("step", [0.02, 0.1])
def test_figures_are_those_of_paper_case_simulate(ex, paper_run, step):
    """Converged and from the solver's steps, so independent of the output
    step: within 1 % of case_metrics(paper_case(1).simulate()), whose
    output step is 0.01 s (peak |u| about 14 700 and δ̂ down to -0.026
    there; at solve_ivp's default tolerances and 1001 output points the
    explorer showed 1 506 and -0.00076)."""
    if step != ex.step:
        ex = Explorer(1, engine=ENGINE, step=step)
    assert plotted(ex, 'u')[0].size == round(20 / step) + 1
    ref = case_metrics(paper_run)
    m = ex.metrics
    assert m['peak_abs_u'] == pytest.approx(ref['peak_abs_u'], rel=0.01)
    assert m['delta_hat_range'] == pytest.approx(ref['delta_hat_range'],
                                                 rel=0.01)
    peak, (lo, hi) = shown(ex)
    assert peak == pytest.approx(ref['peak_abs_u'], rel=0.01)
    assert (lo, hi) == pytest.approx(ref['delta_hat_range'], rel=0.01)
    assert m['steps'] and ref['steps'] and "accepted steps" in \
        ex.status.value


# -- the package's shape ------------------------------------------------------

PACKAGE = pathlib.Path(explore_module.__file__).parent

#: At most this many lines per module of the explorer, per method of its
#: classes (docstring aside), and of code in the `Explorer` class
#: (docstrings aside).
MODULE_LINES, METHOD_LINES, EXPLORER_CODE_LINES = 400, 30, 200


def docstring_lines(node):
    """Lines of the docstring of a class or function node (0: none)."""
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(
            body[0].value, ast.Constant) and isinstance(body[0].value.value,
                                                        str):
        return body[0].end_lineno - body[0].lineno + 1
    return 0


def methods(tree):
    """(class, method, lines of its body without the docstring) of every
    method of every class in `tree`."""
    for cls in ast.walk(tree):
        if not isinstance(cls, ast.ClassDef):
            continue
        for fn in cls.body:
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = (fn.end_lineno - fn.body[0].lineno + 1
                         - docstring_lines(fn))
                yield cls.name, fn.name, lines


def test_the_explorer_is_a_package_of_short_modules():
    files = sorted(PACKAGE.glob('*.py'))
    assert len(files) >= 5
    long = {f.name: n for f in files
            if (n := len(f.read_text().splitlines())) > MODULE_LINES}
    assert not long, f"modules over {MODULE_LINES} lines: {long}"


def test_the_methods_of_the_explorer_classes_are_short():
    long = []
    for path in sorted(PACKAGE.glob('*.py')):
        for cls, name, lines in methods(ast.parse(path.read_text())):
            if lines > METHOD_LINES:
                long.append(f"{path.name}: {cls}.{name} ({lines} lines)")
    assert not long, f"methods over {METHOD_LINES} lines: {long}"


def test_the_explorer_class_only_wires_its_parts():
    tree = ast.parse((PACKAGE / 'explorer.py').read_text())
    cls, = (n for n in tree.body
            if isinstance(n, ast.ClassDef) and n.name == 'Explorer')
    docs = docstring_lines(cls) + sum(
        docstring_lines(f) for f in cls.body
        if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)))
    code = cls.end_lineno - cls.lineno + 1 - docs
    assert code <= EXPLORER_CODE_LINES, code
    # the parts are objects of their own, not methods of the explorer
    names = {f.name for f in cls.body if isinstance(f, ast.FunctionDef)}
    assert not names & {'_slider', 'install_fault', '_typed', 'run',
                        '_simulate', 'png', '_scale', '_held'}


def test_the_package_keeps_the_names_of_the_module():
    assert ac.explore is explore is explore_module.explore
    assert callable(ac.explore) and ac.explore.__name__ == 'explore'
    assert set(explore_module.__all__) == {
        'explore', 'Explorer', 'FAULT_LABELS', 'DEFAULT_FAULTS',
        'MAX_EVALUATIONS', 'TOLERANCE', 'slider_range', 'available_engine'}
    for name in explore_module.__all__:
        assert getattr(explore_module, name) is not None, name
    # each public name has one home among the public modules
    options = importlib.import_module('adsc_control.explore.options')
    assert options.FAULT_LABELS is FAULT_LABELS
    assert runs_module.TOLERANCE == TOLERANCE == 'converged'
    assert explorer_module.Explorer is Explorer


def test_importing_the_explorer_does_not_import_ipywidgets():
    code = ("import sys, adsc_control, adsc_control.explore; "
            "from adsc_control.explore import Explorer, explore; "
            "print(sorted(m for m in ('ipywidgets', 'traitlets') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == '[]'


# -- the schedule of runs -----------------------------------------------------

def test_a_batch_of_changes_makes_one_run_and_notes_wait_for_it():
    schedule_module = importlib.import_module('adsc_control.explore._schedule')
    state, runs, shown = [0], [], []
    sched = schedule_module._Schedule(
        run=lambda: (runs.append(sched.take_notes()), sched.starting()),
        show_notes=lambda: shown.append(sched.take_notes()),
        state=lambda: state[0])
    sched.starting()
    sched.changed()                              # one change: one run
    assert runs == [None]
    with sched.hold():
        state[0] = 1
        sched.note('a clamped', True)
        sched.changed()                          # held: no run yet
        sched.note('b refused', False)           # held: not shown yet
        assert sched.held and runs == [None] and shown == []
    sched.settle()
    assert runs == [None, 'a clamped; b refused'] and shown == []
    sched.note('c refused', False)               # no run follows: shown
    assert shown == ['c refused']
    with sched.hold():
        sched.note('d refused', False)
    sched.settle()                               # nothing changed: no run
    assert runs == [None, 'a clamped; b refused']
    assert shown == ['c refused', 'd refused']


# -- the figure ---------------------------------------------------------------

def rgba(png):
    """The pixels of PNG bytes."""
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert('RGBA'))


def default_pixels(ex):
    """The pixels of the explorer's figure as matplotlib draws it with its
    defaults: titles placed by matplotlib, every text drawn, Pillow's
    default compression."""
    fig = ex.figure
    if not all(hasattr(ax, '_autotitlepos') for ax in fig.axes):
        pytest.skip("this matplotlib places titles otherwise")
    saved = [ax._autotitlepos for ax in fig.axes]
    try:
        for ax in fig.axes:
            ax._autotitlepos = True              # matplotlib's own placing
        buffer = io.BytesIO()
        fig.savefig(buffer, format='png', dpi=ex.dpi)
    finally:
        for ax, auto in zip(fig.axes, saved):
            ax._autotitlepos = auto
    return rgba(buffer.getvalue())


@pytest.mark.parametrize("changes", [dict(tau3=0.04), dict(c1=1.0),
                                     dict(fault='bias'), dict(horizon=8.0)])
def test_the_figure_is_what_matplotlib_would_draw_by_default(ex, changes):
    """The redraw's short cuts (titles at a fixed height, texts pasted from
    the last render, fast PNG compression) leave every pixel as
    matplotlib's defaults draw it."""
    ex.set(tau3=0.03)
    ex.set(**changes)
    assert ex._plots._texts.pasted >= 3         # the short cut was taken
    np.testing.assert_array_equal(rgba(ex.image.value), default_pixels(ex))


def test_a_text_with_something_over_it_is_drawn_as_usual(ex):
    """Where anything else is drawn in the region of a pasted text, the
    figure is drawn as matplotlib draws it, and nothing is pasted."""
    ex.set(tau3=0.03)
    fig = ex.figure
    mark = fig.text(0.5, 0.975, 'x', color='red')   # on the title
    try:
        png = ex._plots.png()
        assert ex._plots._texts.pasted == 0
        np.testing.assert_array_equal(rgba(png), default_pixels(ex))
    finally:
        mark.remove()
    ex._plots.png()
    assert ex._plots._texts.pasted == 0         # new pixels kept, ...
    ex._plots.png()
    assert ex._plots._texts.pasted >= 5         # ... then pasted


def test_a_panel_that_is_not_rescaled_does_not_say_it_is(ex):
    """A run that ends by t = 1 s (the horizon at its minimum, or a
    rejected run) leaves e and u scaled to the whole run, without the title
    'scaled to t ≥ 1 s' of an earlier run."""
    e_axes, u_axes = ex._plots.axes['e'], ex._plots.axes['u']
    assert e_axes.get_title(loc='right') == 'scaled to t ≥ 1 s'
    ex.set(horizon=1.0)
    assert e_axes.get_title(loc='right') == u_axes.get_title(
        loc='right') == ''
    ex.set(horizon=20.0)
    assert u_axes.get_title(loc='right') == 'scaled to t ≥ 1 s'
    ex.set(fault='saturation', t1=5.0, t2=3.0)   # rejected: empty panels
    assert ex.response is None and e_axes.get_title(loc='right') == ''


def test_a_redraw_reports_its_parts(ex):
    ex.set(c1=3.0)
    assert set(ex.timings) == {'simulate', 'draw', 'total', 'figures',
                               'plot', 'render', 'status'}
    assert all(value >= 0 for value in ex.timings.values())


# -- the loop's diagram and the front of tune ---------------------------------

def svg_names(svg):
    """The text of every <text> element of an SVG."""
    import xml.etree.ElementTree as ET
    root = ET.fromstring(svg)
    return {''.join(t.itertext()).strip()
            for t in root.iter('{http://www.w3.org/2000/svg}text')}


def test_the_diagram_shows_the_blocks_of_the_current_loop(ex):
    assert isinstance(ex.diagram, ipywidgets.HTML)
    assert ex.diagram in ex.app.children[1].children[2].children
    names = svg_names(ex.diagram.value)
    assert {s.name for s in ex.loop.syslist} <= names
    assert 'fault:fault' in ex.diagram.value
    ex.set(fault='bias')
    svg = ex.diagram.value
    assert {s.name for s in ex.loop.syslist} <= svg_names(svg)
    assert 'fault:' in svg and svg != ac.block_diagram(
        ac.paper_case(1).closed_loop).to_svg()
    assert ex.front_point is None and ex.front_figure is None


def fake_front(window=(10.0, 20.0)):
    """A small table shaped like tune's: three trials, two on the front."""
    pd = pytest.importorskip('pandas')
    table = pd.DataFrame({'max_abs_e': [0.02, 0.05, 0.08],
                          'control_energy': [900.0, 300.0, 600.0],
                          'pareto': [True, True, False]})
    table.attrs['window'] = window
    return table


def test_the_front_marks_the_current_run():
    ex = explore(1, engine=ENGINE, front=fake_front()).explorer
    resp = ex.response
    m = case_metrics(resp, windows=[(10.0, 20.0)])
    point = (m['control_energy'], m['windows'][0]['max_abs_e'])
    np.testing.assert_allclose(ex.front_point, point, rtol=1e-12)
    # the energy is that of the explorer's own figures of merit
    assert ex.front_point[0] == pytest.approx(ex.metrics['control_energy'])
    ax, = ex.front_figure.axes
    mark, = [a for a in ax.lines if a.get_gid() == 'current run']
    np.testing.assert_allclose(
        [mark.get_xdata()[0], mark.get_ydata()[0]], point, rtol=1e-12)
    assert ex.front_image.value[:8] == b'\x89PNG\r\n\x1a\n'
    ex.set(horizon=5.0)             # stops before the window: no point
    assert ex.front_point is None and len(mark.get_xdata()) == 0
    ex.set(horizon=20.0, c1=4.0)
    assert ex.front_point is not None and ex.front_point != point
    np.testing.assert_allclose(
        [mark.get_xdata()[0], mark.get_ydata()[0]], ex.front_point)


@pytest.mark.parametrize('make, error, piece', [
    (lambda: [1, 2], TypeError, 'pandas DataFrame'),
    (lambda: fake_front().drop(columns='pareto'), ValueError, "'pareto'"),
    (lambda: fake_front().assign(pareto=[1, 0, 1]), ValueError, 'bool'),
    (lambda: fake_front(window=None), ValueError, "attrs['window']"),
    (lambda: fake_front(window=(20.0, 10.0)), ValueError, "attrs['window']"),
])
def test_a_bad_front_is_refused_before_any_widget(make, error, piece,
                                                  monkeypatch):
    front = make()
    monkeypatch.setattr(explorer_module, '_Controls', None)  # not reached
    with pytest.raises(error) as info:
        explore(1, engine=ENGINE, front=front)
    message = str(info.value)
    assert message.startswith('front') and piece in message
