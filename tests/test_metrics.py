import numpy as np
import pytest

import control
from adsc_control.metrics import case_metrics, format_metrics


def synthetic(t, e, u, dh):
    return control.TimeResponseData(
        t, np.vstack([e, u, dh]), output_labels=['e', 'u', 'delta_hat'],
        issiso=False)


def test_metrics_by_hand():
    """Against the integrals done by hand: RMS e is the root of the time
    average of e², ∫u² dt the integral over the run."""
    t = np.linspace(0, 20, 2001)
    e = np.where(t >= 10, 0.5 * np.sin(t), np.sin(t) * (t <= 1))
    u = -3 * np.cos(t)
    dh = 0.01 + t
    m = case_metrics(synthetic(t, e, u, dh))
    w = {tuple(r['window']): r for r in m['windows']}
    assert w[(0.0, 1.0)]['max_abs_e'] == pytest.approx(np.sin(1.0))
    # ∫_0^1 sin² = 1/2 - sin(2)/4
    assert w[(0.0, 1.0)]['rms_e'] == pytest.approx(
        np.sqrt(0.5 - np.sin(2.0) / 4), rel=1e-4)
    assert w[(1.0, 5.0)]['max_abs_e'] == pytest.approx(np.sin(1.0))
    late = t >= 10
    assert w[(10.0, 20.0)]['max_abs_e'] == pytest.approx(
        np.abs(0.5 * np.sin(t[late])).max())
    # ∫_10^20 sin² = 5 - (sin 40 - sin 20)/4
    assert w[(10.0, 20.0)]['rms_e'] == pytest.approx(
        0.5 * np.sqrt((5 - (np.sin(40.0) - np.sin(20.0)) / 4) / 10),
        rel=1e-4)
    # ∫_0^20 9 cos² = 9 (10 + sin(40) / 4)
    assert m['control_energy'] == pytest.approx(9 * (10 + np.sin(40.0) / 4),
                                                rel=1e-4)
    assert m['peak_abs_u'] == pytest.approx(3.0)
    assert m['delta_hat_range'] == [pytest.approx(0.01), pytest.approx(20.01)]
    assert m['success'] and m['stop_time'] is None and not m['steps']
    text = format_metrics("demo", m)
    assert "[10, 20]" in text and "peak |u|" in text
    assert "integral u^2 dt" in text


def _with_steps(t, values, ts, steps_values):
    resp = synthetic(t, *values)
    resp.steps = synthetic(ts, *steps_values)
    return resp


def test_the_solvers_steps_count_and_sampling_does_not():
    """A spike of u between two output times: the output times miss it,
    the accepted steps do not, whatever the output grid."""
    def signals(t):
        u = 1.0 + 99.0 * np.exp(-((t - 0.0123) / 1e-4) ** 2)
        return np.sin(t), u, 0.01 + 0 * t
    fine = np.union1d(np.linspace(0, 2, 4001), [0.0123])   # the steps
    figures = []
    for n in (11, 101, 201):
        t = np.linspace(0, 2, n)
        figures.append(case_metrics(
            _with_steps(t, signals(t), fine, signals(fine)),
            windows=[(0.0, 2.0)]))
        sampled = case_metrics(synthetic(t, *signals(t)),
                               windows=[(0.0, 2.0)])
        assert sampled['peak_abs_u'] < 10
    for m in figures:
        assert m['steps'] and m['peak_abs_u'] == pytest.approx(100.0)
        assert m['peak_abs_u'] == figures[0]['peak_abs_u']
        assert m['control_energy'] == pytest.approx(
            figures[-1]['control_energy'], rel=1e-3)


def test_a_window_edge_between_points_is_interpolated():
    t = np.linspace(0, 2, 21)                   # 0.1 s apart
    e = 3.0 - t                                 # largest at the window's start
    m = case_metrics(synthetic(t, e, 0 * t, 0 * t), windows=[(0.95, 2.0)])
    assert m['windows'][0]['max_abs_e'] == pytest.approx(2.05)


def test_metrics_empty_window():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="window"):
        case_metrics(synthetic(t, t, t, t), windows=[(5.0, 6.0)])
