"""The figures of the paper's Section 5, one function each.

Each ``figure_N`` takes the response of the case the figure belongs to
(figure 1 takes nothing but the design's memberships) and returns a
matplotlib Figure whose title, centred over the (top) axes, names the
paper's figure. Signals are read by name from the `TimeResponseData` of
`PaperCase.simulate`. Legends sit outside the axes, so they never hide a
curve. Every time plot of a run with an actuator fault marks its onset
t1 (`fault_onset`) with a dash-dotted vertical line; a fault-free run
(Case 3's default) has no marker.

The figures are made without pyplot: in Jupyter, a Figure that is the
value of a cell shows once the inline backend is active (``%matplotlib
inline``); in a loop, show each with ``IPython.display.display(fig)``.
"""

import numpy as np
import matplotlib.figure

from .design import PAPER_CENTERS, PAPER_WIDTH
from .fuzzy import FuzzyBasis
from .plants import SHIP_GAIN

__all__ = ['FIGURES', 'CASE_FIGURES', 'make_figure', 'fault_onset',
           'mark_fault'] + [f'figure_{k}' for k in range(1, 18)]

#: Units of the plotted signals, per case. Case 3's u_s is the command
#: -δ̂ α_2 / b0 in the input units of model (65), where b0 u_s is a yaw
#: acceleration in deg/s²: of order 1e7-1e9, it is not a rudder angle.
UNITS = {
    1: dict(y='dimensionless', u='dimensionless', x=('dimensionless',) * 3),
    2: dict(y='rad', u='V', x=('rad', 'rad/s', 'rad/s$^2$')),
    3: dict(y='deg', u='model input units', x=('deg', 'deg/s')),
}


def _signal(response, name):
    return np.asarray(response.outputs[response.output_labels.index(name)])


def fault_onset(response):
    """When the actuator fault of `response` starts (s), or None.

    None when the run shows no fault: its health ρ stays 1 and the
    applied v equals the commanded u throughout (Case 3's default, or
    any fault-free loop). Otherwise the run's ``params['t1']`` when it was
    given one, else the first output time at which the fault shows
    (ρ != 1 or v != u): the onset t1 itself for the paper's fault (2) when
    t1 is an output time; a fault that does not act at once (a saturation
    before |u| reaches its limit, a rate limit's lag) shows later, so pass
    its ``t1`` to the figure functions to mark the onset itself.
    """
    labels = list(response.output_labels)
    t = np.asarray(response.time)
    shows = np.zeros(t.shape, dtype=bool)
    if 'rho' in labels:
        shows |= _signal(response, 'rho') != 1.0
    if 'v' in labels and 'u' in labels:
        shows |= _signal(response, 'v') != _signal(response, 'u')
    if not shows.any():
        return None
    params = getattr(response, 'params', None) or {}
    if 't1' in params:
        return float(params['t1'])
    return float(t[np.argmax(shows)])


def mark_fault(ax, t1):
    """Mark the fault onset `t1` (s) on the time axes `ax`: a dash-dotted
    vertical line labelled "fault at t_1 = ... s" (None: no marker)."""
    if t1 is None:
        return None
    return ax.axvline(t1, color='0.3', ls='-.', lw=1.0,
                      label=f'fault at $t_1$ = {t1:g} s')


def _onset(response, t1):
    return fault_onset(response) if t1 is None else float(t1)


def _axes(title, rows=1):
    fig = matplotlib.figure.Figure(figsize=(7, 3.2 * rows),
                                   layout='constrained')
    axes = fig.subplots(rows, 1, squeeze=False)[:, 0]
    # over the axes, not the axes and their legend (as a suptitle would be)
    axes[0].set_title(title)
    for ax in axes:
        ax.set_xlabel('time t (s)')
        ax.grid(True, alpha=0.3)
    return fig, axes


def _caption(fig, text):
    """A caption under the axes, left-aligned, in the layout."""
    return fig.supxlabel(text, x=0.01, ha='left', fontsize='small')


def _legend(ax, **kw):
    """Legend outside the axes, on the right: it never hides a curve."""
    return ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0),
                     borderaxespad=0.0, **kw)


def _finish(fig, axes, response, t1):
    """Mark the fault onset on every time axes, then add the legends."""
    t1 = _onset(response, t1)
    t = np.asarray(response.time)
    for ax in axes:
        if t1 is not None and t.size and t[0] <= t1 <= t[-1]:
            mark_fault(ax, t1)
        _legend(ax)
    return fig


