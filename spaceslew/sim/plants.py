"""The two plants behind one small protocol: MuJoCo (through dm_control) and modal.

A plant is built for one scenario's initial condition and target, then driven one
control period at a time with a torque held constant over the period (zero-order hold):

- :class:`MujocoPlant` drives a dm_control ``Environment`` of
  :class:`~spaceslew.sim.task.SlewTask`:
  the closed loop really goes through ``env.step``; the measurement handed to the
  controller is read from the environment's observation (hub sensors only).
- :class:`ModalReferencePlant` integrates the paper's truncated modal model
  (:class:`~spaceslew.reference.modal_plant.ModalPlant`, exact ZOH or RK4).

Both also expose what a result records but a controller must not see (elastic energy,
tip deflection, wheel speed, generalised coordinates). The hardware between the law and
the dynamics, the reaction wheel's drive (:mod:`spaceslew.sim.actuator`) and the sensors
(:mod:`spaceslew.sim.sensors`), is one :class:`~spaceslew.sim.hardware.HardwareWrapper`
composed around the dynamics, which take only the structure they contain: the modal
plants step through it (it also follows the wheel they do not have), MuJoCo through the
task's hooks (``before_step``, the observation). With non-ideal sensors :meth:`sample`
carries the true hub state beside the measurement; ideal parts build nothing. The
plants are built by name (:mod:`spaceslew.sim.plant_registry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

import numpy as np
from dm_control.rl.control import PhysicsError

from spaceslew.control.base import Measurement, Target
from spaceslew.errors import SimulationError
from spaceslew.models.projection import MujocoModalProjection
from spaceslew.params import (
    IDEAL_HARDWARE,
    ActuatorParams,
    SensorParams,
    SpacecraftParams,
    StructureParams,
)
from spaceslew.reference.modal import DEFAULT_N_MODES, ModalModel, build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.reference.projection import modal_to_basis
from spaceslew.reference.rk4 import rk4_substeps
from spaceslew.reference.rotating import RotatingModalPlant, build_rotating_model
from spaceslew.sim.hardware import HardwareWrapper, run_hardware
from spaceslew.sim.plant_registry import modal_substeps
from spaceslew.sim.sensors import sensor_model
from spaceslew.sim.task import SlewTask, make_environment


@dataclass(frozen=True)
class PlantSample:
    """What a result records at a sample besides the measurement (not for controllers)."""

    elastic_energy: float  # J
    tip_deflection: float  # m, appendage 0, elastic part in the hub frame
    coordinates: np.ndarray  # qpos (MuJoCo) or eta (modal)
    wheel_speed: float  # rad/s, the reaction wheel relative to its body
    hub: tuple[float, float] | None = None  # true (angle rad, rate rad/s) when the
    # measurement is not the truth (non-ideal sensors); None: the measurement is


class Plant(Protocol):
    """A simulated spacecraft driven by a hub torque, one control period at a time."""

    name: str
    coordinate_name: str
    control_dt: float  # s
    timestep: float  # s, the integrator's own step
    n_segments: int | None
    calibration: dict | None  # the MuJoCo springs' calibration provenance, or None

    def reset(self) -> Measurement: ...
    def step(self, torque: float) -> Measurement:
        """One control period of the torque command ``torque`` (N*m) through the drive."""
        ...

    def applied_torque(self, command: float) -> float:
        """N*m, the torque :meth:`step` would apply over the next period for ``command``
        (the command itself with the ideal actuator); changes nothing."""
        ...

    def time(self) -> float: ...
    def sample(self) -> PlantSample: ...
    def modal_state(self, basis: ModalModel | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(eta, eta_dot) in ``basis``'s modes (default: the plant's own spacecraft's
        modal model); privileged information, for the LQR baseline only."""
        ...


def _initial_hub_state(target: Target, e0: float, e_dot0: float) -> tuple[float, float]:
    angle, rate, _ = target.state(0.0)
    return angle + e0, rate + e_dot0


M = TypeVar("M")


def checked_measurement(measurement: M, time_s: float) -> M:
    """``measurement`` (a dataclass of floats) if every field is finite, else
    :class:`~spaceslew.errors.SimulationError` naming the state and the time (s)."""
    values = vars(measurement)  # the fields, uncopied: this runs every control step
    if not all(math.isfinite(value) for value in values.values()):
        state = ", ".join(f"{name} {value}" for name, value in values.items())
        raise SimulationError(
            f"non-finite state at t = {time_s:.6g} s: {state} (the simulation diverged)"
        )
    return measurement


