"""ModalPlant: analytic solutions, energy balance, RK4 error bounds, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.errors import ParameterError, SimulationError, TimestepError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import ModalModel, build_modal_model
from spaceslew.reference.modal_plant import ModalPlant, discrete_matrices
from spaceslew.reference.rk4 import RK4_STABILITY_LIMIT

U0 = DEFAULT_SPACECRAFT.max_torque  # N*m


@pytest.fixture(scope="module")
def model() -> ModalModel:
    return build_modal_model(DEFAULT_SPACECRAFT)


def _t_min(model: ModalModel) -> float:
    """s, period of the highest retained mode."""
    return 2.0 * math.pi / float(model.omega[-1])


def _rk4_amplification(y: np.ndarray) -> np.ndarray:
    """R(i y) of one classical RK4 step on x' = i omega x, y = omega dt."""
    return 1.0 - y**2 / 2 + y**4 / 24 + 1j * (y - y**3 / 6)


def _bang_bang(plant: ModalPlant, half_steps: int) -> list[float]:
    """+u0 then -u0 for ``half_steps`` each; returns the torque history."""
    torques = [U0] * half_steps + [-U0] * half_steps
    for u in torques:
        plant.step(u)
    return torques


def _state(plant: ModalPlant) -> np.ndarray:
    return np.concatenate([plant.eta, plant.eta_dot])


# ------------------------------------------------------------------ exact solutions


@pytest.mark.parametrize("method", ["zoh", "rk4"])
def test_rigid_mode_under_constant_torque_is_a_parabola(model: ModalModel, method: str) -> None:
    """theta_rigid = eta_1 / sqrt(I) = u t^2 / (2 I). RK4 is exact here too: on the
    rigid mode A^2 = 0, so its step polynomial is the exact exponential."""
    plant = ModalPlant(model, _t_min(model) / 50, method)
    inertia = DEFAULT_SPACECRAFT.total_inertia
    for _ in range(2000):
        plant.step(U0)
    t = plant.time
    rigid_angle = plant.eta[0] * model.mode_shapes[0, 0]
    assert rigid_angle == pytest.approx(U0 * t**2 / (2 * inertia), rel=1e-12)
    assert plant.eta_dot[0] * model.mode_shapes[0, 0] == pytest.approx(U0 * t / inertia, rel=1e-12)


def test_rigid_only_model_is_the_rigid_body() -> None:
    """With only the rigid mode kept, the hub angle itself is u t^2 / (2 I)."""
    plant = ModalPlant(build_modal_model(DEFAULT_SPACECRAFT, n_modes=1), 0.01, "rk4")
    for _ in range(1000):
        plant.step(U0)
    expected = U0 * plant.time**2 / (2 * DEFAULT_SPACECRAFT.total_inertia)
    assert plant.hub_angle == pytest.approx(expected, rel=1e-12)
    assert plant.elastic_energy == 0.0


def test_zoh_flexible_modes_follow_the_step_response(model: ModalModel) -> None:
    """From rest under constant u: eta_i = V'_i u (1 - cos omega_i t) / omega_i^2."""
    plant = ModalPlant(model, 0.0123, "zoh")
    for _ in range(500):
        plant.step(U0)
    w, t = model.omega[1:], plant.time
    static = model.modal_input[1:] * U0 / w**2
    eta_error = np.abs(plant.eta[1:] - static * (1 - np.cos(w * t)))
    rate_error = np.abs(plant.eta_dot[1:] - static * w * np.sin(w * t))
    # expm of the whole state matrix mixes the modes at round-off: errors are relative to
    # the largest modal amplitude.
    assert np.all(eta_error <= 1e-12 * np.abs(static).max())
    assert np.all(rate_error <= 1e-12 * np.abs(static * w).max())


def test_rk4_step_is_the_classical_four_stage_scheme(model: ModalModel) -> None:
    A, B = model.state_space()
    dt, u = _t_min(model) / 7, -3.0
    A_d, B_d = discrete_matrices(A, B, dt, "rk4")
    z = np.random.default_rng(2).normal(size=A.shape[0])

    def f(x: np.ndarray) -> np.ndarray:
        return A @ x + B * u

    k1 = f(z)
    k2 = f(z + dt / 2 * k1)
    k3 = f(z + dt / 2 * k2)
    k4 = f(z + dt * k3)
    stages = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(A_d @ z + B_d * u, stages, rtol=1e-13, atol=1e-13)


# ------------------------------------------------------------------ energy


