"""The explorer's left panel: which sliders a case gets, and the values
typed or set into them.

A slider with a text entry for every scalar design parameter of the
case's loop (`slider_range`), for the fault onset t1, the horizon and the
current fault's constants; the fault drop-down; the reset button. What a
slider clamps or refuses (`_checked_slider`) is reported as a note.
"""

import math
import numbers

import numpy as np

from ..simulation import check_param_keys
from ._sliders import _checked_slider, _clamped, _entry_text, _refused
from .options import (_DESIGN, DEFAULT_FAULTS, FAULT_LABELS,
                      _case_fault_key, _family, _slider_label, slider_range)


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
        #: the drop-down key of the case's own fault
        self.own_fault = self._fault_dropdown()
        self._run_sliders(step)
        self.fault_box = widgets.VBox()
        self.install_fault(case.fault, self.own_fault, start)
        self.widgets['fault'].observe(lambda change: on_fault(change['new']),
                                      names='value')
        for key in (*self.design_keys, 't1', 'horizon'):
            self.widgets[key].observe(self._changed, names='value')
        self.reset_button = widgets.Button(
            description="reset to the starting values" if start
            else "reset to the paper's values",
            layout=widgets.Layout(width='330px'))
        self.panel = self._panel()

    # -- building -------------------------------------------------------------

    def _fault_dropdown(self):
        """The fault drop-down, at the case's own fault; its key ('case'
        for a fault that is not in `FAULT_LABELS`)."""
        w, fault = self._w, self.case.fault
        key = _case_fault_key(fault)
        options = [(FAULT_LABELS[k], k) for k in DEFAULT_FAULTS]
        if key is None:
            key = 'case'
            options.insert(0, (f"the case's fault ({fault.name})", 'case'))
        self.widgets['fault'] = w.Dropdown(
            options=options, value=key, description='fault',
            style={'description_width': 'initial'},
            layout=w.Layout(width='330px'))
        return key

    def _run_sliders(self, step):
        """The sliders of the fault onset t1 and of the horizon."""
        T = self.case.t_final
        # a healthy case (Case 3) starts the faults it is given at 5 s, as
        # Section 5 does
        t1 = 5.0 if self.own_fault == 'healthy' else float(
            self.case.closed_loop.params.get('t1', 0.0))
        t1 = self.start.get('t1', t1)
        self.widgets['t1'] = self._slider('t1', 't1 (s)', t1, min(0.0, t1),
                                          max(3 * T, t1), False, step=0.1)
        self.widgets['horizon'] = self._slider(
            'horizon', 'horizon (s)', T, max(1.0, 10 * step), 3 * T, False,
            step=1.0)

    def _panel(self):
        w = self._w
        return w.VBox(
            [w.HTML('<b>design</b>'),
             *(self._row(k) for k in self.design_keys),
             w.HTML('<b>fault and run</b>'), self.widgets['fault'],
             self.fault_box, self._row('t1'), self._row('horizon'),
             self.reset_button], layout=w.Layout(width='350px'))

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
                low, high, log = slider_range(key, float(value))
                self.widgets[key] = self._slider(key, _slider_label(key),
                                                 float(value), low, high, log)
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
        for name, value in fault.params.items():
            value = start.get(name, value)
            if name == 't1' or np.ndim(value) != 0 or key == 'healthy':
                continue
            slider = self._fault_slider(fault, name, float(value))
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

    def _fault_slider(self, fault, name, value):
        """The slider of the constant `name` of `fault`, at `value`; t2
        spans the horizon's slider, its right end meaning never."""
        if name == 't2':
            T = self.widgets['horizon'].max
            slider = self._slider('t2', 't2 (s)', min(value, T), 0.0, T,
                                  False, step=0.1)
            slider.tooltip = 'end of the fault; at the right end: never'
            return slider
        low, high, log = slider_range(name, value, fault=True)
        return self._slider(name, _slider_label(name, fault), value, low,
                            high, log)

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
            self._unknown(unknown, values, loop)
        for key, value in values.items():
            if isinstance(value, bool) or not isinstance(value,
                                                         numbers.Real):
                raise ValueError(f"{key} must be a real number; got "
                                 f"{value!r}")

    def _unknown(self, unknown, values, loop):
        """Raise the ValueError on the keys `unknown`, that no slider has:
        the closest keys for a misspelt one, else the way to pass it."""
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
        if accepted is None:
            self._on_note(_refused(slider.key, requested, slider.value),
                          False)
            return
        self._on_note(_clamped(slider.key, requested, accepted,
                               slider.bounds), accepted != slider.value)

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
