"""An interactive explorer of a paper case, for Jupyter.

``explore(case=1)`` returns an ipywidgets app: sliders for the design
parameters c_i, τ_i, ϑ, μ, π, Φ_i and η_i, a drop-down of fault blocks
with sliders for that fault's own parameters, the fault onset t1 and the
horizon; four plots (y and y_d, the tracking error e, the control u, and
δ̂ against δ = 1/ρ) and the figures of merit of `adsc_control.metrics`.

A slider change never rebuilds the diagram: every slider is a
python-control parameter of the closed loop under the paper's name
(``c1``, ``tau3``, ``vartheta``, ``t1``, ``rho``, ...), so a change is
one more `simulate` call with other ``params``, on the compiled engine
(``engine='numba'``) where it works and on the python engine where it
does not. Only a change of the fault type rebuilds the loop, with
`adsc_closed_loop`.

Every run is at the tolerances `PaperCase.simulate` defaults to
(`TOLERANCE`) and keeps the solver's accepted steps, so the figures of
merit it shows (`case_metrics`) are converged and do not depend on the
output step of the plots.

A run that diverges or chatters stops early (`simulate` with
``ignore_errors=True`` and a budget of evaluations): the plots show the
run up to the stop and the status line says what happened and when. A
combination that the blocks reject (t2 <= t1) shows the blocks' message.
A value outside a slider's range is clamped with a note saying so, and
a NaN is refused with a note (no run); a misspelt key in ``params`` is a
ValueError naming the closest keys.

ipywidgets is imported only when an explorer is built (it is not a
dependency of the package). Everything the app shows is also reachable
from Python, for scripts and tests::

    app = explore(1)
    ex = app.explorer                 # the Explorer behind the widgets
    ex.controls['tau3'].value = 0.04  # redraws, like a slider drag
    ex.set(c1=5.0, vartheta=0.2)      # several at once, one redraw
    ex.response, ex.message, ex.metrics, ex.figure

Examples
--------
>>> DEFAULT_FAULTS[:3]
('paper', 'constant', 'healthy')
>>> slider_range('tau3', 0.02)
(0.001, 0.1, True)
"""

import contextlib
import functools
import importlib
import io
import math
import numbers
import time
import warnings

import numpy as np
import matplotlib.figure
from matplotlib.backends.backend_agg import FigureCanvasAgg

from .cases import TOLERANCES, PaperCase, paper_case
from .closed_loop import adsc_closed_loop
from .faults import FAULTS, actuator_fault
from .figures import UNITS
from .metrics import case_metrics
from .simulation import check_param_keys, param_keys, simulate

__all__ = ['explore', 'Explorer', 'FAULT_LABELS', 'DEFAULT_FAULTS',
           'MAX_EVALUATIONS', 'TOLERANCE', 'slider_range',
           'available_engine']

#: The solver tolerances of every run, by name in
#: `adsc_control.cases.TOLERANCES`: those `PaperCase.simulate` defaults to,
#: at which the figures of merit are converged. The runs also keep the
#: solver's accepted steps (``record_steps=True``), so that the figures do
#: not depend on the output step of the plots.
TOLERANCE = 'converged'

#: Right-hand-side evaluations a run may take, per engine: a loop that
#: chatters stops there (or earlier, when its pace shows it cannot finish)
#: and the explorer shows the message instead of waiting. At the
#: `TOLERANCE` tolerances (rtol 1e-8 when this was written) Case 1 takes
#: about 62 000 at the paper's values and up to 290 000 for the settings
#: notebook 08 tries (ϑ = 0.02; τ3 =
#: 0.05 takes 220 000 but its transient's pace projects 1.03 million): on
#: the compiled engine 1.5 million take 5 s at most. The python engine
#: takes about 1 ms per evaluation: 150 000 is two minutes, and a run that
#: needs more stops with a message.
MAX_EVALUATIONS = {'numba': 1_500_000, 'python': 150_000}

#: The fault drop-down: key -> label. ``paper``, ``constant`` and
#: ``healthy`` are `actuator_fault` blocks; the others are the factories of
#: `adsc_control.faults.FAULTS` with their default constants.
FAULT_LABELS = {
    'paper': 'paper (2): ρ = 0.5 + 0.45 sin t, f0 = 0.01 sin t',
    'constant': 'constant (2): ρ u + f0',
    'healthy': 'healthy: v = u',
    **{name: name.replace('_', ' ') for name in FAULTS},
}

#: The order of the drop-down.
DEFAULT_FAULTS = tuple(FAULT_LABELS)

# Slider ranges by parameter: (low, high, log) as factors of the value for
# a log slider, absolute bounds for a linear one.
_RANGES = {
    'c': (0.1, 10.0, True), 'tau': (0.05, 5.0, True),
    'vartheta': (0.05, 20.0, True), 'mu': (0.1, 10.0, True),
    'pi': (0.01, 10.0, True), 'Phi': (0.01, 100.0, True),
    'eta': (0.01, 100.0, True),
    # fault constants
    'rho': (0.05, 1.0, False), 'f0': (-0.5, 0.5, False),
    'b': (-1.0, 1.0, False), 'lower': (-200.0, -1.0, False),
    'upper': (1.0, 200.0, False), 'width': (0.05, 20.0, True),
    'step': (0.01, 100.0, True), 'rate': (0.01, 100.0, True),
    'tau_fault': (0.2, 10.0, True),
}

