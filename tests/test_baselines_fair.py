"""Like with like: the matching rules hold, and the figures converge.

Each rule of `adsc_control.baselines.contenders` is checked against an
independent formulation: the slope of the paper's own controller block
(finite differences), the frequency response of the filter blocks
(python-control's `bandwidth` of their linear dynamics), the simulated
peak |u| of the two laws.
"""

import math

import numpy as np
import pytest

import control

import adsc_control as ac
from adsc_control import baselines as bl
from adsc_control.baselines.compare import fine_grid


@pytest.fixture(scope='module')
def design():
    return ac.paper_case(1).design


def test_gain_rule_is_the_slope_of_the_papers_law(design):
    """c' = slope at S_i = 0 of the paper's stabilizing term, read off
    the paper's controller block by central differences."""
    ctrl = ac.adsc_controller(design)
    labels, outs = ctrl.input_labels, ctrl.output_labels
    gains = bl.matched_backstepping_gains(design)
    h = 1e-6

    def out(name, **inputs):
        u = np.zeros(ctrl.ninputs)
        for k, v in inputs.items():
            u[labels.index(k)] = v
        return ctrl.output(0.0, [1.0], u)[outs.index(name)]

    # ψ_2d = -(c1 S1 + ε1 tanh(ε1 S1/ϑ)) with S1 = x1 (y_d = f̂ = 0)
    slope1 = -(out('psi2d', x1=h) - out('psi2d', x1=-h)) / (2 * h)
    # ψ_3d: with S1 = 0 and dy_2d/dt = (ψ_2d - y_2d)/τ2 = 0, S2 = x2
    slope2 = -(out('psi3d', x2=h) - out('psi3d', x2=-h)) / (2 * h)
    # α_3 (40): S3 = x3, the other terms 0
    slope3 = (out('alpha', x3=h) - out('alpha', x3=-h)) / (2 * h)
    np.testing.assert_allclose([slope1, slope2, slope3], gains, rtol=1e-6)
    # by hand: 2.7 + 1.2²/0.09, 1.5 + 5.5²/0.09, 1 + 4²/0.09
    np.testing.assert_allclose(gains, [18.7, 1.5 + 30.25 / 0.09,
                                       1.0 + 16.0 / 0.09], rtol=1e-12)


def _linear(block, params):
    """A, B, C of a linear block, from its callbacks at 0 and unit
    vectors (the filters are linear)."""
    n, m = block.nstates, block.ninputs
    z = np.zeros(n)
    A = np.column_stack([block.updfcn(0.0, e, np.zeros(m), params)
                         for e in np.eye(n)])
    B = np.column_stack([block.updfcn(0.0, z, e, params) for e in np.eye(m)])
    C = np.column_stack([block.outfcn(0.0, e, np.zeros(m), params)
                         for e in np.eye(n)])
    return A, B, C


@pytest.mark.parametrize('tau', [0.02, 0.005])
def test_bandwidth_rule_matches_the_filter_blocks(tau):
    omega = bl.matched_omega(tau)
    cf = bl.command_filter(omega, 0.9, index=2)
    A, B, C = _linear(cf, cf.params)
    position = control.ss(A, B, C[:1], 0)        # x^c from x^0
    dsc = ac.dsc_filter(tau, index=2)
    A2, B2, C2 = _linear(dsc, dsc.params)
    first = control.ss(A2, B2, C2, 0)
    half_power = 20 * math.log10(1 / math.sqrt(2))      # -3.01 dB
    assert control.bandwidth(position, half_power) == pytest.approx(
        1 / tau, rel=1e-4)
    assert control.bandwidth(first, half_power) == pytest.approx(1 / tau,
                                                                 rel=1e-4)
    # and by hand: |H(jω_b)| = 1/√2 at ω_b = filter_bandwidth(ω)
    wb = bl.filter_bandwidth(omega, 0.9)
    s = 1j * wb
    assert abs(omega ** 2 / (s * s + 1.8 * omega * s + omega ** 2)) == \
        pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert wb == pytest.approx(1 / tau, rel=1e-12)


