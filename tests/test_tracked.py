"""The tracked time-optimal law (spaceslew.control.tracked): its predicted hub motion is the
design model's, on the design plant the feedback stays out of the way, the feedforward is
rest to rest, the loop is stable and slower than mode 1, and the arithmetic broadcasts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.control.base import Measurement, Target
from spaceslew.control.shapers import design_shaper
from spaceslew.control.time_optimal import from_modal_model, rigid_profile
from spaceslew.control.tracked import TrackedTimeOptimal, predicted_hub_motion, shaped_profile
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant

SLEW = math.radians(15.0)  # rad
DT = 1e-3  # s


@pytest.fixture(scope="module")
def model():
    return build_modal_model(DEFAULT_SPACECRAFT)


def fly(model, law, duration):
    """The law on the exact ZOH modal plant of ``model`` from -15 deg to 0."""
    plant = ModalPlant(model, DT)
    plant.reset(-SLEW, 0.0)
    law.plan(0.0, Measurement(plant.hub_angle, plant.hub_rate), Target.fixed(0.0))
    t, angle, rate, torque = [], [], [], []
    for _ in range(round(duration / DT)):
        t.append(plant.time)
        angle.append(plant.hub_angle)
        rate.append(plant.hub_rate)
        torque.append(law(plant.time, Measurement(plant.hub_angle, plant.hub_rate)))
        plant.step(torque[-1])
    energies = model.modal_energies(plant.eta, plant.eta_dot)
    return np.array(t), np.array(angle), np.array(rate), np.array(torque), energies


def test_predicted_hub_motion_is_the_modal_plants_under_the_profile(model):
    """Closed-form step responses of every retained mode against the exact ZOH plant fed
    the profile's mean torque per hold (the two differ by O(h^2) of the rigid motion)."""
    profile = from_modal_model(model, SLEW, 3, robust=True)
    plant = ModalPlant(model, DT)
    plant.reset(0.0, 0.0)
    times, angles, rates = [], [], []
    while plant.time < profile.duration + 0.5:
        times.append(plant.time)
        angles.append(plant.hub_angle)
        rates.append(plant.hub_rate)
        plant.step(float(profile.mean_torque(plant.time, DT)))
    angle, rate = predicted_hub_motion(profile, model.omega, model.modal_input, np.array(times))
    assert np.max(np.abs(angle - angles)) < 1e-6 * SLEW
    assert np.max(np.abs(rate - rates)) < 1e-5 * SLEW
    # The profile's own modes (and the rigid one) come to rest at the slew.
    own, _ = predicted_hub_motion(profile, model.omega[:4], model.modal_input[:4], times[-1])
    assert float(own) == pytest.approx(SLEW, rel=1e-9)


def test_on_the_design_plant_the_command_is_the_feedforward(model):
    law = TrackedTimeOptimal(model, control_dt=DT)
    t, angle, rate, torque, energies = fly(model, law, 4.0)
    feedforward = law.profile.mean_torque(t, DT)
    u0 = DEFAULT_SPACECRAFT.max_torque
    # What is left is K_d times the hub rate of modes 4-6, which the reference leaves out.
    assert np.max(np.abs(torque - feedforward)) < 5e-3 * u0
    assert np.max(np.abs(torque)) <= u0
    # Rest to rest at the target at T, the cancelled modes quiet (rigid bang-bang: ~0.08 J).
    end = t >= law.manoeuvre_time
    assert np.max(np.abs(angle[end])) < math.radians(0.01)
    rigid = rigid_profile(DEFAULT_SPACECRAFT.total_inertia, u0, SLEW)
    bound = rigid.residual_energy(model.omega[1:4], model.modal_input[1:4])
    assert np.all(energies[1:4] < 1e-3 * bound)