_SYMBOLS = {'c': 'c', 'tau': 'τ', 'Phi': 'Φ', 'eta': 'η', 'vartheta': 'ϑ',
            'mu': 'μ', 'pi': 'π', 'rho': 'ρ', 'f0': 'f0', 'b': 'bias b',
            'lower': 'lower', 'upper': 'upper', 'width': 'width w',
            'step': 'step q', 'rate': 'rate r'}

# the design sliders, in this order, where the case's loop has them
_DESIGN = ('c', 'tau', 'vartheta', 'mu', 'pi', 'Phi', 'eta')


def _family(key):
    """('tau', 3) for 'tau3', ('mu', None) for 'mu'."""
    stem = key.rstrip('0123456789')
    return stem, (int(key[len(stem):]) if stem != key else None)


def slider_range(key, value, fault=False):
    """Bounds of the slider of parameter `key` around `value`.

    Returns ``(low, high, log)``: a log slider spans the value times the
    factors of its family (τ_i: value/20 .. 5 value, rounded to powers of
    ten for the paper's 0.02), a linear one has fixed bounds that include
    the value.

    Examples
    --------
    >>> slider_range('c1', 2.7)
    (0.27, 27.0, True)
    >>> slider_range('rho', 0.5, fault=True)
    (0.05, 1.0, False)
    """
    stem, _ = _family(key)
    if fault and stem == 'tau':
        stem = 'tau_fault'
    low, high, log = _RANGES.get(stem, (0.1, 10.0, value > 0))
    if not log:
        return min(low, value), max(high, value), False
    if value <= 0:
        raise ValueError(f"a log slider needs a positive value; {key} = "
                         f"{value!r}")
    lo, hi = value * low, value * high
    # round the ends to 2 significant digits (τ: 0.001 .. 0.1)
    return float(f"{lo:.2g}"), float(f"{hi:.2g}"), True


def available_engine(preferred='auto'):
    """The engine the explorer runs on: 'numba' where it imports, else
    'python'.

    ``preferred='python'`` forces the python engine; ``'numba'`` and
    ``'auto'`` take the compiled one when ``adsc_control.engines.numba``
    imports (numba installed, engine present).
    """
    if preferred not in ('auto', 'numba', 'python'):
        raise ValueError(f"engine must be 'auto', 'numba' or 'python'; got "
                         f"{preferred!r}")
    if preferred == 'python':
        return 'python'
    try:
        importlib.import_module('adsc_control.engines.numba')
    except Exception:                          # numba missing or broken
        return 'python'
    return 'numba'


def _fault_block(key):
    """A fresh fault block of kind `key` with its default constants."""
    if key == 'paper':
        return paper_case(1).fault      # ρ(t), f0(t) of Section 5, t1 = 5
    if key == 'constant':
        return actuator_fault(rho=0.5, f0=0.0, t1=5.0)
    if key == 'healthy':
        return actuator_fault()
    return FAULTS[key]()


def _case_fault_key(fault):
    """The drop-down key of a case's own fault block."""
    p = fault.params
    if 'rho' not in p and 'f0' not in p and 'v' in fault.output_labels \
            and 'rho' in fault.output_labels:
        return 'paper'
    if 'rho' in fault.output_labels:
        if p.get('rho') == 1.0 and p.get('f0', 0.0) == 0.0:
            return 'healthy'
        return 'constant'
    return fault.name if fault.name in FAULTS else None


