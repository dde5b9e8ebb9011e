"""The dm_control suite as Gymnasium environments, through Shimmy (the ``[rl]`` extra).

Importing this module registers every task of :data:`spaceslew.suite.SUITE` under the
``spaceslew`` namespace (:data:`GYM_IDS`)::

    import gymnasium
    import spaceslew.rl  # noqa: F401 (registers the environments)

    env = gymnasium.make("spaceslew/RestToRest-v0")
    # or, without the import: gymnasium.make("spaceslew.rl:spaceslew/RestToRest-v0")

Each environment is :class:`shimmy.DmControlCompatibilityV0` around the dm_control
environment of :func:`spaceslew.suite.load` (keywords of ``gymnasium.make`` go to the
task: ``n_segments``, ``control_dt``, ``sensors``, ...): observations a ``Dict`` of the
task's hub observations (nothing from the appendages), the action the hub torque in N·m
within +-u0, the reward and the time limit the task's own (truncation at its end).
"""

from __future__ import annotations

from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.suite import load, task_names

__all__ = ["GYM_IDS", "make_env", "register_envs"]

#: Gymnasium id -> suite task.
GYM_IDS = {
    "spaceslew/RestToRest-v0": "rest_to_rest",
    "spaceslew/MotionToRest-v0": "motion_to_rest",
    "spaceslew/AcceleratingTarget-v0": "accelerating_target",
    "spaceslew/R2P2Synchronized-v0": "r2p2_synchronized",
    "spaceslew/R2P2FlexibleOnly-v0": "r2p2_flexible_only",
}


def make_env(task: str, render_mode: str | None = None, **kwargs: Any) -> Any:
    """The suite's ``task`` as a Gymnasium environment (module docstring)."""
    try:
        from shimmy import DmControlCompatibilityV0
    except ImportError as exc:
        raise ParameterError(
            f"the Gymnasium environments need the [rl] extra (pip install 'spaceslew[rl]'): {exc}"
        ) from None
    return DmControlCompatibilityV0(load(task, **kwargs), render_mode=render_mode)


def register_envs() -> list[str]:
    """Register every :data:`GYM_IDS` entry not yet registered; return the ids."""
    import gymnasium

    missing = sorted(set(GYM_IDS.values()) - set(task_names()))
    if missing:
        raise ParameterError(f"GYM_IDS names tasks the suite lacks: {missing}")
    for gym_id, task in GYM_IDS.items():
        if gym_id not in gymnasium.registry:
            gymnasium.register(gym_id, entry_point=make_env, kwargs={"task": task})
    return list(GYM_IDS)


register_envs()
