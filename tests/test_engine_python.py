import pathlib
import sys

import numpy as np
import pytest

import control
import adsc_control as ac
from adsc_control import simulate
from adsc_control.blocks import block_info
from adsc_control.engines.diagram import flatten
from adsc_control.engines.python import one_pass_system

from conftest import signal

sys.path.insert(0, str(pathlib.Path(__file__).parent.parent / "benchmarks"))
import handfused_case1 as hand                                 # noqa: E402


@pytest.mark.parametrize("number", [1, 2, 3])
def test_one_pass_gives_the_stock_trajectory(number):
    """One pass and python-control's own loop: the same numbers, bit for bit."""
    case = ac.paper_case(number)
    stock = simulate(case.closed_loop, case.timepts(), case.initial_state,
                     fast=False)
    fast = simulate(case.closed_loop, case.timepts(),     # one pass
                    case.initial_state)
    assert fast.output_labels == stock.output_labels
    np.testing.assert_array_equal(fast.outputs, stock.outputs)
    np.testing.assert_array_equal(fast.states, stock.states)
    assert fast.rhs_evaluations == stock.rhs_evaluations


def test_one_pass_matches_right_hand_side_pointwise(case1):
    cl = case1.closed_loop
    fast = one_pass_system(cl).system
    rng = np.random.default_rng(5)
    for t in (0.3, 4.9, 5.0, 11.0):
        x = case1.initial_state + 0.3 * rng.normal(size=cl.nstates)
        np.testing.assert_array_equal(fast.dynamics(t, x, []),
                                      cl.dynamics(t, x, []))
        np.testing.assert_array_equal(fast.output(t, x, []),
                                      cl.output(t, x, []))


def test_blocks_agree_with_hand_fused_formulation(case1):
    """An independent, one-function formulation of the same closed loop."""
    tol = dict(rtol=1e-9, atol=1e-9)
    t = case1.timepts(0.05)
    resp = case1.simulate(timepts=t, solve_ivp_kwargs=tol)
    t_h, y_h, _ = hand.simulate(t, **tol)
    np.testing.assert_array_equal(t_h, resp.time)
    np.testing.assert_allclose(signal(resp, 'y'), y_h, atol=1e-6)


def test_feedthrough_declarations(case1):
    blocks = {b.name: b for b in case1.closed_loop.syslist}
    assert block_info(blocks['plant']).feedthrough == ()
    assert block_info(blocks['filter2']).feedthrough == ()
    assert block_info(blocks['approx2']).feedthrough == (0, 1)    # x1, x2
    assert block_info(blocks['fault']).feedthrough == (0,)
    undeclared = control.nlsys(None, lambda t, x, u, p: u, inputs=2,
                               outputs=2)
    assert block_info(undeclared).feedthrough == (0, 1)
    lin = control.ss([[-1.0]], [[1.0, 0.0]], [[1.0]], [[0.0, 2.0]])
    assert block_info(lin).feedthrough == (1,)


def test_loop_through_undeclared_blocks_falls_back(case1):
    design = case1.design
    approx = [ac.fuzzy_approximator(design.basis(i), design.Phi[i - 1],
                                    design.eta[i - 1], design.theta0[i - 1])
              for i in (1, 2, 3)]
    # as a user's own blocks would be: plain systems, feedthrough unknown
    plain = [control.nlsys(a.updfcn, a.outfcn, inputs=a.input_labels,
                           outputs=a.output_labels, states=a.state_labels,
                           params=a.params, name=a.name) for a in approx]
    cl = ac.adsc_closed_loop(case1.plant, case1.fault, case1.reference,
                             design, approximators=plain)
    assert one_pass_system(cl) is None     # approximator <-> controller loop
    t = np.linspace(0, 0.5, 11)
    slow = simulate(cl, t, case1.initial_state)       # falls back, works
    fast = simulate(case1.closed_loop, t, case1.initial_state)
    np.testing.assert_array_equal(slow.outputs, fast.outputs)


def test_linear_blocks_and_params():
    # x' = -a x + v, controller u = -k (x - r) as a static linear block
    plant = ac.Block(lambda t, x, u, p: [-p['a'] * x[0] + u[0]],
                     lambda t, x, u, p: x, inputs=['v'], outputs=['x'],
                     states=['x'], params={'a': 1.0}, name='p',
                     feedthrough=False)
    ctrl = control.ss([], [], [], [[-2.0, 2.0]], inputs=['x', 'r'],
                      outputs=['v'], name='k')
    ref = control.nlsys(None, lambda t, x, u, p: [1.0], inputs=0,
                        outputs=['r'], name='ref')
    cl = control.interconnect([plant, ctrl, ref], inplist=[], outlist=['x'],
                              outputs=['y'])
    assert flatten(cl).order is not None
    t = np.linspace(0, 3, 31)
    for params in (None, {'a': 3.0}):
        a = control.input_output_response(cl, t, 0, [0.5], params=params)
        fast = one_pass_system(cl, params).system
        b = control.input_output_response(fast, t, 0, [0.5])
        np.testing.assert_allclose(b.outputs, a.outputs, atol=1e-12)
    # x' = -(a + 2) x + 2: the steady state is 2 / (a + 2)
    assert b.outputs[0][-1] == pytest.approx(2 / 5, abs=1e-3)


def test_one_pass_rejects_bad_systems():
    with pytest.raises(TypeError, match="sys must be a control.Interconnected"):
        one_pass_system(control.nlsys(None, lambda t, x, u, p: u, inputs=1,
                                      outputs=1))
    gain = control.nlsys(None, lambda t, x, u, p: u, inputs=['a'],
                         outputs=['b'], name='g')
    with pytest.raises(ValueError, match="no external inputs"):
        one_pass_system(control.interconnect([gain], inplist=['a'],
                                             outlist=['b']))