class _Controls:
    """The left panel: the widgets and what is typed into them.

    A slider with a text entry for every scalar design parameter of the
    case's loop (`slider_range`), for the fault onset t1, the horizon and
    the current fault's constants; the fault drop-down; the reset button.
    Every slider checks the values it is given (`_checked_slider`): what
    it clamps to its range or refuses (NaN, text that is not a number) is
    reported through `on_note`.

    Parameters
    ----------
    widgets : module
        ipywidgets.
    case : PaperCase
        The case; its loop's ``params`` give the design sliders.
    start : dict
        Starting values (`_start_params`), over the case's.
    step : float
        Output step of the plots, s (the horizon is at least 10 steps).
    on_change : callable
        ``on_change()``: a slider's value changed.
    on_fault : callable
        ``on_fault(key)``: the drop-down changed to fault `key`.
    on_note : callable
        ``on_note(note, changes)``: a value was clamped or refused;
        `changes` says whether the control's value changes (a run
        follows) or not.
    """

    def __init__(self, widgets, case, start, step, *, on_change, on_fault,
                 on_note):
        self._w, self.case, self.start = widgets, case, start
        self._on_change, self._on_note = on_change, on_note
        self.widgets, self.entries, self.defaults = {}, {}, {}
        self._syncing = False
        self.design_keys = self._design_sliders()
        self.fault_keys = ()
        key = _case_fault_key(case.fault)
        options = [(FAULT_LABELS[k], k) for k in DEFAULT_FAULTS]
        if key is None:
            key = 'case'
            options.insert(0, (f"the case's fault ({case.fault.name})",
                               'case'))
        #: the drop-down key of the case's own fault
        self.own_fault = key
        self.widgets['fault'] = widgets.Dropdown(
            options=options, value=key, description='fault',
            style={'description_width': 'initial'},
            layout=widgets.Layout(width='330px'))
        T = case.t_final
        # a healthy case (Case 3) starts the faults it is given at 5 s, as
        # Section 5 does
        t1 = 5.0 if key == 'healthy' else float(
            case.closed_loop.params.get('t1', 0.0))
        t1 = start.get('t1', t1)
        self.widgets['t1'] = self._slider('t1', 't1 (s)', t1, min(0.0, t1),
                                          max(3 * T, t1), False, step=0.1)
        self.widgets['horizon'] = self._slider(
            'horizon', 'horizon (s)', T, max(1.0, 10 * step), 3 * T, False,
            step=1.0)
        self.fault_box = widgets.VBox()
        self.install_fault(case.fault, key, start)
        self.widgets['fault'].observe(lambda change: on_fault(change['new']),
                                      names='value')
        for key in (*self.design_keys, 't1', 'horizon'):
            self.widgets[key].observe(self._changed, names='value')
        self.reset_button = widgets.Button(
            description="reset to the starting values" if start
            else "reset to the paper's values",
            layout=widgets.Layout(width='330px'))
        self.panel = widgets.VBox(
            [widgets.HTML('<b>design</b>'),
             *(self._row(k) for k in self.design_keys),
             widgets.HTML('<b>fault and run</b>'), self.widgets['fault'],
             self.fault_box, self._row('t1'), self._row('horizon'),
             self.reset_button], layout=widgets.Layout(width='350px'))

    # -- building -------------------------------------------------------------

    def _slider(self, key, label, value, low, high, log, step=None):
        """A slider for `key` over [low, high] that reports what it clamps
        or refuses, with a text entry beside it."""
        w = self._w
        self.defaults[key] = value
        common = dict(description=label, readout=False,
                      continuous_update=False,
                      style={'description_width': '90px'},
                      layout=w.Layout(width='262px'))
        common.update(bounds=(float(low), float(high)), key=key,
                      report=self._clamped)
        if log:
            lo, hi = math.log10(low), math.log10(high)
            slider = _checked_slider(w.FloatLogSlider)(
                value=value, base=10, min=lo, max=hi, step=(hi - lo) / 200,
                **common)
        else:
            slider = _checked_slider(w.FloatSlider)(
                value=value, min=low, max=high,
                step=step or (high - low) / 200, **common)
        # the slider's own readout clamps what is typed into it without a
        # word (in the browser): the value is typed here instead
        entry = w.Text(value=_entry_text(value), continuous_update=False,
                       layout=w.Layout(width='66px'))
        entry.observe(lambda change, key=key: self._typed(key, change['new']),
                      names='value')
        slider.observe(lambda change, key=key: self._sync_entry(key),
                       names='value')
        self.entries[key] = entry
        return slider

    def _row(self, key):
        """The slider of `key` and its text entry, side by side."""
        return self._w.HBox([self.widgets[key], self.entries[key]])

    def _design_sliders(self):
        params = self.case.closed_loop.params
        keys = []
        for stem in _DESIGN:
            for key in sorted((k for k in params if _family(k)[0] == stem),
                              key=lambda k: _family(k)[1] or 0):
                value = self.start.get(key, params[key])
                if np.ndim(value) != 0:        # a matrix Φ_i: no slider
                    continue
                _, i = _family(key)
                symbol = _SYMBOLS[stem] + ('' if i is None else str(i))
                low, high, log = slider_range(key, float(value))
                self.widgets[key] = self._slider(key, symbol, float(value),
                                                 low, high, log)
                keys.append(key)
        return tuple(keys)

    def install_fault(self, fault, key, start=None):
        """Sliders for the constants of `fault` (drop-down key `key`), at
        their values in `start` where it has them, else at the block's."""
        start = start or {}
        for old in self.fault_keys:
            self.widgets.pop(old).unobserve_all()
            self.entries.pop(old).unobserve_all()
            self.defaults.pop(old, None)
        keys, rows = [], []
        T = self.widgets['horizon'].max
        for name, value in fault.params.items():
            value = start.get(name, value)
            if name == 't1' or np.ndim(value) != 0 or key == 'healthy':
                continue
            if name == 't2':
                slider = self._slider('t2', 't2 (s)', min(float(value), T),
                                      0.0, T, False, step=0.1)
                slider.tooltip = 'end of the fault; at the right end: never'
            else:
                low, high, log = slider_range(name, float(value), fault=True)
                label = _SYMBOLS.get(name, name)
                if name == 'tau':
                    label = 'τ_' + fault.name[0]
                slider = self._slider(name, label, float(value), low, high,
                                      log)
            slider.observe(self._changed, names='value')
            self.widgets[name] = slider
            keys.append(name)
            rows.append(self._row(name))
        if not rows:
            rows = [self._w.HTML(
                '<i>no constants: ρ(t) and f0(t) are functions of time</i>'
                if key == 'paper' else '<i>no constants</i>')]
        self.fault_keys = tuple(keys)
        self.fault_box.children = rows

    # -- values ---------------------------------------------------------------

    def values(self):
        """The sliders' values as run-time ``params`` (t2 at the right end
        of its slider: inf, never)."""
        p = {k: float(self.widgets[k].value) for k in self.design_keys}
        p['t1'] = float(self.widgets['t1'].value)
        for key in self.fault_keys:
            value = float(self.widgets[key].value)
            if key == 't2' and value >= self.widgets['t2'].max:
                value = math.inf
            p[key] = value
        return p

    def state(self):
        """Every slider's value, to tell whether anything changed."""
        return tuple((k, float(w.value)) for k, w in self.widgets.items()
                     if k != 'fault')

    def check(self, values, loop):
        """Raise ValueError unless every key of `values` is a slider and
        every value a real number (`loop`: for the closest keys)."""
        unknown = [k for k in values if k not in self.widgets]
        if unknown:
            try:
                check_param_keys(loop, {k: values[k] for k in unknown},
                                 what='Explorer.set')
            except ValueError as exc:
                raise ValueError(f"{exc}; the explorer's controls are "
                                 f"{sorted(self.widgets)}") from None
            one = len(unknown) == 1
            raise ValueError(
                f"Explorer.set: {', '.join(map(repr, unknown))} "
                f"{'is a parameter' if one else 'are parameters'} of the "
                f"loop without a slider; pass {'it' if one else 'them'} to "
                f"explore(params=...) instead")
        for key, value in values.items():
            if isinstance(value, bool) or not isinstance(value,
                                                         numbers.Real):
                raise ValueError(f"{key} must be a real number; got "
                                 f"{value!r}")

    def assign(self, values):
        """Set sliders by name (checked by `check` first)."""
        for key, value in values.items():
            self.widgets[key].value = float(value)

    def reset(self):
        """Every slider back to its starting value."""
        for key, widget in self.widgets.items():
            if key in self.defaults:
                widget.value = self.defaults[key]

    # -- what is typed --------------------------------------------------------

    def _changed(self, change):
        self._on_change()

    def _clamped(self, slider, requested, accepted):
        """The validator of `slider` clamped `requested` to `accepted`, or
        refused it (`accepted` None: NaN)."""
        key, (low, high) = slider.key, slider.bounds
        if accepted is None:
            self._on_note(_refused(key, requested, slider.value), False)
            return
        side = 'above' if requested > high else 'below'
        self._on_note(
            f"{key} = {_entry_text(requested)} is {side} the range of its "
            f"slider, [{_entry_text(low)}, {_entry_text(high)}]: clamped to "
            f"{_entry_text(accepted)}", accepted != slider.value)

    def _typed(self, key, text):
        """Text typed into the entry of `key`: to its slider, whose
        validator clamps or refuses it with a note."""
        if self._syncing:
            return
        try:
            value = float(str(text).strip())
        except ValueError:
            self._on_note(_refused(key, text, self.widgets[key].value),
                          False)
        else:
            self.widgets[key].value = value
        self._sync_entry(key)

    def _sync_entry(self, key):
        """The entry of `key` shows its slider's value."""
        entry, slider = self.entries.get(key), self.widgets.get(key)
        if entry is None or slider is None:
            return
        self._syncing = True
        try:
            entry.value = _entry_text(slider.value)
        finally:
            self._syncing = False


