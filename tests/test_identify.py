"""In-flight identification (control/identify.py and its parts): physics and statistics.

The truth is the modal plant (7 modes of the 120-element model of each dispersed
spacecraft, :class:`~spaceslew.sim.batch_modal.BatchModalPlant`) flown open loop at a
constant 0.97 u0 through the sensors; the identification model is a different
discretisation (10 elements, 3 flexible modes), so agreement is a physical check.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.beam_family import beam_family
from spaceslew.control.held_response import unit_response
from spaceslew.control.identify import FALLBACK, MIN_WINDOW_PERIODS, identify
from spaceslew.control.identify_model import HubAngleModel
from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams, StructureParams
from spaceslew.reference.modal import HubBeamSystem, assemble_matrices, build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.sensors import IDEAL_SENSORS
from spaceslew.studies.identification import fly_first_bang, identification_errors
from spaceslew.studies.robustness import monte_carlo_plants
from spaceslew.studies.tolerance import REFERENCE_SENSORS

DESIGN = SpacecraftParams()
TIP_MASS = SpacecraftParams(hub_inertia=7.0, appendage_length=3.0, n_appendages=2, tip_mass=0.5)
DT = 1e-3
ZETA = 0.005
#: The reference sensors with one sample of delay (the issue's).
SENSORS = replace(REFERENCE_SENSORS, delay_samples=1)
NAMES = (
    "hub_inertia",
    "flexural_rigidity",
    "linear_density",
    "damping_ratio",
    "total_inertia",
    "first_frequency",
)


@pytest.fixture(autouse=True)
def one_thread():
    with threadpool_limits(1):  # small stacked eigen-solves: threads only cost
        yield


def test_family_modes_are_the_reference_models():
    """The batched modes of a geometry equal build_modal_model's at the same resolution."""
    for design in (DESIGN, TIP_MASS):
        factors = np.array([[1.1, 0.8, 0.9], [0.9, 1.2, 1.1]])
        hub, ei, rho = (
            factors[:, i] * getattr(design, n)
            for i, n in enumerate(("hub_inertia", "flexural_rigidity", "linear_density"))
        )
        omega, gain = beam_family(design, 10).modes(hub, ei, rho, 4)
        for i in range(2):
            run = replace(
                design, hub_inertia=hub[i], flexural_rigidity=ei[i], linear_density=rho[i]
            )
            ref = build_modal_model(run, n_elements=10, n_modes=5)
            np.testing.assert_allclose(omega[i], ref.omega, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(gain[i], ref.modal_input, rtol=1e-12)


def test_gains_sum_to_the_hub_compliance():
    """sum_k b_k^2 over every mode is the hub entry of M^-1 (the impulse response of the
    hub rate to a torque impulse), of the FE mass matrix of the same spacecraft."""
    family = beam_family(TIP_MASS, 6)
    _, gain = family.modes(TIP_MASS.hub_inertia, 1.0, TIP_MASS.linear_density, 12)
    M, _, _ = assemble_matrices(HubBeamSystem.from_params(TIP_MASS), 6)
    assert np.sum(gain**2) == pytest.approx(np.linalg.inv(M)[0, 0], rel=1e-12)


def test_held_response_is_the_exact_zoh_plant():
    """Under a random held torque the damped unit responses give the ModalPlant's angle."""
    model = build_modal_model(DESIGN, n_modes=5)
    plant = ModalPlant(model, DT, structure=StructureParams(damping_ratio=(0.02,)))
    torque = np.repeat(np.random.default_rng(1).uniform(-5.0, 5.0, 12), 75)
    truth = [plant.hub_angle]
    for u in torque:
        plant.step(u)
        truth.append(plant.hub_angle)
    zeta = np.array([[0.0] + [0.02] * 4])
    t = np.arange(torque.size + 1) * DT
    x, _ = unit_response(model.omega[None], zeta, torque[:, None], DT, t)
    np.testing.assert_allclose(x[0] @ model.modal_input**2, truth, rtol=0, atol=1e-15)


@pytest.mark.parametrize("exponent", [0.0, 1.0])
def test_jacobian_matches_finite_differences(exponent):
    """The eigen-perturbation Jacobian against central differences of the model, with one
    damping ratio for all modes and with stiffness-proportional damping."""
    for design in (DESIGN, TIP_MASS):
        torque = np.full((900, 2), 0.97 * design.max_torque)
        torque[500:, 1] = -2.0
        t = np.arange(1, 91) * 0.01
        rates = np.array([0.0, 0.01])
        model = HubAngleModel(beam_family(design, 10), t, torque, DT, rates, 3, exponent)
        base = np.log(
            [
                design.hub_inertia * 1.1,
                design.flexural_rigidity * 0.9,
                design.linear_density * 1.05,
            ]
        )
        q = np.tile(np.concatenate([base, [0.01, 0.2]]), (2, 1))
        runs = np.arange(2)
        J = model.evaluate(q, runs).jacobian
        for i in range(5):
            dq = np.zeros(5)
            dq[i] = 1e-5
            fd = (model.evaluate(q + dq, runs).angle - model.evaluate(q - dq, runs).angle) / 2e-5
            assert np.max(np.abs(fd - J[:, :, i])) <= 1e-6 * np.max(np.abs(fd))


def _errors(truth, window, sensors, design=DESIGN):
    flight = fly_first_bang(design, truth, window, sensors, ZETA)
    result = flight.identify(design, DT)
    return result, identification_errors(result, truth, ZETA)


@pytest.mark.parametrize("design", [DESIGN, TIP_MASS], ids=["default", "tip-mass"])
def test_ideal_sensors_identify_to_the_truncation(design):
    """Exact samples: the standard errors come from the bound delta on the modes left out;
    a model error of RMS <= delta biases parameter i by at most sqrt(m) of its standard
    error (Cauchy-Schwarz on (J^T J)^-1 J^T e); those of I_total and f1 are below 1e-3."""
    truth = monte_carlo_plants(design, 4, seed=3)
    result, errors = _errors(truth, 0.9, IDEAL_SENSORS, design)
    assert np.all(result.accepted)
    assert np.all(result.residual_rms <= result.model_error)
    m = round(0.9 / DT) + 1
    for name in NAMES:
        assert np.all(np.abs(errors[name + "_z"]) < math.sqrt(m)), name
    for name in ("total_inertia", "first_frequency"):
        assert np.all(getattr(result.std_error, name) < 1e-3 * errors[name + "_true"]), name


def test_noisy_errors_are_within_their_standard_errors():
    """Reference sensors over the box: the z-scores of every parameter are N(0, 1)-like
    (all |z| < 4 of 60 runs x 6 values, RMS z within 1 +- 0.3, mean within +- 0.5)."""
    truth = monte_carlo_plants(DESIGN, 60, seed=7)
    sensors = [replace(SENSORS, seed=s) for s in range(60)]
    result, errors = _errors(truth, 0.9, sensors)
    assert np.all(result.accepted)
    for name in NAMES:
        z = errors[name + "_z"]
        assert np.max(np.abs(z)) < 4.0, name
        assert 0.7 < np.sqrt(np.mean(z**2)) < 1.3, name
        assert abs(np.mean(z)) < 0.5, name
    chi2 = np.asarray(result.reduced_chi2)
    assert abs(np.mean(chi2) - 1.0) < 4 * math.sqrt(2.0 / 85 / 60)


def test_batch_equals_scalar():
    truth = monte_carlo_plants(DESIGN, 3, seed=11)
    flight = fly_first_bang(DESIGN, truth, 0.9, [replace(SENSORS, seed=s) for s in range(3)])
    batch = flight.identify(DESIGN, DT)
    for i in range(3):
        alone = identify(
            DESIGN,
            flight.t,
            flight.angle[:, i],
            flight.torque[:, i],
            DT,
            float(flight.angle_sigma[i]),
        )
        assert isinstance(alone.hub_inertia, float) and isinstance(alone.accepted, bool)
        assert alone.iterations == batch.iterations[i]
        assert alone.reduced_chi2 == pytest.approx(batch.reduced_chi2[i], rel=1e-12)
        for name in (*NAMES, "angle_offset"):
            assert getattr(alone, name) == pytest.approx(getattr(batch, name)[i], rel=1e-12)
            a, b = getattr(alone.std_error, name), getattr(batch.std_error, name)[i]
            assert a == pytest.approx(b, rel=1e-12)
        omega, gain, zeta = alone.modal(3)
        np.testing.assert_allclose(omega, batch.modal(3)[0][i], rtol=1e-12)
        np.testing.assert_allclose(gain, batch.modal(3)[1][i], rtol=1e-12)


def test_modal_is_the_identified_spacecraft_or_the_design():
    truth = monte_carlo_plants(DESIGN, 2, seed=5)
    flight = fly_first_bang(DESIGN, truth, 0.9)
    result = flight.identify(DESIGN, DT)
    omega, gain, zeta = result.modal(3)
    assert omega.shape == gain.shape == (2, 4) and zeta.shape == (2, 3)
    for i in range(2):
        ref = build_modal_model(result.spacecraft(i), n_elements=10, n_modes=4)
        np.testing.assert_allclose(omega[i], ref.omega, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(gain[i], ref.modal_input, rtol=1e-12)
    short = identify(DESIGN, flight.t[:50], flight.angle[:50, 0], flight.torque[:, 0], DT, 0.0)
    assert not short.accepted and short.fallback == FALLBACK
    assert short.spacecraft() == DESIGN
    with pytest.raises(ParameterError, match="run must be None"):
        short.spacecraft(0)
    design_model = build_modal_model(DESIGN, n_elements=10, n_modes=4)
    np.testing.assert_allclose(short.modal(3)[0], design_model.omega, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(short.modal(3)[2], np.zeros(3))


def test_short_window_is_refused():
    """Below MIN_WINDOW_PERIODS of the design first-mode period (1.0 s) every run is
    refused, however good its data."""
    window = 0.9 * MIN_WINDOW_PERIODS
    flight = fly_first_bang(DESIGN, [DESIGN] * 2, window)
    result = flight.identify(DESIGN, DT)
    assert not np.any(result.accepted)
    assert all("window" in reason and "shorter" in reason for reason in result.reason)


def test_garbage_is_refused():
    """Samples that are noise, a model that cannot explain them, no excitation."""
    flight = fly_first_bang(
        DESIGN, [DESIGN] * 3, 0.9, [replace(SENSORS, seed=s) for s in range(3)]
    )
    angle = flight.angle.copy()
    angle[:, 0] = np.random.default_rng(0).normal(0.0, 0.01, angle.shape[0])  # noise
    angle[:, 1] += 1e-3 * np.sin(40.0 * flight.t)  # a motion no mode makes
    torque = flight.torque.copy()
    torque[:, 2] = 0.0  # the hub never moved: nothing to identify
    angle[:, 2] = np.random.default_rng(1).normal(0.0, SENSORS.attitude_noise, angle.shape[0])
    result = identify(DESIGN, flight.t, angle, torque, DT, flight.angle_sigma)
    assert not np.any(result.accepted)
    assert any(word in result.reason[0] for word in ("inconsistent", "convergence", "outside"))
    assert "inconsistent with the stated noise" in result.reason[1]
    assert "ill-conditioned" in result.reason[2] or "convergence" in result.reason[2]
    understated = identify(DESIGN, flight.t, flight.angle[:, 0], flight.torque[:, 0], DT, 1e-7)
    assert not understated.accepted and "chi-square" in understated.reason


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"angle": np.full((5, 2), np.nan)}, "angle"),
        ({"angle": np.zeros(4)}, "rows"),
        ({"t": np.array([0.0, 0.2, 0.1, 0.3, 0.4])}, "increasing"),
        ({"t": np.linspace(0.0, 2.0, 5)}, "torque's span"),
        ({"angle_sigma": -1.0}, "angle_sigma"),
        ({"torque": np.zeros((900, 3))}, "does not match"),
        ({"design": "default"}, "SpacecraftParams"),
        ({"control_dt": 0.0}, "control_dt"),
        ({"n_modes": 0}, "n_modes"),
    ],
)
def test_bad_inputs_are_refused_in_one_line(change, message):
    args = {
        "design": DESIGN,
        "t": np.linspace(0.0, 0.4, 5),
        "angle": np.zeros(5),
        "torque": np.ones(900),
        "control_dt": DT,
        "angle_sigma": 0.0,
    }
    args.update(change)
    with pytest.raises(ParameterError, match=message) as info:
        identify(**args)
    assert "\n" not in str(info.value)


