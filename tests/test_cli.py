"""``adsc-control``: the package `adsc_control.cli`, ``reproduce``, the
help of every subcommand, ``--out`` checks, the sweep's time and figure."""

import ast
import errno
import json
import os
import pathlib
import subprocess
import sys
import types

import numpy as np
import pandas as pd
import pytest

import adsc_control as ac
from adsc_control import cli
from adsc_control.cli import _common, main
from adsc_control.metrics import case_metrics

PACKAGE = pathlib.Path(ac.__file__).parent
CLI = PACKAGE / 'cli'


# -- structure: a package, one module per subcommand, no circle -------------

def test_cli_is_a_package_of_one_module_per_subcommand():
    assert hasattr(cli, '__path__'), "adsc_control.cli is not a package"
    assert pathlib.Path(cli.__file__) == CLI / '__init__.py'
    for name in ('reproduce', 'compare', 'sweep', 'tune', '_common'):
        assert (CLI / f'{name}.py').is_file(), name
    for old in ('cli.py', 'compare_cli.py', 'sweep_cli.py'):
        assert not (PACKAGE / old).exists(), old
    assert [m.__name__ for m in cli.SUBCOMMANDS] == [
        'adsc_control.cli.reproduce', 'adsc_control.cli.compare',
        'adsc_control.cli.sweep', 'adsc_control.cli.tune']
    sub = build_subparsers()
    assert sorted(sub) == ['compare', 'reproduce', 'sweep', 'tune']


def build_subparsers():
    parser = cli.build_parser()
    action = next(a for a in parser._actions
                  if a.__class__.__name__ == '_SubParsersAction')
    return action.choices


def _imports_of_the_package_init(path):
    """The imports in `path` (a module of adsc_control/cli) that reach
    ``adsc_control.cli``'s ``__init__`` rather than a sibling module."""
    siblings = {p.stem for p in CLI.glob('*.py')} - {'__init__'}
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names
                      if a.name in ('adsc_control.cli',)]
        elif isinstance(node, ast.ImportFrom):
            where = ('.' * node.level) + (node.module or '')
            if where in ('.', 'adsc_control.cli'):
                # ``from . import x``: only sibling modules, not __init__'s
                found += [f"from {where} import {a.name}" for a in node.names
                          if a.name not in siblings]
            elif where in ('..', 'adsc_control'):
                found += [f"from {where} import cli" for a in node.names
                          if a.name == 'cli']
            elif where in ('..cli', '.__init__', 'adsc_control.cli.__init__'):
                found.append(f"from {where} import ...")
    return found


@pytest.mark.parametrize("path", sorted(p for p in CLI.glob('*.py')
                                        if p.name != '__init__.py'),
                         ids=lambda p: p.name)
def test_no_subcommand_module_imports_the_package_init(path):
    assert _imports_of_the_package_init(path) == []


def test_the_scan_finds_an_import_of_the_package_init(tmp_path):
    """The scan of the test above can fail: a circle as the old modules
    had it (``from .cli import check_out``) is found."""
    bad = tmp_path / 'bad.py'
    bad.write_text("from . import _common, main\nfrom .. import cli\n"
                   "import adsc_control.cli\n")
    assert _imports_of_the_package_init(bad) == [
        "from . import main", "from .. import cli", "adsc_control.cli"]


def test_no_module_of_the_package_names_the_old_modules():
    names = ('compare_cli', 'sweep_cli')
    users = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob('*.py')
             if any(n in p.read_text() for n in names)]
    assert users == []


# -- reproduce ---------------------------------------------------------------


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


def _fails_fast(argv, monkeypatch, capsys):
    """Run main(argv); it must exit 2 before any case is simulated."""
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated before checking --out")
    monkeypatch.setattr(cli.reproduce, 'reproduce_case', no_simulation)
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    assert 'Traceback' not in captured.err
    assert captured.err.startswith('usage: adsc-control reproduce')
    return captured.err.splitlines()[-1]


def test_out_at_a_file_is_an_error(tmp_path, monkeypatch, capsys):
    target = tmp_path / 'results.txt'
    target.write_text('keep me')
    line = _fails_fast(['reproduce', 'case1', '--out', str(target)],
                       monkeypatch, capsys)
    assert line == (f"adsc-control reproduce: error: argument --out: "
                    f"'{target}' is a file, not a folder")
    assert target.read_text() == 'keep me'


@pytest.mark.parametrize("below", ['sub', 'sub/deeper'])
def test_out_below_a_file_is_an_error(below, tmp_path, monkeypatch, capsys):
    target = tmp_path / 'results.txt'
    target.write_text('')
    out = target / below
    line = _fails_fast(['reproduce', 'all', '--out', str(out)],
                       monkeypatch, capsys)
    assert line == (f"adsc-control reproduce: error: argument --out: "
                    f"'{out}' lies below the file '{target}', not a folder")


