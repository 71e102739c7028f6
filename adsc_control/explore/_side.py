"""The explorer's side panels, under the plots: the block diagram of the
current loop (an HTML widget holding its SVG, redrawn when the loop
changes) and, given the table of `adsc_control.tune`, its Pareto front
(Note 7) with the current run's point marked.

The current run's point is its max|e| on the table's objective window
(``front.attrs['window']``) against its control energy ∫u² dt over the
run, both from `adsc_control.metrics.case_metrics`, the figures `tune`
puts in its table. A run that stops before the window ends has no point.
"""

import io
import math
import re

import numpy as np
import matplotlib.figure
from matplotlib.backends.backend_agg import FigureCanvasAgg

from ..diagram import block_diagram
from ..metrics import case_metrics

#: The columns of a `tune` table the front panel reads.
FRONT_COLUMNS = ('max_abs_e', 'control_energy', 'pareto')


def _check_front(front):
    """Raise TypeError or ValueError unless `front` is None or a table of
    `adsc_control.tune`; its objective window as a pair of floats."""
    if front is None:
        return None
    try:
        import pandas as pd
    except ImportError:     # no pandas: no table of tune either
        pd = None
    if pd is None or not isinstance(front, pd.DataFrame):
        raise TypeError(f"front must be the table of adsc_control.tune (a "
                        f"pandas DataFrame); got {type(front).__name__}")
    missing = [c for c in FRONT_COLUMNS if c not in front.columns]
    if missing:
        raise ValueError(f"front lacks the column(s) {missing} of a table "
                         f"of adsc_control.tune (it needs "
                         f"{list(FRONT_COLUMNS)})")
    if front['pareto'].dtype != bool:
        raise ValueError(f"front's 'pareto' column must be bool; got "
                         f"{front['pareto'].dtype}")
    window = front.attrs.get('window')
    try:
        a, b = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(f"front.attrs['window'] must be the objective "
                         f"window (start, end) of adsc_control.tune; got "
                         f"{window!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0 <= a < b):
        raise ValueError(f"front.attrs['window'] must satisfy 0 <= start < "
                         f"end; got {window!r}")
    return a, b


def front_point(resp, window):
    """``(control_energy, max_abs_e)`` of the run `resp`, max|e| on
    `window`, as `tune` measures them; None for no run or a run that
    stops before the window ends."""
    if resp is None or resp.time.size < 2:
        return None
    a, b = window
    if not resp.success or float(resp.time[-1]) < b - 1e-9:
        return None
    m = case_metrics(resp, windows=[(a, b)])
    return float(m['control_energy']), float(m['windows'][0]['max_abs_e'])


def _svg(loop):
    """The block diagram of `loop` as SVG scaled to its widget's width."""
    svg = block_diagram(loop).to_svg()
    svg = svg[svg.index('<svg'):]
    return re.sub(r'width="[^"]*" height="[^"]*"',
                  'width="100%"', svg, count=1)


class _FrontPlot:
    """A small scatter of a `tune` table's trials (grey) and its front
    (black), with the current run's point (a red cross, gid
    'current run')."""

    def __init__(self, front, dpi):
        self.dpi = dpi
        fig = matplotlib.figure.Figure(figsize=(3.6, 2.7), dpi=dpi,
                                       layout='constrained')
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ok = front[np.isfinite(front['max_abs_e'])
                   & np.isfinite(front['control_energy'])]
        on = ok[ok['pareto']]
        ax.plot(ok['control_energy'], ok['max_abs_e'], '.', color='0.7',
                ms=4, label='trials')
        ax.plot(on['control_energy'], on['max_abs_e'], 'o', color='k',
                ms=4, label='front')
        self.current, = ax.plot([], [], 'X', color='tab:red', ms=9,
                                label='this run', gid='current run')
        if len(ok) and (ok['max_abs_e'] > 0).all() and (
                ok['control_energy'] > 0).all():
            ax.set_xscale('log')
            ax.set_yscale('log')
        a, b = front.attrs['window']
        ax.set_xlabel('∫u² dt', fontsize='small')
        ax.set_ylabel(f'max |e| on [{a:g}, {b:g}] s', fontsize='small')
        ax.tick_params(labelsize='x-small')
        ax.legend(fontsize='x-small', loc='upper right')
        self.axes, self.figure = ax, fig

    def mark(self, point):
        """Move the cross to `point` (None: hide it) and rescale."""
        if point is None:
            self.current.set_data([], [])
            self.axes.set_title('this run: no point (stopped before the '
                                'window ends)', fontsize='x-small')
        else:
            self.current.set_data([point[0]], [point[1]])
            self.axes.set_title('')
        self.axes.relim()
        self.axes.autoscale_view()

    def png(self):
        """The figure as PNG bytes."""
        buffer = io.BytesIO()
        self.figure.savefig(buffer, format='png', dpi=self.dpi)
        return buffer.getvalue()


class _Side:
    """The side panels: the loop's block diagram (`diagram`, an HTML
    widget) and, with a front, the front's image (`front_image`) and the
    current run's point (`point`).

    Parameters
    ----------
    widgets : module
        ipywidgets.
    front : pandas.DataFrame or None
        A table of `adsc_control.tune` (checked by `_check_front`).
    window : (float, float) or None
        Its objective window.
    dpi : int
        Resolution of the front's image.
    """

    def __init__(self, widgets, front, window, dpi):
        self.window, self.point, self._drawn = window, None, None
        self.diagram = widgets.HTML(layout=widgets.Layout(width='62%'))
        parts = [self.diagram]
        self.plot = self.front_image = None
        if front is not None:
            self.plot = _FrontPlot(front, dpi)
            self.front_image = widgets.Image(format='png')
            parts.append(self.front_image)
        self.panel = widgets.HBox(parts)

    def show(self, loop, resp):
        """Draw `loop` if it is not the one drawn, and mark the run
        `resp` on the front."""
        if loop is not self._drawn:
            self.diagram.value = _svg(loop)
            self._drawn = loop
        if self.plot is not None:
            self.point = front_point(resp, self.window)
            self.plot.mark(self.point)
            self.front_image.value = self.plot.png()