def test_feedforward_keeps_the_torque_margin_and_its_shaper_zeros(model):
    law = TrackedTimeOptimal(model, torque_margin=0.1)
    law.plan(0.0, Measurement(-SLEW, 0.0), Target.fixed(0.0))
    profile = law.profile
    levels = np.abs(profile.torque(np.linspace(0.0, profile.duration, 20001)))
    assert np.max(levels) == pytest.approx(0.9 * DEFAULT_SPACECRAFT.max_torque, rel=1e-12)
    assert float(profile.impulse(profile.duration)) == pytest.approx(0.0, abs=1e-12)
    omega, gain = model.omega[1:4], model.modal_input[1:4]
    assert np.all(profile.residual_energy(omega, gain) < 1e-20)
    # Convolution multiplies the phasors: the ZV's zero survives at a shifted mode 2.
    zv = design_shaper("zv", 1.1 * model.omega[2])
    shaped = shaped_profile(profile, zv)
    assert abs(shaped.phasor(1.1 * model.omega[2])) < 1e-12
    assert shaped.duration == pytest.approx(profile.duration + zv.duration)


def test_loop_is_stable_damps_mode_1_and_is_slower_than_it(model):
    law = TrackedTimeOptimal(model)
    b, w, n = model.modal_input, model.omega, model.n_modes
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.diag(w**2) - law.kp * np.outer(b, b)
    A[n:, n:] = -law.kd * np.outer(b, b)
    poles = np.linalg.eigvals(A)
    assert np.all(poles.real < 0.0)
    slowest = poles[np.argsort(np.abs(poles))][:4]
    assert np.all(np.abs(slowest) < w[1])  # the rigid loop and mode 1 below omega_1
    damping = -poles.real / np.abs(poles)
    assert np.max(damping[(np.abs(poles) > 0.5 * w[1]) & (np.abs(poles) < 1.5 * w[1])]) > 0.3


def test_per_step_arithmetic_broadcasts_over_runs(model):
    law = TrackedTimeOptimal(model, control_dt=DT)
    law.plan(0.0, Measurement(-SLEW, 0.0), Target.fixed(0.0))
    e = np.linspace(-0.3, 0.1, 7)
    e_dot = np.linspace(-0.2, 0.2, 7)
    for tau in (0.0, 0.7, 2.0, 5.0):
        batch = law._torque(tau, e, e_dot)
        assert batch.shape == (7,)
        single = [float(law._torque(tau, a, b)) for a, b in zip(e, e_dot, strict=True)]
        assert np.array_equal(batch, single)
        assert np.all(np.abs(batch) <= DEFAULT_SPACECRAFT.max_torque)


def test_bad_settings_and_starts_are_refused(model):
    with pytest.raises(ParameterError, match="bandwidth"):
        TrackedTimeOptimal(model, bandwidth=1.0)
    with pytest.raises(ParameterError, match="torque_margin"):
        TrackedTimeOptimal(model, torque_margin=-0.1)
    with pytest.raises(ParameterError, match="n_modes must be <= 6"):
        TrackedTimeOptimal(model, n_modes=7)
    with pytest.raises(ParameterError, match="unknown shaper"):
        TrackedTimeOptimal(model, shaper="zz")
    law = TrackedTimeOptimal(model)
    with pytest.raises(ParameterError, match="target must be fixed"):
        law.plan(0.0, Measurement(0.0, 0.0), Target.constant_rate(1.0, 0.1))
    with pytest.raises(ParameterError, match="initial error rate must be 0"):
        law.plan(0.0, Measurement(0.0, 0.01), Target.fixed(1.0))
    law.plan(0.0, Measurement(1.0, 0.0), Target.fixed(1.0))  # already there: no torque
    assert law(0.0, Measurement(1.0, 0.0)) == 0.0 and law.manoeuvre_time == 0.0


def test_a_rate_within_the_rest_tolerance_is_planned_as_rest():
    """A gyro's noise on a spacecraft at rest (below the settling rate tolerance) plans the
    same profile as rest; above it the law refuses."""
    from spaceslew.control.base import REST_RATE_TOL

    model = build_modal_model(DEFAULT_SPACECRAFT)
    at_rest, noisy = TrackedTimeOptimal(model), TrackedTimeOptimal(model)
    at_rest.plan(0.0, Measurement(-0.26, 0.0), Target.fixed(0.0))
    noisy.plan(0.0, Measurement(-0.26, 0.9 * REST_RATE_TOL), Target.fixed(0.0))
    assert noisy.profile == at_rest.profile
    with pytest.raises(ParameterError, match="within"):
        noisy.plan(0.0, Measurement(-0.26, 1.1 * REST_RATE_TOL), Target.fixed(0.0))