def step_environment(env: Any, action: np.ndarray, time_s: float) -> Any:
    """``env.step(action)``, with MuJoCo's invalid-state report as a SimulationError."""
    try:
        return env.step(action)
    except PhysicsError as exc:
        raise SimulationError(
            f"MuJoCo reported an invalid state at t = {time_s:.6g} s: {exc}"
        ) from None


class MujocoPlant:
    """The MuJoCo spacecraft, stepped through a dm_control Environment."""

    name = "mujoco"
    coordinate_name = "qpos"

    def __init__(
        self,
        params: SpacecraftParams,
        target: Target,
        initial_error: float,
        initial_error_rate: float,
        control_dt: float,
        n_segments: int | None = None,
        calibration: str | None = None,
        actuator: ActuatorParams = IDEAL_HARDWARE.actuator,
        structure: StructureParams = IDEAL_HARDWARE.structure,
        sensors: SensorParams = IDEAL_HARDWARE.sensors,
    ) -> None:
        self.sensors = sensor_model(sensors, control_dt)
        task = SlewTask(
            target, initial_error, initial_error_rate, actuator=actuator, sensors=self.sensors
        )
        self._task = task
        # The episode length is the simulate loop's business: an infinite time limit
        # keeps dm_control from silently resetting the episode mid-run.
        self.env = make_environment(
            task,
            params,
            n_segments,
            time_limit=math.inf,
            control_dt=control_dt,
            calibration=calibration,
            structure=structure,
        )
        self.physics = self.env.physics
        self.control_dt = control_dt
        self.timestep = float(self.physics.timestep())
        self.n_segments = self.physics.n_segments
        self.n_dof = int(self.physics.model.nv)
        self.calibration = self.physics.calibration
        self._params = params
        self._projection: MujocoModalProjection | None = None

    def _measure(self, observation: dict) -> Measurement:
        if self.sensors is not None:
            checked_measurement(self._true_hub(), self.time())
        m = Measurement(float(observation["hub_angle"][0]), float(observation["hub_rate"][0]))
        return checked_measurement(m, self.time())

    def _true_hub(self) -> Measurement:
        return Measurement(self.physics.hub_angle(), self.physics.hub_rate())

    def reset(self) -> Measurement:
        return self._measure(self.env.reset().observation)

    def step(self, torque: float) -> Measurement:
        timestep = step_environment(self.env, np.array([torque]), self.time())
        return self._measure(timestep.observation)

    def applied_torque(self, command: float) -> float:
        return self._task.applied_torque(command, self.physics)

    def time(self) -> float:
        return float(self.physics.time())

    def sample(self) -> PlantSample:
        physics = self.physics
        hub = None if self.sensors is None else (physics.hub_angle(), physics.hub_rate())
        return PlantSample(
            physics.elastic_energy(),
            float(physics.tip_deflections()[0]),
            physics.generalised_coordinates(),
            physics.wheel_speed(),
            hub,
        )

    def modal_state(self, basis: ModalModel | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(eta, eta_dot): qpos and qvel projected on ``basis``'s modes
        (:mod:`spaceslew.reference.projection`; default basis: this spacecraft's modal model)."""
        projection = self._projection
        if projection is None or (basis is not None and basis is not projection.basis):
            basis = build_modal_model(self._params) if basis is None else basis
            projection = self._projection = MujocoModalProjection(self.physics.model.ptr, basis)
        return projection(self.physics.data.qpos, self.physics.data.qvel)


class ModalAdapter:
    """The closed-loop face of an integrator of modal coordinates (linear or rotating).

    ``integrator`` offers reset(angle, rate), step(torque), and the properties time,
    hub_angle, hub_rate, elastic_energy, tip_deflection, eta, eta_dot; ``modes`` is the
    modal model its eta refer to. Each control period runs ``substeps`` integrator steps
    of the torque ``hardware`` puts on the hub for the command
    (:class:`~spaceslew.sim.hardware.HardwareWrapper`: the drive, the wheel the modal
    model does not have, the sensors the measurement goes through).
    """

    coordinate_name = "eta"
    n_segments: int | None = None  # no segments: a modal model
    calibration: dict | None = None  # no springs to calibrate

    def __init__(
        self,
        integrator: Any,
        modes: ModalModel,
        control_dt: float,
        substeps: int,
        initial: tuple[float, float],
        hardware: HardwareWrapper,
    ) -> None:
        self._plant = integrator
        self._hardware = hardware
        self._modes = modes
        self.control_dt = control_dt
        self._substeps = substeps
        self.timestep = control_dt / substeps
        self._initial = initial

    @property
    def plant(self) -> Any:
        """The underlying integrator (for studies that read more than the protocol)."""
        return self._plant

    @property
    def sensors(self) -> Any:
        """The sensor model the measurement goes through (None: the true state)."""
        return self._hardware.sensors

    def _measure(self, first: bool = False) -> Measurement:
        """The hub measurement: the checked true state through the sensors (their reset
        when ``first``)."""
        m = checked_measurement(
            Measurement(self._plant.hub_angle, self._plant.hub_rate), self.time()
        )
        self._hub_rate = m.rate  # rad/s, the true rate, for the wheel's relative speed
        sensed = self._hardware.sense(m.angle, m.rate, first)
        if self.sensors is None:
            return m
        return checked_measurement(Measurement(*sensed), self.time())

    def reset(self) -> Measurement:
        self._plant.reset(*self._initial)
        self._hardware.reset(self._initial[1])
        return self._measure(first=True)

    def step(self, torque: float) -> Measurement:
        hardware = self._hardware
        torque = hardware.on_hub(hardware.motor(torque, self.wheel_speed()))
        for _ in range(self._substeps):
            self._plant.step(torque)
        hardware.advance_wheel(torque)
        return self._measure()

    def applied_torque(self, command: float) -> float:
        return self._hardware.preview(command, self.wheel_speed())

    def wheel_speed(self) -> float:
        """rad/s, the reaction wheel's speed relative to the hub."""
        return self._hardware.wheel_speed(self._hub_rate)

    def time(self) -> float:
        return float(self._plant.time)

    def sample(self) -> PlantSample:
        p = self._plant
        hub = None if self.sensors is None else self._hardware.truth
        return PlantSample(
            float(p.elastic_energy), float(p.tip_deflection), p.eta, self.wheel_speed(), hub
        )

    def modal_state(self, basis: ModalModel | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(eta, eta_dot) of the integrated modes, or in ``basis``'s modes if given."""
        basis = self._modes if basis is None else basis
        return modal_to_basis(self._modes, basis, self._plant.eta, self._plant.eta_dot)


class ModalReferencePlant(ModalAdapter):
    """The paper's truncated modal model (eqs 1-5), the reference for cross-validation."""

    name = "modal"

    def __init__(
        self,
        params: SpacecraftParams,
        target: Target,
        initial_error: float,
        initial_error_rate: float,
        control_dt: float,
        method: str = "zoh",
        n_modes: int = DEFAULT_N_MODES,
        actuator: ActuatorParams = IDEAL_HARDWARE.actuator,
        structure: StructureParams = IDEAL_HARDWARE.structure,
        sensors: SensorParams = IDEAL_HARDWARE.sensors,
    ) -> None:
        self.model = build_modal_model(params, n_modes=n_modes)
        substeps = modal_substeps(float(self.model.omega[-1]), control_dt, method)
        integrator = ModalPlant(self.model, control_dt / substeps, method, structure)
        initial = _initial_hub_state(target, initial_error, initial_error_rate)
        hardware = run_hardware(params, actuator, sensors, control_dt, track_wheel=True)
        super().__init__(integrator, self.model, control_dt, substeps, initial, hardware)


class RotatingReferencePlant(ModalAdapter):
    """The rotating modal model as a closed-loop plant (:class:`spaceslew.sim.plants.Plant`).

    RK4 substeps per control period: at least
    :data:`spaceslew.reference.rk4.RK4_STEPS_PER_MIN_PERIOD` per period of the highest
    retained (non-rotating) mode.
    """

    name = "modal-rotating"

    def __init__(
        self,
        params: SpacecraftParams,
        target: Target,
        initial_error: float,
        initial_error_rate: float,
        control_dt: float,
        n_modes: int = DEFAULT_N_MODES,
        actuator: ActuatorParams = IDEAL_HARDWARE.actuator,
        structure: StructureParams = IDEAL_HARDWARE.structure,
        sensors: SensorParams = IDEAL_HARDWARE.sensors,
    ) -> None:
        self.model = build_rotating_model(params, n_modes=n_modes)
        substeps = rk4_substeps(float(self.model.base.omega[-1]), control_dt)
        integrator = RotatingModalPlant(self.model, control_dt / substeps, structure)
        initial = _initial_hub_state(target, initial_error, initial_error_rate)
        hardware = run_hardware(params, actuator, sensors, control_dt, track_wheel=True)
        super().__init__(integrator, self.model.base, control_dt, substeps, initial, hardware)