class _Runner:
    """Runs the current loop and takes the figures of merit of a run.

    Every run is at the `TOLERANCE` tolerances and keeps the solver's
    accepted steps (as `PaperCase.simulate` runs by default), stops early
    rather than wait (``ignore_errors=True``, `MAX_EVALUATIONS`), and runs
    on the compiled engine where it works, on the python engine for a loop
    the compiled one cannot run.

    Parameters
    ----------
    preferred : {'numba', 'python'}
        The engine to try first (`available_engine`).
    loop : control.InterconnectedSystem
        The closed loop to run.
    x0 : ndarray
        Its initial state.
    """

    def __init__(self, preferred, loop, x0):
        self.preferred = self.engine = preferred
        #: how many loops `use` was given (a new loop: a new run)
        self.generation = 0
        self.use(loop, x0)

    def use(self, loop, x0):
        """Run `loop` from `x0` from now on (the compiled engine first)."""
        self.loop, self.x0 = loop, x0
        self.generation += 1
        self.keys = frozenset(param_keys(loop))
        self._engine_for_loop = self.preferred
        self.engine_note = None

    def run(self, params, times):
        """(response or None, message or None) of one run at `times`: on
        the loop's engine, and on the python engine if the compiled one
        raises."""
        engines = [self._engine_for_loop]
        if engines[0] != 'python':
            engines.append('python')
        first = None
        for engine in engines:
            try:
                with warnings.catch_warnings():
                    # a diverging run overflows on its way out; its message
                    # says so
                    warnings.simplefilter('ignore', RuntimeWarning)
                    resp = simulate(
                        self.loop, times, self.x0, params=params,
                        engine=engine, ignore_errors=True,
                        max_evaluations=MAX_EVALUATIONS[engine],
                        solve_ivp_kwargs=dict(TOLERANCES[TOLERANCE]),
                        record_steps=True)
            except Exception as exc:
                if engine != 'python':
                    first = exc
                    continue
                self.engine = engine
                return None, (f"these parameters are rejected: "
                              f"{type(exc).__name__}: {exc}")
            if first is not None:
                # the compiled engine failed where python did not: keep
                # python for this loop
                self._engine_for_loop = 'python'
                self.engine_note = (f"the compiled engine cannot run this "
                                    f"loop ({type(first).__name__}: "
                                    f"{first}); using the python engine")
            self.engine = engine
            return resp, (None if resp.success else resp.message)

    @staticmethod
    def figures(resp):
        """`case_metrics` of `resp`, windows clipped to it, with its
        right-hand-side evaluations and the name of its tolerances
        (`TOLERANCE`); None for no run."""
        if resp is None or resp.time.size < 2:
            return None
        T = float(resp.time[-1])
        windows = [(a, min(b, T)) for a, b in
                   ((0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, math.inf))
                   if a < T]
        metrics = case_metrics(resp, windows=windows)
        metrics['rhs_evaluations'] = resp.rhs_evaluations
        metrics['tolerance'] = TOLERANCE
        return metrics