def _tracking(ax, response, unit):
    ax.plot(response.time, _signal(response, 'y'), label='$y = x_1$')
    ax.plot(response.time, _signal(response, 'yd'), '--', label='$y_d$')
    ax.set_ylabel(f'output ({unit})')


def _error(ax, response, unit):
    ax.plot(response.time, _signal(response, 'e'), label='$e_1 = y - y_d$')
    ax.set_ylabel(f'tracking error $e_1$ ({unit})')


def tracking_figure(response, title, case, t1=None):
    """Output y against the reference y_d."""
    fig, axes = _axes(title)
    _tracking(axes[0], response, UNITS[case]['y'])
    return _finish(fig, axes, response, t1)


def error_figure(response, title, case, t1=None):
    """Tracking error e_1 = y - y_d."""
    fig, axes = _axes(title)
    _error(axes[0], response, UNITS[case]['y'])
    return _finish(fig, axes, response, t1)


def approximation_figure(response, i, title, own_scale=False, t1=None):
    """True f_i against the approximator's estimate f̂_i.

    With `own_scale`, f̂_i is drawn again on a right-hand axis of its own
    scale (a twin of the axes), and a caption says what it learns: the
    estimate is adapted from S_i ξ_i, not fitted to f_i, and where its
    gain Φ_i is small it stays far below f_i, its shape visible only at
    its own scale.
    """
    fig, axes = _axes(title)
    (ax,) = axes
    t = response.time
    f, f_hat = _signal(response, f'f{i}'), _signal(response, f'f{i}_hat')
    unit = rf'rate of $x_{i}$ per s'
    ax.plot(t, f, label=f'$f_{i}$' + (' (left)' if own_scale else ''))
    ax.plot(t, f_hat, '--', label=rf'$\hat f_{i}$' + (
        ' (left, same scale)' if own_scale else ''))
    ax.set_ylabel(rf'$f_{i}$, $\hat f_{i}$ ({unit})')
    if not own_scale:
        return _finish(fig, axes, response, t1)
    twin = ax.twinx()
    twin.plot(t, f_hat, color='C3', lw=0.9,
              label=rf'$\hat f_{i}$, own scale (right)')
    twin.set_ylabel(rf'$\hat f_{i}$, own scale ({unit})', color='C3')
    twin.tick_params(axis='y', colors='C3')
    onset = _onset(response, t1)
    if onset is not None and t[0] <= onset <= t[-1]:
        mark_fault(ax, onset)
    handles = ax.get_legend_handles_labels()[0] + \
        twin.get_legend_handles_labels()[0]
    # outside the figure's axes, right of the twin's tick labels
    fig.legend(handles=handles, loc='outside right upper')
    peak, peak_hat = np.abs(f).max(), np.abs(f_hat).max()
    late = t >= min(1.0, t[-1])
    corr = np.corrcoef(f[late], f_hat[late])[0, 1] \
        if late.sum() > 2 and np.std(f_hat[late]) > 0 else float('nan')
    share = f'1/{peak / peak_hat:.0f}' if peak_hat > 0 else 'none'
    _caption(fig, (
        rf'$\hat f_{i} = \hat\theta_{i}^T\xi_{i}$ learns what the step-{i} '
        rf'error drives into it, not $f_{i}$ itself:' '\n'
        rf'$\dot{{\hat\theta}}_{i} = \Phi_{i}\xi_{i}S_{i} - \eta_{i}\Phi_{i}'
        rf'(\hat\theta_{i} - \hat\theta_{i}^0)$. Here $|\hat f_{i}| \leq$ '
        rf'{peak_hat:.2g} while $|f_{i}|$ reaches {peak:.3g} ({share});'
        '\n'
        rf'at its own scale (right axis) it follows $f_{i}$ with correlation '
        rf'{corr:.2f} after 1 s. The rest of $f_{i}$' '\n'
        rf'is taken by $c_{i}S_{i}$ and the robust term '
        rf'$\varepsilon_{i}^*\tanh(\varepsilon_{i}^* S_{i}/\vartheta)$ '
        r'of the virtual law.'))
    return fig


def delta_figure(response, title, n, t1=None):
    """δ = 1/ρ(t) against its estimate δ̂."""
    fig, axes = _axes(title)
    (ax,) = axes
    ax.plot(response.time, 1.0 / _signal(response, 'rho'),
            label=rf'$\delta_{n} = 1/\rho$')
    ax.plot(response.time, _signal(response, 'delta_hat'), '--',
            label=rf'$\hat\delta_{n}$')
    ax.set_ylabel(rf'$\delta_{n}$, $\hat\delta_{n}$ (dimensionless)')
    return _finish(fig, axes, response, t1)


