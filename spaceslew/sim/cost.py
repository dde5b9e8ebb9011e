"""What a run will cost, known before it starts: physics steps, an estimate of wall time.

A plant's timestep comes from its highest natural frequency (``models/timestep.py``), so
a stiff or finely divided structure can need millions of physics steps per simulated
second. :func:`check_cost` refuses, before the first step, a run whose physics steps
exceed :data:`MAX_PHYSICS_STEPS` (always) or whose estimated wall time exceeds the
caller's limit (:func:`wall_limit_s`: :data:`MAX_ESTIMATED_WALL_S`, none with ``force``).
It is applied twice: to :func:`chain_cost`, a lower bound from the parameters alone,
before a MuJoCo model is built (building a 200-segment model takes minutes), then to
:func:`plant_cost`, from the built plant's own timestep.

The wall-time model is an envelope of measurements on this project's machine, unloaded
(2 cores; ``scripts/cost_model.py`` re-measures it; a machine shared with other jobs ran
up to twice slower): a fixed cost per control step (law, recording, the dm_control step)
plus a cost per physics step that grows with the model's degrees of freedom ``nv`` as
MuJoCo's dense factorisation does. It decides refusals at the scale of minutes, not
seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from spaceslew.errors import ParameterError

__all__ = [
    "MAX_ESTIMATED_WALL_S",
    "MAX_PHYSICS_STEPS",
    "RunCost",
    "chain_cost",
    "check_cost",
    "format_duration",
    "batch_run_cost",
    "mujoco_step_cost_s",
    "plant_cost",
    "run_cost",
    "wall_limit_s",
]

#: Most physics steps one run may take, with or without ``force`` (1e9 steps is hours at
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
#: The chain's frequency estimate is halved for the check before the build, so that only
#: a run that is too costly even then is refused without building it.
CHAIN_ESTIMATE_MARGIN = 0.5


@dataclass(frozen=True)
class RunCost:
    """A run's size: ``control_steps`` of ``control_dt`` s at a physics ``timestep`` (s),
    ``physics_steps`` in all, and the estimated wall time ``wall_s`` (s)."""

    control_steps: int
    control_dt: float
    timestep: float
    physics_steps: int
    wall_s: float


def wall_limit_s(force: bool) -> float:
    """s, the estimated wall time a run may take: unlimited when ``force``."""
    return math.inf if force else MAX_ESTIMATED_WALL_S


def mujoco_step_cost_s(nv: int) -> float:
    """s, the envelope of one RK4 physics step of a MuJoCo model with ``nv`` DOF."""
    return COST_PER_DOF_S * nv + COST_PER_DOF2_S * nv * nv


def run_cost(control_steps: int, control_dt: float, substeps: int, step_s: float) -> RunCost:
    """The cost of ``control_steps`` periods of ``control_dt`` s, each ``substeps`` physics
    steps of ``step_s`` s besides the control step's own :data:`CONTROL_STEP_COST_S`."""
    physics_steps = control_steps * substeps
    wall_s = control_steps * CONTROL_STEP_COST_S + physics_steps * step_s
    return RunCost(control_steps, control_dt, control_dt / substeps, physics_steps, wall_s)


def plant_cost(plant: Any, control_steps: int) -> RunCost:
    """The cost of ``control_steps`` control periods of a built ``plant`` (its
    ``control_dt`` and ``timestep``; a MuJoCo model also its ``n_dof``, nv)."""
    substeps = max(1, round(plant.control_dt / plant.timestep))
    if getattr(plant, "n_dof", 0):
        step_s = mujoco_step_cost_s(plant.n_dof)
    else:  # one exact ZOH update is counted in the control step; RK4 substeps are not
        step_s = MODAL_SUBSTEP_COST_S if substeps > 1 else 0.0
    return run_cost(control_steps, plant.control_dt, substeps, step_s)


def batch_run_cost(plant: Any, control_steps: int) -> RunCost:
    """The cost of the costliest run of a built batch ``plant`` (per-run ``timestep``
    s; MuJoCo: ``n_dof``), as :func:`plant_cost` gives a single run's: batched studies
    apply the single-run limits to every run."""
    shortest = float(np.min(plant.timestep))
    costliest = SimpleNamespace(
        control_dt=plant.control_dt, timestep=shortest, n_dof=getattr(plant, "n_dof", 0)
    )
    return plant_cost(costliest, control_steps)


def chain_cost(
    control_steps: int, control_dt: float, n_chains: int, n_segments: int, beam: Any
) -> RunCost:
    """A lower bound of the cost of a MuJoCo model of ``n_chains`` appendages of
    ``n_segments`` each, before building it. ``beam``: one appendage
    (:class:`spaceslew.models.mjcf.Beam`: length m, linear_density kg/m,
    flexural_rigidity N*m^2)."""
    from spaceslew.models.timestep import (  # MuJoCo: not at import (the CLI's --help)
        DEFAULT_INTEGRATOR,
        chain_frequency_estimate,
        substeps_for_period,
    )

    omega = CHAIN_ESTIMATE_MARGIN * chain_frequency_estimate(
        beam.length, beam.flexural_rigidity, beam.linear_density, n_segments
    )
    substeps = substeps_for_period(omega, DEFAULT_INTEGRATOR, control_dt)
    nv = n_chains * n_segments + 2  # the hub's and the wheel's hinges besides the chains
    return run_cost(control_steps, control_dt, substeps, mujoco_step_cost_s(nv))


def check_cost(cost: RunCost, max_wall_s: float = MAX_ESTIMATED_WALL_S) -> RunCost:
    """Return ``cost`` if the run may start; else raise, naming what makes it expensive.

    Raises:
        ParameterError: more than :data:`MAX_PHYSICS_STEPS` physics steps, or an
            estimated wall time above ``max_wall_s`` (``math.inf``: no limit).
    """
    why = (
        f"{cost.control_steps} control steps of {cost.control_dt:g} s at a timestep of "
        f"{cost.timestep:.3g} s, set by the model's highest natural frequency (or, with "
        "structural damping, its damped eigenvalues)"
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
            f"{format_duration(cost.wall_s)} of wall time, above the "
            f"{format_duration(max_wall_s)} limit; pass --force to run it anyway"
        )
    return cost


def format_duration(seconds: float) -> str:
    """``seconds`` as a person reads it (s, min, h)."""
    if not math.isfinite(seconds):
        return "unbounded"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.3g} h"