class _Plots:
    """The four panels (y and y_d, e, u, δ̂ and δ = 1/ρ), redrawn in place
    and rendered to PNG.

    Parameters
    ----------
    units : dict
        Units of ``'y'`` and ``'u'`` (`adsc_control.figures.UNITS`).
    dpi : int
        Resolution of the PNG.
    """

    def __init__(self, units, dpi):
        self.dpi = dpi
        fig = matplotlib.figure.Figure(figsize=(9.0, 5.6), dpi=dpi)
        FigureCanvasAgg(fig)
        fig.subplots_adjust(left=0.09, right=0.985, bottom=0.09, top=0.88,
                            wspace=0.28, hspace=0.3)
        axes = fig.subplots(2, 2, sharex=True)
        (ay, ae), (au, ad) = axes
        yu, uu = units['y'], units['u']
        lines = {}
        lines['y'], = ay.plot([], [], label='$y = x_1$')
        lines['yd'], = ay.plot([], [], '--', label='$y_d$')
        ay.set_ylabel(f'output ({yu})')
        lines['e'], = ae.plot([], [], label='$e_1 = y - y_d$')
        ae.set_ylabel(f'tracking error $e_1$ ({yu})')
        lines['u'], = au.plot([], [], label='$u$')
        au.set_ylabel(f'control $u$ ({uu})')
        lines['delta'], = ad.plot([], [], label=r'$\delta = 1/\rho$')
        lines['delta_hat'], = ad.plot([], [], '--', label=r'$\hat\delta$')
        ad.set_ylabel(r'$\delta$, $\hat\delta$ (dimensionless)')
        self.onsets = []
        for ax in axes.flat:
            ax.grid(True, alpha=0.3)
            self.onsets.append(ax.axvline(0.0, color='0.6', lw=0.8, ls=':'))
        for ax in axes[1]:
            ax.set_xlabel('time t (s)')
        for ax in (ay, ae, ad):
            ax.legend(loc='upper right', fontsize='small')
        self.axes = dict(y=ay, e=ae, u=au, delta=ad)
        self.figure, self.lines = fig, lines
        self._delta_label = None

    def draw(self, resp, params, horizon, fault_key, title):
        """Show `resp` (None: empty panels) over [0, horizon], with the
        onset of the fault at ``params['t1']``."""
        lines, axes = self.lines, self.axes
        if resp is None or resp.time.size == 0:
            for line in lines.values():
                line.set_data([], [])
        else:
            t = resp.time
            for key in ('y', 'yd', 'e', 'u', 'delta_hat'):
                lines[key].set_data(t, resp.outputs[key])
            delta = _delta_true(resp, params, fault_key)
            if delta is None:
                lines['delta'].set_data([], [])
                label = (r'$\delta = 1/\rho$: none for '
                         f'{fault_key.replace("_", " ")}')
            else:
                lines['delta'].set_data(t, delta)
                label = r'$\delta = 1/\rho$'
            if label != self._delta_label:
                lines['delta'].set_label(label)
                axes['delta'].legend(loc='upper right', fontsize='small')
                self._delta_label = label
        t1 = params['t1']
        for line in self.onsets:
            line.set_xdata([t1, t1])
            line.set_visible(fault_key != 'healthy' and t1 <= horizon)
        for ax in axes.values():
            ax.relim(visible_only=True)
            ax.autoscale_view()
        # e and u: the first second holds the adaptation's transient (|u|
        # in the thousands for Case 1); scale them to the rest of the run
        for key in ('e', 'u'):
            _scale_after(axes[key], lines[key], 1.0)
        for ax in axes.values():
            ax.set_xlim(0.0, horizon)
        self.figure.suptitle(title, fontsize='medium')

    def png(self):
        """The figure as PNG bytes."""
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format='png', dpi=self.dpi)
        return buffer.getvalue()


