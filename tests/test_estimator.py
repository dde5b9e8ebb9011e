"""The hub estimator: consistency, noise reduction, batch = scalar, delays, refusals."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from spaceslew.control.base import (
    REST_FALSE_ALARM_SIGMAS,
    REST_RATE_TOL,
    Measurement,
    rest_rate,
)
from spaceslew.control.design_estimator import design_estimator
from spaceslew.control.estimator import HubEstimator, channels_of
from spaceslew.control.registry import build_controller
from spaceslew.errors import NotAtRestError, ParameterError, SimulationError
from spaceslew.params import DEFAULT_SPACECRAFT, SensorParams
from spaceslew.params.hardware import Hardware
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.estimator_consistency import DESIGN_SENSORS, consistency, fly

DT_S = 1e-3


@pytest.fixture(scope="module")
def measured():
    """50 seeds of the reference sensors (one sample of delay) on the design plant."""
    return consistency(seeds=50, duration_s=5.0)


def test_nees_stays_in_its_95_percent_band(measured) -> None:
    # A consistent filter leaves about 95 % of the instants' mean NEES (2 x 50 degrees of
    # freedom) in the band; an over- or under-confident one drifts out of it.
    assert measured.inside >= 0.85, (measured.inside, measured.band)
    assert measured.band[0] < float(np.median(measured.mean_nees)) < measured.band[1]


def test_estimate_removes_two_thirds_of_the_gyro_error(measured) -> None:
    rms = measured.rate_rms
    assert rms["estimate_run"] <= rms["gyro_run"] / 3.0
    # At rest the truncated modes' own ringing (which the filter leaves out) dominates
    # what is left; against the modes it carries the estimate is far below a third.
    assert rms["modelled_rest"] <= rms["gyro_rest"] / 3.0
    assert measured.angle_rms["estimate_run"] <= measured.angle_rms["attitude_run"] / 3.0


def _model(n: int = 3):
    model = build_modal_model(DEFAULT_SPACECRAFT, n_modes=n + 1)
    return np.array(model.omega), np.array(model.modal_input)


def _drive(
    estimator: HubEstimator, steps: int, rng: np.random.Generator, nsim: int | None, first=1
):
    """Feed random held samples and torques from step ``first``; the estimates."""
    shape = () if nsim is None else (nsim,)
    out = []
    for k in range(first, first + steps):
        angle, rate = rng.normal(0.0, 1e-4, shape), rng.normal(0.0, 1e-3, shape)
        torque = rng.uniform(-5.0, 5.0, shape)
        if nsim is None:
            angle, rate, torque = float(angle), float(rate), float(torque)
        estimator.update(k * DT_S, Measurement(angle, rate), torque)
        out.append(np.array(estimator.estimate))
    return np.array(out)


def test_batch_equals_scalar() -> None:
    omega, gain = _model()
    gains = np.stack([gain, 1.05 * gain, 0.9 * gain])
    sensors = [
        replace(DESIGN_SENSORS, seed=1),
        replace(DESIGN_SENSORS, attitude_noise=7e-5, delay_samples=2),
        replace(DESIGN_SENSORS, sample_period=0.005, gyro_bias=1e-5),
    ]
    batch = HubEstimator(omega, gains, [0.0, 0.01, 0.02], channels_of(sensors, DT_S), 5.0)
    batch.reset(0.0, Measurement(np.full(3, 0.1), np.zeros(3)), at_rest=True)
    together = _drive(batch, 120, np.random.default_rng(7), 3)
    for i in range(3):
        alone = HubEstimator(
            omega, gains[i], [0.0, 0.01, 0.02], channels_of(sensors[i], DT_S), 5.0
        )
        alone.reset(0.0, Measurement(0.1, 0.0), at_rest=True)
        rng = np.random.default_rng(7)
        values = []
        for k in range(1, 121):  # run i's share of the same draws
            angle, rate = rng.normal(0.0, 1e-4, 3)[i], rng.normal(0.0, 1e-3, 3)[i]
            torque = rng.uniform(-5.0, 5.0, 3)[i]
            alone.update(k * DT_S, Measurement(float(angle), float(rate)), float(torque))
            values.append(alone.estimate)
        scale = np.abs(np.array(values)).max(axis=0)  # rad, rad/s: each series' size
        assert np.all(np.abs(together[:, :, i] - np.array(values)) <= 1e-12 * scale)
        np.testing.assert_allclose(batch.covariance[i], alone.covariance, rtol=1e-10, atol=1e-24)


def test_a_delayed_filter_is_the_prompt_one_carried_over_the_delay() -> None:
    """Samples taken at the same instants, read one sample (10 steps) later: the delayed
    filter's state is the prompt filter's propagated over the delay on the torques."""
    omega, gain = _model()
    prompt_sensors = replace(DESIGN_SENSORS, delay_samples=0)
    delayed_sensors = replace(DESIGN_SENSORS, delay_samples=1)
    prompt = HubEstimator(omega, gain, 0.0, channels_of(prompt_sensors, DT_S), 5.0)
    delayed = HubEstimator(omega, gain, 0.0, channels_of(delayed_sensors, DT_S), 5.0)
    lag, period, steps = 10, 10, 400
    rng = np.random.default_rng(3)
    samples = [(rng.normal(0.0, 1e-4), rng.normal(0.0, 1e-3)) for _ in range(steps // period + 2)]
    torques = np.where(np.arange(steps + lag) >= lag, rng.uniform(-5.0, 5.0, steps + lag), 0.0)
    prompt.reset(-lag * DT_S, Measurement(*samples[0]), at_rest=True)
    delayed.reset(0.0, Measurement(*samples[0]), at_rest=True)
    phi, gamma = delayed.model.phi[1, 0][:-1, :-1], delayed.model.gamma[0][:-1]
    for k in range(1, steps + 1):  # step k of the delayed filter is step k + lag of the prompt
        held = samples[k // period]  # taken at the prompt filter's step k
        prompt.update((k - lag) * DT_S, Measurement(*held), torques[k - 1])
        delayed.update(k * DT_S, Measurement(*samples[k // period]), torques[k + lag - 1])
        carried = prompt.mean
        for j in range(lag):
            carried = phi @ carried + gamma * torques[k + j]
        np.testing.assert_allclose(delayed.mean, carried, rtol=1e-9, atol=1e-13)


def test_ideal_sensors_track_the_true_state() -> None:
    """No noise (the law reads the true instantaneous state): the filter follows the hub
    within the truncated modes' ringing, which it leaves out (about 4e-4 rad/s here)."""
    runs = fly(1, 4.0, sensors=SensorParams())
    peak_rate = np.abs(runs["rate"]).max()
    assert np.abs(runs["estimated_rate"] - runs["rate"]).max() < 3e-3 * peak_rate
    assert np.abs(runs["estimated_angle"] - runs["angle"]).max() < 1e-4 * math.radians(15.0)