@pytest.mark.parametrize("out, verb", [
    ('/proc/adsc-control-out', 'create'),
    ('/proc/adsc-control-out/deeper', 'create'),
    ('/proc', 'write into')])
def test_out_not_writable_names_the_true_reason(out, verb, monkeypatch,
                                               capsys):
    # the tests may run as root, which may write anywhere but in /proc;
    # there mkdir answers "no such file or directory", which is not why
    line = _fails_fast(['reproduce', 'case2', '--out', out],
                       monkeypatch, capsys)
    head = (f"adsc-control reproduce: error: argument --out: cannot {verb} "
            f"the folder '{out}': ")
    assert line.startswith(head), line
    reason = line[len(head):]
    assert reason in ("permission denied", "the file system of '/proc' "
                      "does not allow new files or folders in it"), line
    assert line == line.lower()


@pytest.mark.parametrize("code, reason", [
    (errno.EACCES, "permission denied"),
    (errno.EROFS, "read-only file system"),
    (errno.ENOSPC, "no space left on device")])
@pytest.mark.parametrize("command", [
    ['reproduce', 'case1'], ['compare', '--orders', '2'],
    ['sweep', '--scenarios', '2']])
def test_unwritable_out_exits_2_naming_argument_path_and_reason(
        command, code, reason, tmp_path, monkeypatch, capsys):
    out = tmp_path / 'locked' / 'out'

    def refuse(self, *args, **kwargs):
        raise OSError(code, os.strerror(code), str(self))
    monkeypatch.setattr(pathlib.Path, 'mkdir', refuse)
    with pytest.raises(SystemExit) as exc:
        main([*command, '--out', str(out)])
    assert exc.value.code == _common.EXIT_USAGE == 2
    captured = capsys.readouterr()
    assert captured.out == '' and 'Traceback' not in captured.err
    assert captured.err.splitlines()[-1] == (
        f"adsc-control {command[0]}: error: argument --out: cannot create "
        f"the folder '{out}': {reason}")


def test_out_that_takes_no_files_is_an_error(tmp_path, monkeypatch):
    """The folder exists but a file cannot be made in it."""
    import tempfile

    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")
    monkeypatch.setattr(tempfile, 'NamedTemporaryFile', refuse)
    assert cli.check_out(str(tmp_path)) == (
        f"argument --out: cannot write into the folder '{tmp_path}': "
        f"permission denied")


