"""Each sensor at its own rate and delay, and the gyro's scale-factor error.

Physics: a 10 Hz star tracker and a 100 Hz gyro each hold and delay in their own
samples, exactly; the gyro reads (1 + k) times the mean true rate; both plants, single
and batched, and a campaign fly them; the 100 Hz gyro's noise inside a plant is still its
noise stream, whose Allan deviation is the model's; the default fields reproduce the one
shared sampling.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, Hardware, SensorParams
from spaceslew.reference.allan import allan_deviation
from spaceslew.sim.plants import ModalReferencePlant
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.sensor_noise import NoiseStream, gyro_allan_deviation
from spaceslew.sim.sensors import BatchSensorModel, SensorModel
from spaceslew.sim.simulate import run
from spaceslew.studies.campaign import run_chunk
from spaceslew.studies.campaign_spec import spec_from_document

CONTROL_DT_S = 1e-3
STAR_TRACKER_S, GYRO_S = 0.1, 0.01  # s: 10 Hz and 100 Hz
#: rad/s^0.5 and rad/s: a tactical-grade gyro (0.1 deg/sqrt(h), 1 deg/h).
ARW, BI = math.radians(0.1) / 60.0, math.radians(1.0) / 3600.0
TWO_RATES = SensorParams(
    attitude_sample_period=STAR_TRACKER_S,
    gyro_sample_period=GYRO_S,
    attitude_delay_samples=1,
    gyro_delay_samples=2,
    attitude_noise=2.4e-5,
    gyro_angle_random_walk=ARW,
    gyro_bias_instability=BI,
    gyro_scale_factor_error=3e-4,
    seed=5,
)


def _slew(sensors: SensorParams, plant: str = "modal", **kwargs):
    hardware = Hardware(sensors=sensors)
    return run(rest_to_rest(15.0, plant=plant, duration=1.2, hardware=hardware, **kwargs))


def test_each_sensor_holds_and_delays_in_its_own_samples() -> None:
    """Noise-free: at step k the law sees the angle of step 100 (k // 100 - 1) and the
    mean rate over the gyro interval ending at step 10 (k // 10 - 2), times 1 + k_g; before
    t = 0 the rigid coast."""
    scale = 1e-3
    sensors = SensorParams(
        attitude_sample_period=STAR_TRACKER_S, gyro_sample_period=GYRO_S,
        attitude_delay_samples=1, gyro_delay_samples=2, gyro_scale_factor_error=scale,
    )  # fmt: skip
    result = _slew(sensors, initial_error_rate=math.radians(2.0))
    theta, k = result.hub_angle, np.arange(len(result.t))
    theta0, rate0 = theta[0], result.hub_rate[0]
    j = k // 100 - 1
    coast = theta0 + rate0 * (np.minimum(j, 0) * STAR_TRACKER_S)
    np.testing.assert_array_equal(
        result.measured_angle, np.where(j >= 0, theta[100 * np.maximum(j, 0)], coast)
    )
    i = k // 10 - 2
    late = i >= 1
    mean_rate = (theta[10 * i[late]] - theta[10 * i[late] - 10]) / GYRO_S
    np.testing.assert_array_equal(result.measured_rate[late], (1.0 + scale) * mean_rate)
    assert np.all(result.measured_rate[i <= 0] == (1.0 + scale) * rate0)


def test_default_fields_are_the_shared_sampling() -> None:
    shared = SensorParams(sample_period=0.01, delay_samples=2, attitude_noise=1e-5, seed=3)
    assert (shared.attitude_period_s, shared.gyro_period_s) == (0.01, 0.01)
    assert (shared.attitude_delay, shared.gyro_delay) == (2, 2)
    spelled = SensorParams(
        **{**shared.to_dict(), "attitude_sample_period": 0.01, "gyro_sample_period": 0.01,
           "attitude_delay_samples": 2, "gyro_delay_samples": 2}
    )  # fmt: skip
    angle = np.cumsum(1e-3 * np.random.default_rng(1).standard_normal(3000))
    seen = []
    for params in (shared, spelled):
        model = SensorModel(params, CONTROL_DT_S)
        seen.append([model.reset(angle[0], 0.0)] + [model.step(a) for a in angle[1:]])
    np.testing.assert_array_equal(seen[0], seen[1])
    assert SensorParams(gyro_scale_factor_error=1e-4).is_ideal is False
    assert SensorParams(attitude_delay_samples=0, gyro_delay_samples=0).is_ideal


@pytest.mark.parametrize("plant", ["modal", "mujoco"])
def test_a_star_tracker_and_a_gyro_at_their_rates_fly_on_both_plants(plant: str) -> None:
    kwargs = {"n_segments": 3} if plant == "mujoco" else {}
    result = _slew(TWO_RATES, plant, **kwargs)
    model = SensorModel(TWO_RATES, CONTROL_DT_S)
    angle, rate = result.hub_angle, result.hub_rate
    expected = [model.reset(angle[0], rate[0])] + [
        model.step(a, r) for a, r in zip(angle[1:], rate[1:], strict=True)
    ]
    measured = np.stack([result.measured_angle, result.measured_rate], axis=1)
    np.testing.assert_array_equal(measured, np.array(expected))
    assert np.unique(result.measured_angle).size == 1 + 1200 // 100  # 10 Hz (+ the coast)
    assert np.unique(result.measured_rate).size == 1 + 1200 // 10


def test_batch_form_equals_the_single_run_form_with_own_rates() -> None:
    runs = [
        TWO_RATES,
        SensorParams(attitude_sample_period=0.02, gyro_delay_samples=4, gyro_bias=1e-4),
        SensorParams(sample_period=5e-3, gyro_sample_period=1e-3, attitude_noise=1e-5, seed=9),
        SensorParams(),
    ]
    steps, rng = 9000, np.random.default_rng(2)
    angle = np.cumsum(1e-3 * rng.standard_normal((steps, len(runs))), axis=0)
    rate = rng.standard_normal((steps, len(runs)))
    batch = BatchSensorModel(runs, CONTROL_DT_S)
    seen = [batch.reset(angle[0], rate[0])] + [
        batch.step(angle[k], rate[k]) for k in range(1, steps)
    ]
    seen = np.array(seen)
    for i, params in enumerate(runs):
        if params.is_ideal:
            expected = np.stack([angle[:, i], rate[:, i]], axis=1)
        else:
            model = SensorModel(params, CONTROL_DT_S)
            expected = [model.reset(angle[0, i], rate[0, i])]
            expected += [model.step(angle[k, i], rate[k, i]) for k in range(1, steps)]
        np.testing.assert_array_equal(seen[:, :, i], np.array(expected), err_msg=str(i))


def test_the_100_hz_gyro_beside_a_10_hz_star_tracker_keeps_its_allan_deviation() -> None:
    """A static modal plant for 200 s: the gyro reads exactly its noise stream at 100 Hz
    (the star tracker's samples draw nothing from it), and that stream's Allan deviation
    is the model's (ARW N / sqrt(tau) plus the bias instability) within three standard
    errors of the estimate at tau = 0.1-3 s (2000 to 66 clusters)."""
    sensors = SensorParams(
        attitude_sample_period=STAR_TRACKER_S, gyro_sample_period=GYRO_S, attitude_noise=2.4e-5,
        gyro_angle_random_walk=ARW, gyro_bias_instability=BI, gyro_bias_correlation_time=1e3,
        seed=4,
    )  # fmt: skip
    plant = ModalReferencePlant(
        DEFAULT_SPACECRAFT, Target(), 0.0, 0.0, CONTROL_DT_S, sensors=sensors
    )
    n = 20_000  # gyro samples
    rates = [plant.reset().rate] + [plant.step(0.0).rate for _ in range(10 * (n - 1))]
    gyro = np.array(rates)[::10]
    np.testing.assert_array_equal(gyro, NoiseStream(sensors, GYRO_S).take_rate(n))
    tau, sigma = allan_deviation(gyro, GYRO_S, [0.1, 0.3, 1.0, 3.0])
    clusters = n * GYRO_S / tau
    standard_error = 1.0 / np.sqrt(2.0 * (clusters - 1.0))  # of a non-overlapping estimate
    expected = gyro_allan_deviation(sensors, GYRO_S, tau)
    assert np.all(np.abs(sigma / expected - 1.0) <= 3.0 * standard_error), sigma / expected


def test_a_campaign_flies_the_two_rates_and_disperses_the_scale_factor() -> None:
    document = {
        "campaign": {"samples": 4, "seed": 3, "plant": "modal"},
        "sensors": {**TWO_RATES.to_dict()},
        "dispersions": {"sensors.gyro_scale_factor_error": {"kind": "uniform", "absolute": 2e-4}},
    }
    spec = spec_from_document(document)
    runs = [spec.hardware_of(i, spec.draw(i)) for i in range(spec.samples)]
    scales = [h.sensors.gyro_scale_factor_error for h in runs]
    assert all(1e-4 <= s <= 5e-4 for s in scales) and len(set(scales)) == spec.samples
    assert {h.sensors.gyro_sample_period for h in runs} == {GYRO_S}
    for key in ("attitude_sample_period", "gyro_sample_period"):
        bad = {
            **document,
            "dispersions": {f"sensors.{key}": {"kind": "uniform", "absolute": 1e-3}},
        }
        with pytest.raises(ParameterError, match="unknown dispersed parameter"):
            spec_from_document(bad)
    off_grid = {**document, "sensors": {**TWO_RATES.to_dict(), "gyro_sample_period": 0.0105}}
    with pytest.raises(ParameterError, match="gyro_sample_period = 0.0105 s must be a whole"):
        spec_from_document(off_grid)
    for plant in ("modal", "mujoco"):
        segments = {"n_segments": 3} if plant == "mujoco" else {}
        campaign = {**document["campaign"], "plant": plant, **segments, "duration": 0.5}
        spec = spec_from_document({**document, "campaign": campaign})
        rows, kept = run_chunk(spec, "smooth", 0, 2, 0.5, threads=1, keep=2)
        assert list(rows["status"]) == ["ok", "ok"], rows
        for _, series, _ in kept:  # 10 Hz attitude, 100 Hz gyro (and the coast)
            assert np.unique(series["measured_angle"]).size == 1 + 500 // 100
            assert np.unique(series["measured_rate"]).size == 1 + 500 // 10