def test_rest_test_is_the_old_one_with_ideal_sensors_and_allows_gyro_noise() -> None:
    assert rest_rate("law", 0.99 * REST_RATE_TOL) == 0.0
    with pytest.raises(NotAtRestError):
        rest_rate("law", 1.01 * REST_RATE_TOL)
    sigma = float(channels_of(replace(DESIGN_SENSORS, gyro_angle_random_walk=3 * 4.4e-5),
                              DT_S).rest_rate_sigma[0])  # fmt: skip
    draws = np.random.default_rng(0).normal(0.0, sigma, 10_000)  # a spacecraft at rest
    assert all(rest_rate("law", float(g), sigma) == 0.0 for g in draws)
    with pytest.raises(NotAtRestError, match="rest-to-rest"):
        rest_rate("law", REST_RATE_TOL + 1.01 * REST_FALSE_ALARM_SIGMAS * sigma, sigma)


@pytest.mark.parametrize("name", ["tracked-time-optimal", "adaptive-time-optimal"])
def test_rest_to_rest_laws_plan_from_an_estimator_only_with_sensors(name) -> None:
    assert build_controller("time-optimal", DEFAULT_SPACECRAFT).estimator is None
    law = build_controller(name, DEFAULT_SPACECRAFT, {}, DT_S, DESIGN_SENSORS)
    noisy_rate = 2.0 * REST_RATE_TOL  # refused raw; 1.6 sigma of the reference gyro
    law.plan(0.0, Measurement(-math.radians(15.0), noisy_rate), _fixed())
    assert law.estimator.started and law.manoeuvre_time > 0.0