def test_empty_out_is_an_error(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    line = _fails_fast(['reproduce', 'case1', '--out', ''], monkeypatch,
                       capsys)
    assert line == ("adsc-control reproduce: error: argument --out: "
                    "expected a folder, got an empty path (use --out . "
                    "for the working directory)")
    assert list(tmp_path.iterdir()) == []


def test_default_out_is_checked_too(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / 'figures').write_text('')
    line = _fails_fast([], monkeypatch, capsys)
    assert line.endswith("argument --out: 'figures' is a file, not a folder")


def test_good_out_is_created_and_left_clean(tmp_path):
    out = tmp_path / 'a' / 'b'
    assert cli.check_out(str(out)) is None
    assert out.is_dir() and list(out.iterdir()) == []


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(['--version'])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"adsc-control {ac.__version__}\n"


def test_version_from_the_command_line():
    run = subprocess.run([sys.executable, '-m', 'adsc_control', '--version'],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout == f"adsc-control {ac.__version__}\n"


def test_reproduce_on_the_compiled_engine(tmp_path):
    import json
    assert main(['reproduce', 'case1', '--engine', 'numba',
                 '--out', str(tmp_path)]) == 0
    compiled = json.loads((tmp_path / 'case1_metrics.json').read_text())
    assert compiled['engine'] == 'numba' and compiled['success']
    reference = case_metrics(ac.paper_case(1).simulate())
    for a, b in zip(compiled['windows'], reference['windows']):
        assert a['max_abs_e'] == pytest.approx(b['max_abs_e'], rel=1e-2)


# -- help: a description and an epilog for every subcommand ----------------

@pytest.mark.parametrize("command, says", [
    ('reproduce', ["Simulate the simulation cases", "figure_NN.png",
                   "caseK_metrics.json"]),
    ('compare', ["Compare the paper's law", "complexity.txt",
                 "compare_<scenario>.txt", "bandwidth.txt"]),
    ('sweep', ["Simulate random actuator-fault scenarios", "sweep.csv",
               "sweep.png"])])
def test_every_subcommand_help_has_a_description_and_an_epilog(
        command, says, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, '--help'])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: adsc-control {command}")
    for words in [*says, 'examples:', f'adsc-control {command} ',
                  'exit status: 0']:
        assert words in text, words
    parser = build_subparsers()[command]
    assert len(parser.description) > 200 and len(parser.epilog) > 100


def test_top_level_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(['--help'])
    text = capsys.readouterr().out
    for command in ('reproduce', 'compare', 'sweep', 'tune'):
        assert f"\n  {command} " in text, command
    assert 'exit status' in text.lower()


# -- sweep: the time it prints, its figure ---------------------------------

def _fake_table(n, seed=0, failed=0.1):
    """A table as `sweep` on `random_faults` returns, without running."""
    rng = np.random.default_rng(seed)
    table = pd.DataFrame({
        'fault': ['bias'] * n, 't1': rng.uniform(0, 15, n),
        'rho': rng.uniform(0.1, 1, n), 'rho_amp': rng.uniform(0, 0.1, n),
        'max_abs_e': 10 ** rng.uniform(-3, 0, n),
        'success': rng.random(n) >= failed})
    table.index.name = 'scenario'
    return table


def _sweep_with_clock(monkeypatch, tmp_path, readings, attrs=None, n=5):
    """Run ``sweep`` through `main` on a fake sweep and a fake clock."""
    import adsc_control.sweeps as sweeps
    clock = iter(readings)
    monkeypatch.setattr(_common, 'clock', lambda: next(clock))

    def fake_sweep(case, scenarios, **kwargs):
        assert len(scenarios) == n and kwargs['progress'] is False
        table = _fake_table(n)
        table.attrs.update(attrs or {})
        return table
    monkeypatch.setattr(sweeps, 'sweep', fake_sweep)
    assert main(['sweep', '--scenarios', str(n), '--workers', '1',
                 '--t-final', '2', '--no-progress',
                 '--out', str(tmp_path)]) == 0
    return sorted(p.name for p in tmp_path.iterdir())


def test_sweep_prints_the_time_it_measured(tmp_path, monkeypatch, capsys):
    names = _sweep_with_clock(monkeypatch, tmp_path, [100.0, 112.5])
    assert names == ['sweep.csv', 'sweep.parquet', 'sweep.png']
    out = capsys.readouterr().out
    assert "done in 12.5 s (0.4 scenarios/s): " in out, out


def test_sweep_prints_the_seconds_its_bar_showed(tmp_path, monkeypatch,
                                                 capsys):
    """A sweep that reports its phases (the seconds of its progress bars)
    is timed by them, not by a second clock of the CLI."""
    _sweep_with_clock(monkeypatch, tmp_path, [100.0, 112.5],
                      {'timing': {'compile_s': 2.0, 'run_s': 8.0}})
    out = capsys.readouterr().out
    assert "done in 8.0 s (0.6 scenarios/s) after 2.0 s compiling: " in out
    assert "12.5" not in out


def test_sweep_runs_through_main(tmp_path, capsys):
    out = tmp_path / 'sweep'
    assert main(['sweep', '--scenarios', '1', '--seed', '1', '--out',
                 str(out), '--workers', '1', '--engine', 'python',
                 '--t-final', '1.5', '--no-progress']) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        'sweep.csv', 'sweep.parquet', 'sweep.png']
    printed = capsys.readouterr().out
    assert "on 1 worker process, engine python" in printed
    assert " of 1 ran to 1.5 s" in printed


def _display_points(ax):
    """The data points of `ax`'s scatters and bars, in display pixels."""
    points = [c.get_offset_transform().transform(c.get_offsets())
              for c in ax.collections if len(c.get_offsets())]
    for patch in ax.patches:
        box = patch.get_window_extent()
        if box.height > 0:
            points.append(np.array([[box.x0, box.y1], [box.x1, box.y1],
                                    [(box.x0 + box.x1) / 2, box.y1]]))
    return np.concatenate(points)


@pytest.mark.parametrize("number, failed", [(1, 0.1), (2, 0.0), (3, 0.5)])
def test_sweep_figure_legend_covers_no_data(number, failed):
    import matplotlib
    matplotlib.use('Agg')
    from adsc_control.cli.sweep import figure
    table = _fake_table(400, seed=number, failed=failed)
    fig = figure(table, types.SimpleNamespace(number=number,
                                              t_final=20.0))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes
                                   if ax.get_legend() is not None]
    assert legends, "no legend"
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), \
                "legend inside the axes"
            points = _display_points(ax)
            inside = ((points[:, 0] >= box.x0) & (points[:, 0] <= box.x1)
                      & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1))
            assert not inside.any(), "legend over data"
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_sweep_figure_titles_centred_and_axes_labelled_with_units():
    import re
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from adsc_control.cli.sweep import figure
    fig = figure(_fake_table(50), types.SimpleNamespace(number=2,
                                                         t_final=20.0))
    for ax in fig.axes:
        assert ax.get_title(loc='center'), "a panel without a title"
        assert ax.get_title(loc='left') == ax.get_title(loc='right') == ''
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert re.search(r"\((-|s|rad|deg|count)\)$", label), label
    assert 'max |e| on [1, 20] s (rad)' in fig.axes[0].get_xlabel()
    assert fig.get_suptitle()
    plt.close(fig)
