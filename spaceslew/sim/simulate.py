"""One single-body slew: ``run(scenario)`` -> SlewResult, on the loop of :mod:`spaceslew.sim.loop`.

The controller is called with the plant's hub measurement at every control step (through
the sensors of :mod:`spaceslew.sim.sensors` when they are not ideal). The result records
the true hub state (``hub_angle``, ``hub_rate``, ``error``, ``error_rate``: what the
metrics judge), the measured one (``measured_angle``, ``measured_rate``) and the law's
estimate of it (``estimated_angle``, ``estimated_rate``: its estimator's, or the
measurement for a law without one).

A controller with ``needs_modal_state = True`` (the LQR baseline, the one law allowed
privileged information) receives a :class:`~spaceslew.control.base.ModalMeasurement`
instead: the hub measurement plus the plant's modal coordinates in the modes of the
controller's design model (:mod:`spaceslew.models.projection`,
:mod:`spaceslew.reference.projection`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from spaceslew.control.base import Controller, Measurement, ModalMeasurement, Target
from spaceslew.control.batch import estimated_hub
from spaceslew.control.registry import build_controller, law_entry
from spaceslew.control.rigid import minimum_time
from spaceslew.errors import ParameterError, SimulationError
from spaceslew.reference.modal import ModalModel, build_modal_model
from spaceslew.sim.cost import check_cost, plant_cost, wall_limit_s
from spaceslew.sim.loop import (
    check_control_period,
    check_sampled_stability,
    closed_loop,
    control_steps,
    discretisation,
    package_versions,
    progress_reporter,
)
from spaceslew.sim.plant_registry import build_plant, plant_entry
from spaceslew.sim.plants import Plant, PlantSample
from spaceslew.sim.results import SERIES, SlewResult, series_sample
from spaceslew.sim.scenario import DURATION_FACTOR, DURATION_MARGIN_S, Scenario


def slew(
    plant: Plant,
    controller: Controller,
    target: Target,
    duration: float,
    modal_basis: ModalModel | None = None,
    allow_unstable: bool = False,
    on_progress: Callable[[float], None] | None = None,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Run the closed loop for ``duration`` s; return the series and coordinates.

    ``modal_basis``: the modes in which a controller that ``needs_modal_state`` gets the
    plant's modal coordinates (default: the plant's own spacecraft's modal model).
    A law whose sampled form is unstable at the plant's control period is refused once
    planned, unless ``allow_unstable`` (:func:`spaceslew.sim.loop.check_sampled_stability`).
    ``on_progress``: told the fraction of the run done (:func:`~spaceslew.sim.loop.closed_loop`).
    """
    n_steps = control_steps(duration, plant.control_dt)
    series = {name: np.empty(n_steps + 1) for name in SERIES}

    def observe(measurement: Measurement) -> Measurement:
        if not controller.needs_modal_state:
            return measurement
        return ModalMeasurement.of(measurement, *plant.modal_state(modal_basis))

    def decide(t: float, measurement: Measurement) -> float:
        torque = float(controller(t, measurement))
        if not math.isfinite(torque):
            raise SimulationError(
                f"controller {controller.name!r} gave torque {torque} at t = {t} s"
            )
        return torque

    def record(k: int, t: float, m: Measurement, torque: float, sample: PlantSample) -> None:
        target_angle, target_rate, _ = target.state(t)
        hub = (m.angle, m.rate) if sample.hub is None else sample.hub  # the truth
        row = series_sample(
            t, hub, (target_angle, target_rate), torque, plant.applied_torque(torque),
            sample.elastic_energy, sample.tip_deflection, sample.wheel_speed,
            (m.angle, m.rate), estimated_hub(controller, m),
        )  # fmt: skip
        for name, value in row.items():
            series[name][k] = value

    def begin(t0: float, measurement: Measurement) -> None:
        controller.plan(t0, measurement, target)
        check_sampled_stability(controller, plant.control_dt, allow_unstable)

    return series, closed_loop(plant, n_steps, begin, decide, record, observe, on_progress)


def rigid_time(scenario: Scenario) -> float:
    """s, t_rigid of eq (10) for the scenario's initial error on its design spacecraft."""
    design = scenario.design_params
    return minimum_time(
        scenario.initial_error,
        scenario.initial_error_rate,
        design.total_inertia,
        design.max_torque,
    )


def default_duration(scenario: Scenario) -> float:
    """s, DURATION_FACTOR * t_rigid + DURATION_MARGIN_S (long enough to show settling)."""
    return DURATION_FACTOR * rigid_time(scenario) + DURATION_MARGIN_S


