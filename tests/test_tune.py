"""`adsc_control.tune`: the Pareto flag, reproducibility, failed trials
as rows, argument checks, the paper's design as a trial, the figure and
``adsc-control tune``.

Small and short: budgets of 3 to 12 trials of Case 1 over 2 s, serially
(`SerialExecutor`), so the module takes seconds once the compiled loop
is in numba's cache.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

import adsc_control as ac
from adsc_control.cli import main
from adsc_control.tune import (DEFAULT_SPACE, OBJECTIVES, default_window,
                               front_figure, pareto_front, tune)

T_FINAL = 2.0


@pytest.fixture(scope="module")
def case():
    return ac.paper_case(1, t_final=T_FINAL)


def _tune(case, space=None, budget=8, **kw):
    kw.setdefault('executor', ac.SerialExecutor())
    kw.setdefault('progress', False)
    kw.setdefault('plot', False)
    return tune(case, space, budget=budget, **kw)


@pytest.fixture(scope="module")
def result(case):
    """The default space, 12 trials (paper + 4 initial + 7 refined)."""
    return _tune(case, budget=12, seed=3, rounds=3)


# -- pareto_front, a pure function --------------------------------------------

def brute_front(values):
    values = np.asarray(values, dtype=float)
    n = len(values)
    out = []
    for i in range(n):
        if not np.isfinite(values[i]).all():
            out.append(False)
            continue
        dominated = False
        for j in range(n):
            if j == i or not np.isfinite(values[j]).all():
                continue
            if all(values[j] <= values[i]) and any(values[j] < values[i]):
                dominated = True
                break
        out.append(not dominated)
    return np.array(out, dtype=bool)


def test_pareto_front_of_a_hand_made_table():
    values = [[1.0, 5.0],     # front: least of objective 1
              [2.0, 3.0],     # front
              [2.0, 3.0],     # front: an equal row does not dominate
              [3.0, 3.0],     # dominated by [2, 3]
              [4.0, 1.0],     # front: least of objective 2
              [5.0, 5.0],     # dominated
              [np.nan, 0.0],  # never: a NaN
              [0.0, np.inf]]  # never: an infinity
    expected = [True, True, True, False, True, False, False, False]
    assert pareto_front(values).tolist() == expected
    assert brute_front(values).tolist() == expected


@pytest.mark.parametrize("seed", range(6))
def test_pareto_front_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n, k = rng.integers(1, 60), rng.integers(1, 4)
    values = rng.integers(0, 5, size=(n, k)).astype(float)   # many ties
    values[rng.random((n, k)) < 0.08] = np.nan
    values[rng.random((n, k)) < 0.04] = np.inf
    assert np.array_equal(pareto_front(values), brute_front(values))


def test_pareto_front_edge_cases():
    assert pareto_front(np.empty((0, 2))).tolist() == []
    assert pareto_front([3.0, 1.0, 1.0, 2.0]).tolist() == [False, True,
                                                           True, False]
    assert pareto_front([[np.nan, np.nan]]).tolist() == [False]
    with pytest.raises(ValueError, match="values must be a 2-d array"):
        pareto_front(np.zeros((2, 2, 2)))


# -- the search ---------------------------------------------------------------

def test_every_trial_is_a_row(result):
    table, figure = result
    assert figure is None
    assert len(table) == 12 and table.index.name == 'trial'
    assert list(table.origin).count('paper') == 1
    assert table.origin.iloc[0] == 'paper'
    assert (table.origin == 'initial').sum() == 6     # 2 per dimension
    assert (table.origin == 'refine').sum() == 5
    for key in list(DEFAULT_SPACE) + list(OBJECTIVES) + [
            'success', 'message', 't_end', 'evaluations', 'tolerance',
            'pareto']:
        assert key in table.columns, key
    assert table.attrs['window'] == default_window(T_FINAL) == (1.0, 2.0)
    assert table.attrs['objectives'] == ('max_abs_e', 'control_energy')
    # the drawn trials lie in the space, sampled on its (log) scale
    drawn = table[table.origin != 'paper']
    for key, (lo, hi) in DEFAULT_SPACE.items():
        assert drawn[key].between(lo, hi).all(), key


def test_the_pareto_flag_is_that_of_the_objectives(result):
    table, _ = result
    ok = table.success.to_numpy()
    values = table[['max_abs_e', 'control_energy']].to_numpy()
    assert np.array_equal(table.pareto.to_numpy(),
                          brute_front(values) & ok)
    assert table.pareto.any()


@pytest.fixture(scope="module")
def unconfirmed(case):
    """The same search without the confirmation: every figure is the
    search's own."""
    return _tune(case, budget=12, seed=3, rounds=3, confirm=None).table


