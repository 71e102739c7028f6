"""README's tables of measured results come out of the data file, and the
data file holds what the code computes now.

The first tests need no simulation: README's marked tables must equal
what ``adsc_control/data/report.json`` renders. The last recompute the
cheap entries of the data file (Case 1's figures and a few faults on the
numba engine at the stored tolerance, the operation counts of the
complexity table) and compare them with the stored values to `REL`
relative: the numba engine's steps are its own, so anything beyond that
is a change of the code (or of numpy, numba) to look at, and the fix is
``python -m adsc_control.report`` then ``--write-readme``.
"""

import copy
import math
import pathlib

import pytest

from adsc_control import report

ROOT = pathlib.Path(__file__).parent.parent
README = ROOT / "README.md"
#: Largest relative change of a recomputed figure against the data file.
REL = 1e-6


@pytest.fixture(scope="module")
def data():
    return report.load()


# -- README against the data file (no simulation) -----------------------------

def test_readme_marks_every_table(data):
    marked = report.marked(README.read_text(encoding='utf-8'))
    assert sorted(marked) == sorted(report.TABLES + tuple(report._ALSO))
    assert sorted(data['tables']) == sorted(report.TABLES)


def test_readme_tables_equal_the_data_file(data):
    marked = report.marked(README.read_text(encoding='utf-8'))
    rendered = report.render(data)
    for name, body in marked.items():
        assert body == rendered[name], (
            f"README's table {name!r} is not what the data file renders: "
            f"run python -m adsc_control.report --write-readme")


def test_check_command_passes():
    assert report.main(['--check']) == 0


def test_check_finds_a_typed_number(tmp_path, data, capsys):
    text = README.read_text(encoding='utf-8')
    body = report.marked(text)['cases']
    wrong = tmp_path / 'README.md'
    wrong.write_text(text.replace(body, body.replace('0.0370', '0.037', 1)),
                     encoding='utf-8')
    problems = report.check(data, [wrong])
    assert problems == ["README.md: table 'cases' differs from the data "
                        "file; run python -m adsc_control.report "
                        "--write-readme"]
    assert report.main(['--check', '--readme', str(wrong)]) == 1
    assert "differs" in capsys.readouterr().err
    assert report.main(['--write-readme', '--readme', str(wrong)]) == 0
    assert wrong.read_text(encoding='utf-8') == text


def test_check_wants_marked_tables(tmp_path, data):
    bare = tmp_path / 'plain.md'
    bare.write_text("# nothing marked\n")
    assert report.check(data, [bare]) == [
        "plain.md: no marked table (<!-- report:NAME -->)"]
    odd = tmp_path / 'odd.md'
    odd.write_text("<!-- report:nosuch -->\nx\n<!-- /report:nosuch -->\n")
    assert report.check(data, [odd]) == [
        "odd.md: table 'nosuch' is not in the data file"]
    with pytest.raises(ValueError, match=r"marks table\(s\) \['nosuch'\]"):
        report.rewrite(odd.read_text(), report.render(data))


def test_every_table_names_its_provenance(data):
    for name, table in data['tables'].items():
        for key in ('numpy', 'scipy', 'control', 'numba', 'python'):
            assert table['versions'][key], (name, key)
        assert table['date']
    for name in ('cases', 'faults'):
        table = data['tables'][name]
        assert table['engine'] == 'numba'
        assert table['tolerance'] == report.TOLERANCES[name]
    assert data['tables']['complexity']['versions']['sympy']
    for name in ('comparison', 'sweep'):
        table = data['tables'][name]
        assert table['engine'] == 'numba'
        assert table['tolerance'] == report.TOLERANCES[name] == {
            'rtol': 1e-6, 'atol': 1e-9}             # compare's converged
        rows = [r for s in table.get('scenarios', [table]) for r in s['rows']]
        assert {r['engine'] for r in rows} == {'numba'}
        assert not any('wall_time_s' in r for r in rows)   # no timings


