"""The sensors the laws read (issue 16): Allan deviation of the gyro, sampling, delay,
attitude noise and quantum, seeding, the batch form, and the ideal bypass."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, Hardware, SensorParams
from spaceslew.reference.allan import FLICKER_FLOOR, allan_deviation, gauss_markov_allan_variance
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.plants import ModalReferencePlant, MujocoPlant
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.sensor_noise import NoiseStream, bias_instability, gyro_allan_deviation
from spaceslew.sim.sensors import BatchSensorModel, SensorModel, attitude_value
from spaceslew.sim.simulate import run

#: rad/s^0.5, a tactical-grade gyro's angle random walk, 0.1 deg/sqrt(h).
TACTICAL_ARW = math.radians(0.1) / 60.0
#: rad/s, its bias instability, 1 deg/h.
TACTICAL_BI = math.radians(1.0) / 3600.0
CONTROL_DT_S = 1e-3
SHORT_S = 0.6  # s, closed-loop runs here need only a few hundred samples
NOISY = SensorParams(
    sample_period=2e-3,
    delay_samples=3,
    attitude_noise=2e-5,
    attitude_quantum=1e-5,
    gyro_angle_random_walk=1e-4,
    gyro_bias=1e-4,
    gyro_bias_instability=2e-5,
    gyro_bias_correlation_time=30.0,
    seed=11,
)


def with_(params: SensorParams, **changes) -> SensorParams:
    return SensorParams(**{**params.to_dict(), **changes})


def slew_with(sensors: SensorParams, plant: str = "modal", **kwargs):
    scenario = rest_to_rest(
        15.0, plant=plant, duration=SHORT_S, hardware=Hardware(sensors=sensors), **kwargs
    )
    return run(scenario)


def model_of(result, sensors: SensorParams) -> np.ndarray:
    """The scalar sensor model fed the run's recorded true hub state: (n, 2)."""
    model = SensorModel(sensors, result.metadata["control_dt"])
    angle, rate = result.hub_angle, result.hub_rate
    rows = [model.reset(angle[0], rate[0])]
    rows += [model.step(a, r) for a, r in zip(angle[1:], rate[1:], strict=True)]
    return np.array(rows)


# --- the gyro's Allan deviation -----------------------------------------------------


def test_long_static_run_reads_its_arw_at_one_second_and_its_bias_instability_floor():
    """4e6 samples at 5 Hz (222 h static): the ARW read at tau = 1 s and the floor
    min(sigma) / 0.664 (IEEE 952 conventions) within 10 % of N and B; the whole curve
    within 10 % of the model's analytic one (ARW + the Gauss-Markov sum). Over seeds 0-7
    the readings fall within 1 % (ARW) and 7 % (floor) of the truth
    (``scripts/gyro_allan.py``)."""
    sample_s, n = 0.2, 4_000_000
    gyro = SensorParams(
        gyro_angle_random_walk=TACTICAL_ARW,
        gyro_bias=1e-4,
        gyro_bias_instability=TACTICAL_BI,
        gyro_bias_correlation_time=1e4,
        seed=2,
    )
    _, rate = NoiseStream(gyro, sample_s).take(n)
    wanted = sample_s * np.unique(np.rint(np.logspace(math.log10(5), math.log10(n / 400), 16)))
    tau, sigma = allan_deviation(rate, sample_s, wanted)
    assert tau[0] == 1.0
    assert sigma[0] == pytest.approx(TACTICAL_ARW, rel=0.10)
    assert sigma.min() / FLICKER_FLOOR == pytest.approx(TACTICAL_BI, rel=0.10)
    assert tau[np.argmin(sigma)] > 100.0  # the floor, not the ARW line
    np.testing.assert_allclose(sigma, gyro_allan_deviation(gyro, sample_s, tau), rtol=0.10)