def test_refinement_starts_from_the_front(unconfirmed):
    """Each refined trial lies within 5 steps (the round's σ, in units of
    each log range) of a trial of the front as it was before its round."""
    from adsc_control.tune import _SIGMA
    table = unconfirmed
    span = {k: math.log(hi / lo) for k, (lo, hi) in DEFAULT_SPACE.items()}
    keys = list(DEFAULT_SPACE)
    rounds = sorted(set(table['round']) - {0})
    sigmas = np.geomspace(*_SIGMA, num=len(rounds))
    assert len(rounds) == 3
    for r, sigma in zip(rounds, sigmas):
        before = table[table['round'] < r]
        front = before[pareto_front(before[['max_abs_e', 'control_energy']]
                                    .to_numpy())]
        for _, row in table[table['round'] == r].iterrows():
            dist = min(max(abs(math.log(row[k] / f[k])) / span[k]
                           for k in keys) for _, f in front.iterrows())
            assert dist <= 5 * sigma, (r, dist)


def test_same_seed_same_table(case, result):
    again, _ = _tune(case, budget=12, seed=3, rounds=3)
    pd.testing.assert_frame_equal(again, result.table)
    other, _ = _tune(case, budget=12, seed=4, rounds=3)
    assert not np.allclose(other.c1.iloc[1:], result.table.c1.iloc[1:])


def test_the_paper_design_is_a_row_measured_as_sweep_measures_it(case,
                                                                 result):
    table, _ = result
    paper = table.iloc[0]
    assert paper.origin == 'paper' and paper.success
    assert (paper.c1, paper.vartheta, paper.tau) == (2.7, 0.09, 0.02)
    row = ac.sweep(case, [{}], executor=ac.SerialExecutor(), progress=False,
                   windows=[(1.0, 2.0)], tolerance=paper.tolerance,
                   max_evaluations=2_000_000).iloc[0]
    assert paper.max_abs_e == row['max_abs_e_1_2']
    assert paper.rms_e == row['rms_e_1_2']
    assert paper.control_energy == row['control_energy']
    assert paper.peak_abs_u == row['peak_abs_u']


def test_the_front_is_confirmed_at_the_converged_tolerance(case, result):
    table, _ = result
    front = table[table.pareto]
    assert (front.tolerance == 'converged').all()
    assert table.attrs['confirmed'] >= len(front)
    assert set(table.tolerance) == {'scipy', 'converged'}
    # a confirmed row holds the figures of a converged run of its design
    k = front.index[-1]
    scenario = {key: table.loc[k, key] for key in DEFAULT_SPACE}
    row = ac.sweep(case, [scenario], executor=ac.SerialExecutor(),
                   progress=False, windows=[(1.0, 2.0)],
                   tolerance='converged', max_evaluations=2_000_000).iloc[0]
    assert table.loc[k, 'max_abs_e'] == row['max_abs_e_1_2']
    assert table.loc[k, 'control_energy'] == row['control_energy']


def test_without_confirmation_every_figure_is_the_search_s(unconfirmed):
    assert set(unconfirmed.tolerance) == {'scipy'}
    assert unconfirmed.attrs['confirmed'] == 0


def test_a_family_key_sets_every_member_and_the_window_is_settable(case):
    table, _ = _tune(case, {'tau': (0.01, 0.03)}, budget=3,
                     window=(1.5, 2.0), confirm=None)
    assert table.attrs['window'] == (1.5, 2.0)
    tau = float(table.tau.iloc[1])
    row = ac.sweep(case, [{'tau2': tau, 'tau3': tau}],
                   executor=ac.SerialExecutor(), progress=False,
                   windows=[(1.5, 2.0)], tolerance='scipy').iloc[0]
    assert table.max_abs_e.iloc[1] == row['max_abs_e_1.5_2']
    assert table.control_energy.iloc[1] == row['control_energy']