def _excited(model: ModalModel, method: str, dt: float) -> ModalPlant:
    """A plant left vibrating by a 2 s + 2 s bang-bang slew (energy in every mode)."""
    plant = ModalPlant(model, dt, method)
    _bang_bang(plant, int(round(2.0 / dt)))
    return plant


def _free_run(plant: ModalPlant, periods: float) -> int:
    t_1 = 2.0 * math.pi / float(plant.model.omega[1])
    n_steps = int(round(periods * t_1 / plant.dt))
    for _ in range(n_steps):
        plant.step(0.0)
    return n_steps


def test_zoh_conserves_energy_without_torque(model: ModalModel) -> None:
    plant = _excited(model, "zoh", _t_min(model) / 50)
    start = plant.total_energy
    _free_run(plant, 100)
    assert abs(plant.total_energy / start - 1) <= 1e-10  # round-off over ~2.7e5 steps


def test_rk4_energy_drift_is_its_analytic_dissipation(model: ModalModel) -> None:
    """Each RK4 step multiplies mode i's energy by |R(i omega_i dt)|^2 exactly, so the
    drift over 100 first-mode periods at dt = T_min/50 is predicted, not just bounded.
    It is ~8e-6 relative for this state: the required 1e-8 is not reachable at T_min/50
    once the top modes hold energy (see the next test)."""
    dt = _t_min(model) / 50
    plant = _excited(model, "rk4", dt)
    per_mode = model.modal_energies(plant.eta, plant.eta_dot)
    n_steps = _free_run(plant, 100)
    decay = np.abs(_rk4_amplification(model.omega * dt)) ** (2 * n_steps)
    predicted = per_mode @ decay - per_mode.sum()
    measured = plant.total_energy - per_mode.sum()
    assert predicted < 0
    assert measured == pytest.approx(predicted, rel=1e-4)


def test_rk4_drift_of_a_first_mode_vibration_meets_1e_8_at_t_min_over_50(
    model: ModalModel,
) -> None:
    """The drift criterion as stated (dt = T_min/50, 100 first-mode periods), for a state
    excited at the first mode: a Hann-windowed torque at omega_1 puts energy in mode 1 and
    almost none in the top modes, whose RK4 dissipation (omega dt)^6/72 per step is what
    breaks 1e-8 for the bang-bang state above."""
    dt = _t_min(model) / 50
    plant = ModalPlant(model, dt, "rk4")
    omega_1 = float(model.omega[1])
    n_drive = int(round(5 * 2 * math.pi / omega_1 / dt))  # five first-mode periods
    for k in range(n_drive):
        window = math.sin(math.pi * k / n_drive) ** 2
        plant.step(U0 * window * math.sin(omega_1 * k * dt))
    energies = model.modal_energies(plant.eta, plant.eta_dot)
    assert energies[1] > 0.99 * energies[1:].sum() > 0  # a first-mode vibration
    start = plant.total_energy
    _free_run(plant, 100)
    assert abs(plant.total_energy / start - 1) <= 1e-8


def test_rk4_energy_drift_meets_1e_8_at_t_min_over_250(model: ModalModel) -> None:
    """Drift ~ N (omega dt)^6 ~ dt^5: T_min/250 gives ~2.7e-9 (T_min/200: 8.3e-9)."""
    plant = _excited(model, "rk4", _t_min(model) / 250)
    start = plant.total_energy
    _free_run(plant, 100)
    assert abs(plant.total_energy / start - 1) <= 1e-8


@pytest.mark.parametrize(("method", "tolerance"), [("zoh", 1e-11), ("rk4", 1e-9)])
def test_work_of_the_torque_is_the_energy_change(
    model: ModalModel, method: str, tolerance: float
) -> None:
    """dE/dt = u theta_dot, so with u held over a step the work is u (theta_end -
    theta_start). ZOH: exact up to round-off; RK4: up to its O(dt^4) error. Both are
    relative to the peak energy of the slew."""
    plant = ModalPlant(model, _t_min(model) / 50, method)
    half = int(round(2.1 / plant.dt))
    work, energy, peak = 0.0, plant.total_energy, 0.0
    for u in [U0] * half + [-U0] * half:
        before = plant.hub_angle
        plant.step(u)
        work += u * (plant.hub_angle - before)
        peak = max(peak, plant.total_energy)
    assert abs((plant.total_energy - energy) - work) <= tolerance * peak