def test_allan_deviation_of_white_noise_is_n_over_root_tau():
    sample_s, density = 0.01, 3e-3  # s, rad/s^0.5
    white = density / math.sqrt(sample_s) * np.random.default_rng(5).standard_normal(400_000)
    tau, sigma = allan_deviation(white, sample_s, [0.01, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(sigma, density / np.sqrt(tau), rtol=0.05)


def test_gauss_markov_sum_has_the_flicker_floor_between_its_correlation_times():
    """0.664 B within 2 % from 20 T_s to 0.1 T_c (the derivation of sensor_noise)."""
    gyro = SensorParams(gyro_bias_instability=1e-5, gyro_bias_correlation_time=1e4)
    sample_s = 0.01
    tau = np.logspace(math.log10(20 * sample_s), math.log10(0.1e4), 200)
    floor = np.sqrt(bias_instability(gyro, sample_s).allan_variance(tau))
    np.testing.assert_allclose(floor, FLICKER_FLOOR * 1e-5, rtol=0.02)


def test_gauss_markov_allan_variance_limits():
    """tau << T: a rate random walk 2 s^2 tau / (3 T); tau >> T: white, 2 s^2 T / tau."""
    variance, correlation_s = 4.0, 10.0
    small, large = 1e-4, 1e6
    assert gauss_markov_allan_variance(variance, correlation_s, small) == pytest.approx(
        2 * variance * small / (3 * correlation_s), rel=1e-4
    )
    assert gauss_markov_allan_variance(variance, correlation_s, large) == pytest.approx(
        2 * variance * correlation_s / large, rel=1e-4
    )


def test_gyro_inside_a_plant_gives_the_noise_stream_sequence():
    """A static modal plant (e0 = 0): the gyro reads exactly the stream's rate error."""
    gyro = SensorParams(
        sample_period=3e-3, gyro_angle_random_walk=TACTICAL_ARW, gyro_bias=1e-5,
        gyro_bias_instability=TACTICAL_BI, gyro_bias_correlation_time=50.0, seed=4,
    )  # fmt: skip
    plant = ModalReferencePlant(DEFAULT_SPACECRAFT, Target(), 0.0, 0.0, CONTROL_DT_S, sensors=gyro)
    rates = [plant.reset().rate] + [plant.step(0.0).rate for _ in range(3 * 5000)]
    expected = NoiseStream(gyro, 3e-3).take(5001)[1]
    np.testing.assert_array_equal(np.array(rates)[::3], expected)


# --- sampling, delay, attitude ------------------------------------------------------


@pytest.mark.parametrize("plant", ["modal", "mujoco"])
def test_measurement_is_the_model_of_the_true_state_in_both_plants(plant):
    """The measured series is the sensor model applied to the recorded true hub state,
    bit for bit: the plants hand the law the measurement and record the truth."""
    kwargs = {"n_segments": 3} if plant == "mujoco" else {}
    result = slew_with(NOISY, plant, **kwargs)
    measured = np.stack([result.measured_angle, result.measured_rate], axis=1)
    np.testing.assert_array_equal(measured, model_of(result, NOISY))
    assert not np.array_equal(result.measured_angle, result.hub_angle)
    np.testing.assert_array_equal(result.error, result.hub_angle - result.target_angle)


def test_delay_and_hold_are_exact_in_samples():
    """n = 2 control periods a sample, 3 samples late, no noise: the law sees at step k
    the angle of step 2 (k // 2 - 3), and before t = 0 the rigid coast theta0 + w0 t."""
    sensors = SensorParams(sample_period=2e-3, delay_samples=3)
    result = slew_with(sensors, initial_error_rate=math.radians(2.0))
    k = np.arange(len(result.t))
    j = k // 2 - 3
    theta0, rate0 = result.hub_angle[0], result.hub_rate[0]
    coast = theta0 + rate0 * (np.minimum(j, 0) * 2e-3)
    expected = np.where(j >= 0, result.hub_angle[2 * np.maximum(j, 0)], coast)
    np.testing.assert_array_equal(result.measured_angle, expected)
    mean_rate = (result.hub_angle[2 * j[j >= 1]] - result.hub_angle[2 * j[j >= 1] - 2]) / 2e-3
    np.testing.assert_array_equal(result.measured_rate[j >= 1], mean_rate)
    assert np.all(result.measured_rate[j <= 0] == rate0)


def test_attitude_noise_sigma_and_quantum():
    sigma, quantum, angle = 1e-4, 1e-6, 0.3
    model = SensorModel(SensorParams(attitude_noise=sigma, seed=1), CONTROL_DT_S)
    noisy = np.array([model.reset(angle, 0.0)[0]] + [model.step(angle)[0] for _ in range(50_000)])
    assert np.std(noisy - angle) == pytest.approx(sigma, rel=0.02)
    assert abs(np.mean(noisy - angle)) < 4 * sigma / math.sqrt(len(noisy))
    model = SensorModel(SensorParams(attitude_quantum=quantum), CONTROL_DT_S)
    angles = np.linspace(-0.01, 0.01, 1001) + 1e-8
    read = np.array([model.reset(a, 0.0)[0] for a in angles])
    np.testing.assert_allclose(read / quantum, np.rint(read / quantum), atol=1e-6)
    assert np.max(np.abs(read - angles)) <= quantum / 2


def test_quantum_rounds_to_nearest_in_floats_and_arrays_alike():
    x = np.array([0.25, 0.36, -0.25, -1.05, 7.0, math.inf])
    q = np.array([0.1, 0.1, 0.1, 0.1, 0.0, 0.1])
    arrays = attitude_value(x, 0.0, q, np.floor)
    floats = [attitude_value(a, 0.0, b, math.floor) for a, b in zip(x, q, strict=True)]
    np.testing.assert_array_equal(arrays, floats)
    np.testing.assert_allclose(arrays[:5], [0.3, 0.4, -0.2, -1.0, 7.0])


# --- seeds, batch, bypass, refusals -------------------------------------------------


def test_same_seed_same_noise_reset_reproduces_it_other_seed_differs():
    plant = ModalReferencePlant(
        DEFAULT_SPACECRAFT, Target(), -0.1, 0.0, CONTROL_DT_S, sensors=NOISY
    )

    def history(p):
        return [vars(p.reset())] + [vars(p.step(1.0)) for _ in range(200)]

    first = history(plant)
    assert history(plant) == first  # reset restarts the noise from the seed
    again = ModalReferencePlant(
        DEFAULT_SPACECRAFT, Target(), -0.1, 0.0, CONTROL_DT_S, sensors=NOISY
    )
    assert history(again) == first
    other = ModalReferencePlant(
        DEFAULT_SPACECRAFT, Target(), -0.1, 0.0, CONTROL_DT_S, sensors=with_(NOISY, seed=12)
    )
    assert history(other) != first


def test_batch_form_equals_the_single_run_form_per_run():
    """Runs of their own periods, delays, noises and seeds (one ideal) on a shared true
    history: each batch column is the single-run model's sequence, bit for bit."""
    runs = [
        NOISY,
        SensorParams(),
        with_(NOISY, sample_period=0.0, delay_samples=0, seed=3),
        with_(NOISY, sample_period=5e-3, delay_samples=7, attitude_quantum=0.0),
    ]
    steps, rng = 9000, np.random.default_rng(0)  # > 2 noise blocks at 1 sample a step
    angle = np.cumsum(1e-3 * rng.standard_normal((steps, len(runs))), axis=0)
    rate = rng.standard_normal((steps, len(runs)))
    batch = BatchSensorModel(runs, CONTROL_DT_S)
    seen = [batch.reset(angle[0], rate[0])] + [
        batch.step(angle[k], rate[k]) for k in range(1, steps)
    ]
    seen = np.array(seen)  # (steps, 2, runs)
    for i, params in enumerate(runs):
        if params.is_ideal:
            expected = np.stack([angle[:, i], rate[:, i]], axis=1)
        else:
            model = SensorModel(params, CONTROL_DT_S)
            expected = [model.reset(angle[0, i], rate[0, i])]
            expected += [model.step(angle[k, i], rate[k, i]) for k in range(1, steps)]
        np.testing.assert_array_equal(seen[:, :, i], np.array(expected), err_msg=str(i))


def test_batch_loop_sees_the_measurement_and_records_the_truth():
    """BatchModalPlant under run_batch vs the single-run path, run by run (the plants
    agree to round-off, the sensors are the same sequence)."""
    from spaceslew.control.batch import build_batch_controller
    from spaceslew.sim.scenario import FIG3_SETTINGS

    runs = [NOISY, with_(NOISY, seed=5, delay_samples=0)]
    e0 = np.full(2, -math.radians(15.0))
    plant = BatchModalPlant([DEFAULT_SPACECRAFT] * 2, e0, np.zeros(2), CONTROL_DT_S, sensors=runs)
    law = build_batch_controller(
        "smooth", [DEFAULT_SPACECRAFT] * 2, [dict(FIG3_SETTINGS)] * 2, CONTROL_DT_S
    )
    inertia = np.full(2, DEFAULT_SPACECRAFT.total_inertia)
    outcome = run_batch(
        plant, law, Target(), SHORT_S, DEFAULT_SPACECRAFT.max_torque, inertia, keep=2
    )
    for i, sensors in enumerate(runs):
        single = slew_with(sensors)
        for name in ("hub_angle", "hub_rate", "measured_angle", "measured_rate", "torque"):
            np.testing.assert_allclose(outcome.series[name][:, i], single.series[name], atol=1e-9)
        assert outcome.metrics["final_error_deg"][i] == pytest.approx(
            math.degrees(single.error[-1]), abs=1e-7
        )


def test_ideal_sensors_are_bypassed_bit_identically():
    ideal = with_(SensorParams(), seed=9, gyro_bias_correlation_time=3.0)  # still ideal
    assert ideal.is_ideal
    base, same = slew_with(SensorParams()), slew_with(ideal)
    for name, values in base.series.items():
        assert np.array_equal(values, same.series[name]), name
    np.testing.assert_array_equal(base.measured_angle, base.hub_angle)
    np.testing.assert_array_equal(base.measured_rate, base.hub_rate)
    args = (DEFAULT_SPACECRAFT, Target(), -0.1, 0.0, CONTROL_DT_S)
    assert ModalReferencePlant(*args, sensors=ideal).sensors is None
    assert MujocoPlant(*args, n_segments=3, sensors=ideal).sensors is None
    batch = BatchModalPlant(
        [DEFAULT_SPACECRAFT], np.zeros(1), np.zeros(1), CONTROL_DT_S, sensors=ideal
    )
    assert batch.sensors is None


def test_sample_period_off_the_control_grid_is_refused():
    with pytest.raises(
        ParameterError, match=r"sample_period = 0.0015 s .* control period 0.001 s"
    ):
        SensorModel(SensorParams(sample_period=1.5e-3), CONTROL_DT_S)


def test_bias_correlation_time_within_a_sample_is_refused():
    gyro = SensorParams(
        sample_period=0.01, gyro_bias_instability=1e-5, gyro_bias_correlation_time=0.005
    )
    with pytest.raises(ParameterError, match="gyro_bias_correlation_time = 0.005 s must exceed"):
        SensorModel(gyro, CONTROL_DT_S)


def test_task_observation_is_measured_and_asking_twice_changes_nothing():
    from spaceslew.suite import load

    env = load("rest_to_rest", n_segments=3, sensors=NOISY)
    first = env.reset().observation["hub_angle"][0]
    assert first != env.physics.hub_angle()
    assert env.task.get_observation(env.physics)["hub_angle"][0] == first
    steps = [env.step(np.array([1.0])).observation["hub_angle"][0] for _ in range(10)]
    assert env.reset().observation["hub_angle"][0] == first  # a new episode, the same noise
    assert [env.step(np.array([1.0])).observation["hub_angle"][0] for _ in range(10)] == steps


def test_batch_mujoco_plant_measures_through_the_batch_model():
    from spaceslew.sim.batch_mujoco import BatchMujocoPlant

    runs = [NOISY, with_(NOISY, seed=21, sample_period=0.0)]
    crafts, e0 = [DEFAULT_SPACECRAFT] * 2, np.array([-0.1, 0.2])
    plant = BatchMujocoPlant(crafts, e0, np.zeros(2), CONTROL_DT_S, 3, threads=1, sensors=runs)
    seen, truth = [plant.reset()], [plant.hub_state()]
    for _ in range(40):
        seen.append(plant.step(np.array([1.0, -1.0])))
        truth.append(plant.hub_state())
    model = BatchSensorModel(runs, CONTROL_DT_S)
    expected = [model.reset(*truth[0])] + [model.step(*state) for state in truth[1:]]
    np.testing.assert_array_equal(np.array(seen), np.array(expected))
    assert not np.array_equal(np.array(seen), np.array(truth))
