"""The explorer's figure: four panels (y and y_d, e, u, δ̂ and δ = 1/ρ)
built once, whose lines take each run's data in place, rendered to PNG.

A redraw renders the figure once (no axes or lines are re-created), with
three short cuts that leave every pixel as matplotlib draws it by default:
the panels' titles sit at a fixed height (where matplotlib would place
them: there are no ticks on top), which spares it the search for their
place; the texts that are the same from one run to the next (the title
over the panels, the axis labels, the panels' titles) are pasted from the
last render instead of drawn glyph by glyph (`_StaticTexts`); and the PNG
is written with fast compression.
"""

import io
import math

import numpy as np
import matplotlib.figure
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from ._texts import _StaticTexts

#: zlib level of the PNG of a redraw: 1 takes half the time of Pillow's
#: default 6 for the same pixels (and a file a few per cent larger).
PNG_COMPRESSION = 1

# the height of the panels' titles, in axes coordinates: where
# matplotlib's automatic placement puts them on these panels
_TITLE_Y = 1.0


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


def _scale_after(ax, line, after):
    """y-limits of `ax` from the part of `line` at t >= `after`, with a
    title that says so (none when the line does not reach `after`)."""
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
    late = y[t >= after] if t.size and t[-1] > after else y[:0]
    late = late[np.isfinite(late)]
    if not late.size:
        ax.set_title('', loc='right', y=_TITLE_Y)
        return
    lo, hi = float(late.min()), float(late.max())
    pad = 0.08 * (hi - lo) or 0.05 * max(abs(hi), 1e-9)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_title(f'scaled to t ≥ {after:g} s', fontsize='small', loc='right',
                 y=_TITLE_Y)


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
        self.lines = self._lines(axes, units)
        self.onsets = []
        for ax in axes.flat:
            ax.grid(True, alpha=0.3)
            self.onsets.append(ax.axvline(0.0, color='0.6', lw=0.8, ls=':'))
            ax.set_title('', y=_TITLE_Y)
        for ax in axes[1]:
            ax.set_xlabel('time t (s)')
        (ay, ae), (au, ad) = axes
        for ax in (ay, ae, ad):
            ax.legend(loc='upper right', fontsize='small')
        self.axes = dict(y=ay, e=ae, u=au, delta=ad)
        self.figure = fig
        self._delta_label = None
        self._texts = _StaticTexts(fig, [
            fig.suptitle('', fontsize='medium'),
            *(ax.yaxis.label for ax in axes.flat),
            *(ax.xaxis.label for ax in axes[1]),
            *(ax.set_title('', loc='right', y=_TITLE_Y) for ax in (ae, au))])

    @staticmethod
    def _lines(axes, units):
        """The empty lines of the panels, by output name, and the panels'
        y labels."""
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
        return lines

    def draw(self, resp, params, horizon, fault_key, title):
        """Show `resp` (None: empty panels) over [0, horizon], with the
        onset of the fault at ``params['t1']``."""
        if resp is None or resp.time.size == 0:
            for line in self.lines.values():
                line.set_data([], [])
        else:
            self._show(resp, params, fault_key)
        t1 = params['t1']
        for line in self.onsets:
            line.set_xdata([t1, t1])
            line.set_visible(fault_key != 'healthy' and t1 <= horizon)
        self._scale(horizon)
        self.figure.suptitle(title, fontsize='medium')

    def _show(self, resp, params, fault_key):
        """The lines take the run `resp`; δ = 1/ρ where the fault has one,
        else a legend that says there is none."""
        lines, t = self.lines, resp.time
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
            self.axes['delta'].legend(loc='upper right', fontsize='small')
            self._delta_label = label

    def _scale(self, horizon):
        """Limits: the data, e and u after the first second, t in
        [0, horizon]."""
        axes = self.axes
        for ax in axes.values():
            ax.relim(visible_only=True)
            ax.autoscale_view()
        # e and u: the first second holds the adaptation's transient (|u|
        # in the thousands for Case 1); scale them to the rest of the run
        for key in ('e', 'u'):
            _scale_after(axes[key], self.lines[key], 1.0)
        for ax in axes.values():
            ax.set_xlim(0.0, horizon)

    def png(self):
        """The figure as PNG bytes: the pixels of ``figure.savefig(...,
        format='png')``."""
        self._texts.render()
        canvas = self.figure.canvas
        width, height = canvas.get_width_height()
        image = Image.frombuffer('RGBA', (width, height),
                                 canvas.buffer_rgba(), 'raw', 'RGBA', 0, 1)
        buffer = io.BytesIO()
        image.save(buffer, format='png', dpi=(self.dpi, self.dpi),
                   compress_level=PNG_COMPRESSION)
        return buffer.getvalue()
