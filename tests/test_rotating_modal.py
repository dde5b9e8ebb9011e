"""The rotating modal reference: geometric stiffness, Southwell coefficient, the
Omega = 0 limit, invariants, and the rate-induced frequency shift against MuJoCo."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.optimize
from numpy.polynomial import Polynomial

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError, TimestepError
from spaceslew.models.mjcf import DEFAULT_CALIBRATION, DEFAULT_N_SEGMENTS
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import HubBeamSystem, assemble_matrices, build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.reference.rotating import (
    RotatingModalModel,
    RotatingModalPlant,
    build_rotating_model,
    centrifugal_matrix,
    geometric_stiffness,
    tension_per_rate_squared,
)
from spaceslew.sim.plants import ModalReferencePlant, RotatingReferencePlant

#: Southwell coefficient of the first out-of-plane mode of a uniform cantilever clamped
#: on the axis (as quoted by Wright, Smith, Thresher & Wang, J. Appl. Mech. 49, 1982;
#: recomputed from the exact mode shape by the test below).
SOUTHWELL_K1_LITERATURE = 1.1933


@pytest.fixture(scope="module")
def rotating_model() -> RotatingModalModel:
    return build_rotating_model(DEFAULT_SPACECRAFT)


def _min_period(model: RotatingModalModel) -> float:
    return 2.0 * math.pi / float(model.base.omega[-1])


# ----------------------------------------------------------------------------- K_g


@pytest.mark.parametrize("power", [2, 3])
def test_geometric_stiffness_is_exact_for_polynomial_deflections(power: int) -> None:
    """``q^T K_g q = n int T_hat w'^2 ds`` exactly for the clamped w = s^2, s^3 (which
    Hermite cubics represent exactly); s^3 has a degree-6 integrand (4 Gauss points)."""
    system = HubBeamSystem(0.0, 0.3, 3, 1.7, 0.8, 5.0, tip_mass=0.4)
    n_el = 7
    s = np.linspace(0.0, system.appendage_length, n_el + 1)[1:]
    q = np.column_stack([s**power, power * s ** (power - 1)]).ravel()
    r, tip = system.hub_radius, system.hub_radius + system.appendage_length
    tension = Polynomial(
        [
            system.tip_mass * tip + system.linear_density * (tip**2 - r**2) / 2,
            -system.linear_density * r,
            -system.linear_density / 2,
        ]
    )
    slope = Polynomial.basis(power - 1) * power
    integral = (tension * slope**2).integ()(system.appendage_length)
    got = q @ geometric_stiffness(system, n_el) @ q
    assert got == pytest.approx(system.n_appendages * integral, rel=1e-13)


def test_tension_is_the_centrifugal_load_outboard() -> None:
    """T_hat(r) = rho ((r+L)^2 - r^2)/2 + m_t (r+L): the root carries all the load."""
    system = HubBeamSystem(1.0, 0.5, 4, 2.0, 1.0, 20.0, tip_mass=0.3)
    outboard = scipy.integrate.quad(lambda x: system.linear_density * x, 0.5, 2.5)[0]
    root = float(tension_per_rate_squared(system, np.array(0.5)))
    assert root == pytest.approx(outboard + 0.3 * 2.5, rel=1e-12)
    assert float(tension_per_rate_squared(system, np.array(2.5))) == pytest.approx(0.3 * 2.5)


# ----------------------------------------------------------------------------- Southwell


def _cantilever_southwell(radius_ratio: float) -> float:
    """``k1 = int T_hat phi'^2 / int phi^2`` (rho = L = 1) of the exact first cantilever
    mode ``phi = cosh - cos - s (sinh - sin)``, beta L the root of 1 + cos cosh = 0."""
    beta = scipy.optimize.brentq(lambda b: 1.0 + math.cos(b) * math.cosh(b), 1.5, 2.5)
    sig = (math.cosh(beta) + math.cos(beta)) / (math.sinh(beta) + math.sin(beta))

    def shape(x: float) -> float:
        b = beta * x
        return math.cosh(b) - math.cos(b) - sig * (math.sinh(b) - math.sin(b))

    def slope(x: float) -> float:
        b = beta * x
        return beta * (math.sinh(b) + math.sin(b) - sig * (math.cosh(b) - math.cos(b)))

    def tension(x: float) -> float:
        return ((1.0 + radius_ratio) ** 2 - (radius_ratio + x) ** 2) / 2.0

    top = scipy.integrate.quad(lambda x: tension(x) * slope(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)
    bottom = scipy.integrate.quad(lambda x: shape(x) ** 2, 0, 1, epsabs=0, epsrel=1e-13)
    return top[0] / bottom[0]


def _clamped_rotating_problem(radius: float, length: float, n_el: int = 40):
    """(K_ww, C, M_ww) of one appendage whose root turns at a prescribed rate."""
    system = HubBeamSystem(0.0, radius, 1, length, 1.3, 7.0)
    M, K, _ = assemble_matrices(system, n_el)
    return K[1:, 1:], centrifugal_matrix(system, n_el), M[1:, 1:]


def test_exact_cantilever_southwell_coefficient_matches_literature() -> None:
    assert _cantilever_southwell(0.0) == pytest.approx(SOUTHWELL_K1_LITERATURE, abs=1e-4)


@pytest.mark.parametrize("radius_ratio", [0.0, 0.25])
def test_clamped_beam_in_plane_frequency_shift_is_southwell_minus_one(
    radius_ratio: float,
) -> None:
    """In-plane: omega^2 = omega_0^2 + (k1 - 1) Omega^2 to first order in Omega^2, the
    slope at Omega -> 0 being the Rayleigh quotient of C on the non-rotating mode.

    The slope is the analytic eigenvalue derivative ``psi^T C psi``. The finite difference
    of two eigenvalues checks it within its own error bound: LAPACK's absolute eigenvalue
    error on the pencil is about ``eps * lambda_max`` (the stiff FE matrix's largest
    eigenvalue, ~7e8 lambda_0 here), so the difference over ``Omega^2`` carries up to
    ``2 eps lambda_max / Omega^2``; the second-order term is at most ``b Omega^2`` with
    ``b = (|C psi|^2_{M^-1} - s^2) / (lambda_1 - lambda_0)`` (second-order perturbation
    theory: every other eigenvalue is at least the gap away). The step minimises the sum.
    """
    length = 1.6
    K, C, M = _clamped_rotating_problem(radius_ratio * length, length)
    lam, psi = scipy.linalg.eigh(K, M, subset_by_index=[0, 1])
    slope = float(psi[:, 0] @ C @ psi[:, 0])  # psi^T M psi = 1
    expected = _cantilever_southwell(radius_ratio) - 1.0
    assert slope == pytest.approx(expected, rel=1e-7)
    lam_max = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[len(K) - 1] * 2)[0]
    rounding = np.finfo(float).eps * lam_max  # (rad/s)^2, per eigenvalue
    c_psi = C @ psi[:, 0]
    second = (float(c_psi @ np.linalg.solve(M, c_psi)) - slope**2) / (lam[1] - lam[0])
    rate_sq = math.sqrt(2.0 * rounding / second)  # (rad/s)^2, minimises the bound
    bound = 2.0 * rounding / rate_sq + second * rate_sq
    shifted = scipy.linalg.eigh(K + rate_sq * C, M, eigvals_only=True, subset_by_index=[0, 0])
    assert abs((shifted[0] - lam[0]) / rate_sq - slope) <= bound
    assert bound < 2e-3 * slope  # the check is sharp: a 0.2 % error in the slope fails


# ----------------------------------------------------------------------------- Omega = 0


def _bang_bang(k: int, n: int) -> float:
    return 2.0 if k < n // 2 else -2.0


def test_without_centrifugal_terms_it_is_the_linear_rk4_plant() -> None:
    base = build_modal_model(DEFAULT_SPACECRAFT, n_elements=30)
    dt = _min_period(RotatingModalModel(base, np.zeros((7, 7)))) / 50.0
    rotating = RotatingModalPlant(RotatingModalModel(base, np.zeros((7, 7))), dt)
    linear = ModalPlant(base, dt, method="rk4")
    for plant in (rotating, linear):
        plant.reset(0.1, 0.05)
        for k in range(3000):
            plant.step(_bang_bang(k, 3000))
    scale = float(np.max(np.abs(linear.eta)))
    np.testing.assert_allclose(rotating.eta, linear.eta, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(rotating.eta_dot, linear.eta_dot, rtol=0, atol=1e-10 * scale)
    assert rotating.elastic_energy == pytest.approx(linear.elastic_energy, rel=1e-9)


def test_rate_correction_is_third_order_in_the_drive(rotating_model) -> None:
    """Linear response ~ a; the Omega^2 terms add ~ a^3: doubling a multiplies the
    rotating-minus-linear difference by 8 (up to O(a^2) relative)."""
    dt = _min_period(rotating_model) / 50.0
    n = round(1.5 / dt)

    def tip_gap(amplitude: float) -> float:
        tips = []
        for gamma in (rotating_model.centrifugal, np.zeros_like(rotating_model.centrifugal)):
            plant = RotatingModalPlant(RotatingModalModel(rotating_model.base, gamma), dt)
            for k in range(n):
                plant.step(amplitude * _bang_bang(k, n))
            tips.append(plant.tip_deflection)
        return tips[0] - tips[1]

    assert tip_gap(0.2) / tip_gap(0.1) == pytest.approx(8.0, rel=1e-2)


# ----------------------------------------------------------------------------- invariants


def _spinning_plant(model: RotatingModalModel, rate: float, dt: float) -> RotatingModalPlant:
    plant = RotatingModalPlant(model, dt)
    eta, eta_dot = model.base.initial_state(0.0, rate)
    eta[1], eta_dot[2] = 0.05, 0.4  # mode 1 deflected, mode 2 moving (kg^0.5 m(/s))
    plant.set_state(eta, eta_dot)
    return plant


def _free_spin_drift(model: RotatingModalModel, dt: float) -> tuple[float, float, float]:
    plant = _spinning_plant(model, 2.0, dt)
    e0, h0, el0 = plant.total_energy, plant.angular_momentum, plant.elastic_energy
    for _ in range(round(1.0 / dt)):
        plant.step(0.0)
    return (
        abs(plant.total_energy / e0 - 1.0),
        abs(plant.angular_momentum / h0 - 1.0),
        abs(plant.elastic_energy / el0 - 1.0),
    )


def test_free_spin_conserves_energy_and_angular_momentum(rotating_model) -> None:
    dt = _min_period(rotating_model) / 50.0
    energy, momentum, elastic = _free_spin_drift(rotating_model, dt)
    assert momentum < 1e-13  # p_0' = 0 is integrated exactly
    assert energy < 1e-11
    assert elastic < 1e-9
    coarse = _free_spin_drift(rotating_model, 2.0 * dt)[0]
    assert coarse / energy > 16.0  # RK4: at least fourth order


def test_constant_torque_work_and_impulse(rotating_model) -> None:
    """H(t) - H(0) = u t and E(t) - E(0) = u (theta(t) - theta(0))."""
    dt = _min_period(rotating_model) / 50.0
    plant = _spinning_plant(rotating_model, 1.5, dt)
    e0, h0, theta0 = plant.total_energy, plant.angular_momentum, plant.hub_angle
    u = 3.0
    n = round(1.0 / dt)
    for _ in range(n):
        plant.step(u)
    round_off = 4 * n * np.finfo(float).eps * abs(plant.angular_momentum)  # exact otherwise
    assert plant.angular_momentum - h0 == pytest.approx(u * plant.time, abs=round_off)
    work = u * (plant.hub_angle - theta0)
    assert plant.total_energy - e0 == pytest.approx(work, rel=1e-9)


def test_elastic_energy_expansion(rotating_model) -> None:
    """Step 9: E - H^2/(2I) = linear formula + Omega^2 sigma / 2 - Omega sigma delta
    - Omega^2 sigma^2 / (2 I), with delta the hub rate carried by the flexible modes."""
    plant = _spinning_plant(rotating_model, 2.0, 1e-4)
    eta, rate = plant.eta, plant.hub_rate
    sigma = eta @ rotating_model.centrifugal @ eta
    delta = rotating_model.hub_row[1:] @ plant.eta_dot[1:]
    inertia = DEFAULT_SPACECRAFT.total_inertia
    expected = plant.linear_elastic_energy + 0.5 * rate**2 * sigma - rate * sigma * delta
    expected -= (rate * sigma) ** 2 / (2.0 * inertia)
    assert plant.elastic_energy == pytest.approx(expected, rel=1e-12)
    assert plant.elastic_energy - plant.linear_elastic_energy > 0.02 * plant.elastic_energy


# ----------------------------------------------------------------------------- MuJoCo


def _mujoco_spin_frequencies(
    n_segments: int, rate: float, calibration: str, eps: float = 1e-6
) -> np.ndarray:
    """rad/s, frequencies of the MuJoCo chain linearised (central differences of
    ``qacc``) about a steady rigid spin at ``rate`` rad/s."""
    physics = SpacecraftPhysics.from_params(
        DEFAULT_SPACECRAFT, n_segments, calibration=calibration
    )
    physics.set_rigid_state(0.0, rate)
    model, nv = physics.model.ptr, physics.model.ptr.nv
    data = mujoco.MjData(model)
    x0 = np.concatenate([physics.data.qpos, physics.data.qvel])

    def flow(x: np.ndarray) -> np.ndarray:
        data.qpos[:], data.qvel[:] = x[:nv], x[nv:]
        mujoco.mj_forward(model, data)
        return np.concatenate([x[nv:], data.qacc])

    jacobian = np.column_stack(
        [(flow(x0 + e) - flow(x0 - e)) / (2 * eps) for e in eps * np.eye(2 * nv)]
    )
    lam = np.linalg.eigvals(jacobian)
    return np.sort(lam.imag[lam.imag > 1e-3])


def _mujoco_shift_error(
    model: RotatingModalModel, n_segments: int, rate: float, calibration: str = "single-factor"
) -> np.ndarray:
    """Relative error of MuJoCo's omega^2 shift for the first two antisymmetric modes."""
    shifts = []
    for spin, modal in ((0.0, model.base.omega[1:3]), (rate, model.frequencies_at(rate)[:2])):
        w = _mujoco_spin_frequencies(n_segments, spin, calibration)
        shifts.append(np.array([w[np.argmin(np.abs(w - f))] for f in modal]) ** 2)
    modal_shift = model.frequencies_at(rate)[:2] ** 2 - model.base.omega[1:3] ** 2
    return (shifts[1] - shifts[0]) / modal_shift - 1.0


