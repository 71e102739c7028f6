"""``adsc-control compare``, from adsc_control.cli.compare."""

import argparse
import json

import pytest

from adsc_control.cli import compare as compare_cli
from adsc_control.cli import main


def parse(argv):
    parser = argparse.ArgumentParser(prog='adsc-control')
    sub = parser.add_subparsers(dest='command')
    compare_cli.add_parser(sub)
    return parser.parse_args(argv)


def test_parse_orders():
    assert compare_cli.parse_orders('2-4') == (2, 3, 4)
    assert compare_cli.parse_orders('2,5') == (2, 5)
    for bad in ('', 'a-b', '0-3', '3,x'):
        with pytest.raises(ValueError, match="orders must be"):
            compare_cli.parse_orders(bad)


def test_compare_writes_tables_and_figures(tmp_path, capsys):
    out = tmp_path / 'cmp'
    args = parse(['compare', '--case', '1', '--out', str(out), '--orders',
                  '2-3', '--t-final', '7.5', '--controllers', 'paper'])
    assert args.run(args) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(
        ['complexity.txt', 'complexity.json', 'complexity.png']
        + [f'compare_{s}.{ext}' for s in ('paper_fault', 'rate_limit',
                                          'saturation')
           for ext in ('txt', 'json', 'png')])
    table = json.loads((out / 'complexity.json').read_text())
    assert table['orders'] == [2, 3]
    rate = json.loads((out / 'compare_rate_limit.json').read_text())
    assert rate['rows'][0]['name'] == 'paper (DSC)'
    assert not rate['rows'][0]['success']     # the paper's law diverges
    printed = capsys.readouterr().out
    assert 'BS ops tree' in printed and 'case 1, saturation' in printed
    assert 'engine numba; converged tolerance' in printed
    assert rate['settings']['solve_ivp_kwargs'] == {'rtol': 1e-6,
                                                    'atol': 1e-9}


def test_loose_look_and_scenario_keys(tmp_path, capsys):
    from adsc_control.baselines import CASE1_KEYS
    out = tmp_path / 'loose'
    args = parse(['compare', '--out', str(out), '--orders', '2',
                  '--t-final', '6', '--controllers', 'backstepping',
                  '--loose'])
    assert args.run(args) == 0
    saved = json.loads((out / 'compare_paper_fault.json').read_text())
    assert saved['settings']['solve_ivp_kwargs'] == {}
    assert saved['settings']['fine'] is False
    assert 'scipy tolerance' in capsys.readouterr().out
    assert compare_cli.scenario_keys('paper fault') == CASE1_KEYS
    assert 'command-filtered-best' not in compare_cli.scenario_keys(
        'rate limit')
    assert compare_cli.scenario_keys('saturation', ['paper']) == ('paper',)


@pytest.mark.parametrize("argv, message", [
    (['--orders', 'x'], "argument --orders"),
    (['--t-final', '3'], "argument --t-final"),
    (['--controllers', 'pid'], "argument --controllers"),
    (['--saturation-limit', '0'], "argument --saturation-limit"),
])
def test_bad_arguments_fail_at_once(tmp_path, capsys, argv, message):
    args = parse(['compare', '--out', str(tmp_path)] + argv)
    with pytest.raises(SystemExit):
        args.run(args)
    assert message in capsys.readouterr().err


def test_bad_case_is_refused(capsys):
    with pytest.raises(SystemExit):
        parse(['compare', '--case', '2'])
    assert 'invalid choice' in capsys.readouterr().err


def test_compare_through_main_checks_arguments_first(tmp_path, capsys):
    out = tmp_path / 'never'
    with pytest.raises(SystemExit) as exc:
        main(['compare', '--out', str(out), '--orders', '0-2'])
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "adsc-control compare: error: argument --orders: orders must be a "
        "range 'a-b' or a list 'a,b,c' of orders >= 1; got '0-2'")
    assert not out.exists()         # nothing created for a bad command
