import numpy as np

from sim.maths import GRAVITY_M_S2
from sim.planner.lipm import Lipm, integrate, step_matrices


def test_condensed_prediction_matches_the_recursion_eq1_eq2():
    lipm = Lipm(0.877, 0.1, 16)
    rng = np.random.default_rng(1)
    x0, u = rng.normal(size=3), rng.normal(size=16)
    a, b = step_matrices(0.1)
    s, p = lipm.state_maps
    x = x0.copy()
    for i in range(16):
        x = a @ x + b * u[i]
        assert np.allclose(s[i] @ x0 + p[i] @ u, x, atol=1e-12)


def test_cop_is_c_x_eq3():
    lipm = Lipm(0.8, 0.1, 16)
    rng = np.random.default_rng(2)
    x0, u = rng.normal(size=3), rng.normal(size=16)
    s_z, p_z = lipm.cop
    s_p, p_p = lipm.position
    s_a, p_a = lipm.acceleration
    expected = (s_p @ x0 + p_p @ u) - 0.8 / GRAVITY_M_S2 * (s_a @ x0 + p_a @ u)
    assert np.allclose(s_z @ x0 + p_z @ u, expected)


def test_integrate_agrees_with_the_step_matrices():
    a, b = step_matrices(0.1)
    x0 = np.array([[0.1, -0.2], [0.3, 0.05], [-1.0, 2.0]])
    jerk = np.array([4.0, -3.0])
    end = integrate(x0, jerk, [0.1])[0]
    assert np.allclose(end, a @ x0 + np.outer(b, jerk))