def test_rk4_and_zoh_agree_within_the_rk4_error_bound(model: ModalModel) -> None:
    """Per mode, in the energy norm |zeta| = sqrt(omega^2 eta^2 + eta_dot^2): both maps
    share the exact static equilibrium of a held torque, so the RK4 error obeys
    |e_N| <= N |R(i y) - e^{i y}| max_k |zeta_k - zeta*_k| (|R| <= 1, y = omega dt).
    The rigid mode is exact in both (to round-off)."""
    dt = _t_min(model) / 50
    runs = {}
    for method in ("zoh", "rk4"):
        plant = ModalPlant(model, dt, method)
        history, torques = [], []
        for u in [U0] * 420 + [-U0] * 420:
            plant.step(u)
            history.append(_state(plant))
            torques.append(u)
        runs[method] = np.array(history)
    m, w, v = model.n_modes, model.omega, model.modal_input
    exact, rk4 = runs["zoh"], runs["rk4"]
    u = np.array(torques)
    assert rk4[-1, 0] == pytest.approx(exact[-1, 0], rel=1e-13)
    y = w * dt
    gap = np.abs(_rk4_amplification(y) - np.exp(1j * y))
    for i in range(1, m):
        offset = np.hypot(w[i] * (exact[:, i] - v[i] * u / w[i] ** 2), exact[:, m + i]).max()
        error = math.hypot(w[i] * (rk4[-1, i] - exact[-1, i]), rk4[-1, m + i] - exact[-1, m + i])
        assert error <= len(u) * gap[i] * offset, i


# ------------------------------------------------------------------ bookkeeping


def test_reset_time_and_readouts(model: ModalModel) -> None:
    plant = ModalPlant(model, 0.01)
    plant.reset(angle=0.4, rate=0.1)
    assert plant.time == 0.0
    assert plant.hub_angle == pytest.approx(0.4, rel=1e-15)
    assert plant.hub_rate == pytest.approx(0.1, rel=1e-15)
    assert plant.elastic_energy == 0.0 and plant.tip_deflection == 0.0
    for _ in range(300):
        plant.step(1.0)
    assert plant.time == 300 * 0.01
    assert plant.tip_deflection == pytest.approx(model.tip_deflection(plant.eta), rel=1e-15)
    assert plant.elastic_energy == pytest.approx(
        model.elastic_energy(plant.eta, plant.eta_dot), rel=1e-15
    )
    copy = plant.eta
    copy[:] = 0.0
    assert np.any(plant.eta != 0.0)
    plant.reset()
    assert plant.time == 0.0 and np.all(plant.eta == 0.0) and np.all(plant.eta_dot == 0.0)


# ------------------------------------------------------------------ errors


def test_unknown_method_lists_the_choices(model: ModalModel) -> None:
    with pytest.raises(ParameterError, match=r"\['rk4', 'zoh'\]"):
        ModalPlant(model, 0.01, "euler")


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf")])
def test_bad_timestep_is_refused(model: ModalModel, dt: float) -> None:
    with pytest.raises(ParameterError, match="dt"):
        ModalPlant(model, dt)


def test_rk4_timestep_above_the_stability_limit_is_refused(model: ModalModel) -> None:
    limit = RK4_STABILITY_LIMIT / float(model.omega[-1])
    with pytest.raises(TimestepError, match="stability"):
        ModalPlant(model, limit * 1.001, "rk4")
    ModalPlant(model, limit * 1.001, "zoh")  # the exact map has no limit
    # Just inside the limit every mode's amplification is <= 1; just outside it is > 1.
    assert np.all(np.abs(_rk4_amplification(model.omega * limit * 0.999)) <= 1.0)
    assert abs(_rk4_amplification(np.array(RK4_STABILITY_LIMIT * 1.001))) > 1.0
    ModalPlant(model, limit * 0.999, "rk4")


@pytest.mark.parametrize("torque", [float("nan"), float("inf"), "abc", None])
def test_bad_torque_is_refused(model: ModalModel, torque: object) -> None:
    plant = ModalPlant(model, 0.01)
    with pytest.raises(ParameterError, match="torque"):
        plant.step(torque)  # type: ignore[arg-type]
    assert plant.time == 0.0


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_overflowing_state_raises_and_keeps_the_last_state(model: ModalModel) -> None:
    plant = ModalPlant(model, 1.0)
    with pytest.raises(SimulationError, match="non-finite"):
        for _ in range(10_000):
            plant.step(1e308)
    assert np.all(np.isfinite(plant.eta)) and np.all(np.isfinite(plant.eta_dot))
    assert plant.time < 10_000
