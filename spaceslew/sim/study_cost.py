"""What a study of many runs will cost, known before its first run.

:func:`check_study_cost` adds up the runs' estimated wall times
(:func:`scenario_wall_s`: :mod:`spaceslew.sim.cost`'s model, from the parameters alone,
before anything is built), shares them among the study's worker processes, and refuses
a study above :data:`~spaceslew.sim.cost.MAX_ESTIMATED_WALL_S` unless ``force``. The
estimate of a run is its plant entry's cost bound before the build (MuJoCo's
:func:`~spaceslew.sim.cost.chain_cost`), or for a plant without one (the modal plants)
its control steps alone: a lower bound either way.
"""

from __future__ import annotations

from collections.abc import Sequence

from spaceslew.errors import ParameterError
from spaceslew.sim.cost import CONTROL_STEP_COST_S, format_duration, wall_limit_s
from spaceslew.sim.loop import control_steps
from spaceslew.sim.plant_registry import plant_entry
from spaceslew.sim.scenario import Scenario

__all__ = ["BATCH_RUN_STEP_COST_S", "check_study_cost", "scenario_wall_s"]

#: s, one run's control step in a batch of the modal plant: a lower bound (measured 10 us
#: per run and step in 64-run batches of the smooth law; costlier laws take up to 100x).
BATCH_RUN_STEP_COST_S = 10e-6


def scenario_wall_s(scenario: Scenario, batched: bool = False) -> float:
    """s, the estimated wall time of one run of ``scenario`` (module docstring), or of
    its share of a batch of the modal plant (``batched``: :data:`BATCH_RUN_STEP_COST_S`
    per control step)."""
    from spaceslew.sim.simulate import default_duration

    duration = scenario.duration or default_duration(scenario)
    steps = control_steps(duration, scenario.control_dt)
    entry = plant_entry(scenario.plant)
    if entry.structure_cost is None:
        return steps * (BATCH_RUN_STEP_COST_S if batched else CONTROL_STEP_COST_S)
    options = {option: getattr(scenario, option) for option in entry.options}
    return entry.structure_cost(scenario.spacecraft, options, steps, scenario.control_dt).wall_s


def check_study_cost(
    scenarios: Sequence[Scenario], workers: int, what: str, force: bool | None = None,
    weights: Sequence[int] | None = None, batched: bool = False,
) -> float:  # fmt: skip
    """The estimated wall time (s) of ``what``'s runs on ``workers`` processes; refused
    above the limit unless ``force`` (default: every scenario's own ``force``).

    ``weights``: how many of the study's runs each scenario stands for (default one
    each), so a huge study is refused from a sample, before its scenarios are built.
    ``batched``: the modal runs are costed as in a batch (:func:`scenario_wall_s`).
    """
    if not scenarios:
        return 0.0
    force = all(s.force for s in scenarios) if force is None else force
    weights = [1] * len(scenarios) if weights is None else list(weights)
    total = sum(w * scenario_wall_s(s, batched) for s, w in zip(scenarios, weights, strict=True))
    count = sum(weights)
    wall = total / max(1, workers)
    if wall > wall_limit_s(force):
        raise ParameterError(
            f"{what}: {count} runs need an estimated {format_duration(wall)} of wall time on "
            f"{max(1, workers)} worker(s), above the {format_duration(wall_limit_s(False))} "
            "limit: fewer runs (a coarser step, fewer samples), or pass --force to run it anyway"
        )
    return wall
