"""The sampled closed loop of a batch of runs, and every run's metrics without its series.

:func:`run_batch` is :func:`spaceslew.sim.loop.closed_loop` for ``nsim`` runs stepped in
lockstep: at each control step the batch controller gets every run's hub measurement
(``(nsim,)`` arrays) and returns every run's torque, held over the next period. The
metrics of :func:`spaceslew.sim.results.compute_metrics` are accumulated sample by
sample (:class:`StreamingMetrics`, the same operations on the same samples), so memory
is ``O(nsim)`` whatever the duration; only the first ``keep`` runs keep their series.

The metrics' torque is the torque applied over each period (after the plant's actuator,
``plant.applied_torque``), as in the single-run result's ``torque`` series.

With non-ideal sensors (the plant's ``sensors``), the laws get the measured state and the
metrics and series the true one (``plant.hub_state()``), as on the single-run path.

A run that fails (its plant reports a non-finite or invalid state, or the law a
non-finite torque) gets its failure as ``status``; it is held at zero torque with a zero
measurement from then on and its metrics are NaN, while the others go on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.control.batch import estimated_hub
from spaceslew.control.rigid import arc_times
from spaceslew.reference.modal import ModalModel
from spaceslew.sim.batch_plant import BatchPlant
from spaceslew.sim.loop import control_steps
from spaceslew.sim.results import (
    SERIES,
    SETTLE_ANGLE_TOL_DEG,
    SETTLE_RATE_TOL_DEG_S,
    SIGN_CHANGE_FRACTION,
    series_sample,
)

__all__ = ["METRIC_KEYS", "BatchOutcome", "StreamingMetrics", "run_batch"]

#: The metric keys of ``summary.json`` (:func:`spaceslew.sim.results.compute_metrics`).
METRIC_KEYS = (
    "t_rigid",
    "settle_time",
    "residual_elastic_energy",
    "final_elastic_energy",
    "max_elastic_energy",
    "peak_torque",
    "final_error_deg",
    "torque_sign_changes",
)


class StreamingMetrics:
    """:func:`~spaceslew.sim.results.compute_metrics` of ``nsim`` runs, one sample at a time.

    Args:
        nsim: runs.
        max_torque: N*m, each run's design u0 (the torque sign-change threshold).
        total_inertia: kg*m^2, each run's plant's total inertia (for ``t_rigid``).
    """

    def __init__(self, nsim: int, max_torque: Any, total_inertia: Any) -> None:
        self._u0, self._inertia = max_torque, total_inertia
        self.settle_index = np.zeros(nsim, dtype=np.int64)
        self.settle_time = np.zeros(nsim)
        self.settle_energy = np.zeros(nsim)
        self.max_energy = np.full(nsim, -np.inf)
        self.peak_torque = np.zeros(nsim)
        self.last_sign = np.zeros(nsim)
        self.sign_changes = np.zeros(nsim, dtype=np.int64)
        self.inside = np.zeros(nsim, dtype=bool)
        self.t_rigid = np.full(nsim, np.nan)
        self.final_energy = self.final_error = np.full(nsim, np.nan)

    def add(self, k: int, t: float, e: Any, e_dot: Any, torque: Any, energy: Any) -> None:
        """Sample ``k`` at time ``t`` s: error (rad), rate (rad/s), torque (N*m), energy (J)."""
        if k == 0:
            self.t_rigid = arc_times(e, e_dot, self._inertia, self._u0, 0.0)[2]
        self.inside = (np.abs(np.degrees(e)) <= SETTLE_ANGLE_TOL_DEG) & (
            np.abs(np.degrees(e_dot)) <= SETTLE_RATE_TOL_DEG_S
        )
        self.settle_index[~self.inside] = k + 1
        starts = self.settle_index == k  # the first inside sample after the last outside
        self.settle_time = np.where(starts, t, self.settle_time)
        self.settle_energy = np.where(starts, energy, self.settle_energy)
        self.max_energy = np.maximum(self.max_energy, energy)
        self.peak_torque = np.maximum(self.peak_torque, np.abs(torque))
        significant = np.abs(torque) >= SIGN_CHANGE_FRACTION * self._u0
        sign = np.sign(torque)
        changed = significant & (self.last_sign != 0.0) & (sign != self.last_sign)
        self.sign_changes += changed
        self.last_sign = np.where(significant, sign, self.last_sign)
        self.final_energy, self.final_error = energy, np.degrees(e)

    def result(self) -> dict[str, np.ndarray]:
        """The metrics, (nsim,) each; an unsettled run's settle time and energy are NaN."""
        settled = self.inside
        return {
            "t_rigid": np.asarray(self.t_rigid, dtype=float),
            "settle_time": np.where(settled, self.settle_time, np.nan),
            "residual_elastic_energy": np.where(settled, self.settle_energy, np.nan),
            "final_elastic_energy": np.asarray(self.final_energy, dtype=float),
            "max_elastic_energy": self.max_energy,
            "peak_torque": self.peak_torque,
            "final_error_deg": np.asarray(self.final_error, dtype=float),
            "torque_sign_changes": self.sign_changes,
        }


