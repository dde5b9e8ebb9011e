"""A group of runs as one batch, built and run: :func:`run_group`.

The batched studies (:mod:`spaceslew.studies.batched`) and the campaigns
(:func:`spaceslew.studies.campaign.run_chunk`) both describe a batch as a template
:class:`~spaceslew.sim.scenario.Scenario` (plant and its options, law, design spacecraft,
control period, ``force``) and what each run has of its own (:class:`BatchRuns`), and
hand it here: one batch controller (:func:`spaceslew.control.batch.build_batch_controller`),
one batch plant (:func:`spaceslew.sim.plant_registry.build_batch_plant`), the batch loop
(:func:`spaceslew.sim.batch_loop.run_batch`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.params import Hardware, SpacecraftParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_loop import BatchOutcome, run_batch
from spaceslew.sim.loop import control_steps
from spaceslew.sim.plant_registry import build_batch_plant

__all__ = ["BatchRuns", "run_group"]


@dataclass(frozen=True)
class BatchRuns:
    """What each run of a batch has of its own.

    Attributes:
        spacecraft: each run's plant spacecraft.
        hardware: each run's hardware as flown.
        settings: each run's law settings.
        initial_error: rad, (nsim,).
        initial_error_rate: rad/s, (nsim,).
        target_acceleration: rad/s^2, one for all or (nsim,).
    """

    spacecraft: Sequence[SpacecraftParams]
    hardware: Sequence[Hardware]
    settings: Sequence[dict[str, Any]]
    initial_error: np.ndarray
    initial_error_rate: np.ndarray
    target_acceleration: Any

    @property
    def nsim(self) -> int:
        return len(self.spacecraft)


def run_group(
    template: Any, runs: BatchRuns, duration: float, threads: int | None = None, keep: int = 0
) -> BatchOutcome:
    """Build and run ``runs`` for ``duration`` s as one batch of ``template``'s plant, law
    and control period, designed on ``template.design_params``; the first ``keep`` runs
    keep their series."""
    n = runs.nsim
    design = template.design_params
    controller = build_batch_controller(
        template.law, [design] * n, list(runs.settings), template.control_dt,
        [h.sensors for h in runs.hardware],
    )  # fmt: skip
    basis = build_modal_model(design) if controller.needs_modal_state else None
    steps = control_steps(duration, template.control_dt)
    plant = build_batch_plant(
        template, list(runs.spacecraft), list(runs.hardware), runs.initial_error,
        runs.initial_error_rate, threads, basis, steps,
    )  # fmt: skip
    inertia = np.array([c.total_inertia for c in runs.spacecraft])
    target = Target(acceleration=runs.target_acceleration)
    return run_batch(
        plant, controller, target, duration, design.max_torque, inertia, keep=keep, basis=basis
    )
