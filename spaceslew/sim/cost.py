"""What a run will cost, known before it starts: physics steps, an estimate of wall time.

A plant's timestep comes from its highest natural frequency (``models/timestep.py``), so
a stiff or finely divided structure can need millions of physics steps per simulated
second. :func:`check_cost` refuses, before the first step, a run whose physics steps
exceed :data:`MAX_PHYSICS_STEPS` (always) or whose estimated wall time exceeds the
caller's limit (the CLI's default :data:`MAX_ESTIMATED_WALL_S`, lifted by ``--force``).

The wall-time model is a measured upper envelope on this project's reference machine
(2 cores; ``scripts/cost_model.py`` re-measures it): a fixed cost per control step (law,
recording, the dm_control step) plus a cost per physics step that grows with the model's
degrees of freedom ``nv`` as MuJoCo's dense factorisation does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from spaceslew.errors import ParameterError

__all__ = [
    "MAX_ESTIMATED_WALL_S",
    "MAX_PHYSICS_STEPS",
    "RunCost",
    "check_cost",
    "estimate_cost",
    "wall_limit_s",
]

#: Most physics steps one run may take, with or without ``--force`` (1e9 steps is hours at
#: the cheapest model's ~16 us per step; beyond, the step count is a modelling mistake).
MAX_PHYSICS_STEPS = 1_000_000_000
#: s, the estimated wall time above which a run is refused unless forced.
MAX_ESTIMATED_WALL_S = 600.0
#: s, per control step: the law, the recording and the environment step's overhead
#: (measured 50-120 us on MuJoCo at N = 5-20, 65 us on the modal plant with ZOH).
CONTROL_STEP_COST_S = 150e-6
#: s, per physics step of a MuJoCo model: COST_PER_DOF * nv + COST_PER_DOF2 * nv^2
#: (measured RK4 steps: 16 us at nv = 22, 81 us at 82, 222 us at 162, 717 us at 322,
#: 3.5 ms at 642; the envelope is above every point).
COST_PER_DOF_S = 1.0e-6
COST_PER_DOF2_S = 0.01e-6
#: s, per integrator substep of the modal plants stepped in Python (RK4: ~190 us, the
#: rotating model ~260 us, the rigid two-body model similar).
MODAL_SUBSTEP_COST_S = 300e-6


def wall_limit_s(force: bool) -> float:
    """s, the estimated wall time a run may take: unlimited when ``force``."""
    return math.inf if force else MAX_ESTIMATED_WALL_S


@dataclass(frozen=True)
class RunCost:
    """A run's size: ``control_steps``, ``physics_steps`` and ``wall_s`` (estimated, s)."""

    control_steps: int
    physics_steps: int
    wall_s: float


def estimate_cost(plant: Any, n_control_steps: int) -> RunCost:
    """The cost of ``n_control_steps`` control periods of ``plant``.

    ``plant`` has ``control_dt`` and ``timestep`` (s), ``name``, and for MuJoCo plants
    ``n_dof`` (the model's nv).
    """
    substeps = max(1, round(plant.control_dt / plant.timestep))
    physics_steps = n_control_steps * substeps
    wall_s = n_control_steps * CONTROL_STEP_COST_S + physics_steps * _step_cost_s(plant)
    return RunCost(n_control_steps, physics_steps, wall_s)


def _step_cost_s(plant: Any) -> float:
    if plant.name == "mujoco":
        nv = plant.n_dof
        return COST_PER_DOF_S * nv + COST_PER_DOF2_S * nv * nv
    substeps = round(plant.control_dt / plant.timestep)
    return MODAL_SUBSTEP_COST_S if substeps > 1 else 0.0  # ZOH: one exact update, counted above


def check_cost(cost: RunCost, plant: Any, max_wall_s: float = MAX_ESTIMATED_WALL_S) -> RunCost:
    """Return ``cost`` if the run may start; else raise, naming what makes it expensive.

    Raises:
        ParameterError: more than :data:`MAX_PHYSICS_STEPS` physics steps, or an
            estimated wall time above ``max_wall_s`` (``math.inf``: no limit).
    """
    why = (
        f"{cost.control_steps} control steps of {plant.control_dt:g} s at a timestep of "
        f"{plant.timestep:.3g} s, set by the model's highest natural frequency"
    )
    if cost.physics_steps > MAX_PHYSICS_STEPS:
        raise ParameterError(
            f"the run needs {cost.physics_steps:.3g} physics steps: {why}; at most "
            f"{MAX_PHYSICS_STEPS:.0e} are allowed: a stiffer or finer structure than the "
            "model can represent (check flexural_rigidity, linear_density, n_segments)"
        )
    if cost.wall_s > max_wall_s:
        raise ParameterError(
            f"the run needs {cost.physics_steps:.3g} physics steps: {why}; estimated "
            f"{_duration(cost.wall_s)} of wall time, above the {_duration(max_wall_s)} limit; "
            "pass --force to run it anyway"
        )
    return cost


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "unbounded"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"