class Explorer:
    """The state behind the app of `explore`: widgets, loop, last run.

    Parameters
    ----------
    case : int or PaperCase, optional
        A case of Section 5 (1, 2, 3) or a built `PaperCase` (default 1).
    engine : {'auto', 'numba', 'python'}, optional
        'auto' (the default): the compiled engine where it works, with the
        python engine as fallback.
    step : float, optional
        Output step of the plots in seconds (default 0.02); the figures
        of merit do not depend on it.
    dpi : int, optional
        Resolution of the plotted image (default 72).
    params : dict, optional
        Starting values by the paper's names (``{'tau3': 0.04}``): a key
        with a slider starts the slider there (its range is laid around
        it, and *reset* comes back to it); a key without one (``eps1``,
        an array ``theta1_0``) is passed to every run of a loop that
        reads it. Fault constants apply to the case's own fault.

    Raises
    ------
    ValueError
        If `params` has a key that no block of the case's loop reads
        (the message names the closest keys and
        `adsc_control.PARAMETERS`; see `adsc_control.check_param_keys`),
        or a value that is not a finite number; raised before any widget
        is built.

    Attributes
    ----------
    app : ipywidgets.Widget
        The app (what `explore` returns); ``app.explorer`` is this object.
    controls : dict
        Widgets by parameter name (``'c1'``, ``'tau3'``, ``'t1'``, the
        fault's constants such as ``'rho'``), plus ``'fault'`` (the
        drop-down) and ``'horizon'``. Setting a ``value`` redraws; a
        value outside a slider's range is clamped to it with a note
        (`notice`), a NaN is refused with a note and no run.
    entries : dict
        The text entry beside each slider, by the same names: a value
        typed there (``entries['c1'].value = '1000'``) goes to the slider
        with the same checks. (The sliders' own readouts are off: the
        browser clamps what is typed into them without a word.)
    notice : str or None
        What the explorer did to the values of the last change: clamped
        to a slider's range, or refused (NaN, not a number); None if it
        took them as given. Shown in the status line.
    loop : control.InterconnectedSystem
        The closed loop of the current fault.
    response : SimulationResponse or None
        The last run (None if its parameters were rejected), with the
        solver's accepted steps (``response.steps``).
    message : str or None
        Why the last run stopped early or was rejected (None: it ran to
        the horizon).
    metrics : dict or None
        `case_metrics` of the last run, windows clipped to it: at the
        `TOLERANCE` tolerances, from its output points and the solver's
        accepted steps, so that they do not depend on `step`.
    engine : str
        The engine of the last run ('numba' or 'python').
    figure : matplotlib.figure.Figure
        The plots, redrawn in place.
    timings : dict
        Seconds of the last redraw: ``simulate``, ``draw``, ``total``.
    redraws : int
        Redraws so far.

    Notes
    -----
    The work is shared by three parts: `_Controls` (the widgets and the
    checks of what is typed), `_Runner` (the runs and their figures of
    merit) and `_Plots` (the figure); the explorer holds the last run and
    decides when to rerun.
    """

    def __init__(self, case=1, *, engine='auto', step=0.02, dpi=72,
                 params=None):
        self.case = case if isinstance(case, PaperCase) else paper_case(case)
        self.n = self.case.design.n
        if not (isinstance(step, (int, float)) and 0 < step
                <= self.case.t_final / 10):
            raise ValueError(f"step must be positive and at most t_final/10"
                             f" = {self.case.t_final / 10:g} s; got "
                             f"{step!r}")
        # checked before any widget is built: a misspelt key is an error
        # naming it, not a slider silently left at the paper's value
        self._start = _start_params(self.case.closed_loop, params)
        import ipywidgets as widgets
        self.step, self.dpi = float(step), int(dpi)
        self.units = UNITS.get(self.case.number, UNITS[1])
        self.response = self.message = self.metrics = None
        self.notice, self._notes = None, []
        self.timings, self.redraws, self._hold = {}, 0, 0
        self._last_run = None
        self._runner = _Runner(available_engine(engine),
                               self.case.closed_loop,
                               self.case.initial_state)
        self._controls = _Controls(
            widgets, self.case, self._start, self.step,
            on_change=self._on_change, on_fault=self.set_fault,
            on_note=self._note)
        self.fault_key = self._controls.own_fault
        self._controls.reset_button.on_click(lambda _: self.reset())
        self._plots = _Plots(self.units, self.dpi)
        self.image = widgets.Image(format='png')
        self.status = widgets.HTML()
        self.app = widgets.HBox(
            [self._controls.panel, widgets.VBox([self.image, self.status])])
        self.app.explorer = self
        self.redraw()

    # the parts' state under the explorer's names
    controls = property(lambda self: self._controls.widgets)
    entries = property(lambda self: self._controls.entries)
    loop = property(lambda self: self._runner.loop)
    x0 = property(lambda self: self._runner.x0)
    engine = property(lambda self: self._runner.engine)
    engine_note = property(lambda self: self._runner.engine_note)
    figure = property(lambda self: self._plots.figure)
    lines = property(lambda self: self._plots.lines)
    _onsets = property(lambda self: self._plots.onsets)

    # -- what the user does, from Python -------------------------------------

    def set(self, **values):
        """Set several controls by name (``tau3=0.04, fault='bias'``), then
        redraw once (not at all if nothing changed).

        A value outside a slider's range is clamped to it and a NaN is
        refused, each with a note in the status line (`notice`), as when
        it is typed.

        Raises
        ------
        ValueError
            For a name that is not a control (naming the closest
            parameter keys, see `adsc_control.check_param_keys`), or a
            value that is not a number.
        """
        values = dict(values)
        with self._held():
            if 'fault' in values:           # first: it brings its sliders
                self.set_fault(values.pop('fault'))
            self._controls.check(values, self.loop)
            self._controls.assign(values)
        self._redraw_if_changed()
        return self

    def set_fault(self, key):
        """Swap in the fault block `key` (see `FAULT_LABELS`): rebuild the
        loop with `adsc_closed_loop` (the case's own fault: the case's
        loop), show its sliders, redraw."""
        if key == self.fault_key and self.controls['fault'].value == key:
            return
        own = key == self._controls.own_fault
        if not own and key not in FAULT_LABELS:
            raise ValueError(f"unknown fault {key!r}; faults are "
                             f"{list(FAULT_LABELS)}")
        self.fault_key = key
        self.status.value = (
            f'<p><i>building the loop with the fault '
            f'"{_escape(FAULT_LABELS.get(key, key))}" (the compiled engine '
            f'compiles a new kind of loop once)...</i></p>')
        with self._held():
            self.controls['fault'].value = key
            if own:
                fault = self.case.fault
                self._runner.use(self.case.closed_loop,
                                 self.case.initial_state)
            else:
                fault = _fault_block(key)
                loop = adsc_closed_loop(
                    self.case.plant, fault, self.case.reference,
                    self.case.design, name=self.case.closed_loop.name)
                self._runner.use(loop, self._initial_state(loop))
            self._controls.install_fault(fault, key,
                                         self._start if own else None)
        if not self._hold:
            self.redraw()

    def reset(self):
        """Back to the starting values (the case's, with the `params` the
        explorer was given) and the fault's default constants (the fault
        drop-down stays); no run if nothing changed."""
        with self._held():
            self._controls.reset()
        self._redraw_if_changed()

    def params(self):
        """The run-time ``params`` of the next run: the sliders' values
        (paper's names), and the `params` the explorer was given that
        have no slider, where the loop reads them."""
        p = {k: v for k, v in self._start.items()
             if k not in self.controls and k in self._runner.keys}
        p.update(self._controls.values())
        return p

    def timepts(self):
        """Output times 0..horizon every `step` seconds."""
        T = float(self.controls['horizon'].value)
        return np.linspace(0.0, T, int(round(T / self.step)) + 1)

    # -- running and drawing --------------------------------------------------

    def redraw(self):
        """Run the loop with the sliders' values and redraw everything."""
        start = time.perf_counter()
        self.notice, self._notes = '; '.join(self._notes) or None, []
        self._last_run = self._state()
        params = self.params()
        self.response, self.message = self._runner.run(params,
                                                       self.timepts())
        ran = time.perf_counter()
        self.metrics = self._runner.figures(self.response)
        fault = FAULT_LABELS.get(self.fault_key, self.fault_key)
        self._plots.draw(
            self.response, params, float(self.controls['horizon'].value),
            self.fault_key,
            f'Case {self.case.number}: {self.case.title}; fault: {fault}')
        self.image.value = self._plots.png()
        self.status.value = self._status_html()
        end = time.perf_counter()
        self.timings = dict(simulate=ran - start, draw=end - ran,
                            total=end - start)
        self.redraws += 1

    def _initial_state(self, loop):
        """The case's initial state by name; states it lacks start at 0."""
        known = dict(zip(self.case.closed_loop.state_labels,
                         self.case.initial_state))
        return np.array([known.get(s, 0.0) for s in loop.state_labels])

    def _state(self):
        """What a run depends on: the loop and every slider's value."""
        return (self._runner.generation, self.fault_key,
                self._controls.state())

    def _redraw_if_changed(self):
        """Redraw if a control changed since the last run; else show the
        pending notes (a refused or clamped value) without a run."""
        if self._state() != self._last_run:
            self.redraw()
        elif self._notes:
            self._show_notes()

    @contextlib.contextmanager
    def _held(self):
        """Change several widgets, then redraw once."""
        self._hold += 1
        try:
            yield
        finally:
            self._hold -= 1

    def _on_change(self):
        if not self._hold:
            self.redraw()

    def _note(self, note, changes):
        """A value was clamped or refused: shown with the run it changes,
        or at once if none follows."""
        self._notes.append(note)
        if not changes and not self._hold:
            self._show_notes()

    def _show_notes(self):
        """Show the pending notes without a run."""
        self.notice, self._notes = '; '.join(self._notes) or None, []
        self.status.value = self._status_html()

    def _status_html(self):
        return _status_html(self.notice, self.message, self.response,
                            self.metrics, self.engine, self.engine_note)

    def _repr_png_(self):
        return self._plots.png()