def test_modal_state_predicts_the_plant():
    """The identified model's predicted state gives the plant's hub angle and rate at the
    end of the window, the rate to the bound of the plant's modes the model leaves out
    (``u sum_{k > 3} b_k^2 / omega_k``: a high mode's rate is its static angle times omega)."""
    truth = monte_carlo_plants(DESIGN, 2, seed=13)
    plant = BatchModalPlant(
        truth, np.full(2, -0.2), np.zeros(2), DT, structure=StructureParams(damping_ratio=(ZETA,))
    )
    torque = np.full((900, 2), 4.85)
    seen = [plant.reset()]
    for u in torque:
        seen.append(plant.step(u))
    angle = np.array([s[0] for s in seen])
    t = np.arange(901) * DT
    result = identify(DESIGN, t, angle, torque, DT, 0.0)
    eta, eta_dot = result.modal_state(0.9, torque, DT)
    _, gain, _ = result.modal(3)
    hub_angle, hub_rate = plant.hub_state()
    np.testing.assert_allclose(np.sum(gain * eta, axis=1), hub_angle, rtol=0, atol=1e-6)
    for i, craft in enumerate(truth):
        plant_model = build_modal_model(craft)
        b2, omega = plant_model.modal_input[4:] ** 2, plant_model.omega[4:]
        bound = torque[0, i] * np.sum(b2 / omega)
        assert abs(np.sum(gain[i] * eta_dot[i]) - hub_rate[i]) < bound