def test_rendered_tables_state_tolerance_and_engine(data):
    rendered = report.render(data)
    assert "engine numba, rtol 1e-8, atol 1e-11" in \
        " ".join(rendered['cases'].split())
    assert "engine numba, rtol 1e-8, atol 1e-11" in \
        " ".join(rendered['faults'].split())
    assert "tolerance         rtol 1e-08, atol 1e-11" in rendered['reproduce']
    assert "| 2 | min δ̂ |" in rendered['tolerance']
    assert "sympy `count_ops` of u" in rendered['complexity']
    assert "µs" not in rendered['complexity']          # no timings
    for name in ('comparison', 'sweep'):
        text = " ".join(rendered[name].split())
        assert "engine numba, rtol 1e-6, atol 1e-9" in text
        assert "RHS evaluations are the numba engine's" in text


def test_readme_tables_say_what_the_data_says(data):
    """A few cells read back (a guard against a renderer that drops
    rows)."""
    rendered = report.render(data)
    rows = {r['case']: r for r in data['tables']['cases']['rows']}
    e1 = rows[1]['figures']['max_abs_e[2,20]']
    assert f"| {report._g(e1)} on [2, 20] s |" in rendered['cases']
    assert rendered['cases'].count("| `paper_case(") == 3
    faults = rendered['faults']
    assert faults.count("\n| `") == len(report.FAULT_ROWS)
    assert "| `rate_limit(rate=100)` |" in faults
    assert rendered['complexity'].count("\n| ") == len(
        data['tables']['complexity']['rows']) // 2     # one per order


def test_comparison_rows_read_back_the_data_file(data):
    """A rendered comparison row carries the stored max|e|, peak |u| and
    evaluations of its contender; a changed value changes the row."""
    table = data['tables']['comparison']
    paper = {s['name']: {r['key']: r for r in s['rows']}
             for s in table['scenarios']}['paper fault']
    row = paper['backstepping-gain']
    e = next(w['max_abs_e'] for w in row['windows']
             if w['window'] == [2.0, 20.0])
    rendered = report.render(data)['comparison']
    line = next(l for l in rendered.splitlines()
                if l.startswith("| backstepping, matched gains ("))
    cells = [c.strip() for c in line.strip('|').split(' | ')]
    assert cells[1] == report._m(e)
    assert cells[4] == report._peak(row['peak_abs_u'])
    assert cells[5] == report._int(row['rhs_evaluations'])
    assert rendered.count("\n| ") == len(             # one per contender
        {r['key'] for s in table['scenarios'] for r in s['rows']})
    changed = copy.deepcopy(data)
    for s in changed['tables']['comparison']['scenarios']:
        for r in s['rows']:
            if s['name'] == 'paper fault' and r['key'] == 'backstepping-gain':
                r['rhs_evaluations'] = 123456
    assert "| 123 456 |" in report.render(changed)['comparison']
    sweep = report.render(data)['sweep']
    assert sweep.count("\n| ") == len(data['tables']['sweep']['bandwidths'])


def test_comparison_without_numba_drops_evaluations(data):
    changed = copy.deepcopy(data)
    for s in changed['tables']['comparison']['scenarios']:
        for r in s['rows']:
            r['engine'] = 'python'
    text = report.render(changed)['comparison']
    assert text.splitlines()[2].endswith("| 14 750 |  |")
    assert "RHS evaluations left out" in " ".join(text.split())


@pytest.mark.parametrize("value, text", [
    (0.0370259, '0.0370'), (0.104811, '0.105'), (14751.7, '14800'),
    (3107.7, '3110'), (5.45855e9, '5.46e9'), (-0.025744, '-0.0257'),
    (10.5469, '10.5'), (0.0, '0'), (None, 'n/a'), (math.nan, 'n/a'),
    (999.6, '1000'), (99999.0, '1.00e5'), (2e-5, '2.00e-5')])
