"""The terminal-constraint LQR baseline: exactness on its design model, the final-time
bisection, the inverse-Riccati solution against independent computations, closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.control.lqr import TerminalLQRModal, bisect_final_time
from spaceslew.control.lqr_solver import (
    DEFAULT_WEIGHTS,
    LQRDesign,
    LQRWeights,
    TerminalLQR,
    expm,
    open_loop,
    scaled_norm,
    solver_for,
)
from spaceslew.control.rigid import rest_to_rest_time
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant

SLEW = math.radians(15.0)  # rad, the paper's Fig 4 rest-to-rest slew
E0 = -SLEW  # e0 = theta0 - theta_target


@pytest.fixture(scope="module")
def design() -> LQRDesign:
    return LQRDesign.from_params(DEFAULT_SPACECRAFT)


@pytest.fixture(scope="module")
def horizon(design: LQRDesign) -> float:
    return bisect_final_time(design, E0)


def fly(controller, plant: ModalPlant, duration: float) -> list[float]:
    """Closed loop on a modal plant with the modal coordinates measured; the torques."""

    def measure() -> ModalMeasurement:
        return ModalMeasurement(
            plant.hub_angle, plant.hub_rate, tuple(plant.eta), tuple(plant.eta_dot)
        )

    controller.plan(plant.time, measure(), Target())
    torques = []
    for _ in range(round(duration / plant.dt)):
        torques.append(controller(plant.time, measure()))
        plant.step(torques[-1])
    torques.append(controller(plant.time, measure()))
    return torques


def design_state(plant: ModalPlant, controller: TerminalLQRModal) -> np.ndarray:
    return np.array([*plant.eta[:2], *plant.eta_dot[:2], *controller.internal_torque])


@pytest.mark.parametrize(
    ("e0", "e_dot0", "horizon_factor"),
    [(E0, 0.0, 1.5), (math.radians(40.0), 0.0, 1.2), (E0, math.radians(3.0), 2.0)],
)
def test_open_loop_plan_reaches_the_origin(design, e0, e_dot0, horizon_factor):
    """x(t_f) = 0 to 1e-6 in the manoeuvre's own scales (LQRDesign.state_scales)."""
    T = horizon_factor * rest_to_rest_time(e0, design.inertia, design.max_torque)
    plan = open_loop(design, design.rigid_state(e0, e_dot0), T)
    scales = design.state_scales(e0, T)
    assert scaled_norm(plan.state[0], scales) > 0.99  # it starts far from the origin
    assert scaled_norm(plan.terminal_state, scales) < 1e-6


def test_bisected_final_time_just_saturates(design, horizon):
    """Peak |u| within 1 % of u0 and never above; slower than the rigid minimum time."""
    plan = open_loop(design, design.rigid_state(E0, 0.0), horizon)
    u0 = design.max_torque
    assert u0 * 0.99 <= plan.peak_torque <= u0
    assert horizon > rest_to_rest_time(E0, design.inertia, u0)  # eq (10) is the bound
    assert scaled_norm(plan.terminal_state, design.state_scales(E0, horizon)) < 1e-6


def test_plan_cost_equals_the_value_function(design):
    """int (x'Qx + r w^2) dt along the plan = x0' W(T)^-1 x0 (the optimal cost)."""
    T = 4.0
    x0 = design.rigid_state(E0, 0.0)
    plan = open_loop(design, x0, T)
    Q = design.cost_matrix(DEFAULT_WEIGHTS)
    integrand = np.einsum("ti,ij,tj->t", plan.state, Q, plan.state)
    integrand += DEFAULT_WEIGHTS.r * plan.control**2
    cost = scipy.integrate.simpson(integrand, x=plan.t)
    value = x0 @ solver_for(design, T).costate(T, x0)
    assert cost == pytest.approx(value, rel=1e-6)