def _fixed():
    from spaceslew.control.base import Target

    return Target.fixed(0.0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"omega": np.array([1.0, 6.0])}, "omega must be 0"),
        ({"gain": np.ones(3)}, "alike"),
        ({"zeta": 1.0}, "damping ratio"),
        ({"max_torque": -1.0}, "max_torque"),
        ({"model_error": -0.1}, "model_error"),
    ],
)
def test_bad_models_are_refused_in_one_line(change, match) -> None:
    args = {"omega": np.array([0.0, 6.0]), "gain": np.array([0.2, 0.2]), "zeta": 0.0,
            "max_torque": 5.0, "model_error": 0.0}  # fmt: skip
    args |= change
    channels = channels_of(DESIGN_SENSORS, DT_S)
    with pytest.raises(ParameterError, match=match) as refusal:
        HubEstimator(args["omega"], args["gain"], args["zeta"], channels, args["max_torque"],
                     model_error=args["model_error"])  # fmt: skip
    assert "\n" not in str(refusal.value)


def test_bad_sensors_and_calls_are_refused() -> None:
    with pytest.raises(ParameterError, match="whole multiple"):
        channels_of(replace(DESIGN_SENSORS, sample_period=0.0105), DT_S)
    with pytest.raises(ParameterError, match="exceed"):
        channels_of(replace(DESIGN_SENSORS, gyro_bias_correlation_time=0.05), DT_S)
    estimator = design_estimator(DEFAULT_SPACECRAFT, DESIGN_SENSORS, DT_S)
    with pytest.raises(SimulationError, match="before reset"):
        estimator.update(DT_S, Measurement(0.0, 0.0), 0.0)
    with pytest.raises(ParameterError, match="finite"):
        estimator.reset(0.0, Measurement(math.nan, 0.0), at_rest=True)
    estimator.reset(0.0, Measurement(0.0, 0.0), at_rest=True)
    with pytest.raises(SimulationError, match="given step 2"):
        estimator.update(2 * DT_S, Measurement(0.0, 0.0), 0.0)


def test_a_noisy_run_records_the_estimate_and_its_replay_plots_it(tmp_path) -> None:
    from spaceslew.params.hardware import Hardware
    from spaceslew.sim.results import load_result, save_result
    from spaceslew.viz.spacecraft_replay import _series

    scenario = rest_to_rest(
        15.0, plant="modal", law="time-optimal", settings={"n_modes": 3}, duration=3.0,
        hardware=Hardware(sensors=DESIGN_SENSORS),
    )  # fmt: skip
    result = run(scenario)
    s = result.series
    raw, estimated = s["measured_rate"] - s["hub_rate"], s["estimated_rate"] - s["hub_rate"]
    assert np.sqrt(np.mean(estimated**2)) < np.sqrt(np.mean(raw**2)) / 3.0
    save_result(result, tmp_path)
    loaded = load_result(tmp_path)
    assert np.array_equal(loaded.series["estimated_angle"], s["estimated_angle"])
    paths = set(_series(loaded))
    assert {"/plots/error/estimated_e_deg", "/plots/rate/estimated_rate_deg_s",
            "/plots/rate/measured_rate_deg_s"} <= paths  # fmt: skip