def test_peak_rule_holds(case1, design):
    """backstepping-peak has the paper's peak |u| over the whole run, to
    1 % (both converged, on the fine grid)."""
    res = bl.compare_case(case1, bl.case1_contenders(
        design, only=['paper', 'backstepping-peak']))
    paper, bs = res.rows
    assert paper['success'] and bs['success']
    assert bs['peak_abs_u'] == pytest.approx(paper['peak_abs_u'], rel=0.01)
    # the gains are the stated multiple of the matched ones
    ctrl = bl.case1_contenders(design, only=['backstepping-peak'])[0]
    c = [ctrl.controller.params[f'c{i}'] for i in (1, 2, 3)]
    np.testing.assert_allclose(
        c, np.multiply(bl.CASE1_PEAK_SCALE,
                       bl.matched_backstepping_gains(design)))


def test_fine_grid_resolves_the_peak(case1, design):
    """The paper's |u| peaks at 0.4 ms: the fine grid finds it within
    1 % of a 1 µs grid, the 0.01 s output grid does not."""
    c = bl.paper_contender(design)
    loop = c.closed_loop(case1.plant, case1.fault, case1.reference)
    x0 = c.initial_state(loop, [1.0, 0.5, 0.0])
    ivp = bl.TOLERANCES['converged']
    dense = ac.simulate(loop, np.linspace(0.0, 0.01, 10001), x0,
                        engine='numba', solve_ivp_kwargs=ivp)
    truth = np.abs(dense.outputs[dense.output_labels.index('u')]).max()
    fine = bl.compare_case(case1, [c], t_final=1.0).rows[0]['peak_abs_u']
    coarse = bl.compare_case(case1, [c], t_final=1.0, fine=False).rows[0][
        'peak_abs_u']
    assert fine == pytest.approx(truth, rel=0.01)
    assert coarse < 0.5 * truth
    times, keep = fine_grid(1.0, 0.01)
    np.testing.assert_allclose(times[keep], np.linspace(0.0, 1.0, 101),
                               rtol=0, atol=0)


def test_figures_are_converged(case1, design):
    """rtol 1e-6 against rtol 1e-10: every figure within 1 %."""
    contenders = bl.case1_contenders(
        design, only=['paper', 'backstepping-gain', 'command-filtered'])
    kwargs = dict(t_final=8.0, windows=[(0.0, 2.0), (2.0, 5.0), (5.0, 8.0)])
    loose = bl.compare_case(case1, contenders, **kwargs)
    tight = bl.compare_case(case1, contenders, solve_ivp_kwargs=dict(
        rtol=1e-10, atol=1e-12), **kwargs)
    assert loose.settings['solve_ivp_kwargs'] == dict(rtol=1e-6, atol=1e-9)
    for a, b in zip(loose.rows, tight.rows):
        assert a['success'] and b['success']
        pairs = [(wa[k], wb[k]) for wa, wb in zip(a['windows'],
                                                  b['windows'])
                 for k in ('max_abs_e', 'rms_e')]
        pairs += [(a['peak_abs_u'], b['peak_abs_u']),
                  (a['energy'], b['energy'])]
        pairs += list(zip(a['delta_hat_range'], b['delta_hat_range']))
        for x, y in pairs:
            assert x == pytest.approx(y, rel=0.01, abs=1e-6), a['name']


def test_the_old_look_is_an_option(case1, design):
    c = [bl.paper_contender(design)]
    old = bl.compare_case(case1, c, tolerance='scipy',
                          fine=False)
    new = bl.compare_case(case1, c)
    assert old.settings['solve_ivp_kwargs'] == {}
    assert 'scipy tolerance' in old.format() and 'output grid' in old.format()
    assert 'converged tolerance' in new.format()
    # at solve_ivp's defaults δ̂ dips to -0.19; converged, to -0.026
    assert old.rows[0]['delta_hat_range'][0] < -0.15
    assert new.rows[0]['delta_hat_range'][0] == pytest.approx(-0.0257,
                                                              abs=1e-3)
    with pytest.raises(ValueError, match="tolerance must be one of"):
        bl.compare_case(case1, c, t_final=1.0, tolerance='tight')
    with pytest.raises(ValueError, match="engine must be"):
        bl.compare_case(case1, c, t_final=1.0, engine='fortran')