def run(scenario: Scenario, progress: bool | Callable[[float], None] = False) -> SlewResult:
    """Run one scenario end to end and return its result.

    ``progress``: ``True`` draws a bar of simulated time on stderr once the run has
    lasted 2 s; a callable is told the fraction done
    (:func:`~spaceslew.sim.loop.progress_reporter`).

    Raises:
        ParameterError: before the first step, if the run would take more physics steps
            or (estimated, unless ``scenario.force``) wall time than
            :mod:`spaceslew.sim.cost` allows, if the control period cannot resolve the
            manoeuvre, or if the sampled law is unstable at it (unless
            ``scenario.allow_unstable``).
    """
    duration, n_steps = check_before_build(scenario)
    target = scenario.target()
    controller = build_controller(
        scenario.law, scenario.design_params, scenario.settings, scenario.control_dt,
        scenario.hardware.sensors,
    )  # fmt: skip
    plant = build_plant(scenario, target)
    check_cost(plant_cost(plant, n_steps), wall_limit_s(scenario.force))
    basis = None
    if controller.needs_modal_state:
        basis = build_modal_model(scenario.design_params)  # the design model's modes
    on_progress, close = progress_reporter(progress, duration, f"slew ({plant.name})")
    try:
        series, coordinates = slew(
            plant, controller, target, duration, basis, scenario.allow_unstable, on_progress
        )
    finally:
        close()
    return SlewResult(
        series,
        plant_entry(plant.name).coordinate_name,
        coordinates,
        _metadata(scenario, plant, controller, duration),
    )


def check_before_build(scenario: Scenario) -> tuple[float, int]:
    """(duration s, control steps) of ``scenario``, checked before anything is built:
    a rest-to-rest law's start (:func:`check_rest_start`), the control period and the
    sensors' sample period against the manoeuvre (:func:`check_sample_period`), the
    control-step cap, and the plant's cost bound before it is built (its registry
    entry's ``structure_cost``: a fine MuJoCo model takes minutes to build).

    Raises:
        ParameterError: naming the rule the scenario breaks.
    """
    duration = scenario.duration or default_duration(scenario)
    check_rest_start(scenario)
    check_control_period(scenario.control_dt, rigid_time(scenario))
    check_sample_period(scenario)
    n_steps = control_steps(duration, scenario.control_dt)
    entry = plant_entry(scenario.plant)
    if entry.structure_cost is not None:
        options = {option: getattr(scenario, option) for option in entry.options}
        cost = entry.structure_cost(scenario.spacecraft, options, n_steps, scenario.control_dt)
        check_cost(cost, wall_limit_s(scenario.force))
    return duration, n_steps


def check_sample_period(scenario: Scenario) -> None:
    """Refuse sensors sampled too slowly for the manoeuvre: the law acts on each sample
    for a whole sample period, so each sensor's period is held to the control period's
    rule (the message names the key that set it)."""
    sensors = scenario.hardware.sensors
    for own, period in (
        ("attitude_sample_period", sensors.attitude_period_s),
        ("gyro_sample_period", sensors.gyro_period_s),
    ):
        key = sensors.period_key(own)
        if period > scenario.control_dt:
            try:
                check_control_period(period, rigid_time(scenario))
            except ParameterError as exc:
                raise ParameterError(f"[sensors] {key}, the law's own period: {exc}") from None


def check_rest_start(scenario: Scenario) -> None:
    """Refuse a rest-to-rest law (:attr:`~spaceslew.control.registry.Law.rest_to_rest`)
    on a scenario that does not start at rest: the law tells rest from a sensor's noise
    only to a tolerance (:func:`spaceslew.control.base.rest_rate`); the scenario knows."""
    if law_entry(scenario.law).rest_to_rest and scenario.initial_error_rate != 0.0:
        raise ParameterError(
            f"{scenario.law} is a rest-to-rest law: the initial error rate must be 0 rad/s, "
            f"got {scenario.initial_error_rate!r} rad/s"
        )


def check_sampled_law(scenario: Scenario) -> None:
    """Refuse ``scenario``'s law, planned at its start, if its sampled form is unstable at
    its control period (unless ``allow_unstable``): the check :func:`slew` makes, for
    callers that run the law another way (campaigns, batches).

    Only a law with a sampled-stability limit (``max_stable_step``) is planned.
    """
    controller = build_controller(
        scenario.law, scenario.design_params, scenario.settings, scenario.control_dt,
        scenario.hardware.sensors,
    )  # fmt: skip
    if getattr(controller, "max_stable_step", None) is None:
        return
    controller.plan(0.0, scenario.start(), scenario.target())
    check_sampled_stability(controller, scenario.control_dt, scenario.allow_unstable)


def _metadata(
    scenario: Scenario, plant: Plant, controller: Controller, duration: float
) -> dict[str, Any]:
    return {
        "plant": plant.name,
        "law": scenario.law,
        "controller_settings": controller.settings(),
        "spacecraft": scenario.spacecraft.to_dict(),
        "design_spacecraft": scenario.design_params.to_dict(),
        "hardware": scenario.hardware.to_dict(),
        **discretisation(plant, duration),
        "calibration": plant.calibration,
        "modal_method": (
            scenario.modal_method if "modal_method" in plant_entry(plant.name).options else None
        ),
        "allow_unstable": scenario.allow_unstable,
        "target": {"angle": 0.0, "rate": 0.0, "acceleration": scenario.target_acceleration},
        "initial": {"error": scenario.initial_error, "error_rate": scenario.initial_error_rate},
        "max_torque": scenario.design_params.max_torque,
        "total_inertia": scenario.spacecraft.total_inertia,
        "versions": package_versions(),
    }