def test_reinitialise_on_the_same_model_keeps_the_state_and_goes_on() -> None:
    omega, gain = _model()
    estimator = HubEstimator(omega, gain, 0.0, channels_of(DESIGN_SENSORS, DT_S), 5.0)
    estimator.reset(0.0, Measurement(0.1, 0.0), at_rest=True)
    rng = np.random.default_rng(5)
    _drive(estimator, 35, rng, None)
    mean, covariance = estimator.mean, estimator.covariance
    estimator.reinitialise(omega, gain, 0.0, mean, covariance)
    np.testing.assert_allclose(estimator.mean, mean, rtol=1e-9, atol=1e-15)
    grown = np.diag(estimator.covariance) - np.diag(covariance)  # no process noise lost
    assert np.all(grown >= -1e-12 * np.abs(np.diag(covariance)))
    assert np.all(np.isfinite(_drive(estimator, 40, rng, None, first=36)))


def test_a_batch_shares_one_estimator_and_reproduces_each_run() -> None:
    """tracked-time-optimal on noisy sensors: one batched estimator behind the batched
    law; each run's series equals its single run (the seed reproduces it alone)."""
    from spaceslew.control.base import Target
    from spaceslew.control.batch import build_batch_controller
    from spaceslew.params.hardware import Hardware
    from spaceslew.sim.batch_loop import run_batch
    from spaceslew.sim.batch_modal import BatchModalPlant

    runs = [replace(DESIGN_SENSORS, seed=s) for s in (0, 2)]
    e0 = np.full(2, -math.radians(15.0))
    plant = BatchModalPlant([DEFAULT_SPACECRAFT] * 2, e0, np.zeros(2), DT_S, sensors=runs)
    law = build_batch_controller("tracked-time-optimal", [DEFAULT_SPACECRAFT] * 2, [{}] * 2,
                                 DT_S, runs)  # fmt: skip
    assert law.estimator is not None  # one batched estimator for the whole batch
    inertia = np.full(2, DEFAULT_SPACECRAFT.total_inertia)
    outcome = run_batch(plant, law, Target(), 1.0, DEFAULT_SPACECRAFT.max_torque, inertia, keep=2)
    for i, sensors in enumerate(runs):
        single = run(rest_to_rest(15.0, plant="modal", law="tracked-time-optimal", settings={},
                                  duration=1.0, hardware=Hardware(sensors=sensors)))  # fmt: skip
        for name in ("estimated_angle", "estimated_rate", "torque", "hub_angle"):
            np.testing.assert_allclose(
                outcome.series[name][:, i], single.series[name], rtol=1e-9, atol=1e-12
            )


def test_each_sensor_has_its_own_rate_and_delay_and_a_slow_tracker_is_filtered() -> None:
    """A 10 Hz star tracker with a 100 Hz gyro, each delayed one of its own samples: the
    channels carry each period and delay in control steps, and the filter's hub angle
    tracks the truth better than one tracker sample's noise (it integrates the gyro
    between the tracker's samples)."""
    dt = 1e-3
    sensors = replace(
        DESIGN_SENSORS, attitude_sample_period=0.1, gyro_sample_period=0.01, delay_samples=1
    )
    channels = channels_of(sensors, dt)
    assert (channels.attitude.period_steps[0], channels.attitude.delay_steps[0]) == (100, 100)
    assert (channels.gyro.period_steps[0], channels.gyro.delay_steps[0]) == (10, 10)
    own = replace(sensors, attitude_delay_samples=0, gyro_delay_samples=2)
    channels = channels_of(own, dt)
    assert (channels.attitude.delay_steps[0], channels.gyro.delay_steps[0]) == (0, 20)
    scenario = rest_to_rest(15.0, plant="modal", law="tracked-time-optimal", settings={})
    result = run(scenario.with_(hardware=Hardware(sensors=sensors), duration=4.0))
    s = result.series
    angle_rms = float(np.sqrt(np.mean((s["estimated_angle"] - s["hub_angle"]) ** 2)))
    assert angle_rms < sensors.attitude_noise
    rate_rms = float(np.sqrt(np.mean((s["estimated_rate"] - s["hub_rate"]) ** 2)))
    gyro_rms = float(np.sqrt(np.mean((s["measured_rate"] - s["hub_rate"]) ** 2)))
    assert rate_rms < gyro_rms / 3.0
