"""The rigid two-body dynamics: three independent derivations agree, and the nonlinear
model conserves what internal forces conserve."""

import numpy as np
import pytest

from spaceslew.params import DEFAULT_R2P2, R2P2Params
from spaceslew.reference.two_body import (
    LATERAL,
    PHI,
    THETA_A,
    RigidTwoBody,
    rigid_acceleration_map,
    rigid_input_matrix,
    rigid_mass_matrix,
    simulate,
    theta_a_acceleration,
)

# A deliberately lopsided system so that no entry of the map vanishes by symmetry.
ODD = R2P2Params(mass_a=150.0, inertia_a=35.0, arm_a=1.3, core_mass_b=25.0, arm_b=0.6)


def newton_euler_map(p: R2P2Params) -> np.ndarray:
    """Eq (49) from free-body diagrams (module docstring, step 6), no carriage."""
    ia, ib, ma, mb, ra, rb = p.inertia_a, p.inertia_b, p.mass_a, p.mass_b, p.arm_a, p.arm_b
    return np.array(
        [
            [-rb / ib, 0.0, 1.0 / ib],
            [ra / ia - rb / ib, -1.0 / ia, 1.0 / ia + 1.0 / ib],
            [1 / ma + 1 / mb + ra**2 / ia + rb**2 / ib, -ra / ia, ra / ia - rb / ib],
        ]
    )


def maximal_coordinates_map(p: R2P2Params, m_c: float, i_c: float) -> np.ndarray:
    """Eq (49) from three free bodies (A, carriage C, B) with Lagrange multipliers.

    Body coordinates (x, y, theta) of A at 0, C at (R_A, 0), B at (R_A + R_B, 0); linearised
    joint constraints at rest: slide (theta_C = theta_A, x_C = x_A), hinge (B's interface
    point on C). Forces: F_y on C and -F_y on A at C's place, U_A on A, U_B on B and -U_B
    on C.
    """
    mass = np.diag(
        [p.mass_a, p.mass_a, p.inertia_a, m_c, m_c, i_c, p.mass_b, p.mass_b, p.inertia_b]
    )
    constraints = np.array(
        [
            [0, 0, -1, 0, 0, 1, 0, 0, 0],
            [-1, 0, 0, 1, 0, 0, 0, 0, 0],
            [0, 0, 0, -1, 0, 0, 1, 0, 0],
            [0, 0, 0, 0, -1, 0, 0, 1, -p.arm_b],
        ],
        dtype=float,
    )
    # columns: F_y, U_A, U_B
    forces = np.zeros((9, 3))
    forces[1, 0], forces[2, 0], forces[4, 0] = -1.0, -p.arm_a, 1.0
    forces[2, 1] = 1.0
    forces[5, 2], forces[8, 2] = -1.0, 1.0
    kkt = np.block([[mass, constraints.T], [constraints, np.zeros((4, 4))]])
    acc = np.linalg.solve(kkt, np.vstack([forces, np.zeros((4, 3))]))[:9]
    y_ddot = acc[4] - acc[1] - p.arm_a * acc[2]  # Y = (r_C - r_A) . e2(theta_A)
    return np.vstack([acc[8], acc[8] - acc[5], y_ddot])


