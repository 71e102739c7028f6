"""Figures of merit of a simulated case.

The figures are taken from every point the run offers: the output times
and, where the response carries them (``simulate(..., record_steps=True)``,
the default of `PaperCase.simulate`), the steps the solver accepted. So
an extremum between two output times is not missed, integrals are exact
to the solver's tolerance, and the figures do not depend on how many
output points were asked for. Means and integrals are over time
(trapezoidal rule on that merged grid), not over samples.
"""

import math

import numpy as np

__all__ = ['case_metrics', 'signal_figures', 'merged_points',
           'format_metrics', 'DEFAULT_WINDOWS']

#: The windows of max|e| and RMS e, in seconds (the last ends at T).
DEFAULT_WINDOWS = ((0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, None))


def merged_points(response, names):
    """(t, {name: values}): the outputs `names` of `response` over its
    output times and, where it carries them, its accepted steps (up to
    its last output time), sorted, one value a time."""
    def signals(resp):
        labels = list(resp.output_labels)
        missing = [n for n in names if n not in labels]
        if missing:
            raise ValueError(f"response has no output {missing[0]!r}; its "
                             f"outputs are {labels}")
        outputs = np.atleast_2d(np.asarray(resp.outputs))
        return np.asarray(resp.time, dtype=float), np.stack(
            [outputs[labels.index(n)] for n in names])

    t, values = signals(response)
    steps = getattr(response, 'steps', None)
    if steps is not None and np.size(steps.time):
        ts, vs = signals(steps)
        keep = ts <= (t[-1] if t.size else -math.inf)
        t = np.concatenate((t, ts[keep]))
        values = np.concatenate((values, vs[:, keep]), axis=1)
        t, first = np.unique(t, return_index=True)   # sorted, one a time
        values = values[:, first]
    return t, dict(zip(names, values))


def _integral(t, y):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) \
        if t.size > 1 else 0.0


def signal_figures(t, e, u, delta_hat, windows):
    """The figures of merit of sampled signals.

    Parameters
    ----------
    t : ndarray
        Increasing times (s).
    e, u, delta_hat : ndarray
        Tracking error, control and δ̂ at `t`.
    windows : sequence of (float, float)
        Windows [a, b] (s) for max|e| and RMS e.

    Returns
    -------
    dict
        See `case_metrics`.
    """
    rows = []
    for a, b in windows:
        mask = (t >= a) & (t <= b)
        if not mask.any():
            raise ValueError(f"window [{a:g}, {b:g}] holds no time point of "
                             f"the run (it spans [{t[0]:g}, {t[-1]:g}] s)")
        tw, ew = t[mask], e[mask]
        # the window's edges, interpolated where no point falls on them
        # (an error steep at t = 1 s would otherwise depend on the grid)
        edges = [x for x in (a, b) if t[0] <= x <= t[-1] and x not in tw]
        if edges:
            tw = np.concatenate((tw, edges))
            ew = np.concatenate((ew, np.interp(edges, t, e)))
            order = np.argsort(tw)
            tw, ew = tw[order], ew[order]
        span = tw[-1] - tw[0]
        rms = math.sqrt(_integral(tw, ew ** 2) / span) if span > 0 \
            else float(abs(ew[0]))
        rows.append(dict(window=[a, b], max_abs_e=float(np.abs(ew).max()),
                         rms_e=rms))
    return dict(windows=rows, peak_abs_u=float(np.abs(u).max()),
                control_energy=_integral(t, u ** 2),
                delta_hat_range=[float(delta_hat.min()),
                                 float(delta_hat.max())])


def case_metrics(response, t_final=None, windows=None):
    """Tracking and effort figures of a closed-loop response.

    Parameters
    ----------
    response : control.TimeResponseData
        From `PaperCase.simulate` (outputs ``e``, ``u``, ``delta_hat``);
        with ``steps`` (`SimulationResponse.steps`) the solver's accepted
        steps count too.
    t_final : float, optional
        End of the last default window (default the last time point).
    windows : sequence of (float, float), optional
        Windows [a, b] for max|e| and RMS e (default `DEFAULT_WINDOWS`:
        [0,1], [1,5], [5,10], [10,T]).

    Returns
    -------
    dict
        ``windows``: one entry per window with ``max_abs_e`` and
        ``rms_e`` (the root of the time average of e², s⁻¹∫e² dt);
        ``peak_abs_u``; ``control_energy`` (∫u² dt over the run);
        ``delta_hat_range`` (min, max); ``success``; ``stop_time`` (the
        time the run stopped, None if it succeeded); ``points`` (how
        many points the figures were taken from) and ``steps`` (whether
        the solver's accepted steps were among them).

    Examples
    --------
    >>> import numpy as np, control
    >>> t = np.linspace(0.0, 2.0, 201)
    >>> resp = control.TimeResponseData(
    ...     t, np.vstack([np.sin(t), 2 * np.ones_like(t), t]), issiso=False,
    ...     output_labels=['e', 'u', 'delta_hat'])
    >>> m = case_metrics(resp, windows=[(0.0, 2.0)])
    >>> round(m['control_energy'], 6), m['delta_hat_range']
    (8.0, [0.0, 2.0])
    """
    t, s = merged_points(response, ('e', 'u', 'delta_hat'))
    if not t.size:
        raise ValueError("response holds no time point")
    T = float(t[-1]) if t_final is None else float(t_final)
    if windows is None:
        windows = [(a, T if b is None else b) for a, b in DEFAULT_WINDOWS]
    out = signal_figures(t, s['e'], s['u'], s['delta_hat'], windows)
    success = bool(response.success)
    out.update(success=success,
               stop_time=None if success else float(t[-1]),
               points=int(t.size),
               steps=getattr(response, 'steps', None) is not None)
    return out


def format_metrics(name, metrics):
    """Render `case_metrics` (plus optional extras) as a text table."""
    lines = [f"{name}", f"  {'window (s)':>14}  {'max|e|':>10}  {'RMS e':>10}"]
    for row in metrics['windows']:
        a, b = row['window']
        lines.append(f"  {f'[{a:g}, {b:g}]':>14}  {row['max_abs_e']:10.4g}"
                     f"  {row['rms_e']:10.4g}")
    lo, hi = metrics['delta_hat_range']
    lines.append(f"  peak |u|          {metrics['peak_abs_u']:.4g}")
    if 'control_energy' in metrics:
        lines.append(f"  integral u^2 dt   {metrics['control_energy']:.4g}")
    lines.append(f"  delta_hat range   [{lo:.4g}, {hi:.4g}]")
    for key in ('success', 'stop_time', 'tolerance', 'rhs_evaluations',
                'wall_time_s'):
        if metrics.get(key) is not None:
            value = metrics[key]
            value = f"{value:.3g}" if isinstance(value, float) else value
            lines.append(f"  {key.replace('_', ' '):<17} {value}")
    return "\n".join(lines)
