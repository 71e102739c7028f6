"""Figures of merit of a simulated case."""

import numpy as np

__all__ = ['case_metrics', 'format_metrics']


def _signal(response, name):
    return np.asarray(response.outputs[response.output_labels.index(name)])


def case_metrics(response, t_final=None, windows=None):
    """Tracking and effort figures of a closed-loop response.

    Parameters
    ----------
    response : control.TimeResponseData
        From `PaperCase.simulate` (outputs ``e``, ``u``, ``delta_hat``).
    t_final : float, optional
        End of the last window (default the last time point).
    windows : sequence of (float, float), optional
        Windows [a, b] for max|e| and RMS e (default [0,1], [1,5], [5,10],
        [10,T]).

    Returns
    -------
    dict
        ``windows``: one entry per window with ``max_abs_e``, ``rms_e``;
        ``peak_abs_u``; ``delta_hat_range`` (min, max); ``success``.
    """
    t = np.asarray(response.time)
    T = float(t[-1]) if t_final is None else float(t_final)
    if windows is None:
        windows = [(0.0, 1.0), (1.0, 5.0), (5.0, 10.0), (10.0, T)]
    e, u = _signal(response, 'e'), _signal(response, 'u')
    dh = _signal(response, 'delta_hat')
    rows = []
    for a, b in windows:
        mask = (t >= a) & (t <= b)
        if not mask.any():
            raise ValueError(f"window [{a}, {b}] holds no time point")
        rows.append(dict(window=[a, b],
                         max_abs_e=float(np.abs(e[mask]).max()),
                         rms_e=float(np.sqrt(np.mean(e[mask] ** 2)))))
    return dict(windows=rows, peak_abs_u=float(np.abs(u).max()),
                delta_hat_range=[float(dh.min()), float(dh.max())],
                success=bool(response.success))


def format_metrics(name, metrics):
    """Render `case_metrics` (plus optional extras) as a text table."""
    lines = [f"{name}", f"  {'window (s)':>14}  {'max|e|':>10}  {'RMS e':>10}"]
    for row in metrics['windows']:
        a, b = row['window']
        lines.append(f"  {f'[{a:g}, {b:g}]':>14}  {row['max_abs_e']:10.4g}"
                     f"  {row['rms_e']:10.4g}")
    lo, hi = metrics['delta_hat_range']
    lines.append(f"  peak |u|          {metrics['peak_abs_u']:.4g}")
    lines.append(f"  delta_hat range   [{lo:.4g}, {hi:.4g}]")
    for key in ('success', 'rhs_evaluations', 'wall_time_s'):
        if key in metrics:
            value = metrics[key]
            value = f"{value:.3g}" if isinstance(value, float) else value
            lines.append(f"  {key.replace('_', ' '):<17} {value}")
    return "\n".join(lines)
