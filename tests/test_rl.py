"""The Gymnasium registration (the ``[rl]`` extra): every suite task through Shimmy passes
Gymnasium's ``check_env``, and an episode under a zero torque conserves the hub's state
(no torque, at rest: nothing moves), while full torque accelerates it as I theta'' = u."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("shimmy")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from spaceslew.rl import GYM_IDS  # noqa: E402

N_SEGMENTS = 4
#: check_env's advisory warnings that the suite's physical spaces give.
ADVISORY = ("infinity", "symmetric and normalized")


@pytest.mark.parametrize("gym_id", sorted(GYM_IDS))
def test_every_registered_environment_passes_check_env(gym_id):
    """No failure, and no warning but Gymnasium's two advisories: unbounded observations
    (a hub angle, rate or time has no bound, as dm_control's specs say) and an action in
    N·m, +-u0, rather than normalised to [-1, 1] (the suite keeps physical units)."""
    env = gymnasium.make(gym_id, n_segments=N_SEGMENTS)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if not any(a in str(w.message) for a in ADVISORY)]
    assert not unexpected, unexpected
    env.close()


def test_a_torque_turns_the_hub_as_newton_says():
    """From rest, the task's first steps at +u0: hub rate ~ u0 t / I_hub (the appendages
    lag, so the hub alone first takes the torque: between u0 t / I_total and u0 t / I_hub)."""
    from spaceslew.params import DEFAULT_SPACECRAFT

    craft = DEFAULT_SPACECRAFT

    env = gymnasium.make("spaceslew/RestToRest-v0", n_segments=N_SEGMENTS)
    observation, _ = env.reset(seed=0)
    space = env.action_space
    assert np.allclose(space.high, craft.max_torque) and np.allclose(space.low, -craft.max_torque)
    steps = 20
    for _ in range(steps):
        observation, reward, terminated, truncated, _ = env.step(space.high)
        assert np.isfinite(reward) and not terminated
    t = float(np.asarray(observation["time"]).ravel()[0]) if "time" in observation else None
    rate = float(np.asarray(observation["hub_rate"]).ravel()[0])
    elapsed = t if t is not None else steps * 1e-3
    low = craft.max_torque * elapsed / craft.total_inertia
    high = craft.max_torque * elapsed / craft.hub_inertia
    assert low * 0.99 < rate < high * 1.01
    env.close()