@pytest.mark.parametrize("params", [DEFAULT_R2P2, ODD])
def test_map_matches_newton_euler(params):
    np.testing.assert_allclose(
        rigid_acceleration_map(params), newton_euler_map(params), rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize("m_c, i_c", [(0.0, 0.0), (3.0, 0.0), (3.0, 0.05)])
def test_map_with_carriage_matches_maximal_coordinates(m_c, i_c):
    np.testing.assert_allclose(
        rigid_acceleration_map(ODD, m_c, i_c),
        maximal_coordinates_map(ODD, m_c, i_c),
        rtol=1e-12,
        atol=1e-15,
    )


def test_carriage_changes_the_map():
    # the maximal-coordinates comparison above is only meaningful if m_c matters
    change = rigid_acceleration_map(ODD, 3.0) - rigid_acceleration_map(ODD)
    assert np.abs(change).max() > 1e-3


def test_theta_a_acceleration_is_net_torque_over_inertia():
    f_y, u_a, u_b = 2.0, 7.0, -3.0
    expected = (u_a - u_b - ODD.arm_a * f_y) / ODD.inertia_a  # eq (50)
    assert theta_a_acceleration(ODD, [f_y, u_a, u_b]) == pytest.approx(expected, rel=1e-12)


def test_mass_matrix_at_rest_is_symmetric_positive_definite():
    m = rigid_mass_matrix(ODD, 2.0)
    np.testing.assert_allclose(m, m.T, atol=0.0)
    assert np.linalg.eigvalsh(m).min() > 0.0
    assert m[0, 0] == pytest.approx(ODD.mass_a + 2.0 + ODD.mass_b, rel=1e-15)


def test_bias_matches_christoffel_symbols_of_the_mass_matrix():
    """c_i = sum_jk (dM_ij/dq_k - dM_jk/dq_i / 2) qd_j qd_k, by central differences."""
    model = RigidTwoBody.from_params(ODD, 2.0, 0.1)
    rng = np.random.default_rng(3)
    q, q_dot = rng.normal(size=5), rng.normal(size=5)
    h = 1e-6
    dm = np.empty((5, 5, 5))  # dm[k] = dM/dq_k
    for k in range(5):
        step = np.zeros(5)
        step[k] = h
        dm[k] = (model.mass_matrix(q + step) - model.mass_matrix(q - step)) / (2 * h)
    expected = np.einsum("kij,j,k->i", dm, q_dot, q_dot)
    expected -= 0.5 * np.einsum("ijk,j,k->i", dm, q_dot, q_dot)
    np.testing.assert_allclose(model.bias(q, q_dot), expected, rtol=1e-7, atol=1e-8)


def test_nonlinear_accelerations_at_rest_are_the_linear_map():
    model = RigidTwoBody.from_params(ODD, 1.5)
    u = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(
        model.accelerations(np.zeros(5), np.zeros(5), u), model.linear_map() @ u, rtol=1e-13
    )
    assert model.linear_map().shape == (5, 3)
    np.testing.assert_array_equal(rigid_input_matrix().sum(axis=1), [0, 0, 1, 1, 1])


def _constant(u):
    return lambda t, q, q_dot: u


def test_exact_linear_step_is_a_parabola():
    model = RigidTwoBody.from_params(ODD)
    u = np.array([0.7, 3.0, -1.0])
    t, states, _ = simulate(model, _constant(u), np.zeros(5), np.zeros(5), 2.0, 0.5, linear=True)
    np.testing.assert_allclose(states[-1, :5], 0.5 * model.linear_map() @ u * t[-1] ** 2)
    np.testing.assert_allclose(states[-1, 5:], model.linear_map() @ u * t[-1])


def _free_spin(dt):
    model = RigidTwoBody.from_params(ODD, 2.0, 0.1)
    q0 = np.array([0.1, -0.2, 0.3, 0.05, 0.4])
    q_dot0 = np.array([0.2, 0.1, 0.8, -0.3, -1.1])
    _, states, _ = simulate(model, _constant(np.zeros(3)), q0, q_dot0, 3.0, dt)
    return model, states


def test_free_motion_conserves_energy_and_momenta():
    model, states = _free_spin(1e-3)
    energy = [model.kinetic_energy(s[:5], s[5:]) for s in states]
    momenta = [model.momentum(s[:5], s[5:]) for s in states]
    linear = np.array([m[0] for m in momenta])
    angular = np.array([m[1] for m in momenta])
    assert np.ptp(energy) < 1e-9 * energy[0]
    assert np.ptp(linear, axis=0).max() < 1e-12
    assert np.ptp(angular) < 1e-9 * abs(angular[0])


def test_rk4_converges_at_fourth_order():
    errors = []
    reference = _free_spin(2.5e-3)[1][-1]
    for dt in (0.1, 0.05):
        errors.append(np.abs(_free_spin(dt)[1][-1] - reference).max())
    assert 13.0 < errors[0] / errors[1] < 19.0


def test_work_and_wheel_impulse_under_inputs():
    """Internal joint forces conserve linear momentum; H changes by the wheel's impulse;
    the kinetic energy changes by the actuators' work."""
    model = RigidTwoBody.from_params(ODD, 2.0)
    dt = 1e-3

    def policy(t, q, q_dot):
        return np.array([3.0 * np.sin(2 * t), 5.0 * np.cos(t), -2.0 + t])

    t, states, inputs = simulate(model, policy, np.zeros(5), np.zeros(5), 2.0, dt)
    # inputs are held over each step: work = integral of u_k * q_dot over [t_k, t_k+1)
    work = np.sum(inputs[:-1, 0] * np.diff(states[:, LATERAL]))
    work += np.sum(inputs[:-1, 1] * np.diff(states[:, THETA_A]))
    work += np.sum(inputs[:-1, 2] * np.diff(states[:, PHI]))
    energy = model.kinetic_energy(states[-1, :5], states[-1, 5:])
    assert energy == pytest.approx(work, rel=1e-9)
    assert energy > 0.1  # J: the check is not vacuous
    linear, angular = model.momentum(states[-1, :5], states[-1, 5:])
    assert np.abs(linear).max() < 1e-12
    assert angular == pytest.approx(np.sum(inputs[:-1, 1]) * dt, rel=1e-9)
