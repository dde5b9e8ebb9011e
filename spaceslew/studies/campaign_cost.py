"""What a campaign will cost, known before its first run: :func:`check_campaign_cost`.

A campaign's wall time is ``runs x control steps`` times the cost of one run's control
step in a batch, plus, on MuJoCo, that run's physics steps
(:func:`spaceslew.sim.cost.chain_cost`'s lower bound, before anything is built).

The per-law costs are envelopes of ``scripts/campaign_cost_model.py`` (8-run chunks of
the modal plant, 3 s runs at 1 ms, on this project's 2-core machine shared with other
jobs: the measured spread was up to 2x, and the table takes the upper end). A law
missing from the table is costed as the costliest one. The estimate is for one process:
a Dask cluster of many workers shares it, and ``force`` lifts the limit.
"""

from __future__ import annotations

from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.sim.cost import MAX_ESTIMATED_WALL_S, format_duration, wall_limit_s
from spaceslew.sim.loop import control_steps
from spaceslew.sim.plant_registry import plant_entry

__all__ = ["LAW_RUN_STEP_COST_S", "campaign_wall_s", "check_campaign_cost"]

#: s, one run's control step in a batch of the modal plant, per law (envelopes).
LAW_RUN_STEP_COST_S = {
    "bang-bang": 100e-6,
    "smooth": 120e-6,
    "zv": 120e-6,
    "zvd": 120e-6,
    "ei": 120e-6,
    "smooth-zv": 150e-6,
    "smooth-zvd": 150e-6,
    "smooth-ei": 150e-6,
    "robust-time-optimal": 350e-6,
    "time-optimal": 600e-6,
    "tracked-time-optimal": 600e-6,
    "lqr-modal": 1.8e-3,
}
#: s, per run, the cost of a law missing from the table.
UNKNOWN_LAW_RUN_STEP_COST_S = max(LAW_RUN_STEP_COST_S.values())


def campaign_wall_s(spec: Any, duration: float) -> float:
    """s, the estimated wall time of every run of ``spec`` (module docstring)."""
    steps = control_steps(duration, spec.control_dt)
    per_run = (
        sum(LAW_RUN_STEP_COST_S.get(law, UNKNOWN_LAW_RUN_STEP_COST_S) for law in spec.laws) * steps
    )
    structure_cost = plant_entry(spec.plant).structure_cost
    if structure_cost is not None:
        options = {"n_segments": spec.n_segments, "modal_method": spec.modal_method}
        physics = structure_cost(spec.design, options, steps, spec.control_dt)
        per_run += len(spec.laws) * physics.wall_s
    return spec.samples * per_run


def check_campaign_cost(spec: Any, duration: float, force: bool) -> float:
    """The estimated wall time (s) of ``spec``; refused above
    :data:`~spaceslew.sim.cost.MAX_ESTIMATED_WALL_S` unless ``force``."""
    wall = campaign_wall_s(spec, duration)
    if wall > wall_limit_s(force):
        runs = spec.samples * len(spec.laws)
        raise ParameterError(
            f"the campaign's {runs} runs of {duration:g} s on the {spec.plant} plant need "
            f"an estimated {format_duration(wall)} of wall time in one process, above the "
            f"{format_duration(MAX_ESTIMATED_WALL_S)} limit: lower [campaign] samples, or "
            "pass --force to run it anyway"
        )
    return wall