def test_held_damping_is_held():
    """With the damping ratio held at the truth, the others fit with smaller standard
    errors (one correlated unknown fewer: on average over the runs, each at its own
    solution) and the held value has none."""
    truth = monte_carlo_plants(DESIGN, 20, seed=17)
    sensors = [replace(SENSORS, seed=s) for s in range(20)]
    flight = fly_first_bang(DESIGN, truth, 0.5, sensors, ZETA)
    free = flight.identify(DESIGN, DT)
    held = flight.identify(DESIGN, DT, damping_ratio=ZETA)
    assert np.all(held.accepted)
    np.testing.assert_array_equal(held.damping_ratio, ZETA)
    np.testing.assert_array_equal(held.std_error.damping_ratio, 0.0)
    np.testing.assert_array_equal(held.correlation[:, 3, :4], [[0.0, 0.0, 0.0, 1.0]] * 20)
    for name in ("linear_density", "total_inertia", "first_frequency"):
        assert np.mean(getattr(held.std_error, name)) < np.mean(getattr(free.std_error, name))
    z = identification_errors(held, truth, ZETA)["total_inertia_z"]
    assert np.max(np.abs(z)) < 4.0
    with pytest.raises(ParameterError, match="damping_ratio"):
        flight.identify(DESIGN, DT, damping_ratio=-0.1)


