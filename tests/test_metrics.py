import numpy as np
import pytest

import control
from adsc_control.metrics import case_metrics, format_metrics


def synthetic(t, e, u, dh):
    return control.TimeResponseData(
        t, np.vstack([e, u, dh]), output_labels=['e', 'u', 'delta_hat'],
        issiso=False)


def test_metrics_by_hand():
    t = np.linspace(0, 20, 2001)
    e = np.where(t < 1, 1.0, 0.0) + np.where(t >= 10, 0.5 * np.sin(t), 0.0)
    u = -3 * np.cos(t)
    dh = 0.01 + t
    m = case_metrics(synthetic(t, e, u, dh))
    w = {tuple(r['window']): r for r in m['windows']}
    assert w[(0.0, 1.0)]['max_abs_e'] == 1.0
    mask = (t >= 0) & (t <= 1)
    assert w[(0.0, 1.0)]['rms_e'] == pytest.approx(
        np.sqrt(np.mean(e[mask] ** 2)))
    assert w[(1.0, 5.0)]['max_abs_e'] == 0.0
    late = t >= 10
    assert w[(10.0, 20.0)]['max_abs_e'] == pytest.approx(
        np.abs(0.5 * np.sin(t[late])).max())
    assert m['peak_abs_u'] == pytest.approx(3.0)
    assert m['delta_hat_range'] == [pytest.approx(0.01), pytest.approx(20.01)]
    text = format_metrics("demo", m)
    assert "[10, 20]" in text and "peak |u|" in text


def test_metrics_empty_window():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="window"):
        case_metrics(synthetic(t, t, t, t), windows=[(5.0, 6.0)])
