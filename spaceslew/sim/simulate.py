"""One single-body slew: ``run(scenario)`` -> SlewResult, on the loop of :mod:`spaceslew.sim.loop`.

The controller is called with the plant's hub measurement at every control step.

A controller with ``needs_modal_state = True`` (the LQR baseline, the one law allowed
privileged information) receives a :class:`~spaceslew.control.base.ModalMeasurement`
instead: the hub measurement plus the plant's modal coordinates in the modes of the
controller's design model (:mod:`spaceslew.models.projection`,
:mod:`spaceslew.reference.projection`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from spaceslew.control.base import Controller, Measurement, ModalMeasurement, Target
from spaceslew.control.registry import build_controller
from spaceslew.control.rigid import minimum_time
from spaceslew.errors import SimulationError
from spaceslew.reference.modal import ModalModel, build_modal_model
from spaceslew.sim.loop import closed_loop, control_steps, discretisation, package_versions
from spaceslew.sim.plants import (
    ModalReferencePlant,
    MujocoPlant,
    Plant,
    PlantSample,
    RotatingReferencePlant,
)
from spaceslew.sim.results import SERIES, SlewResult
from spaceslew.sim.scenario import DURATION_FACTOR, DURATION_MARGIN_S, Scenario


def slew(
    plant: Plant,
    controller: Controller,
    target: Target,
    duration: float,
    modal_basis: ModalModel | None = None,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Run the closed loop for ``duration`` s; return the series and coordinates.

    ``modal_basis``: the modes in which a controller that ``needs_modal_state`` gets the
    plant's modal coordinates (default: the plant's own spacecraft's modal model).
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
        for name, value in (
            ("t", t),
            ("hub_angle", m.angle),
            ("hub_rate", m.rate),
            ("error", m.angle - target_angle),
            ("error_rate", m.rate - target_rate),
            ("target_angle", target_angle),
            ("torque", torque),
            ("elastic_energy", sample.elastic_energy),
            ("tip_deflection", sample.tip_deflection),
        ):
            series[name][k] = value

    def begin(t0: float, measurement: Measurement) -> None:
        controller.plan(t0, measurement, target)

    return series, closed_loop(plant, n_steps, begin, decide, record, observe)


def default_duration(scenario: Scenario) -> float:
    """s, DURATION_FACTOR * t_rigid + DURATION_MARGIN_S (long enough to show settling)."""
    design = scenario.design_params
    t_rigid = minimum_time(
        scenario.initial_error,
        scenario.initial_error_rate,
        design.total_inertia,
        design.max_torque,
    )
    return DURATION_FACTOR * t_rigid + DURATION_MARGIN_S


def build_plant(scenario: Scenario, target: Target) -> Plant:
    args = (
        scenario.spacecraft,
        target,
        scenario.initial_error,
        scenario.initial_error_rate,
        scenario.control_dt,
    )
    if scenario.plant == "mujoco":
        return MujocoPlant(*args, n_segments=scenario.n_segments, calibration=scenario.calibration)
    if scenario.plant == "modal-rotating":
        return RotatingReferencePlant(*args)
    return ModalReferencePlant(*args, method=scenario.modal_method)


def run(scenario: Scenario) -> SlewResult:
    """Run one scenario end to end and return its result."""
    target = Target(acceleration=scenario.target_acceleration)
    controller = build_controller(
        scenario.law, scenario.design_params, scenario.settings, scenario.control_dt
    )
    plant = build_plant(scenario, target)
    duration = scenario.duration or default_duration(scenario)
    basis = None
    if controller.needs_modal_state:
        basis = build_modal_model(scenario.design_params)  # the design model's modes
    series, coordinates = slew(plant, controller, target, duration, basis)
    return SlewResult(
        series,
        plant.coordinate_name,
        coordinates,
        _metadata(scenario, plant, controller, duration),
    )


def _metadata(
    scenario: Scenario, plant: Plant, controller: Controller, duration: float
) -> dict[str, Any]:
    return {
        "plant": plant.name,
        "law": scenario.law,
        "controller_settings": controller.settings(),
        "spacecraft": scenario.spacecraft.to_dict(),
        "design_spacecraft": scenario.design_params.to_dict(),
        **discretisation(plant, duration),
        "calibration": plant.calibration,
        "modal_method": scenario.modal_method if plant.name == "modal" else None,
        "target": {"angle": 0.0, "rate": 0.0, "acceleration": scenario.target_acceleration},
        "initial": {"error": scenario.initial_error, "error_rate": scenario.initial_error_rate},
        "max_torque": scenario.design_params.max_torque,
        "total_inertia": scenario.spacecraft.total_inertia,
        "versions": package_versions(),
    }