def test_a_family_whose_members_differ_is_nan_in_the_paper_row(case):
    table, _ = _tune(case, {'c': (1.0, 3.0)}, budget=2)
    assert math.isnan(table.c.iloc[0])          # c = (2.7, 1.5, 1.0)
    assert table.success.iloc[0]


def test_a_diverging_trial_is_a_row_off_the_front(case):
    """b0 < 0 turns the law's sign: the loop diverges at once."""
    table, _ = _tune(case, {'b0': (-1.0, 2.0, 'lin')}, budget=8, seed=1)
    failed = table[~table.success]
    assert len(failed) >= 1 and (failed.b0 < 0).all()
    assert not failed.pareto.any()
    assert failed[list(OBJECTIVES)].isna().all().all()
    assert failed.message.str.contains('diverged|stopped|stalled').all()
    assert table.success.iloc[0] and table.pareto.any()


def test_a_budget_of_evaluations_too_small_fails_every_trial(case):
    with pytest.warns(ac.AdscWarning, match="the front is empty"):
        table, _ = _tune(case, budget=4, max_evaluations=50)
    assert not table.success.any() and not table.pareto.any()
    assert table.message.str.contains('max_evaluations').all()


def test_budget_one_is_the_paper_design_alone(case):
    table, _ = _tune(case, budget=1)
    assert list(table.origin) == ['paper']


def test_a_paper_design_outside_the_space_warns(case):
    with pytest.warns(ac.ParameterWarning, match="c1=2.7"):
        table, _ = _tune(case, {'c1': (3.0, 5.0)}, budget=2)
    assert table.origin.iloc[0] == 'paper' and table.c1.iloc[0] == 2.7


# -- argument checks, before any run ------------------------------------------

@pytest.mark.parametrize("kwargs, error, match", [
    (dict(space={'tau_3': (0.01, 0.02)}), ValueError,
     r"space has unknown key 'tau_3' \(closest: 'tau3'"),
    (dict(space={'taus': (0.01, 0.02)}), ValueError,
     r"unknown key 'taus'.*family keys"),
    (dict(space={'c1': (5.0, 1.0)}), ValueError,
     r"space\['c1'\] must be finite bounds with low < high; got \(5.0, 1.0\)"),
    (dict(space={'c1': (1.0, 1.0)}), ValueError, r"low < high"),
    (dict(space={'c1': (1.0, math.inf)}), ValueError, r"finite bounds"),
    (dict(space={'c1': (math.nan, 2.0)}), ValueError, r"finite bounds"),
    (dict(space={'c1': ('a', 2.0)}), TypeError,
     r"space\['c1'\] bounds must be real numbers"),
    (dict(space={'c1': 2.0}), TypeError, r"space\['c1'\] must be a pair"),
    (dict(space={'b0': (-1.0, 1.0, 'log')}), ValueError,
     r"space\['b0'\]: a 'log' scale needs low > 0"),
    (dict(space={'c1': (1.0, 2.0, 'cubic')}), ValueError,
     r"the scale must be 'log' or 'lin'; got 'cubic'"),
    (dict(space={'c': (1.0, 2.0), 'c1': (1.0, 2.0)}), ValueError,
     r"space sets 'c1' twice: through 'c' and 'c1'"),
    (dict(space={}), ValueError, r"space must name at least one parameter"),
    (dict(space=[('c1', (1, 2))]), TypeError, r"space must be a dict"),
    (dict(objectives=('max_abs_e', 'energy')), ValueError,
     r"objectives must be names from .*got \['max_abs_e', 'energy'\]"),
    (dict(objectives=()), ValueError, r"objectives must be names"),
    (dict(objectives=('rms_e', 'rms_e')), ValueError, r"must not repeat"),
    (dict(budget=0), ValueError, r"budget must be at least 1; got 0"),
    (dict(budget=2.5), TypeError, r"budget must be an integer; got 2.5"),
    (dict(budget=True), TypeError, r"budget must be an integer; got True"),
    (dict(seed=-1), ValueError, r"seed must be at least 0; got -1"),
    (dict(window=(1.0, 3.0)), ValueError,
     r"window must satisfy 0 <= start < end <= 2 s .*got \(1.0, 3.0\)"),
    (dict(window=(1.5, 1.0)), ValueError, r"window must satisfy"),
    (dict(window='late'), TypeError, r"window must be a pair"),
    (dict(rounds=0), ValueError, r"rounds must be at least 1"),
    (dict(executor='pool'), TypeError, r"executor must be a concurrent"),
    (dict(executor=0), ValueError, r"executor must be at least 1"),
    (dict(progress='yes'), TypeError, r"progress must be True or False"),
    (dict(tolerance='tight'), ValueError,
     r"tolerance must be one of \['converged', 'scipy'\]; got 'tight'"),
    (dict(confirm='tight'), ValueError,
     r"confirm must be one of .* or None; got 'tight'"),
])
def test_bad_arguments_raise_naming_them(case, kwargs, error, match):
    kwargs.setdefault('executor', ac.SerialExecutor())
    space = kwargs.pop('space', None)
    with pytest.raises(error, match=match):
        tune(case, space, budget=kwargs.pop('budget', 2),
             progress=kwargs.pop('progress', False), plot=False, **kwargs)