def _delta_true(resp, params, fault_key):
    """δ = 1/ρ over `resp.time` where the fault has a ρ, else None."""
    t = resp.time
    if 'rho' in resp.output_labels:
        rho = np.asarray(resp.outputs['rho'], dtype=float)
        with np.errstate(divide='ignore'):
            return 1.0 / rho
    if fault_key == 'loss_of_effectiveness':
        on = (t >= params['t1']) & (t < params.get('t2', math.inf))
        return np.where(on, 1.0 / params['rho'], 1.0)
    return None


def _status_html(notice, message, response, metrics, engine, engine_note):
    """The status line: the note on the values, why the run stopped, the
    figures of merit and where they come from, the engine."""
    parts = []
    if notice:
        parts.append(f'<p style="color:#8a4b00"><b>Note.</b> '
                     f'{_escape(notice)}.</p>')
    if message is not None:
        reached = '' if response is None or not response.time.size else (
            f" The plots show the run up to t = {response.time[-1]:.3g} s.")
        parts.append(f'<p style="color:#b00020"><b>Stopped.</b> '
                     f'{_escape(message)}.{reached}</p>')
    m = metrics
    if m is not None:
        rows = ''.join(
            f"<tr><td>[{w['window'][0]:g}, {w['window'][1]:.3g}]</td>"
            f"<td>{w['max_abs_e']:.4g}</td><td>{w['rms_e']:.4g}</td></tr>"
            for w in m['windows'])
        lo, hi = m['delta_hat_range']
        parts.append(
            '<table><tr><th>window (s)</th><th>max|e|</th>'
            f'<th>RMS e</th></tr>{rows}</table>'
            f"<p>peak |u| {m['peak_abs_u']:.5g}; δ̂ in [{lo:.3g}, "
            f"{hi:.3g}]; {m['rhs_evaluations']} right-hand-side "
            f"evaluations; engine {engine}</p>"
            f"<p><small>{_escape(_provenance(m))}</small></p>")
    if engine_note:
        parts.append(f'<p><i>{_escape(engine_note)}</i></p>')
    return ''.join(parts)


