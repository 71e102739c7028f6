import json

import pytest

from adsc_control.cli import main
from adsc_control.metrics import case_metrics


def test_reproduce_all_writes_figures_and_metrics(tmp_path, capsys,
                                                  responses):
    assert main(['reproduce', 'all', '--out', str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob('*.png'))
    assert pngs == [f'figure_{k:02d}.png' for k in range(1, 18)]
    for number, t_final in [(1, 20.0), (2, 20.0), (3, 30.0)]:
        written = json.loads(
            (tmp_path / f'case{number}_metrics.json').read_text())
        direct = case_metrics(responses[number], t_final)
        assert len(written['windows']) == 4
        for got, want in zip(written['windows'], direct['windows']):
            assert got['window'] == want['window']
            assert got['max_abs_e'] == pytest.approx(want['max_abs_e'],
                                                     rel=1e-9)
            assert got['rms_e'] == pytest.approx(want['rms_e'], rel=1e-9)
        assert written['peak_abs_u'] == pytest.approx(direct['peak_abs_u'],
                                                      rel=1e-9)
        assert written['delta_hat_range'] == pytest.approx(
            direct['delta_hat_range'], rel=1e-9)
        assert written['success'] is True and written['rhs_evaluations'] > 0
        assert written['wall_time_s'] > 0
    out = capsys.readouterr().out
    assert 'max|e|' in out and '[10, 20]' in out and '[10, 30]' in out


@pytest.mark.parametrize("argv", [['reproduce', 'case9'], ['reproduce'],
                                  ['bogus'], ['reproduce', 'case1', '--x']])
def test_bad_arguments_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert 'usage' in capsys.readouterr().err