def test_bad_case_raises(case):
    with pytest.raises(TypeError, match="case must be a PaperCase"):
        tune('case 1', budget=1)


def test_default_window_is_the_last_window_of_the_figures_of_merit():
    assert default_window(20.0) == (10.0, 20.0)
    assert default_window(10.0) == (5.0, 10.0)
    assert default_window(5.0) == (1.0, 5.0)
    assert default_window(0.5) == (0.0, 0.5)


# -- the figure ---------------------------------------------------------------

def test_front_figure_labels_its_axes_with_units_and_marks_the_paper(result):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig = front_figure(result.table)
    try:
        ax = fig.axes[0]
        assert ax.get_xlabel() == '∫u² dt over [0, 2] s (s)'
        assert ax.get_ylabel() == 'max |e| on [1, 2] s (-)'
        assert fig.axes[1].get_ylabel() == 'peak |u| over [0, 2] s (-)'
        labels = ax.get_legend_handles_labels()[1]
        assert any(label.startswith("the paper's design") for label in labels)
        assert any(label.startswith('Pareto front') for label in labels)
    finally:
        plt.close(fig)


def test_tune_draws_the_front_by_default(case):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    table, fig = _tune(case, {'c1': (2.0, 4.0)}, budget=2, plot=True)
    try:
        assert fig is not None and fig.axes[0].get_xscale() == 'log'
    finally:
        plt.close(fig)


# -- adsc-control tune -------------------------------------------------------

def test_cli_writes_its_files_and_prints_the_front(tmp_path, capsys):
    out = tmp_path / 'out'
    status = main(['tune', '--case', '1', '--budget', '5', '--seed', '2',
                   '--t-final', str(T_FINAL), '--workers', '1',
                   '--space', 'c1=1.5:4', '--space', 'tau=0.01:0.03',
                   '--out', str(out), '--no-progress'])
    assert status == 0
    for name in ('tune.csv', 'tune.json', 'tune_front.png'):
        assert (out / name).is_file() and (out / name).stat().st_size, name
    table = pd.read_csv(out / 'tune.csv', index_col='trial')
    assert len(table) == 5 and table.origin.iloc[0] == 'paper'
    summary = json.loads((out / 'tune.json').read_text())
    assert summary['window'] == [1.0, 2.0] and summary['budget'] == 5
    assert summary['space'] == {'c1': [1.5, 4.0, 'log'],
                                'tau': [0.01, 0.03, 'log']}
    assert summary['paper']['trial'] == 0
    assert len(summary['front']) == int(table.pareto.sum()) >= 1
    text = capsys.readouterr().out
    assert 'on the front of max_abs_e, control_energy (max|e| on [1, 2] s)' \
        in text
    assert "the paper's design (trial 0)" in text
    assert 'wrote tune.csv, tune.json, tune_front.png' in text


@pytest.mark.parametrize("argv, match", [
    (['--space', 'tau_3=0.01:0.02'], "unknown key 'tau_3'"),
    (['--space', 'c1=3:1'], "low < high"),
    (['--space', 'c1:1:3'], "expected KEY=LOW:HIGH"),
    (['--objectives', 'max_abs_e,effort'], "objectives must be names"),
    (['--budget', '0'], "expected an integer >= 1"),
])
def test_cli_refuses_bad_arguments(tmp_path, capsys, argv, match):
    with pytest.raises(SystemExit) as exit_:
        main(['tune', '--t-final', '2', '--workers', '1', '--out',
              str(tmp_path), '--no-progress'] + argv)
    assert exit_.value.code == 2
    assert match in capsys.readouterr().err
