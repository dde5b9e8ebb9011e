"""Contract tests, in the manner of dm_control's ``suite_test.py``: one parametrised test per
promise, over every registered law x plant and every suite task, so a law or task added
later is checked without a new test.

Laws: the command is within +-u0 before any clip, two runs with the same inputs are
bit-identical, and the settings round-trip through a settings file. Tasks: observations
carry nothing from the appendages, observation arrays share no memory (with each other or
with the physics), and the observation spec matches what is returned.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from spaceslew.control.registry import LAWS, build_controller, law_names, takes_smooth_settings
from spaceslew.io.settings_file import load_settings, settings_toml
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.suite import SUITE, load

#: Short runs: 0.6 s of a 15 deg slew at a 2 ms control period, 4 MuJoCo segments.
PLANTS = ("modal", "mujoco")
DURATION_S = 0.6
CONTROL_DT_S = 2e-3
N_SEGMENTS = 4


def _settings(law: str) -> dict:
    """Settings a user would give ``law``: Fig 3's for the smooth family, two shaped
    modes for the shapers, nothing else."""
    settings = dict(FIG3_SETTINGS) if takes_smooth_settings(law) else {}
    if "n_modes" in LAWS[law].settings:
        settings["n_modes"] = 2
    return settings


def _run(law: str, plant: str):
    scenario = rest_to_rest(
        15.0,
        plant=plant,
        law=law,
        settings=_settings(law),
        duration=DURATION_S,
        control_dt=CONTROL_DT_S,
        n_segments=N_SEGMENTS if plant == "mujoco" else None,
    )
    return run(scenario)


@pytest.fixture(scope="module", params=list(itertools.product(law_names(), PLANTS)), ids=str)
def runs(request):
    law, plant = request.param
    return law, plant, _run(law, plant), _run(law, plant)


def test_command_is_within_the_torque_limit(runs):
    law, plant, result, _ = runs
    u0 = DEFAULT_SPACECRAFT.max_torque
    peak = float(np.max(np.abs(result.torque)))  # the law's own command: nothing clips it
    assert peak <= u0, f"{law} on {plant}: peak {peak} N*m > u0 = {u0} N*m"
    assert peak > 0.1 * u0, f"{law} on {plant} barely acts ({peak} N*m): a vacuous run"


def test_same_inputs_give_bit_identical_runs(runs):
    law, plant, first, second = runs
    for name, series in first.series.items():
        assert np.array_equal(series, second.series[name]), (law, plant, name)
    assert np.array_equal(first.coordinates, second.coordinates)


@pytest.mark.parametrize("law", law_names())
def test_settings_round_trip_through_a_settings_file(law, tmp_path):
    settings = _settings(law)
    path = tmp_path / "settings.toml"
    path.write_text(settings_toml(law, settings), encoding="utf-8")
    loaded = load_settings(path, law)
    assert loaded == settings
    built = build_controller(law, DEFAULT_SPACECRAFT, loaded)
    assert built.settings() == build_controller(law, DEFAULT_SPACECRAFT, settings).settings()


@pytest.mark.parametrize("law", law_names())
def test_hub_only_laws_say_so(law):
    """Only the LQR baseline declares modal sensing, its name and its entry say so, and a
    law's entry says whether it is rest-to-rest as the law does."""
    controller = build_controller(law, DEFAULT_SPACECRAFT, _settings(law))
    assert controller.needs_modal_state == law.endswith("-modal") == LAWS[law].needs_modal_state
    assert getattr(controller, "rest_to_rest", False) == LAWS[law].rest_to_rest


# --- suite tasks ---------------------------------------------------------------------


@pytest.fixture(scope="module", params=sorted(SUITE))
def environment(request):
    return request.param, load(request.param, n_segments=N_SEGMENTS)


def _appendage_joints(physics) -> list[str]:
    model = physics.model
    names = [model.id2name(j, "joint") for j in range(model.njnt)]
    return [name for name in names if name.startswith("app")]


def test_observations_carry_nothing_from_the_appendages(environment):
    name, env = environment
    env.reset()
    physics, task = env.physics, env.task
    before = task.get_observation(physics)
    joints = _appendage_joints(physics)
    assert joints, name
    rng = np.random.default_rng(0)
    for joint in joints:  # bend and shake every appendage, leave the hub as it is
        physics.named.data.qpos[joint] = rng.uniform(-0.2, 0.2)
        physics.named.data.qvel[joint] = rng.uniform(-1.0, 1.0)
    physics.forward()
    after = task.get_observation(physics)
    for key in before:
        assert np.array_equal(before[key], after[key]), (name, key)


def test_observation_arrays_share_no_memory(environment):
    name, env = environment
    observation = env.reset().observation
    arrays = list(observation.values())
    for a, b in itertools.combinations(arrays, 2):
        assert not np.shares_memory(a, b), name
    data = env.physics.data
    for value in arrays:
        for field in (data.qpos, data.qvel, data.sensordata, data.time):
            assert not np.shares_memory(value, np.asarray(field)), name


def test_observation_spec_matches_what_is_returned(environment):
    name, env = environment
    spec = env.observation_spec()
    observation = env.step(np.zeros(env.action_spec().shape)).observation
    assert list(observation) == list(spec), name
    for key, value in observation.items():
        spec[key].validate(value)
        assert value.dtype == spec[key].dtype and value.shape == spec[key].shape, (name, key)
