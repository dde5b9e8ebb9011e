"""Time-optimal and robust time-optimal rest-to-rest bang-bang (spaceslew.control.time_optimal):
an independent two-mass benchmark (exact simulation, brute-force LP), the default spacecraft
(residual energies on the exact modal plant), robustness, bad inputs, the sampled law."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from spaceslew.control import time_optimal as to
from spaceslew.control.bang_bang_profile import BangBangProfile
from spaceslew.control.base import Measurement, Target
from spaceslew.control.time_optimal import (
    TimeOptimalBangBang,
    TimeOptimalDesignError,
    from_modal_model,
    pontryagin_margin,
    rest_to_rest_conditions,
    rigid_profile,
    time_optimal_profile,
)
from spaceslew.control.time_optimal_robustness import robustness_width, sensitivity
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant, discrete_matrices

# Two masses (m1 = m2 = 1 kg) joined by a spring (k = 1 N/m), force on mass 1, |u| <= 1 N,
# unit rest-to-rest move. Mass-normalised modes: rigid [1, 1]/sqrt(2) (total "inertia"
# m1 + m2 = 2 kg), flexible [1, -1]/sqrt(2) at omega = sqrt(k (m1 + m2)/(m1 m2)) = sqrt(2)
# rad/s with input gain b = phi[0] = 1/sqrt(2) (force on mass 1).
TWO_MASS = {"inertia": 2.0, "max_torque": 1.0, "angle": 1.0, "omega": [math.sqrt(2.0)]}
TWO_MASS_GAIN = 1.0 / math.sqrt(2.0)
#: T* of this benchmark, s: our exact value 4.21787 (switches 1.0027, 2.1089, 3.2152 s).
#: The brief quoted 4.2200; the brute-force LP below brackets T* within 0.1 % of 4.2179.
TWO_MASS_T = 4.2179

SLEW = math.radians(15.0)  # rad
CASES = [(n, robust) for robust in (False, True) for n in (1, 2, 3)]


def two_mass_matrices() -> tuple[np.ndarray, np.ndarray]:
    """x = [x1, x2, v1, v2]: x' = A x + B u."""
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-1, 1, 0, 0], [1, -1, 0, 0]], dtype=float)
    return A, np.array([0.0, 0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def two_mass():
    return time_optimal_profile(**TWO_MASS)


@pytest.fixture(scope="module")
def model():
    return build_modal_model(DEFAULT_SPACECRAFT)


@pytest.fixture(scope="module")
def profiles(model):
    designed = {case: from_modal_model(model, SLEW, *case) for case in CASES}
    designed[(0, False)] = from_modal_model(model, SLEW, 0)
    return designed


def modelled_energy_ratios(model, profile):
    """Residual energy of each modelled mode over the rigid bang-bang's in that mode."""
    n = profile.n_modes
    omega, gain = model.omega[1 : n + 1], model.modal_input[1 : n + 1]
    rigid = rigid_profile(profile.inertia, profile.max_torque, profile.angle)
    return profile.residual_energy(omega, gain) / rigid.residual_energy(omega, gain)


def exact_final_state(A, B, profile):
    """State after the profile, integrating each constant-torque segment exactly (ZOH)."""
    x = np.zeros(A.shape[0])
    times = profile.switch_times
    for start, end in zip(times[:-1], times[1:], strict=True):
        A_d, B_d = discrete_matrices(A, B, end - start, "zoh")
        x = A_d @ x + B_d * float(profile.torque(start))
    return x


# ----------------------------------------------------------------------------- two masses


def test_two_mass_benchmark_three_switches_and_minimum_time(two_mass):
    assert len(two_mass.sign_changes) == 3
    assert two_mass.duration == pytest.approx(TWO_MASS_T, abs=1e-3)
    assert two_mass.sign_changes == pytest.approx([1.0027, 2.1089, 3.2152], abs=1e-4)
    assert two_mass.amplitudes == (1.0, -2.0, 2.0, -2.0, 1.0)
    assert pontryagin_margin(two_mass) > 0.0


def test_two_mass_switch_times_are_symmetric_about_half_time(two_mass):
    times = np.array(two_mass.switch_times)
    assert np.max(np.abs(times + times[::-1] - two_mass.duration)) < 1e-10
    assert np.all(np.diff(times) > 0.0)


def test_two_mass_ends_at_rest_at_the_target_tight_ode(two_mass):
    """DOP853 at rtol 1e-12 across each segment of constant force."""
    A, B = two_mass_matrices()
    x = np.zeros(4)
    times = two_mass.switch_times
    for start, end in zip(times[:-1], times[1:], strict=True):
        force = float(two_mass.torque(start))
        fit = scipy.integrate.solve_ivp(
            lambda t, y, f=force: A @ y + B * f, (start, end), x, method="DOP853",
            rtol=1e-12, atol=1e-14,
        )  # fmt: skip
        x = fit.y[:, -1]
    assert x == pytest.approx([1.0, 1.0, 0.0, 0.0], abs=1e-8)
    rigid = rigid_profile(2.0, 1.0, 1.0)
    assert exact_final_state(A, B, rigid)[:2] != pytest.approx([1.0, 1.0], abs=1e-3)


def test_two_mass_residual_energy_formula_matches_the_plant(two_mass):
    """0.5 |b u0 Z / omega|^2 against the exact state of the rigid bang-bang (which rings)."""
    A, B = two_mass_matrices()
    rigid = rigid_profile(2.0, 1.0, 1.0)
    x1, x2, v1, v2 = exact_final_state(A, B, rigid)
    stretch, rate = (x1 - x2) / math.sqrt(2.0), (v1 - v2) / math.sqrt(2.0)  # modal eta, eta'
    energy = 0.5 * (rate**2 + 2.0 * stretch**2)
    assert energy > 1e-2
    assert rigid.residual_energy(math.sqrt(2.0), TWO_MASS_GAIN) == pytest.approx(energy, rel=1e-10)


@pytest.mark.parametrize(("factor", "feasible"), [(0.999, False), (1.001, True)])
def test_two_mass_brute_force_lp_brackets_the_minimum_time(two_mass, factor, feasible):
    """Any force on 400 equal holds, no symmetry or switch count assumed: rest at the target
    is out of reach 0.1 % below T* (a continuous control can't either) and reachable 0.1 %
    above it."""
    A, B = two_mass_matrices()
    n, T = 400, factor * two_mass.duration
    A_d, B_d = discrete_matrices(A, B, T / n, "zoh")
    columns, power = [], np.eye(4)
    for _ in range(n):
        columns.append(power @ B_d)
        power = power @ A_d
    final = np.array(columns[::-1]).T  # final state per unit force in each hold
    fit = scipy.optimize.linprog(
        np.zeros(n), A_eq=final, b_eq=[1.0, 1.0, 0.0, 0.0], bounds=(-1.0, 1.0), method="highs"
    )
    assert (fit.status == 0) is feasible


def test_full_equations_from_an_asymmetric_start_return_to_the_symmetric_solution(two_mass):
    """Newton on the unsymmetric conditions (3 switches and T, 4 equations)."""
    seed = np.array(two_mass.switch_times[1:]) * np.array([1.03, 0.98, 1.02, 1.01])

    def conditions(x):
        return rest_to_rest_conditions(
            np.concatenate([[0.0], x]), two_mass.amplitudes, 2.0, 1.0, 1.0, [math.sqrt(2.0)]
        )

    fit = scipy.optimize.least_squares(conditions, seed, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.max(np.abs(conditions(fit.x))) < 1e-12
    assert fit.x == pytest.approx(two_mass.switch_times[1:], abs=1e-10)


def test_certificate_rejects_a_slower_rest_to_rest_profile(two_mass):
    """Another root of the same three-switch equations (T = 10.96 s) also ends at rest,
    but no switching function fits it: it is not time-optimal."""
    amplitudes = two_mass.amplitudes

    def conditions(x):
        t1, T = x
        times = [0.0, t1, T / 2, T - t1, T]
        return rest_to_rest_conditions(times, amplitudes, 2.0, 1.0, 1.0, [math.sqrt(2.0)])[::2]

    t1, T = scipy.optimize.fsolve(conditions, [1.74, 10.96], xtol=1e-12)
    assert np.max(np.abs(conditions([t1, T]))) < 1e-12 and T > 2.0 * two_mass.duration
    slower = BangBangProfile(
        (0.0, t1, T / 2, T - t1, T), amplitudes, 1.0, 2.0, 1.0, (math.sqrt(2.0),)
    )
    assert pontryagin_margin(slower) < 0.0 < pontryagin_margin(two_mass)


# ----------------------------------------------------------------------------- spacecraft


def test_one_mode_time_is_about_two_percent_above_rigid(profiles):
    ratio = profiles[(1, False)].duration / profiles[(1, False)].rigid_time
    assert ratio == pytest.approx(1.02257, abs=1e-5)  # the "about 1.02"
    assert profiles[(0, False)].duration == pytest.approx(profiles[(1, False)].rigid_time)


@pytest.mark.parametrize(("n", "robust"), CASES)
def test_every_modelled_mode_is_cancelled_and_the_profile_is_certified(model, profiles, n, robust):
    profile = profiles[(n, robust)]
    assert np.all(modelled_energy_ratios(model, profile) <= 1e-12)
    times = np.array(profile.switch_times)
    assert times[0] == 0.0 and np.all(np.diff(times) > 0.0)
    assert np.max(np.abs(times + times[::-1] - profile.duration)) < 1e-10
    assert pontryagin_margin(profile) > 0.0
    assert np.all(np.abs(profile.torque(np.linspace(-1.0, 5.0, 2001))) <= profile.max_torque)


def test_time_grows_with_the_modes_and_with_robustness(profiles):
    plain = [profiles[(n, False)].duration for n in range(4)]
    robust = [profiles[(n, True)].duration for n in (1, 2, 3)]
    assert np.all(np.diff(plain) > 0.0) and np.all(np.diff(robust) > 0.0)
    assert np.all(np.array(robust) > np.array(plain[1:]))


def test_optimal_switch_count_is_not_always_2n_plus_1(profiles):
    """Measured structure at 15 deg (the field's "usual case" 2n + 1 / 4n + 1 fails here)."""
    counts = {case: len(p.sign_changes) for case, p in profiles.items()}
    assert counts == {
        (0, False): 1, (1, False): 3, (2, False): 7, (3, False): 11,
        (1, True): 7, (2, True): 9, (3, True): 15,
    }  # fmt: skip


@pytest.mark.parametrize("n", [1, 2, 3])
def test_robust_profile_is_wider_in_every_modelled_mode(model, profiles, n):
    for k in range(1, n + 1):
        plain = robustness_width(profiles[(n, False)], model.omega[k])
        robust = robustness_width(profiles[(n, True)], model.omega[k])
        assert plain[0] < 0.0 < plain[1] and robust[0] < plain[0] and robust[1] > plain[1]


def test_robust_sensitivity_is_flat_to_fourth_order(model, profiles):
    """E ~ delta^2 for a simple zero, delta^4 for the repeated (robust) one."""
    omega, gain = model.omega[1], model.modal_input[1]
    for robust, order in ((False, 2), (True, 4)):
        energy = sensitivity(profiles[(1, robust)], omega, gain, [1e-4, 2e-4])
        assert energy[1] / energy[0] == pytest.approx(2.0**order, rel=1e-2)
    assert sensitivity(profiles[(1, False)], omega, gain, 0.0) == pytest.approx(
        profiles[(1, False)].residual_energy(omega, gain)
    )


@pytest.mark.parametrize(("n", "robust"), [(1, False), (3, True)])
def test_exact_modal_plant_confirms_the_residual_energies(model, profiles, n, robust):
    """Every mode of the 7-mode model (modelled or not) integrated exactly segment by
    segment ends with the analytic residual energy, the hub at rest at the slew."""
    profile = profiles[(n, robust)]
    A, B = model.state_space()
    z = exact_final_state(A, B, profile)
    eta, eta_dot = z[: model.n_modes], z[model.n_modes :]
    energies = model.modal_energies(eta, eta_dot)[1:]
    analytic = profile.residual_energy(model.omega[1:], model.modal_input[1:])
    scale = rigid_profile(profile.inertia, profile.max_torque, SLEW).residual_energy(
        model.omega[1:], model.modal_input[1:]
    )
    assert np.all(np.abs(energies - analytic) <= 1e-9 * scale)
    assert np.all(energies[:n] <= 1e-12 * scale[:n])
    assert eta[0] * model.mode_shapes[0, 0] == pytest.approx(SLEW, rel=1e-12)
    assert abs(eta_dot[0]) < 1e-12


@pytest.mark.parametrize("degrees", [5.0, 30.0, 60.0])
def test_other_slews_are_certified(model, degrees):
    for robust in (False, True):
        profile = from_modal_model(model, math.radians(degrees), 2, robust)
        assert np.all(modelled_energy_ratios(model, profile) <= 1e-12)
        assert pontryagin_margin(profile) > 0.0


def test_negative_slew_mirrors_the_positive_one(profiles, model):
    mirrored = from_modal_model(model, -SLEW, 1, True)
    positive = profiles[(1, True)]
    assert mirrored.switch_times == pytest.approx(positive.switch_times, rel=1e-12)
    assert mirrored.amplitudes == tuple(-a for a in positive.amplitudes)


# ----------------------------------------------------------------------------- inputs


@pytest.mark.parametrize(
    "change",
    [
        {"inertia": 0.0},
        {"inertia": -1.0},
        {"max_torque": 0.0},
        {"angle": 0.0},
        {"angle": math.nan},
        {"omega": [2.0, 1.0]},
        {"omega": [1.0, 1.0]},
        {"omega": [-1.0]},
        {"omega": [[1.0]]},
    ],
)
def test_bad_inputs_are_parameter_errors(change):
    with pytest.raises(ParameterError):
        time_optimal_profile(**(TWO_MASS | change))


def test_too_many_modes_for_the_model(model):
    with pytest.raises(ParameterError, match="n_modes must be <= 6"):
        from_modal_model(model, SLEW, 7)


def test_a_failed_design_raises_instead_of_returning(monkeypatch):
    monkeypatch.setattr(to, "_LP_INTERVALS", (3,))  # far too coarse to seed Newton
    with pytest.raises(TimeOptimalDesignError, match="no robust time-optimal profile"):
        time_optimal_profile(30.0, 5.0, SLEW, [6.28, 26.1], robust=True)


def test_controller_refuses_moving_targets_and_initial_rates():
    law = TimeOptimalBangBang(2.0, 1.0, [math.sqrt(2.0)])
    with pytest.raises(ParameterError, match="target must be fixed"):
        law.plan(0.0, Measurement(0.0, 0.0), Target.constant_rate(1.0, 0.1))
    with pytest.raises(ParameterError, match="initial error rate must be 0"):
        law.plan(0.0, Measurement(0.0, 0.01), Target.fixed(1.0))
    law.plan(0.0, Measurement(1.0, 0.0), Target.fixed(1.0))  # already there: no torque
    assert law(0.0, Measurement(1.0, 0.0)) == 0.0 and law.manoeuvre_time == 0.0


# ----------------------------------------------------------------------------- controller


def fly(model, law, dt, duration=3.0):
    """The law on the exact ZOH modal plant from -15 deg to 0; (modal energies, commands)."""
    plant = ModalPlant(model, dt)
    plant.reset(-SLEW, 0.0)
    law.plan(0.0, Measurement(plant.hub_angle, plant.hub_rate), Target.fixed(0.0))
    commands = []
    for _ in range(round(duration / dt)):
        commands.append(law(plant.time, Measurement(plant.hub_angle, plant.hub_rate)))
        plant.step(commands[-1])
    return model.modal_energies(plant.eta, plant.eta_dot), np.array(commands)


def test_sampled_law_cancels_the_modelled_modes_on_the_modal_plant(model):
    """At 1 kHz the held step means leave O((omega h)^2) of the rigid bang-bang's energy."""
    p = model.params
    rigid, _ = fly(model, TimeOptimalBangBang(p.total_inertia, p.max_torque, []), 1e-3)
    law = TimeOptimalBangBang(p.total_inertia, p.max_torque, model.omega[1:4], robust=True)
    energies, commands = fly(model, law, 1e-3)
    assert np.all(energies[1:4] / rigid[1:4] < 1e-5)
    assert np.all(np.abs(commands) <= p.max_torque)
    assert np.sum(commands) * 1e-3 == pytest.approx(0.0, abs=1e-9)  # net impulse
    assert law.settings()["robust"] is True and law.manoeuvre_time > 2.0


@settings(max_examples=8, deadline=None)
@given(st.floats(0.05, 1.5), st.sampled_from([1e-3, 2.7e-3, 1e-2]), st.booleans())
def test_sampled_command_never_exceeds_the_limit(angle, dt, robust):
    law = TimeOptimalBangBang(2.0, 1.0, [math.sqrt(2.0)], robust, control_dt=dt)
    law.plan(0.0, Measurement(angle, 0.0), Target.fixed(0.0))
    times = np.arange(0.0, law.manoeuvre_time + 2 * dt, dt)
    commands = np.array([law(t, Measurement(0.0, 0.0)) for t in times])
    assert np.all(np.abs(commands) <= 1.0)
    held = np.cumsum(commands) * dt  # the held torque's impulse at the end of each hold
    assert held == pytest.approx(law.profile.impulse(times + dt), abs=1e-9)
    assert held[-1] == pytest.approx(0.0, abs=1e-9)


def test_a_grid_the_lp_solver_fails_on_falls_back_to_the_finer_one():
    """HiGHS fails on the 2,000-interval programme of this slew of a soft spacecraft (EI
    15 N*m^2); the 8,000-interval one gives the certified profile."""
    soft = replace(DEFAULT_SPACECRAFT, flexural_rigidity=15.0)
    model = build_modal_model(soft, n_modes=2)
    profile = from_modal_model(model, 0.19640959081335208, 1)
    assert pontryagin_margin(profile) > 0.0