@dataclass
class BatchOutcome:
    """What a batch run returns.

    Attributes:
        metrics: :data:`METRIC_KEYS` -> (nsim,) arrays (NaN: unsettled or failed).
        status: per run, ``"ok"`` or the failure.
        series: the :data:`~spaceslew.sim.results.SERIES` of the first ``keep`` runs,
            each (n_samples, keep).
        coordinates: (n_samples, keep, n_coords) generalised coordinates of those runs.
    """

    metrics: dict[str, np.ndarray]
    status: list[str]
    series: dict[str, np.ndarray]
    coordinates: np.ndarray


def _observe(plant: BatchPlant, controller: Any, angle: Any, rate: Any, basis: Any) -> Measurement:
    if not controller.needs_modal_state:
        return Measurement(angle, rate)
    return ModalMeasurement(angle, rate, *plant.modal_state(basis))


def _truth(plant: BatchPlant, angle: Any, rate: Any, failed: np.ndarray) -> tuple[Any, Any]:
    """The true hub (angle, rate): the measurement itself with ideal sensors."""
    if plant.sensors is None:
        return angle, rate
    true_angle, true_rate = plant.hub_state()
    return np.where(failed, 0.0, true_angle), np.where(failed, 0.0, true_rate)


def run_batch(
    plant: BatchPlant,
    controller: Any,
    target: Target,
    duration: float,
    max_torque: Any,
    total_inertia: Any,
    keep: int = 0,
    basis: ModalModel | None = None,
) -> BatchOutcome:
    """Run the batch closed loop for ``duration`` s (module docstring).

    Args:
        plant: a batch plant (:class:`~spaceslew.sim.batch_plant.BatchPlant`).
        controller: a batch controller (:func:`spaceslew.control.batch.build_batch_controller`).
        target: the runs' targets (fields float or (nsim,)).
        max_torque, total_inertia: each run's design u0 and plant inertia (metrics).
        keep: how many of the first runs keep their full series.
        basis: the design model's modes, for a law that ``needs_modal_state``.
    """
    n_steps = control_steps(duration, plant.control_dt)
    nsim = plant.nsim
    status = ["ok"] * nsim
    failed = np.zeros(nsim, dtype=bool)
    metrics = StreamingMetrics(nsim, max_torque, total_inertia)
    keep = min(keep, nsim)
    series = {name: np.empty((n_steps + 1, keep)) for name in SERIES}
    coordinates: list[np.ndarray] = []
    angle, rate = plant.reset()
    controller.plan(plant.time(), _observe(plant, controller, angle, rate, basis), target)
    for i, why in getattr(controller, "failures", {}).items():  # refused to start
        status[i], failed[i] = why, True
    for k in range(n_steps + 1):
        t = plant.time()
        torque = np.array(controller(t, _observe(plant, controller, angle, rate, basis)))
        bad = ~np.isfinite(torque) & ~failed
        for i in np.flatnonzero(bad):
            status[i] = f"controller {controller.name!r} gave torque {torque[i]} at t = {t} s"
        failed |= bad
        torque = np.where(failed, 0.0, torque)
        applied = plant.applied_torque(torque)
        target_angle, target_rate, _ = target.state(t)
        true_angle, true_rate = _truth(plant, angle, rate, failed)
        error, error_rate = true_angle - target_angle, true_rate - target_rate
        energy = plant.elastic_energy()
        metrics.add(k, t, error, error_rate, applied, energy)
        if keep:
            values = series_sample(
                t, (true_angle, true_rate), (target_angle, target_rate), torque, applied,
                energy, plant.tip_deflection(), plant.wheel_speed(), (angle, rate),
                estimated_hub(controller, Measurement(angle, rate)),
            )  # fmt: skip
            for name in SERIES:
                series[name][k] = np.broadcast_to(values[name], (nsim,))[:keep]
            coordinates.append(plant.coordinates()[:keep])
        if k < n_steps:
            angle, rate = plant.step(torque)
            for i, message in plant.failures().items():
                if not failed[i]:
                    status[i], failed[i] = message, True
            angle, rate = np.where(failed, 0.0, angle), np.where(failed, 0.0, rate)
    result = metrics.result()
    for values in result.values():
        if values.dtype.kind == "f":
            values[failed] = np.nan
    return BatchOutcome(result, status, series, np.array(coordinates))
