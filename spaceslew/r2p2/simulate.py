"""The two-body closed loop: ``run(R2P2Scenario)`` -> :class:`R2P2Result`.

At every control step k (``t_k = k * control_dt``) the :class:`TwoBodySlew` controller is
called with the rigid-body measurement of both bodies and the joint
(:class:`~spaceslew.control.multibody.TwoBodyMeasurement`), its command
``(U_A, U_B, F_y)`` is recorded and held over ``[t_k, t_k+1)`` (zero-order hold). Sample
0 is the initial state; the last sample's command is not simulated (as
:mod:`spaceslew.sim.loop`).

Plants: :mod:`spaceslew.r2p2.plants`; the result: :mod:`spaceslew.r2p2.results`. The
loop, the control-step count and the recorded discretisation are those of
:mod:`spaceslew.sim.loop`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from spaceslew.control.multibody import Actuators, TwoBodyMeasurement, TwoBodySlew, physical_limits
from spaceslew.control.rigid import rest_to_rest_time
from spaceslew.errors import ParameterError, SimulationError
from spaceslew.models.segments import R2P2_DEFAULT_N_SEGMENTS
from spaceslew.models.two_body import r2p2_beam
from spaceslew.r2p2.plants import TwoBodyPlant, build_plant
from spaceslew.r2p2.results import COMMAND_SERIES, EXTRA_SERIES, R2P2Result
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.sim.cost import chain_cost, check_cost, plant_cost, wall_limit_s
from spaceslew.sim.loop import (
    check_control_period,
    check_sampled_stability,
    closed_loop,
    control_steps,
    discretisation,
    package_versions,
    progress_reporter,
)
from spaceslew.sim.plants import PlantSample
from spaceslew.sim.results import SERIES
from spaceslew.sim.scenario import DURATION_FACTOR, DURATION_MARGIN_S
from spaceslew.sim.sensors import sensor_model

__all__ = ["default_duration", "rigid_time", "run", "slew"]


def slew(
    plant: TwoBodyPlant,
    controller: TwoBodySlew,
    target_angle: float,
    duration: float,
    allow_unstable: bool = False,
    on_progress: Callable[[float], None] | None = None,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Run the closed loop for ``duration`` s; return the series and the coordinates
    (a profile unstable at the control period refused unless ``allow_unstable``;
    ``on_progress``: told the fraction done, :func:`~spaceslew.sim.loop.closed_loop`)."""
    n_steps = control_steps(duration, plant.control_dt)
    series = {name: np.empty(n_steps + 1) for name in (*SERIES, *EXTRA_SERIES)}

    def begin(t0: float, measurement: TwoBodyMeasurement) -> None:
        controller.plan(t0, measurement, target_angle)
        check_sampled_stability(controller, plant.control_dt, allow_unstable)

    def decide(t: float, measurement: TwoBodyMeasurement) -> Actuators:
        command = controller(t, measurement)
        if not all(math.isfinite(v) for v in command):
            raise SimulationError(f"controller {controller.name!r} gave {command} at t = {t} s")
        return command

    def record(
        k: int, t: float, m: TwoBodyMeasurement, command: Actuators, sample: PlantSample
    ) -> None:
        _record(series, k, t, m, command, plant.applied(command), target_angle, sample)

    return series, closed_loop(plant, n_steps, begin, decide, record, on_progress=on_progress)


def _record(
    series: dict[str, np.ndarray],
    k: int,
    t: float,
    m: TwoBodyMeasurement,
    command: Actuators,
    applied: Actuators,
    target_angle: float,
    sample: PlantSample,
) -> None:
    angle, rate = (m.theta_b, m.rate_b) if sample.hub is None else sample.hub  # the truth
    values = {
        "t": t,
        "hub_angle": angle,
        "hub_rate": rate,
        "error": angle - target_angle,
        "error_rate": rate,
        "target_angle": target_angle,
        "torque": applied.U_B,  # what B's motor applies over the period
        "torque_command": command.U_B,
        "wheel_speed": sample.wheel_speed,  # A's wheel relative to A
        "elastic_energy": sample.elastic_energy,
        "tip_deflection": sample.tip_deflection,
        "measured_angle": m.theta_b,  # what the law saw of B
        "measured_rate": m.rate_b,
        "estimated_angle": m.theta_b,  # its law reads the sensors
        "estimated_rate": m.rate_b,
        "theta_a": m.theta_a,
        "rate_a": m.rate_a,
        "phi": m.phi,
        "lateral_y": m.y,
        **dict(zip(COMMAND_SERIES, command, strict=True)),
    }
    for name, value in values.items():
        series[name][k] = value