def _control_panels(axes, t, u, label, ylabel, after=1.0):
    """u over the whole run (top) and for t >= `after` (bottom).

    The first second holds the adaptation's transient (|u| near 3000 in
    Case 1, |u_s| near 3e9 model input units in Case 3), which flattens
    the rest of the run; the bottom panel shows the rest at its own scale.
    """
    top, bottom = axes
    top.plot(t, u, label=label)
    late = t >= after
    bottom.plot(t[late], u[late], label=rf'{label}, $t \geq {after:g}$ s')
    if t[-1] > after:
        bottom.set_xlim(after, t[-1])
    for ax in axes:
        ax.set_ylabel(ylabel)


def control_figure(response, title, case, label='$u(t)$', t1=None):
    """Commanded control u: the whole run, and the view after 1 s."""
    fig, axes = _axes(title, rows=2)
    _control_panels(axes, response.time, _signal(response, 'u'), label,
                    f'control $u$ ({UNITS[case]["u"]})')
    return _finish(fig, axes, response, t1)


def figure_1(centers=PAPER_CENTERS, width=PAPER_WIDTH):
    """Figure 1: the Gaussian membership functions."""
    fig, (ax,) = _axes('Figure 1. Fuzzy membership functions')
    x = np.linspace(-6, 6, 601)
    mu = FuzzyBasis(centers, width, 1).membership(x)
    for k, c in enumerate(centers):
        ax.plot(x, mu[:, k], label=f'centre {c:g}')
    ax.set_xlabel('state $x_i$ (dimensionless)')
    ax.set_ylabel(r'membership $\mu(x_i)$ (dimensionless)')
    _legend(ax, fontsize='small')
    return fig


# Every figure of a run takes `t1`: None (default) marks the onset that
# `fault_onset` reads from the response, a time in seconds marks that.

def figure_2(response, t1=None):
    """Figure 2: Case 1 tracking performance."""
    return tracking_figure(
        response, 'Figure 2. The curves of tracking performance (Case 1)', 1,
        t1=t1)


def figure_3(response, t1=None):
    """Figure 3: Case 1 tracking error."""
    return error_figure(
        response, 'Figure 3. The curve of tracking error (Case 1)', 1, t1=t1)


def figure_4(response, t1=None):
    """Figure 4: Case 1, f_1 against f̂_1."""
    return approximation_figure(
        response, 1, r'Figure 4. Response of $f_1$ and $\hat f_1$ (Case 1)',
        t1=t1)


def figure_5(response, t1=None):
    """Figure 5: Case 1, f_2 against f̂_2, and f̂_2 at its own scale.

    With the paper's slow gain Φ_2 = 1 (Φ_1 = 85, Φ_3 = 40), f̂_2 stays
    about a hundredth of f_2 and looks flat on f_2's scale; the right axis
    shows it at its own, and the caption says what it learns.
    """
    return approximation_figure(
        response, 2, r'Figure 5. Response of $f_2$ and $\hat f_2$ (Case 1)',
        own_scale=True, t1=t1)


def figure_6(response, t1=None):
    """Figure 6: Case 1, f_3 against f̂_3."""
    return approximation_figure(
        response, 3, r'Figure 6. Response of $f_3$ and $\hat f_3$ (Case 1)',
        t1=t1)


def figure_7(response, t1=None):
    """Figure 7: Case 1, δ_3 = 1/ρ against δ̂_3."""
    return delta_figure(
        response,
        r'Figure 7. Response of $\delta_3$ and $\hat\delta_3$ (Case 1)', 3,
        t1=t1)


def figure_8(response, t1=None):
    """Figure 8: Case 1 control input u."""
    return control_figure(
        response, 'Figure 8. The curve of control input u(t) (Case 1)', 1,
        t1=t1)


def figure_9(response, t1=None):
    """Figure 9: Case 2 tracking performance."""
    return tracking_figure(
        response, 'Figure 9. The curves of tracking performance (Case 2)', 2,
        t1=t1)


def figure_10(response, t1=None):
    """Figure 10: Case 2 tracking error."""
    return error_figure(
        response, 'Figure 10. The curve of tracking error (Case 2)', 2,
        t1=t1)