def test_inverse_riccati_is_the_gramian_when_q_is_zero(design):
    """Q = 0: W(tau) = int_0^tau e^{-As} B B' e^{-A's} ds / r (Van Loan's block exponential)."""
    A, B = design.matrices()
    r, tau = 2.0, 1.3
    solver = TerminalLQR(A, B, np.zeros((6, 6)), r, horizon=2.0)
    n = 6
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:], block[n:, n:] = A, B @ B.T / r, -A.T
    van_loan = scipy.linalg.expm(block * tau)
    gramian = van_loan[:n, n:] @ van_loan[:n, :n].T  # e^{-A tau} int e^{As}BB'e^{A's} ...
    expected = scipy.linalg.expm(-A * tau) @ gramian @ scipy.linalg.expm(-A.T * tau)
    W = solver.inverse_riccati(tau)
    assert np.allclose(W, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def test_inverse_riccati_solves_its_ode(design):
    """dW/dtau = -A W - W A' + B B'/r - W Q W, W(0) = 0, integrated independently."""
    A, B = design.matrices()
    Q, r = design.cost_matrix(LQRWeights(q_rigid=3.0, q_elastic=2.0, r=0.5)), 0.5
    solver = TerminalLQR(A, B, Q, r, horizon=1.0)

    def rhs(_tau, w):
        W = w.reshape(6, 6)
        return (-A @ W - W @ A.T + B @ B.T / r - W @ Q @ W).ravel()

    sol = scipy.integrate.solve_ivp(rhs, (0, 0.77), np.zeros(36), rtol=1e-12, atol=1e-16)
    W = sol.y[:, -1].reshape(6, 6)
    assert np.allclose(solver.inverse_riccati(0.77), W, rtol=1e-7, atol=1e-9 * np.abs(W).max())


def test_small_matrix_exponential_matches_scipy(design, horizon):
    H = solver_for(design, horizon).H
    for dt in (1e-4, 3e-3, 0.012):
        assert np.allclose(expm(H * dt), scipy.linalg.expm(H * dt), rtol=1e-13, atol=1e-15)


def test_reference_state_solves_the_model_and_sits_on_the_target(design):
    """x_ref' = A x_ref for a target of constant acceleration; its hub angle is the target's."""
    target = Target.constant_acceleration(0.3, 0.02, 0.01)
    A, _ = design.matrices()
    t, h = 2.0, 1e-4
    derivative = (design.reference(target, t + h) - design.reference(target, t - h)) / (2 * h)
    assert np.allclose(derivative, A @ design.reference(target, t), rtol=1e-7, atol=1e-10)
    x_ref = design.reference(target, t)
    assert design.hub[0] * x_ref[0] + design.hub[1] * x_ref[1] == pytest.approx(
        target.state(t)[0], rel=1e-14
    )


def test_steady_state_regulator_is_stabilising(design, horizon):
    solver = solver_for(design, horizon)
    closed = solver.A - solver.B @ solver.steady_gain()[None, :]
    assert np.max(np.linalg.eigvals(closed).real) < 0.0


def test_closed_loop_on_the_design_model_converges_at_second_order(design):
    """On the 2-mode modal plant (the design model) x(t_f) -> 0 as dt^2 (hold-mean output)."""
    T = 3.6  # s, a multiple of both control periods, so t_f is a control instant
    model = build_modal_model(DEFAULT_SPACECRAFT, n_modes=2)
    errors = []
    for dt in (2e-3, 1e-3):
        plant = ModalPlant(model, dt)
        plant.reset(E0, 0.0)
        controller = TerminalLQRModal(design, horizon=T)
        fly(controller, plant, T)
        errors.append(scaled_norm(design_state(plant, controller), design.state_scales(E0, T)))
    assert errors[1] < 1e-6
    assert errors[0] / errors[1] > 3.0  # second order: 4 expected


def test_closed_loop_on_the_full_modal_plant(design, horizon):
    """7-mode plant, bisected t_f: the two modelled modes end quiescent (measured through
    eta), the torque stays within u0, and the unmodelled modes hold the residual energy."""
    model = build_modal_model(DEFAULT_SPACECRAFT)
    plant = ModalPlant(model, 1e-3)
    plant.reset(E0, 0.0)
    controller = TerminalLQRModal(design)
    torques = fly(controller, plant, 5.0)
    assert controller.horizon == pytest.approx(horizon, rel=1e-12)
    assert max(map(abs, torques)) <= design.max_torque
    energies = model.modal_energies(plant.eta, plant.eta_dot)
    # J, what one torque jump of u0 leaves in the first mode: 1/2 (b_2 u0 / omega)^2
    one_jump = 0.5 * (design.inputs[1] * design.max_torque / design.omega) ** 2
    assert energies[0] < 1e-15  # rigid mode at rest at the target (J)
    assert energies[1] < 1e-12 * one_jump
    assert plant.elastic_energy == pytest.approx(energies[2:].sum(), rel=1e-9)


def test_controller_identity_and_privileged_measurement(design):
    controller = TerminalLQRModal(design, horizon=3.0)
    assert controller.name == "lqr-modal" and controller.needs_modal_state
    controller.plan(0.0, Measurement(E0, 0.0), Target())  # planning from a rigid state is fine
    with pytest.raises(ParameterError, match="ModalMeasurement"):
        controller(0.001, Measurement(E0, 0.0))


@pytest.mark.parametrize(
    ("build", "value"),
    [
        (lambda: LQRWeights(r=0.0), "0.0"),
        (lambda: LQRWeights(q_elastic=-1.0), "-1.0"),
        (lambda: LQRDesign(30.0, 5.0, -6.0, (0.18, -0.2), (0.18, -0.2)), "-6.0"),
        (
            lambda: TerminalLQRModal(
                LQRDesign(30.0, 5.0, 6.0, (0.18, -0.2), (0.18, -0.2)), horizon=0.0
            ),
            "0.0",
        ),
    ],
)
def test_bad_settings_are_refused(build, value):
    with pytest.raises(ParameterError, match=value):
        build()


def test_bisected_horizon_limits_the_applied_torque_for_an_accelerating_target():
    """The error state's torque is measured from I a_target: the horizon must make the
    applied torque (that plus I a_target), not the error torque, just reach u0. Checked
    on the controller's own unclipped torque state through a closed-loop run."""
    from spaceslew.control.base import Target as _Target
    from spaceslew.control.registry import build_controller
    from spaceslew.sim.plants import ModalReferencePlant
    from spaceslew.sim.simulate import slew

    u0, inertia = DEFAULT_SPACECRAFT.max_torque, DEFAULT_SPACECRAFT.total_inertia
    target = _Target(acceleration=0.5 * u0 / inertia)  # holding it takes u0 / 2
    controller = build_controller("lqr-modal", DEFAULT_SPACECRAFT)
    plant = ModalReferencePlant(DEFAULT_SPACECRAFT, target, -math.radians(15), 0.0, 1e-3)
    internal = []

    def recording(t, measurement):
        torque = controller(t, measurement)
        internal.append(controller.internal_torque[0])
        return torque

    slew(plant, _Recorder(controller, recording), target, 5.0)
    peak = max(abs(u) for u in internal)
    assert u0 * (1 - 0.02) <= peak <= u0 * (1 + 1e-3), peak


class _Recorder:
    """A controller that forwards to another and records through ``call``."""

    def __init__(self, inner, call):
        self._inner, self._call = inner, call
        self.name = inner.name
        self.needs_modal_state = getattr(inner, "needs_modal_state", False)

    def plan(self, t0, measurement, target):
        self._inner.plan(t0, measurement, target)

    def __call__(self, t, measurement):
        return self._call(t, measurement)

    def settings(self):
        return self._inner.settings()