def rigid_time(scenario: R2P2Scenario, controller: TwoBodySlew | None = None) -> float:
    """s, eq (10) ``2 sqrt(I_eff |angle| / u0)`` with the scenario's equivalent inertia and
    saturating limit: the rigid minimum time under the scenario's ratios."""
    controller = controller or scenario.controller()
    u0 = float(controller.settings()["max_torque"])
    return rest_to_rest_time(scenario.angle, controller.inertia, u0)


def default_duration(scenario: R2P2Scenario, controller: TwoBodySlew | None = None) -> float:
    """s, ``DURATION_FACTOR t_rigid + DURATION_MARGIN_S`` (:func:`rigid_time`)."""
    return DURATION_FACTOR * rigid_time(scenario, controller) + DURATION_MARGIN_S


def run(scenario: R2P2Scenario, progress: bool | Callable[[float], None] = False) -> R2P2Result:
    """Run one two-body scenario end to end and return its result (``progress`` as for
    :func:`spaceslew.sim.simulate.run`).

    Refused before the first step if the control period cannot resolve the manoeuvre or
    the run is too costly (:mod:`spaceslew.sim.cost`; ``scenario.force`` lifts the
    wall-time limit), and once planned if the profile is unstable at the control period.
    """
    controller = scenario.controller()
    duration = scenario.duration or default_duration(scenario, controller)
    t_rigid = rigid_time(scenario, controller)
    check_control_period(scenario.control_dt, t_rigid)
    check_sample_periods(scenario, t_rigid)
    n_steps = control_steps(duration, scenario.control_dt)
    wall_limit = wall_limit_s(scenario.force)
    if scenario.plant == "mujoco":
        params, n_segments = scenario.params, scenario.n_segments or R2P2_DEFAULT_N_SEGMENTS
        cost = chain_cost(
            n_steps, scenario.control_dt, params.n_appendages_b, n_segments, r2p2_beam(params)
        )
        check_cost(cost, wall_limit)  # before a costly build
    plant = build_plant(scenario)
    check_cost(plant_cost(plant, n_steps), wall_limit)
    on_progress, close = progress_reporter(progress, duration, f"r2p2 ({plant.name})")
    try:
        series, coordinates = slew(
            plant, controller, scenario.angle, duration, scenario.allow_unstable, on_progress
        )
    finally:
        close()
    return R2P2Result(
        series, "qpos", coordinates, _metadata(scenario, plant, controller, duration)
    )


def check_sample_periods(scenario: R2P2Scenario, t_rigid: float) -> None:
    """Refuse B's sensors sampled too slowly for the manoeuvre (``t_rigid`` s): each
    sensor's period is held to the control period's rule, as a spacecraft's
    (:func:`spaceslew.sim.simulate.check_sample_period`), the key that set it named."""
    sensors = scenario.hardware.sensors
    sensor_model(sensors, scenario.control_dt)  # whole multiples of the control period
    for own, period in (
        ("attitude_sample_period", sensors.attitude_period_s),
        ("gyro_sample_period", sensors.gyro_period_s),
    ):
        if period > scenario.control_dt:
            try:
                check_control_period(period, t_rigid)
            except ParameterError as exc:
                key = sensors.period_key(own)
                raise ParameterError(f"[sensors] {key}, the law's own period: {exc}") from None


def _metadata(
    scenario: R2P2Scenario, plant: TwoBodyPlant, controller: TwoBodySlew, duration: float
) -> dict[str, Any]:
    limits = controller.limits
    u_b_share = abs(limits.U_B) / float(controller.settings()["max_torque"])
    return {
        "system": "r2p2",
        "plant": plant.name,
        "law": controller.name,
        "scenario": scenario.scenario,
        "controller_settings": controller.settings(),
        "r2p2": scenario.params.to_dict(),
        "hardware": scenario.hardware.to_dict(),
        **discretisation(plant, duration),
        "target": {"angle": scenario.angle, "rate": 0.0, "acceleration": 0.0},
        "initial": {"error": -scenario.angle, "error_rate": 0.0, "offset": scenario.offset},
        "limits": limits._asdict(),
        "physical_limits": physical_limits(scenario.params)._asdict(),
        "omega_n": controller.omega_n,
        "max_torque": abs(limits.U_B),
        "total_inertia": controller.inertia * u_b_share,
        "coordinate_joints": list(plant.coordinate_joints),
        "allow_unstable": scenario.allow_unstable,
        "versions": package_versions(),
    }