def figure_11(response, t1=None):
    """Figure 11: Case 2, f_2 against f̂_2, and f̂_2 at its own scale
    (Φ_2 = 1 as in Case 1: see `figure_5`)."""
    return approximation_figure(
        response, 2, r'Figure 11. Response of $f_2$ and $\hat f_2$ (Case 2)',
        own_scale=True, t1=t1)


def figure_12(response, t1=None):
    """Figure 12: Case 2, f_3 against f̂_3."""
    return approximation_figure(
        response, 3, r'Figure 12. Response of $f_3$ and $\hat f_3$ (Case 2)',
        t1=t1)


def figure_13(response, t1=None):
    """Figure 13: Case 2, δ_3 = 1/ρ against δ̂_3."""
    return delta_figure(
        response,
        r'Figure 13. Response of $\delta_3$ and $\hat\delta_3$ (Case 2)', 3,
        t1=t1)


def figure_14(response, t1=None):
    """Figure 14: Case 2 control input u."""
    return control_figure(
        response, 'Figure 14. The curve of control input u(t) (Case 2)', 2,
        t1=t1)


def figure_15(response, t1=None):
    """Figure 15: Case 3 tracking performance and error."""
    fig, axes = _axes(
        'Figure 15. The curves of tracking performance and error (Case 3)',
        rows=2)
    _tracking(axes[0], response, UNITS[3]['y'])
    _error(axes[1], response, UNITS[3]['y'])
    return _finish(fig, axes, response, t1)


def figure_16(response, t1=None):
    """Figure 16: Case 3 states x_1 (heading) and x_2 (yaw rate)."""
    fig, axes = _axes('Figure 16. The curves of states $x_1$ and $x_2$ '
                      '(Case 3)', rows=2)
    for i, (ax, unit) in enumerate(zip(axes, UNITS[3]['x']), start=1):
        ax.plot(response.time, _signal(response, f'x{i}'), label=f'$x_{i}$')
        ax.set_ylabel(f'$x_{i}$ ({unit})')
    return _finish(fig, axes, response, t1)


#: The caption of Figure 17: u_s is a command through b0 in the model's
#: input units, not a rudder angle.
FIGURE_17_NOTE = (
    r'$u_s = -\hat\delta\,\alpha_2/b_0$ is the input the law commands, in '
    'the input units of model (65),\n'
    r'where $b_0 u_s$ is a yaw acceleration in deg/s$^2$ (the preset'
    "'" r's $b_0 = K\omega_n^2$ = {b0:.3g}):' '\n'
    'it is not a physical rudder angle (the paper\'s figure shows the same '
    'magnitudes);\n'
    r'$|u_s|$ peaks at {early:.1e} in the initial transient, {late:.1e} '
    r'for $t \geq 1$ s.')


def figure_17(response, t1=None):
    """Figure 17: Case 3 input command u_s (whole run, and after 1 s).

    With the preset's nominal gain b0 = K ω_n² ≈ 1.5e-6 the command
    u_s = -δ̂ α_2 / b0 is of order 1e7-1e9 in the input units of model
    (65) (b0 u_s in deg/s²): it is what the law asks of the input channel,
    not a physical rudder angle, and the axis and caption say so.
    """
    fig, axes = _axes(
        'Figure 17. The curve of control input $u_s(t)$ (Case 3)', rows=2)
    t, u = response.time, _signal(response, 'u')
    _control_panels(axes, t, u, '$u_s(t)$',
                    f'command $u_s$ ({UNITS[3]["u"]})')
    early, late = t < 1.0, t >= 1.0
    _caption(fig, FIGURE_17_NOTE.format(
        b0=SHIP_GAIN, early=np.abs(u[early]).max(initial=0.0),
        late=np.abs(u[late]).max(initial=0.0)))
    return _finish(fig, axes, response, t1)


#: Figure number -> function.
FIGURES = {k: globals()[f'figure_{k}'] for k in range(1, 18)}
#: Case number -> the figures that show it.
CASE_FIGURES = {1: tuple(range(1, 9)), 2: tuple(range(9, 15)),
                3: (15, 16, 17)}


def make_figure(number, response=None, t1=None):
    """Return figure `number` (1-17); figure 1 needs no response.

    `t1` marks the fault onset at that time (s) on the time plots; None
    (default) marks the onset `fault_onset` reads from the response, and
    none on a fault-free run.
    """
    if number not in FIGURES:
        raise ValueError(f"number must be 1..17; got {number!r}")
    return FIGURES[number]() if number == 1 else \
        FIGURES[number](response, t1=t1)
