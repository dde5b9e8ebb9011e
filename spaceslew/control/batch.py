"""A batch of runs for every registered law: :func:`build_batch_controller`.

A batch controller has the :class:`~spaceslew.control.base.Controller` interface with
``(nsim,)`` arrays in place of floats: ``plan(t0, measurement, target)`` with the runs'
measurements and targets as arrays, then ``controller(t, measurement) -> (nsim,)``
torques. How a law gets there is its registry entry's ``batch`` kind
(:mod:`spaceslew.control.registry`):

* ``"arrays"``: the law itself, built once with each run's design values (I, u0) and
  numeric settings as arrays where they differ between runs (the same object that runs
  one run with floats; :mod:`spaceslew.control.arrays`);
* ``"shared-design"``: the same, built once per distinct design spacecraft (and value of
  the settings it cannot take per run: all but ``Law.per_run_settings``); several such
  groups make a :class:`GroupedBatch`;
* ``"looped"`` (a user's law without an array form): :class:`LoopedBatch`, one scalar
  controller per run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.control.base import (
    Controller,
    Measurement,
    ModalMeasurement,
    Target,
)
from spaceslew.control.design_estimator import design_estimator
from spaceslew.control.registry import IDEAL_SENSORS, build_controller, law_entry
from spaceslew.errors import NotAtRestError, ParameterError
from spaceslew.params import SensorParams, SpacecraftParams
from spaceslew.params.hardware import per_run

__all__ = [
    "BatchDesign",
    "GroupedBatch",
    "LoopedBatch",
    "build_batch_controller",
    "estimated_hub",
    "is_number",
    "merged_settings",
    "run_of",
]


@dataclass(frozen=True)
class BatchDesign:
    """The design values an ``"arrays"`` law reads, one per run.

    Attributes:
        total_inertia: kg*m^2, (nsim,), each run's design I.
        max_torque: N*m, (nsim,), each run's design u0.
    """

    total_inertia: np.ndarray
    max_torque: np.ndarray


def is_number(value: Any) -> bool:
    """Whether ``value`` is an int or a float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def merged_settings(settings: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One settings mapping for a batch: a key's value where every run has the same, an
    ``(nsim,)`` float array where the runs' numbers differ.

    Raises:
        ParameterError: runs with different keys, or a non-numeric setting that differs.
    """
    keys = set(settings[0])
    merged: dict[str, Any] = {}
    for i, run in enumerate(settings):
        if set(run) != keys:
            raise ParameterError(
                f"batch run {i} has settings {sorted(run)}, run 0 has {sorted(keys)}: every "
                "run of a batch needs the same keys"
            )
    for key in sorted(keys):
        values = [run[key] for run in settings]
        if all(value == values[0] for value in values):
            merged[key] = values[0]
        elif all(is_number(value) for value in values):
            merged[key] = np.array(values, dtype=float)
        else:
            raise ParameterError(
                f"setting {key!r} differs between the runs of a batch and is not a number: "
                f"{sorted(set(map(repr, values)))}"
            )
    return merged


def build_batch_controller(
    law: str,
    designs: Sequence[SpacecraftParams],
    settings: Sequence[Mapping[str, Any]],
    control_dt: float,
    sensors: SensorParams | Sequence[SensorParams] = IDEAL_SENSORS,
) -> Any:
    """The controller ``law`` for a batch of ``len(designs)`` runs, run ``i`` designed on
    ``designs[i]`` with ``settings[i]``, sampled every ``control_dt`` s, reading
    ``sensors`` (every run's, or one per run; default ideal).

    Raises:
        ParameterError: unknown law, a setting it does not take, mismatched lengths.
    """
    if len(designs) != len(settings) or not designs:
        raise ParameterError(
            f"a batch needs one design and one settings mapping per run (>= 1), got "
            f"{len(designs)} and {len(settings)}"
        )
    for run in settings:
        law_entry(law, run)
    merged_settings(settings)  # refuses runs with different keys or differing strings
    flown = per_run(sensors, len(designs))
    entry = law_entry(law)
    if entry.batch == "looped":
        return _looped(law, designs, settings, flown, control_dt)
    groups = [list(range(len(designs)))]
    if entry.batch == "shared-design":
        groups = _design_groups(entry, designs, settings)
    built = [(rows, _native(entry, rows, designs, settings, flown, control_dt)) for rows in groups]
    return built[0][1] if len(built) == 1 else GroupedBatch(len(designs), built)


def _design_groups(
    entry: Any, designs: Sequence[SpacecraftParams], settings: Sequence[Mapping[str, Any]]
) -> list[list[int]]:
    """The runs of a ``"shared-design"`` law split by design spacecraft and by the
    settings it cannot take per run (all but ``entry.per_run_settings``), in run order."""
    groups: list[tuple[Any, dict[str, Any], list[int]]] = []
    for i, (design, run) in enumerate(zip(designs, settings, strict=True)):
        shared = {k: v for k, v in run.items() if k not in entry.per_run_settings}
        for key_design, key_shared, rows in groups:
            if key_design == design and key_shared == shared:
                rows.append(i)
                break
        else:
            groups.append((design, shared, [i]))
    return [rows for _, _, rows in groups]


def _native(
    entry: Any,
    rows: Sequence[int],
    designs: Sequence[SpacecraftParams],
    settings: Sequence[Mapping[str, Any]],
    sensors: Sequence[SensorParams],
    control_dt: float,
) -> Any:
    """The law itself on the runs ``rows``: one design (or each run's I and u0 as
    arrays), the settings merged, the sensors shared or one per run."""
    chosen = [designs[i] for i in rows]
    design: Any = chosen[0]
    if any(d != chosen[0] for d in chosen):
        design = BatchDesign(
            np.array([d.total_inertia for d in chosen]), np.array([d.max_torque for d in chosen])
        )
    flown = [sensors[i] for i in rows]
    shared = flown[0] if all(f == flown[0] for f in flown) else flown
    merged = merged_settings([settings[i] for i in rows])
    return entry.builder(design, merged, control_dt, shared)


def _looped(
    law: str,
    designs: Sequence[SpacecraftParams],
    settings: Sequence[Mapping[str, Any]],
    sensors: Sequence[SensorParams],
    control_dt: float,
) -> LoopedBatch:
    """One scalar controller per run; a rest-to-rest law on one design with sensors that
    are not ideal shares one batched design estimator (one update a step for every run)."""
    shared = all(d == designs[0] for d in designs) and law_entry(law).rest_to_rest
    if not shared or all(s.is_ideal for s in sensors):
        runs = zip(designs, settings, sensors, strict=True)
        return LoopedBatch([build_controller(law, d, s, control_dt, f) for d, s, f in runs])
    estimator = design_estimator(designs[0], sensors, control_dt)
    sigma = np.broadcast_to(estimator.channels.rest_rate_sigma, (len(designs),))
    controllers = [
        build_controller(law, d, s, control_dt) for d, s in zip(designs, settings, strict=True)
    ]
    for controller, rate_sigma in zip(controllers, sigma, strict=True):
        controller.rest_rate_sigma = float(rate_sigma)  # type: ignore[attr-defined]
    return LoopedBatch(controllers, estimator)


def _item(value: Any, i: int) -> Any:
    """Run ``i``'s value of a batch field (a float is every run's)."""
    if isinstance(value, np.ndarray):
        return value[i] if value.ndim == 1 else tuple(float(v) for v in value[i])
    return value


def run_of(measurement: Measurement, i: int) -> Measurement:
    """Run ``i``'s measurement of a batch measurement (floats; modal rows as tuples)."""
    angle, rate = float(_item(measurement.angle, i)), float(_item(measurement.rate, i))
    if isinstance(measurement, ModalMeasurement):
        return ModalMeasurement(
            angle, rate, _item(measurement.eta, i), _item(measurement.eta_dot, i)
        )
    return Measurement(angle, rate)


def _target_of(target: Target, i: int) -> Target:
    return Target(
        float(_item(target.angle, i)),
        float(_item(target.rate, i)),
        float(_item(target.acceleration, i)),
    )


class LoopedBatch:
    """One scalar controller per run behind the batch interface (a Python loop over runs).

    ``settings()`` is run 0's. With ``estimator`` (a batched
    :class:`~spaceslew.control.estimator.HubEstimator` of every run, for rest-to-rest
    laws): it is reset at rest at :meth:`plan`, each run plans from its estimated angle
    (and its measured rate, for the start test), and it is updated at every call.
    """

    def __init__(self, controllers: Sequence[Controller], estimator: Any = None) -> None:
        self.controllers = list(controllers)
        self.estimator = estimator
        self._last: Any = 0.0
        self.name = self.controllers[0].name
        self.needs_modal_state = self.controllers[0].needs_modal_state
        #: Runs whose law refused to start on what it measured (index -> why); they
        #: get no torque, and the batch loop reports them failed.
        self.failures: dict[int, str] = {}

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        self.failures = {}
        if self.estimator is not None:
            start = float(np.max(t0))
            self.estimator.reset(start, measurement, at_rest=True)
            self._last = 0.0
            measurement = Measurement(self.estimator.estimate[0], measurement.rate)
        for i, controller in enumerate(self.controllers):
            try:
                controller.plan(float(_item(t0, i)), run_of(measurement, i), _target_of(target, i))
            except NotAtRestError as refusal:
                self.failures[i] = str(refusal)

    def __call__(self, t: float, measurement: Measurement) -> np.ndarray:
        if self.estimator is not None:
            self.estimator.update(t, measurement, self._last)
        self._last = np.array(
            [
                0.0
                if i in self.failures
                else float(controller(float(_item(t, i)), run_of(measurement, i)))
                for i, controller in enumerate(self.controllers)
            ]
        )
        return self._last

    def settings(self) -> dict[str, float | str | bool]:
        return self.controllers[0].settings()


def _rows_of(value: Any, rows: np.ndarray) -> Any:
    """The runs ``rows`` of a batch field (a float is every run's)."""
    return value[rows] if isinstance(value, np.ndarray) and value.ndim else value


def rows_of(measurement: Measurement, rows: np.ndarray) -> Measurement:
    """The runs ``rows`` of a batch measurement."""
    angle, rate = _rows_of(measurement.angle, rows), _rows_of(measurement.rate, rows)
    if isinstance(measurement, ModalMeasurement):
        eta, eta_dot = _rows_of(measurement.eta, rows), _rows_of(measurement.eta_dot, rows)
        return ModalMeasurement(angle, rate, eta, eta_dot)
    return Measurement(angle, rate)


class GroupedBatch:
    """A ``"shared-design"`` law on runs of several design spacecraft (or shared settings):
    one controller of the law per group of runs, each on its runs' ``(g,)`` arrays.

    ``failures`` gathers the groups' refusals by batch index; ``settings()`` is the first
    group's.
    """

    def __init__(self, nsim: int, groups: Sequence[tuple[Sequence[int], Any]]) -> None:
        self.nsim = nsim
        self.groups = [(np.asarray(rows, dtype=np.intp), law) for rows, law in groups]
        first = self.groups[0][1]
        self.name, self.needs_modal_state = first.name, first.needs_modal_state
        self.failures: dict[int, str] = {}

    def plan(self, t0: Any, measurement: Measurement, target: Target) -> None:
        self.failures = {}
        for rows, law in self.groups:
            fields = (target.angle, target.rate, target.acceleration)
            group_target = Target(*(_rows_of(value, rows) for value in fields))
            law.plan(_rows_of(t0, rows), rows_of(measurement, rows), group_target)
            for i, why in getattr(law, "failures", {}).items():
                self.failures[int(rows[i])] = why

    def __call__(self, t: Any, measurement: Measurement) -> np.ndarray:
        torque = np.zeros(self.nsim)
        for rows, law in self.groups:
            torque[rows] = law(_rows_of(t, rows), rows_of(measurement, rows))
        return torque

    def estimated_hub(self, measurement: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """(rad, rad/s), ``(nsim,)``: each group's :func:`estimated_hub`."""
        angle, rate = np.zeros(self.nsim), np.zeros(self.nsim)
        for rows, law in self.groups:
            angle[rows], rate[rows] = estimated_hub(law, rows_of(measurement, rows))
        return angle, rate

    def settings(self) -> dict[str, float | str | bool]:
        return self.groups[0][1].settings()  # type: ignore[no-any-return]


def estimated_hub(controller: Any, measurement: Measurement) -> tuple[Any, Any]:
    """(rad, rad/s): the hub state ``controller`` holds after its call on ``measurement``:
    its estimator's estimate, or ``measurement``'s for a law without one (or not started);
    of a :class:`LoopedBatch` or a :class:`GroupedBatch`, each run's, as ``(nsim,)``
    arrays."""
    if isinstance(controller, GroupedBatch):
        return controller.estimated_hub(measurement)
    if isinstance(controller, LoopedBatch) and controller.estimator is None:
        runs = [
            estimated_hub(c, run_of(measurement, i)) for i, c in enumerate(controller.controllers)
        ]
        return np.array([a for a, _ in runs]), np.array([r for _, r in runs])
    estimator = getattr(controller, "estimator", None)
    if estimator is None or not estimator.started:
        return measurement.angle, measurement.rate
    return estimator.estimate  # type: ignore[no-any-return]