def test_mujoco_rate_stiffening_converges_to_the_rotating_model(rotating_model) -> None:
    """The nonlinear chain's rate-induced frequency shift converges to Gamma's as 1/N^2
    (uniform springs: the single factor; the per-hinge fit changes the springs with N, so
    its error has no clean order). The shift is geometric (centrifugal stiffening of the
    chain), so the default model's per-hinge springs leave it no worse than the single
    factor's at the same N (2.4 % against 2.7 % for mode 2 at N = 14, 3 rad/s)."""
    coarse = _mujoco_shift_error(rotating_model, 10, 3.0)
    fine = _mujoco_shift_error(rotating_model, 20, 3.0)
    assert np.all(np.abs(fine) < 0.02)
    np.testing.assert_allclose(coarse / fine, 4.0, rtol=0.1)
    default = _mujoco_shift_error(rotating_model, DEFAULT_N_SEGMENTS, 3.0, DEFAULT_CALIBRATION)
    single = _mujoco_shift_error(rotating_model, DEFAULT_N_SEGMENTS, 3.0)
    assert np.all(np.abs(default) <= np.abs(single)), (default, single)


# ----------------------------------------------------------------------------- adapter


def test_reference_plant_follows_the_linear_one_at_low_rate() -> None:
    target = Target.fixed()
    plants = [
        cls(DEFAULT_SPACECRAFT, target, -0.1, 0.0, 1e-3)
        for cls in (RotatingReferencePlant, ModalReferencePlant)
    ]
    for plant in plants:
        first = plant.reset()
        assert first.angle == pytest.approx(-0.1) and first.rate == 0.0
        for k in range(400):
            plant.step(_bang_bang(k, 400))
    assert plants[0].time() == pytest.approx(0.4)
    assert plants[0].sample().elastic_energy == pytest.approx(
        plants[1].sample().elastic_energy, rel=1e-3
    )
    assert plants[0].reset().angle == pytest.approx(-0.1)


def test_step_above_the_rk4_limit_is_refused(rotating_model) -> None:
    limit = 2.0 * math.sqrt(2.0) / float(rotating_model.base.omega[-1])
    with pytest.raises(TimestepError, match="stability limit"):
        RotatingModalPlant(rotating_model, 1.01 * limit)
    plant = RotatingModalPlant(rotating_model, 0.99 * limit)
    plant.reset(0.0, 60.0)  # rad/s: stiffens the top mode past the limit
    with pytest.raises(TimestepError, match="hub rate"):
        plant.step(0.0)
    with pytest.raises(ParameterError, match="finite"):
        plant.step(math.nan)