def test_number_format(value, text):
    assert report._g(value) == text


def test_outcome_words():
    window = [10.0, 20.0]
    ok = dict(success=True, figures={'max_abs_e[10,20]': 0.0371})
    lost = dict(success=True, figures={'max_abs_e[10,20]': 4.05})
    stall = dict(success=False, t_end=7.46, message="... stalled at ...",
                 figures={'delta_hat_max': 5e8})
    boom = dict(success=False, t_end=5.05, message="... diverged near ...",
                figures={'delta_hat_max': 20.0})
    assert report._outcome(ok, window) == (
        'tracks', "tracks (max\\|e\\| 0.037 on [10, 20] s)")
    assert report._outcome(lost, window)[0] == 'lost'
    assert report._outcome(stall, window) == (
        'fails', "stalls at 7.5 s, δ̂ winds up")
    assert report._outcome(boom, window) == ('fails', "diverges at 5.0 s")


def test_compute_names_tables():
    with pytest.raises(ValueError, match="tables must name tables among"):
        report.compute(['nosuch'])


def test_save_and_load_round_trip(tmp_path, data):
    path = tmp_path / 'report.json'
    changed = copy.deepcopy(data)
    changed['tables']['cases']['rows'][0]['figures']['x'] = math.nan
    report.save(changed, path)
    back = report.load(path)
    assert back['tables']['cases']['rows'][0]['figures']['x'] is None
    with pytest.raises(FileNotFoundError, match="no data file"):
        report.load(tmp_path / 'missing.json')


# -- the data file against what the code computes now -------------------------

def _close(stored, now, where):
    moved = []
    for name, old in stored.items():
        new = now.get(name)
        if old is None or new is None or not math.isfinite(new):
            if not (old is None and (new is None or not math.isfinite(new))):
                moved.append(f"{name}: stored {old!r}, now {new!r}")
        elif abs(new - old) > max(REL * abs(old), 1e-12):
            moved.append(f"{name}: stored {old!r}, now {new!r}")
    assert not moved, (f"{where} moved beyond {REL:g} relative; run python "
                       f"-m adsc_control.report and --write-readme:\n  "
                       + "\n  ".join(moved))


@pytest.mark.drift
def test_case1_is_what_the_code_computes(data):
    from adsc_control import paper_case
    table = data['tables']['cases']
    row = next(r for r in table['rows'] if r['case'] == 1)
    case = paper_case(1)
    now = report._run('cases', case, report._windows(case.t_final,
                                                     row['window']))
    assert now['success'] == row['success'] is True
    _close(row['figures'], now['figures'], "Case 1's figures")


@pytest.mark.drift
@pytest.mark.parametrize("name", ['float_fault', 'lock_in_place'])
def test_faults_are_what_the_code_computes(data, name):
    from adsc_control import faults, paper_case
    table = data['tables']['faults']
    row = next(r for r in table['rows'] if r['name'] == name)
    base = paper_case(1)
    case = report.with_fault(base, faults.FAULTS[name]())
    now = report._run('faults', case, report._windows(
        base.t_final, (5.0, base.t_final)))
    assert now['success'] == row['success']
    assert now['t_end'] == pytest.approx(row['t_end'], rel=REL)
    _close(row['figures'], now['figures'], f"Case 1 under {name}")


@pytest.mark.drift
def test_operation_counts_are_what_sympy_computes(data):
    pytest.importorskip('sympy')
    from adsc_control.baselines import complexity_table
    stored = {(r['order'], r['law']): r['sizes']
              for r in data['tables']['complexity']['rows']}
    table = complexity_table(orders=[2, 3, 4], repeat=1)
    for r in table.rows:
        sizes = stored[r['order'], r['law']]
        for key, value in sizes.items():
            assert r[key] == value, (r['order'], r['law'], key)
