"""The state behind the explorer's app: the `Explorer`, which wires the
controls, the runs, the figure and the status line.

A change of a control reruns the loop with the new ``params`` and redraws
(`Explorer.redraw`); `Explorer.set` changes several controls with one
redraw; a change of the fault type rebuilds the loop
(`Explorer.set_fault`).
"""

import time

import numpy as np

from ..cases import PaperCase, paper_case
from ..figures import UNITS
from ._controls import _Controls
from ._plots import _Plots
from ._schedule import _Schedule
from ._side import _check_front, _Side
from ._status import _escape, _status_html
from .options import FAULT_LABELS
from .runs import _fault_loop, _Runner, _start_params, available_engine

__all__ = ['Explorer']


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
    front : pandas.DataFrame, optional
        The table of `adsc_control.tune` for this case: its trials and
        Pareto front (Note 7) are drawn beside the loop's diagram, with
        the current run's point (max|e| on ``front.attrs['window']``
        against ∫u² dt, as `tune` measures them).

    Raises
    ------
    ValueError
        If `params` has a key that no block of the case's loop reads
        (the message names the closest keys and
        `adsc_control.PARAMETERS`; see `adsc_control.check_param_keys`),
        or a value that is not a finite number; or if `front` lacks a
        column of a `tune` table or its ``attrs['window']``; raised
        before any widget is built.
    TypeError
        If `front` is not a pandas DataFrame.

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
    diagram : ipywidgets.HTML
        The block diagram of `loop` (`adsc_control.block_diagram`, SVG),
        redrawn when the fault block changes.
    front_point : tuple or None
        With `front`: ``(control_energy, max_abs_e)`` of the last run,
        the point marked on the front (None: no run, or a run that
        stopped before the window ends, or no `front`).
    front_figure : matplotlib.figure.Figure or None
        With `front`: the front and the point (its artist has gid
        'current run'), shown in ``front_image``.
    timings : dict
        Seconds of the last redraw: ``simulate``, ``draw``, ``total``;
        and the parts of ``draw``: ``figures`` (the figures of merit),
        ``plot`` (the lines and limits), ``render`` (the PNG, the
        diagram and the front) and
        ``status`` (the status line).
    redraws : int
        Redraws so far.

    Notes
    -----
    The work is shared by four parts, each in a module of its own:
    `_Controls` (the widgets and the checks of what is typed), `_Runner`
    (the runs and their figures of merit, `adsc_control.explore.runs`),
    `_Plots` (the figure) and `_Schedule` (when to rerun, and the notes
    waiting for a run); the explorer holds the last run and wires them.
    """


    def __init__(self, case=1, *, engine='auto', step=0.02, dpi=72,
                 params=None, front=None):
        self.case = case if isinstance(case, PaperCase) else paper_case(case)
        self.n = self.case.design.n
        _check_step(step, self.case.t_final)
        # checked before any widget is built: a misspelt key is an error
        # naming it, not a slider silently left at the paper's value
        self._start = _start_params(self.case.closed_loop, params)
        window = _check_front(front)
        import ipywidgets as widgets
        self.step, self.dpi = float(step), int(dpi)
        self.units = UNITS.get(self.case.number, UNITS[1])
        self.response = self.message = self.metrics = None
        self.notice = None
        self.timings, self.redraws = {}, 0
        self._runner = _Runner(available_engine(engine),
                               self.case.closed_loop,
                               self.case.initial_state)
        self._schedule = _Schedule(self.redraw, self._show_notes,
                                   self._state)
        self._controls = _Controls(
            widgets, self.case, self._start, self.step,
            on_change=self._schedule.changed, on_fault=self.set_fault,
            on_note=self._schedule.note)
        self.fault_key = self._controls.own_fault
        self._controls.reset_button.on_click(lambda _: self.reset())
        self._plots = _Plots(self.units, self.dpi)
        self._side = _Side(widgets, front, window, self.dpi)
        self._build_app(widgets)
        self.redraw()

    def _build_app(self, widgets):
        """The app: the panel of controls beside the image and the status
        line; ``app.explorer`` is this explorer."""
        self.image = widgets.Image(format='png')
        self.status = widgets.HTML()
        self.app = widgets.HBox(
            [self._controls.panel,
             widgets.VBox([self.image, self.status, self._side.panel])])
        self.app.explorer = self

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
    diagram = property(lambda self: self._side.diagram)
    front_image = property(lambda self: self._side.front_image)
    front_point = property(lambda self: self._side.point)
    front_figure = property(
        lambda self: getattr(self._side.plot, 'figure', None))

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
        with self._schedule.hold():
            if 'fault' in values:           # first: it brings its sliders
                self.set_fault(values.pop('fault'))
            self._controls.check(values, self.loop)
            self._controls.assign(values)
        self._schedule.settle()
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
        with self._schedule.hold():
            self.controls['fault'].value = key
            fault, loop, x0 = _fault_loop(self.case, key, own)
            self._runner.use(loop, x0)
            self._controls.install_fault(fault, key,
                                         self._start if own else None)
        self._schedule.changed()

    def reset(self):
        """Back to the starting values (the case's, with the `params` the
        explorer was given) and the fault's default constants (the fault
        drop-down stays); no run if nothing changed."""
        with self._schedule.hold():
            self._controls.reset()
        self._schedule.settle()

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
        self.notice = self._schedule.take_notes()
        self._schedule.starting()
        params = self.params()
        self.response, self.message = self._runner.run(params,
                                                       self.timepts())
        ran = time.perf_counter()
        parts = self._show_run(params)
        end = time.perf_counter()
        self.timings = dict(simulate=ran - start, draw=end - ran,
                            total=end - start, **parts)
        self.redraws += 1

    def _show_run(self, params):
        """The figures of merit, the plots and the status line of the run
        just made; the seconds of each part."""
        t0 = time.perf_counter()
        self.metrics = self._runner.figures(self.response)
        t1 = time.perf_counter()
        fault = FAULT_LABELS.get(self.fault_key, self.fault_key)
        self._plots.draw(
            self.response, params, float(self.controls['horizon'].value),
            self.fault_key,
            f'Case {self.case.number}: {self.case.title}; fault: {fault}')
        t2 = time.perf_counter()
        self.image.value = self._plots.png()
        self._side.show(self.loop, self.response)
        t3 = time.perf_counter()
        self.status.value = self._status_html()
        t4 = time.perf_counter()
        return dict(figures=t1 - t0, plot=t2 - t1, render=t3 - t2,
                    status=t4 - t3)

    def _state(self):
        """What a run depends on: the loop and every slider's value."""
        return (self._runner.generation, self.fault_key,
                self._controls.state())

    def _show_notes(self):
        """Show the pending notes without a run."""
        self.notice = self._schedule.take_notes()
        self.status.value = self._status_html()

    def _status_html(self):
        return _status_html(self.notice, self.message, self.response,
                            self.metrics, self.engine, self.engine_note)

    def _repr_png_(self):
        return self._plots.png()


def _check_step(step, t_final):
    """Raise ValueError unless the output step `step` is positive and at
    most a tenth of the run `t_final`."""
    if not (isinstance(step, (int, float)) and 0 < step <= t_final / 10):
        raise ValueError(f"step must be positive and at most t_final/10"
                         f" = {t_final / 10:g} s; got {step!r}")
