"""``adsc-control reproduce ... --check-convergence``."""

import pytest

from adsc_control import cli
from adsc_control.cli import build_parser, main


def test_flag_is_off_by_default():
    args = build_parser().parse_args(['reproduce', 'case1'])
    assert args.check_convergence is False
    args = build_parser().parse_args(['reproduce', 'all',
                                      '--check-convergence'])
    assert args.check_convergence is True


def test_check_convergence_prints_the_table(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main(['reproduce', 'case1', '--engine', 'numba',
                   '--check-convergence'])
    out = capsys.readouterr().out
    assert "case 1: running at 4 tolerances on the numba engine" in out
    assert "figures of merit by solver tolerance" in out
    for text in ('rtol 1e-03', 'rtol 1e-09', 'max_abs_e[10,20]',
                 'peak_abs_u', 'delta_hat_min', 't_end', 'converged'):
        assert text in out, text
    # every figure of Case 1 has converged at 1e-7 against 1e-9
    assert status == 0 and "not converged" not in out
    assert not list(tmp_path.iterdir())     # no figures, no --out folder


def test_status_is_1_when_a_figure_has_not_converged(capsys, monkeypatch):
    """At rtol 1e-2 against 1e-3, δ̂'s minimum has not converged."""
    import sys
    module = sys.modules['adsc_control.convergence']
    study = module.convergence
    monkeypatch.setattr(module, 'convergence', lambda number, engine: study(
        number, rtols=(1e-2, 1e-3), engine=engine))
    assert cli.check_convergence([1], 'numba') == 1
    out = capsys.readouterr().out
    assert "case 1: not converged:" in out and "delta_hat_min" in out


@pytest.mark.parametrize("argv", [['reproduce', '--check-convergence'],
                                  ['reproduce', 'case1',
                                   '--check-convergence=yes']])
def test_bad_use_exits_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