def test_compare_runs_numba_where_it_can(case1, design):
    res = bl.compare_case(case1, bl.case1_contenders(
        design, only=['paper', 'backstepping', 'projection']), t_final=0.5)
    assert {r['engine'] for r in res.rows} == {'numba'}
    slow = bl.compare_case(case1, [bl.paper_contender(design)], t_final=0.5,
                           engine='python')
    assert slow.rows[0]['engine'] == 'python'
    a = res.responses['paper (DSC)'].outputs
    b = slow.responses['paper (DSC)'].outputs
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * np.abs(b).max())


def test_to_pandas(case1, design):
    res = bl.compare_case(case1, bl.case1_contenders(
        design, only=['paper', 'backstepping']), t_final=1.0,
        windows=[(0.0, 1.0)])
    df = res.to_pandas()
    assert list(df['controller']) == ['paper (DSC)',
                                      'backstepping (known model)']
    assert all('(' in col for col in df.columns if col != 'controller')
    assert df['max|e| [0,1] s (dimensionless)'].tolist() == [
        r['windows'][0]['max_abs_e'] for r in res.rows]
    assert df['peak |u| (dimensionless)'].tolist() == [
        r['peak_abs_u'] for r in res.rows]
    table = bl.complexity_table(orders=[2, 3], repeat=1)
    frame = table.to_pandas()
    assert frame['n'].tolist() == [2, 3]
    assert frame['backstepping ops, tree (count)'].tolist() == [40, 152]
    assert frame['DSC rules (count)'].tolist() == [30, 155]
    assert all('(' in col for col in frame.columns if col != 'n')


def test_complexity_counts_both_ways():
    """ops after CSE equal an independent count (sympy.cse of the same
    expressions); CSE'd backstepping grows ~2.1-2.4x per order, its tree
    4-7x; DSC's whole controller costs more than its law."""
    import sympy as sp
    table = bl.complexity_table(orders=range(2, 6), repeat=1)
    law = bl.backstepping_law(bl.chain_model(3))
    reps, reduced = sp.cse(list(law.z) + list(law.alpha))
    count = sum(sp.count_ops(v) for _, v in reps) + sum(
        sp.count_ops(e) for e in reduced)
    assert table.column('backstepping', 'ops_cse')[1] == count
    cse = table.growth('backstepping', 'ops_cse')
    tree = table.growth('backstepping')
    assert all(1.9 < r < 2.6 for r in cse[1:]), cse
    assert all(r > 3.5 for r in tree[1:]), tree
    for r in table.rows:
        assert r['ops_cse'] <= r['ops']
        if r['law'] == 'dsc':
            assert r['controller_us'] > r['eval_us']
    assert 'ops CSE' in table.format() and 'ctrl us' in table.format()


def test_bandwidth_sweep(case1):
    sweep = bl.bandwidth_sweep(case1, bandwidths=[50.0, 200.0], t_final=8.0,
                               window=(2.0, 8.0))
    assert sweep.column('paper', 'parameter') == [0.02, 0.005]
    assert sweep.column('command-filtered', 'parameter') == pytest.approx(
        [bl.matched_omega(0.02), bl.matched_omega(0.005)])
    # at the DSC filters' bandwidth the paper's law tracks better
    dsc = sweep.column('paper', 'max_abs_e')
    cf = sweep.column('command-filtered', 'max_abs_e')
    assert dsc[0] < cf[0]
    assert sweep.best('paper') == 50.0
    assert 'best: DSC at 50 rad/s' in sweep.format()
    assert list(sweep.to_pandas()['bandwidth (rad/s)']) == [50.0, 200.0]
