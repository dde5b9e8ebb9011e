"""Issue 16: the spacecraft as flown, matched in both plants and carried through campaigns.

The same scenario with damping, a lagging wheel with a speed limit and noisy, delayed
sensors, flown on MuJoCo and on the modal reference: with the same sensor seed both
plants' laws see the same noise sequence, so the closed-loop hub angles must still agree
within ``validate``'s tolerance (the plants differ only by their structural models).
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from spaceslew.cli import main
from spaceslew.errors import ParameterError
from spaceslew.params import ActuatorParams, Hardware, SensorParams, StructureParams
from spaceslew.sim.scenario import FIG4_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.batched import batch_metrics, batch_plant
from spaceslew.studies.campaign_spec import spec_from_document
from spaceslew.studies.validate import Thresholds

FLOWN = Hardware(
    structure=StructureParams(damping_ratio=(0.005,)),
    actuator=ActuatorParams(motor_time_constant=0.02, max_torque_rate=100.0, deadband=0.01),
    sensors=SensorParams(
        sample_period=0.01,
        delay_samples=1,
        attitude_noise=2.4e-5,
        gyro_angle_random_walk=4.4e-5,
        gyro_bias=1e-5,
        seed=11,
    ),
)


def test_both_plants_agree_when_flown_with_the_same_hardware() -> None:
    base = rest_to_rest(15.0, settings=dict(FIG4_SETTINGS), hardware=FLOWN, duration=8.0)
    mujoco = run(base.with_(plant="mujoco", n_segments=8))
    modal = run(base.with_(plant="modal"))
    gap_deg = math.degrees(float(np.max(np.abs(mujoco.hub_angle - modal.hub_angle))))
    assert gap_deg < Thresholds().hub_angle_deg
    # the laws saw the noise: once the hub is nearly still (t > 6 s), measured and true
    # differ by the attitude noise sigma, plus at most the hub's motion over the hold and
    # the delay (1.5 sample periods)
    late = mujoco.t > 6.0
    seen = (mujoco.series["measured_angle"] - mujoco.hub_angle)[late]
    sigma, held = FLOWN.sensors.attitude_noise, 1.5 * FLOWN.sensors.sample_period
    motion = held * float(np.max(np.abs(mujoco.hub_rate[late])))
    assert 0.8 * sigma < float(np.std(seen)) < math.hypot(sigma, motion)
    # the drive shaped the torque: the applied torque lags the command
    assert not np.array_equal(modal.series["torque"], modal.series["torque_command"])
    assert mujoco.metadata["hardware"] == FLOWN.to_dict() == modal.metadata["hardware"]


CAMPAIGN = """
[campaign]
samples = 6
seed = 5
plant = "modal"
law = "smooth"
angle_deg = 15.0
duration = 4.0
chunk = 4
[settings]
T1 = 0.35
alpha = 0.93
beta = 0.97
[actuator]
motor_time_constant = 0.02
[sensors]
sample_period = 0.01
attitude_noise = 2.4e-5
gyro_angle_random_walk = 4.4e-5
[dispersions."actuator.motor_time_constant"]
kind = "uniform"
relative = 0.5
[dispersions."sensors.attitude_noise"]
kind = "uniform"
relative = 0.5
"""


def test_a_campaign_flies_dispersed_hardware_and_a_row_reruns_alone(tmp_path: Path) -> None:
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text(CAMPAIGN, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["campaign", str(spec_path), "--out", str(out), "--no-progress"]) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 6 and (runs["status"] == "ok").all()
    assert runs["actuator.motor_time_constant"].between(0.01, 0.03).all()
    assert runs["actuator.motor_time_constant"].nunique() == 6
    import tomllib

    spec = spec_from_document(tomllib.loads(CAMPAIGN))
    alone = run(spec.scenario(4, "smooth", 4.0))
    row = runs.iloc[4]
    hardware = alone.metadata["hardware"]
    assert hardware["actuator"]["motor_time_constant"] == row["actuator.motor_time_constant"]
    assert hardware["sensors"]["seed"] == row["seed"]
    for key, value in alone.metrics().items():
        if value is None:
            assert np.isnan(row[key]), key
        else:
            assert row[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_a_suite_task_flies_the_hardware_it_is_given() -> None:
    """dm_control users get the spacecraft as flown too: ``hardware=`` on any suite task."""
    from spaceslew import suite

    u0 = 5.0  # N*m, the default spacecraft's max_torque
    env = suite.load("rest_to_rest", hardware=FLOWN, n_segments=4)
    first = env.reset().observation
    assert first["hub_angle"][0] != env.physics.hub_angle()  # the sensors' noise
    assert env.physics.model.ntendon == 4  # one damping tendon per flexible mode (N = 4)
    for _ in range(10):
        env.step(np.array([u0]))
    # rate limit 100 N*m/s: the held command reaches 10 * 0.1 = 1 N*m after 10 periods
    # while the lag follows it; the applied torque is below both
    assert 0.0 < float(env.physics.data.ctrl[0]) < 1.0
    with pytest.raises(ParameterError, match="not both"):
        suite.load("rest_to_rest", hardware=FLOWN, sensors=FLOWN.sensors)


def test_a_replay_shows_what_the_law_saw_and_commanded_only_when_flown() -> None:
    from spaceslew.viz.spacecraft_replay import _series

    flown = run(rest_to_rest(15.0, plant="modal", hardware=FLOWN, duration=2.0))
    ideal = run(rest_to_rest(15.0, plant="modal", duration=2.0))
    extra = {"/plots/error/measured_e_deg", "/plots/torque/command_Nm"}
    assert extra <= set(_series(flown)) and not extra & set(_series(ideal))


def test_a_batch_flies_the_wheel_of_an_otherwise_ideal_actuator() -> None:
    """A wheel's inertia and initial speed change no torque, so the actuator is ideal;
    the batch plants must still spin that wheel, as the single-run plants do."""
    wheel = Hardware(actuator=ActuatorParams(wheel_inertia=0.05, initial_wheel_speed=100.0))
    assert wheel.actuator.is_ideal
    for plant, segments in (("modal", None), ("mujoco", 4)):
        scenario = rest_to_rest(
            15.0, plant=plant, n_segments=segments, hardware=wheel, duration=1.0
        )
        alone = run(scenario)
        assert alone.series["wheel_speed"][0] == 100.0
        batched = batch_metrics([scenario])[0]
        for key, value in alone.metrics().items():
            if value is None:
                assert batched[key] is None, key
            else:
                assert batched[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
        crafts, e0, rate0 = [scenario.spacecraft], np.array([-0.26]), np.zeros(1)
        built = batch_plant(scenario, crafts, [wheel], e0, rate0, 1, None, 10)
        built.reset()
        assert built.wheel_speed()[0] == 100.0


def test_a_damped_mujoco_batch_is_checked_at_its_damped_timestep() -> None:
    """Damping near zeta = 0.54 (where RK4's region is narrowest, 2.6155) shortens a MuJoCo
    RK4 model's timestep by 8 % (its damped eigenvalues): at a 2.2 ms control period the
    N = 14 chain takes 3 steps a period instead of 2, and the batch is refused on the
    built model's cost, as a single run is, not on the undamped one's (which passes)."""
    from spaceslew.models.physics import SpacecraftPhysics
    from spaceslew.sim.cost import check_cost, plant_cost

    damped = Hardware(structure=StructureParams(damping_ratio=(0.54,)))
    control_dt, duration = 2.2e-3, 3500.0
    craft = rest_to_rest(15.0).spacecraft
    steps = [
        round(
            control_dt
            / SpacecraftPhysics.for_control_period(craft, control_dt, 14, **kw).timestep()
        )
        for kw in ({}, {"structure": damped.structure})
    ]
    assert steps == [2, 3]
    ideal = rest_to_rest(15.0, plant="mujoco", n_segments=14, duration=duration)
    ideal = ideal.with_(control_dt=control_dt)
    nv, control_steps = 4 * 14 + 2, round(duration / control_dt)
    undamped_plant = SimpleNamespace(
        name="mujoco", control_dt=control_dt, n_dof=nv, timestep=control_dt / 2
    )
    check_cost(plant_cost(undamped_plant, control_steps))  # the undamped model may run
    with pytest.raises(ParameterError, match="damped eigenvalues"):
        batch_metrics([ideal.with_(hardware=damped)])
