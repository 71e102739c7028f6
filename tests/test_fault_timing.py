"""A fault may start at 0, between output points, at the end or beyond."""

import numpy as np
import pytest

import control
import adsc_control as ac

T_FINAL = 3.0


def by_hand(closed_loop, t, x0, t1):
    """Split at t1 by hand with two direct input_output_response calls."""
    if not (t[0] < t1 < t[-1]):
        return control.input_output_response(closed_loop, t, 0, x0)
    first = control.input_output_response(
        closed_loop, np.r_[t[t < t1], t1], 0, x0)
    second = control.input_output_response(
        closed_loop, np.r_[t1, t[t > t1]], 0, np.array(first.states[:, -1]))
    keep1 = np.isin(first.time, t) & (first.time < t1)
    keep2 = np.isin(second.time, t)
    return (np.r_[first.time[keep1], second.time[keep2]],
            np.hstack([first.outputs[:, keep1], second.outputs[:, keep2]]))


@pytest.mark.parametrize("t1", [0.0, 1.2345, 1.5, T_FINAL, 7.0],
                         ids=["at 0", "between points", "on a point",
                              "at the end", "beyond"])
def test_fault_onset_anywhere(t1):
    case = ac.paper_case(1, t1=t1, t_final=T_FINAL)
    t = case.timepts(0.1)
    resp = ac.simulate(case.closed_loop, t, case.initial_state, fast=False)
    ref = by_hand(case.closed_loop, t, case.initial_state, t1)
    times, outputs = (ref.time, ref.outputs) if hasattr(ref, 'time') else ref
    np.testing.assert_array_equal(resp.time, t)
    np.testing.assert_array_equal(times, t)
    np.testing.assert_array_equal(resp.outputs, outputs)
    fast = ac.simulate(case.closed_loop, t, case.initial_state)  # one pass
    assert np.abs(fast.outputs - resp.outputs).max() <= 1e-9
    rho = resp.outputs[resp.output_labels.index('rho')]
    np.testing.assert_array_equal(rho == 1.0, t < t1)


def test_fault_beyond_the_horizon_is_no_fault():
    late = ac.paper_case(1, t1=50.0, t_final=T_FINAL)
    healthy = ac.paper_case(1, fault=False, t_final=T_FINAL)
    a, b = late.simulate(), healthy.simulate()
    np.testing.assert_array_equal(a.outputs, b.outputs)
