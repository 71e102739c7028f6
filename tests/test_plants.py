import math

import numpy as np
import pytest

import control
from adsc_control import plants


@pytest.mark.parametrize("name, n", [
    ('case1_plant', 3), ('manipulator_plant', 3), ('ship_plant', 2),
    ('flexible_joint_robot', 4), ('moore_greitzer_surge', 2),
    ('inverted_pendulum', 2)])
def test_plants_are_strict_feedback_blocks(name, n):
    p = plants.PLANTS[name]()
    assert isinstance(p, control.NonlinearIOSystem)
    assert p.nstates == n and p.input_labels == ['v']
    assert p.output_labels[:n] == [f'x{i}' for i in range(1, n + 1)]
    assert "Source" in plants.PLANTS[name].__doc__
    # strict-feedback structure: x_i' - x_(i+1) depends on x1..xi only
    rng = np.random.default_rng(0)
    x = rng.normal(size=n)
    base = p.dynamics(0.3, x, [0.0])
    for i in range(n - 1):
        moved = x.copy()
        moved[i + 1:] += 1.0
        d = p.dynamics(0.3, moved, [0.0])
        assert d[i] - moved[i + 1] == pytest.approx(base[i] - x[i + 1])


def test_moore_greitzer_by_hand():
    p = plants.moore_greitzer_surge()
    x1, x2 = 0.4, -0.3
    np.testing.assert_allclose(p.dynamics(0, [x1, x2], [0.7]),
                               [x2 - 1.5 * x1 ** 2 - 0.5 * x1 ** 3, 0.7])


def test_inverted_pendulum_by_hand():
    p = plants.inverted_pendulum(length=0.5, mass=2.0, friction=0.3)
    x1, x2, v = 0.2, -1.0, 1.5
    np.testing.assert_allclose(
        p.dynamics(0, [x1, x2], [v]),
        [x2, 9.81 / 0.5 * math.sin(x1) - 0.3 / 2.0 * x2 + v / (2.0 * 0.25)])


def test_ship_by_hand():
    p = plants.ship_plant()
    np.testing.assert_allclose(
        p.dynamics(0, [10.0, 2.0], [1000.0]),
        [2.0, 9.5e-7 * 1.25 ** 2 * 1000 - 2 * 0.8 * 1.25 * 2 - 1.25 ** 2 * 10])


def test_flexible_joint_matches_the_mechanical_model():
    """The strict-feedback coordinates against the model in (q1, q2)."""
    mgl, I, J, K = 5.0, 1.0, 2.0, 40.0
    p = plants.flexible_joint_robot(mgl=mgl, inertia=I, motor_inertia=J,
                                    stiffness=K)

    def mech(t, q, u, params):
        q1, w1, q2, w2 = q
        return [w1, (-mgl * math.sin(q1) - K * (q1 - q2)) / I,
                w2, (u[0] + K * (q1 - q2)) / J]

    model = control.nlsys(mech, None, inputs=1, states=4, outputs=4)
    t = np.linspace(0, 2, 201)
    v = np.sin(3 * t)
    q0 = np.array([0.3, 0.0, 0.1, 0.0])
    tol = dict(rtol=1e-10, atol=1e-12)
    ref = control.input_output_response(model, t, v, q0,
                                        solve_ivp_kwargs=tol)
    z0 = [q0[0], q0[1], K / I * q0[2], K / I * q0[3]]
    got = control.input_output_response(p, t, v, z0, solve_ivp_kwargs=tol)
    q1, w1, q2, w2 = ref.outputs
    np.testing.assert_allclose(got.outputs[0], q1, atol=1e-7)
    np.testing.assert_allclose(got.outputs[2], K / I * q2, atol=1e-6)


@pytest.mark.parametrize("call, match", [
    (lambda: plants.inverted_pendulum(length=0.0), "length must be positive"),
    (lambda: plants.flexible_joint_robot(stiffness=-1.0),
     "stiffness must be positive"),
])
def test_plant_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()
