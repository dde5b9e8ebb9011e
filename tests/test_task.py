"""dm_control task invariants: spec, finiteness, no shared memory, seeding, hub-only sensing."""

import math

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError
from spaceslew.sim.task import SlewTask, make_environment
from spaceslew.suite import SUITE, load

N_SEGMENTS = 5  # small model: these are interface tests
SINGLE_BODY_TASKS = ("rest_to_rest", "motion_to_rest", "accelerating_target")
HUB_ONLY_KEYS = {
    "hub_angle",
    "hub_rate",
    "wheel_speed",
    "target_angle",
    "target_rate",
    "target_acceleration",
    "time",
}


@pytest.fixture(params=sorted(SINGLE_BODY_TASKS))
def env(request):
    return load(request.param, n_segments=N_SEGMENTS)


def run_steps(env, n, torque=1.0):
    timesteps = [env.reset()]
    timesteps += [env.step(np.array([torque * (-1) ** (k // 100)])) for k in range(n)]
    return timesteps


def test_observation_spec_matches_observations(env):
    spec = env.observation_spec()
    for timestep in run_steps(env, 20):
        assert set(timestep.observation) == set(spec)
        for key, value in timestep.observation.items():
            assert value.shape == spec[key].shape and value.dtype == spec[key].dtype, key


def test_observations_are_finite_and_do_not_share_memory(env):
    first, *rest = run_steps(env, 50)
    for timestep in rest:
        for key, value in timestep.observation.items():
            assert np.all(np.isfinite(value)), key
            assert not np.shares_memory(value, first.observation[key]), key
            assert not np.shares_memory(value, env.physics.data.sensordata), key


def test_observations_hold_hub_sensors_target_and_time_only(env):
    assert set(env.observation_spec()) == HUB_ONLY_KEYS


def test_appendage_state_does_not_reach_the_observation():
    env = load("rest_to_rest", n_segments=N_SEGMENTS)
    before = env.reset().observation
    physics = env.physics
    joint = physics.model.joint("app0_j1").id
    physics.data.qpos[physics.model.jnt_qposadr[joint]] += 0.05
    physics.forward()
    assert physics.tip_deflections()[0] > 0.01  # the appendage did bend
    after = env.task.get_observation(physics)
    for key in before:
        np.testing.assert_array_equal(before[key], after[key], err_msg=key)


def test_initial_state_matches_the_requested_error():
    env = load("accelerating_target", n_segments=N_SEGMENTS)
    obs = env.reset().observation
    error = obs["hub_angle"][0] - obs["target_angle"][0]
    rate_error = obs["hub_rate"][0] - obs["target_rate"][0]
    assert error == pytest.approx(-math.radians(57.3), abs=1e-12)
    assert rate_error == pytest.approx(math.radians(2.0), abs=1e-12)
    assert obs["target_acceleration"][0] == pytest.approx(math.radians(5.0))


def trajectory(seed):
    task = SlewTask(
        Target(), -math.radians(15), 0.0, initial_error_jitter=math.radians(1.0), random=seed
    )
    env = make_environment(task, n_segments=N_SEGMENTS)
    return np.array([ts.observation["hub_angle"][0] for ts in run_steps(env, 30)])


def test_same_seed_same_trajectory_different_seed_different_start():
    np.testing.assert_array_equal(trajectory(7), trajectory(7))
    assert trajectory(7)[0] != trajectory(8)[0]


def test_reward_is_one_on_target_and_less_away_from_it():
    env = load("rest_to_rest", n_segments=N_SEGMENTS)
    env.reset()
    away = env.task.get_reward(env.physics)
    with env.physics.reset_context():
        env.physics.set_rigid_state(0.0, 0.0)
    assert env.task.get_reward(env.physics) == 1.0
    assert 0.0 <= away < 0.5


def test_the_registry_holds_the_single_body_tasks():
    assert set(SINGLE_BODY_TASKS) <= set(SUITE)


def test_unknown_task_lists_the_available_ones():
    with pytest.raises(ParameterError, match="available tasks"):
        load("spin_forever")


@pytest.mark.parametrize("x", [-7.3, -5.05, -0.05, 0.0, 0.03, 0.051, 1.0, 5.05, 12.0])
def test_scalar_tolerance_is_dm_controls_gaussian_tolerance(x):
    from dm_control.utils import rewards

    from spaceslew.sim.task import tolerance

    expected = rewards.tolerance(x, bounds=(-0.05, 0.05), margin=5.0, sigmoid="gaussian")
    assert tolerance(x, 0.05, 5.0) == pytest.approx(float(expected), rel=1e-12, abs=1e-300)