def test_a_spacecraft_outside_the_bounds_is_refused():
    """A flown EI 2.5 times the design's is identified (the trial range is a factor 4) but
    refused: beyond BOUND_FACTOR (2) of the design it is not the spacecraft designed."""
    stiff = replace(DESIGN, flexural_rigidity=2.5 * DESIGN.flexural_rigidity)
    result, errors = _errors([stiff], 0.9, IDEAL_SENSORS)
    assert not result.accepted[0]
    assert "flexural_rigidity" in result.reason[0] and "outside" in result.reason[0]
    assert abs(errors["flexural_rigidity"][0]) < 1e-3 * stiff.flexural_rigidity


def test_identifies_through_a_switch():
    """A short slew's window holds its switch (+u, then -u from 0.6 s): the errors are
    still within their standard errors (the held response carries the state across)."""
    truth = monte_carlo_plants(DESIGN, 30, seed=19)
    sensors = [replace(SENSORS, seed=100 + s) for s in range(30)]
    profile = np.where(np.arange(900) < 600, 4.85, -4.85)
    flight = fly_first_bang(DESIGN, truth, 0.9, sensors, ZETA, slew_deg=5.0, torque=profile)
    result = flight.identify(DESIGN, DT)
    assert np.all(result.accepted)
    errors = identification_errors(result, truth, ZETA)
    for name in NAMES:
        z = errors[name + "_z"]
        assert np.max(np.abs(z)) < 4.0 and 0.6 < np.sqrt(np.mean(z**2)) < 1.4, name


def test_stiffness_proportional_damping():
    """A structure damped in proportion to stiffness (zeta_k = zeta_1 omega_k / omega_1,
    the MuJoCo chain's form), flown with the reference sensors: with the form stated the
    errors are within their standard errors; with one ratio assumed for every mode the
    residual still passes but the total inertia is biased (mode 2 decays 4 times faster
    than assumed)."""
    craft = replace(DESIGN, flexural_rigidity=0.8 * DESIGN.flexural_rigidity)
    omega = build_modal_model(craft).omega[1:]
    ratios = tuple(float(r) for r in 0.01 * omega / omega[0])
    truth = [craft] * 30
    sensors = [replace(SENSORS, seed=200 + s) for s in range(30)]
    structure = StructureParams(damping_ratio=ratios)
    flight = fly_first_bang(DESIGN, truth, 0.9, sensors, structure=structure)
    stated = flight.identify(DESIGN, DT, damping_exponent=1.0)
    assert np.all(stated.accepted)
    errors = identification_errors(stated, truth, 0.01)
    for name in NAMES:
        z = errors[name + "_z"]
        assert np.max(np.abs(z)) < 4.0 and 0.6 < np.sqrt(np.mean(z**2)) < 1.4, name
    omega_id, _, zeta_id = stated.modal(3)
    expected = stated.damping_ratio[:, None] * omega_id[:, 1:] / omega_id[:, 1:2]
    np.testing.assert_allclose(zeta_id, expected, rtol=1e-14)
    assumed = flight.identify(DESIGN, DT)
    bias = identification_errors(assumed, truth, 0.01)["total_inertia_z"]
    assert abs(np.mean(bias)) > 5.0 / math.sqrt(30)