def _refused(key, given, current):
    """The note on a value `given` for `key` that is not a number."""
    shown = repr(given) if isinstance(given, str) else _entry_text(given)
    return (f"{key} = {shown} is not a number: refused; {key} stays "
            f"{_entry_text(current)} and the loop was not rerun")


def _scale_after(ax, line, after):
    """y-limits of `ax` from the part of `line` at t >= `after`."""
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    late = y[t >= after] if t.size and t[-1] > after else y[:0]
    late = late[np.isfinite(late)]
    if not late.size:
        ax.set_title('')
        return
    lo, hi = float(late.min()), float(late.max())
    pad = 0.08 * (hi - lo) or 0.05 * max(abs(hi), 1e-9)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_title(f'scaled to t ≥ {after:g} s', fontsize='small', loc='right')


def _provenance(metrics):
    """Where the figures of `metrics` come from, in a sentence."""
    tol = ', '.join(f'{k} {v:g}' for k, v in TOLERANCES[TOLERANCE].items())
    if metrics.get('steps'):
        return (f"figures from {metrics['points']} points (the output points "
                f"and the solver's accepted steps) at {tol}")
    return (f"figures from the {metrics['points']} output points only (the "
            f"engine kept no steps): they depend on the output step")


def _start_params(loop, params):
    """`params` checked against `loop`: scalars as floats, arrays as
    given; ``{}`` for None.

    Raises
    ------
    ValueError
        For a key that no block of `loop` reads (naming the closest
        keys, `adsc_control.check_param_keys`) or a scalar that is not a
        finite number (``t2`` may be ``inf``: never).
    """
    if params is None:
        return {}
    if not isinstance(params, dict):
        raise TypeError(f"params must be a dict; got {params!r}")
    check_param_keys(loop, params)
    out = {}
    for key, value in params.items():
        if np.ndim(value) == 0:
            if isinstance(value, bool) or not isinstance(value,
                                                         numbers.Real):
                raise ValueError(f"params[{key!r}] must be a real number; "
                                 f"got {value!r}")
            value = float(value)
            if math.isnan(value) or (math.isinf(value) and key != 't2'):
                raise ValueError(f"params[{key!r}] must be finite; got "
                                 f"{value!r}")
        out[key] = value
    return out


def _entry_text(value):
    """A value as its text entry shows it (4 significant digits)."""
    return f"{float(value):.4g}"


@functools.lru_cache(maxsize=None)
def _checked_slider(base):
    """A subclass of the ipywidgets slider class `base` whose validator
    does what the stock one does without a word: it clamps a value outside
    `bounds` and reports it, and it refuses NaN (the value stays, no change
    event, no run) and reports it, through ``report(slider, requested,
    accepted)`` (`accepted` None for a refusal)."""
    import traitlets

    class Checked(base):
        def __init__(self, *, bounds, key, report, **kwargs):
            self.bounds, self.key, self.report = bounds, key, report
            super().__init__(**kwargs)

        @traitlets.validate('value')
        def _validate_value(self, proposal):
            value = proposal['value']
            if math.isnan(value):
                if self.report is not None:
                    self.report(self, value, None)
                return self.value
            low, high = self.bounds
            if low <= value <= high:
                return value
            accepted = min(max(value, low), high)
            if self.report is not None:
                self.report(self, value, accepted)
            return accepted

    Checked.__name__ = Checked.__qualname__ = f"Checked{base.__name__}"
    return Checked


def _escape(text):
    return (str(text).replace('&', '&amp;').replace('<', '&lt;')
            .replace('>', '&gt;'))


def explore(case=1, *, engine='auto', step=0.02, params=None):
    """An ipywidgets app to explore a case of Section 5.

    Sliders set the design parameters c_i, τ_i, ϑ, μ, π, Φ_i, η_i (the
    python-control ``params`` of the closed loop, under the paper's
    names), a drop-down picks the fault block (`FAULT_LABELS`) and shows
    sliders for its own constants, and two sliders set the fault onset
    t1 and the horizon. Each change reruns the loop with the new
    ``params`` (no rebuild; a fault change rebuilds the loop) and redraws
    y and y_d, e, u, and δ̂ against δ = 1/ρ, with the figures of merit of
    the run. A run that diverges shows its message instead.

    Parameters
    ----------
    case : int or PaperCase, optional
        1, 2 or 3 (`paper_case`), or a built case (default 1).
    engine : {'auto', 'numba', 'python'}, optional
        'auto': the compiled engine where it works, else python.
    step : float, optional
        Output step of the plots, s (default 0.02); the figures of merit
        do not depend on it (they include the solver's accepted steps).
    params : dict, optional
        Starting values by the paper's names, e.g. ``{'tau3': 0.04}``
        (see `Explorer`).

    Returns
    -------
    ipywidgets.HBox
        Display it in Jupyter; ``app.explorer`` is the `Explorer`.

    Raises
    ------
    ValueError
        If `params` has a key that no block of the case's loop reads,
        naming the closest keys (`adsc_control.check_param_keys`).

    Examples
    --------
    >>> app = explore(1)
    >>> ex = app.explorer
    >>> ex.controls['tau3'].value = 0.04      # redraws with the new run
    >>> ex.params()['tau3'], ex.message is None, ex.loop is ex.case.closed_loop
    (0.04, True, True)
    """
    return Explorer(case, engine=engine, step=step, params=params).app
