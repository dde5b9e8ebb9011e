"""The two-body plants behind one protocol, :class:`TwoBodyPlant`.

* :class:`MujocoTwoBodyPlant`: the R2P2 MuJoCo model (flexible appendages on B) stepped
  through the dm_control environment of :mod:`spaceslew.r2p2.task`; the measurement is
  read from the environment's observation.
* :class:`RigidTwoBodyPlant`: the nonlinear rigid two-body model of
  :mod:`spaceslew.reference.two_body` (B's appendages rigid, as the paper's eq 49),
  classical RK4 over each control period. Its elastic energy and tip deflection are 0 by
  construction; it is the reference the derived limits are exact on. It has no wheel:
  A's wheel (the MuJoCo model's spin inertia) is followed from U_A's impulses
  (:class:`~spaceslew.sim.actuator.WheelTracker`).

The ``wheel_speed`` both report is A's reaction wheel relative to A (B has no wheel).

Hardware (:mod:`spaceslew.r2p2.hardware`): both plants put the same three drives between
the law's command and the motors (MuJoCo in the task's ``before_step``, the rigid model in
its step, with A's wheel bearing friction on A and the wheel) and read B's attitude and
rate through the same sensor model (MuJoCo in the task's observation, the rigid model in
its measurement); :meth:`sample` then carries B's true angle and rate beside it.
:meth:`applied` is what the drives make of a command over the next period.

Both report through :class:`~spaceslew.sim.plants.PlantSample` and check their
measurements with :func:`~spaceslew.sim.plants.checked_measurement`, as the single-body
plants do.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from spaceslew.control.multibody import Actuators, TwoBodyMeasurement
from spaceslew.params import IDEAL_HARDWARE, Hardware, R2P2Params
from spaceslew.r2p2.hardware import build_drives, wheel_a_tracker
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.task import R2P2Task, make_r2p2_environment
from spaceslew.reference.two_body import COORDINATES, RigidTwoBody, simulate
from spaceslew.sim.plants import PlantSample, checked_measurement, step_environment
from spaceslew.sim.sensors import sensor_model

__all__ = [
    "RIGID_JOINTS",
    "MujocoTwoBodyPlant",
    "RigidTwoBodyPlant",
    "TipGauge",
    "TwoBodyPlant",
    "build_plant",
]

#: MuJoCo joints of the rigid model's coordinates (spaceslew.reference.two_body.COORDINATES).
RIGID_JOINTS = ("a_x", "a_y", "a_theta", "gimbal_y", "gimbal_phi")


class TwoBodyPlant(Protocol):
    """A simulated two-body system driven by (U_A, U_B, F_y), one control period at a time."""

    name: str
    control_dt: float  # s
    timestep: float  # s, the integrator's own step
    n_segments: int | None
    coordinate_joints: tuple[str, ...]  # MuJoCo joint of each stored coordinate

    def reset(self) -> TwoBodyMeasurement: ...
    def step(self, command: Actuators) -> TwoBodyMeasurement: ...
    def applied(self, command: Actuators) -> Actuators:
        """The actuators :meth:`step` would apply over the next period (changes nothing)."""
        ...

    def time(self) -> float: ...
    def sample(self) -> PlantSample: ...


class TipGauge:
    """B's appendage-0 tip deflection (m): the tip's offset in B's core frame from the
    undeformed appendage line, positive in the direction of positive rotation.

    R2P2Physics has no such accessor; it is computed here from named data
    (``site_xpos["app0_tip"]``, ``xpos`` / ``xmat`` of ``body_b``), the undeformed
    direction taken from the model at rest.
    """

    def __init__(self, physics: Any) -> None:
        import mujoco

        model = physics.model.ptr
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        self._site = model.site("app0_tip").id
        self._body = model.body("body_b").id
        rot = data.xmat[self._body].reshape(3, 3)
        radial = (data.site_xpos[self._site] - data.xpos[self._body]) @ rot
        radial /= np.linalg.norm(radial[:2])
        self._lateral = np.array([-radial[1], radial[0], 0.0])

    def __call__(self, physics: Any) -> float:
        data = physics.data.ptr
        rot = data.xmat[self._body].reshape(3, 3)
        rel = (data.site_xpos[self._site] - data.xpos[self._body]) @ rot
        return float(rel @ self._lateral)


class MujocoTwoBodyPlant:
    """The R2P2 MuJoCo model, stepped through the dm_control environment."""

    name = "mujoco"

    def __init__(
        self,
        params: R2P2Params,
        scenario: str,
        target_angle: float,
        offset: float,
        control_dt: float,
        n_segments: int | None = None,
        hardware: Hardware = IDEAL_HARDWARE,
    ) -> None:
        self.sensors = sensor_model(hardware.sensors, control_dt)
        task = R2P2Task(
            scenario, target_angle, offset, actuator=hardware.actuator, sensors=self.sensors
        )
        self._task = task
        self.env = make_r2p2_environment(
            task,
            params,
            n_segments,
            time_limit=math.inf,
            control_dt=control_dt,
            structure=hardware.structure,
        )
        self.physics = self.env.physics
        model = self.physics.model
        self.control_dt = control_dt
        self.timestep = float(self.physics.timestep())
        self.n_dof = int(self.physics.model.nv)
        names = [model.id2name(j, "joint") for j in range(model.njnt)]
        self.n_segments = sum(name.startswith("app0_j") for name in names)
        self.coordinate_joints = tuple(names)  # every joint is a 1-dof hinge or slide
        self._tip = TipGauge(self.physics)

    def _measure(self, observation: Mapping[str, np.ndarray], time_s: float) -> TwoBodyMeasurement:
        if self.sensors is not None:
            physics = self.physics
            truth = dataclasses.replace(
                _measured(observation), theta_b=physics.theta_b(), rate_b=physics.rate_b()
            )
            checked_measurement(truth, time_s)
        return checked_measurement(_measured(observation), time_s)

    def reset(self) -> TwoBodyMeasurement:
        return self._measure(self.env.reset().observation, self.time())

    def step(self, command: Actuators) -> TwoBodyMeasurement:
        timestep = step_environment(self.env, np.array(command, dtype=float), self.time())
        return self._measure(timestep.observation, self.time())

    def applied(self, command: Actuators) -> Actuators:
        return self._task.applied(command, self.physics)

    def time(self) -> float:
        return float(self.physics.time())

    def sample(self) -> PlantSample:
        physics = self.physics
        hub = None if self.sensors is None else (physics.theta_b(), physics.rate_b())
        return PlantSample(
            physics.elastic_energy(),
            self._tip(physics),
            physics.generalised_coordinates(),
            physics.wheel_a_speed(),
            hub,
        )


def _measured(observation: Mapping[str, np.ndarray]) -> TwoBodyMeasurement:
    """The law's measurement from the task's observation."""

    def value(key: str) -> float:
        return float(observation[key][0])

    return TwoBodyMeasurement(
        theta_a=value("theta_a"),
        rate_a=value("rate_a"),
        theta_b=value("theta_b"),
        rate_b=value("rate_b"),
        phi=value("phi"),
        y=value("lateral_y"),
        y_rate=value("lateral_y_rate"),
    )


class RigidTwoBodyPlant:
    """The nonlinear rigid two-body model (no flexibility), RK4 over each control period."""

    name = "rigid"
    n_segments: int | None = None  # the rigid model has no segments
    coordinate_joints: tuple[str, ...] = RIGID_JOINTS

    def __init__(
        self,
        params: R2P2Params,
        offset: float,
        control_dt: float,
        hardware: Hardware = IDEAL_HARDWARE,
    ) -> None:
        self.model = RigidTwoBody.from_params(params)
        self.control_dt = self.timestep = control_dt
        self._q0 = np.zeros(len(COORDINATES))
        self._q0[COORDINATES.index("y")] = offset
        self._state = np.concatenate([self._q0, np.zeros(len(COORDINATES))])
        self._time = 0.0
        # A's wheel, as in the MuJoCo model (spaceslew.models.two_body)
        self._wheel = wheel_a_tracker(params, hardware.actuator, control_dt)
        self._drives = build_drives(params, hardware.actuator, control_dt)
        self.sensors = sensor_model(hardware.sensors, control_dt)

    def _measure(self, read: Any = None) -> TwoBodyMeasurement:
        """The measurement; ``read`` (the sensors' reset or step) turns B's checked true
        angle and rate into what the law sees."""
        n = len(COORDINATES)
        measurement = TwoBodyMeasurement.from_state(self._state[:n], self._state[n:])
        checked_measurement(measurement, self._time)
        if read is None:
            return measurement
        theta_b, rate_b = read(measurement.theta_b, measurement.rate_b)
        seen = dataclasses.replace(measurement, theta_b=theta_b, rate_b=rate_b)
        return checked_measurement(seen, self._time)

    def reset(self) -> TwoBodyMeasurement:
        self._state = np.concatenate([self._q0, np.zeros(len(COORDINATES))])
        self._time = 0.0
        self._wheel.reset(0.0)
        if self._drives is not None:
            self._drives.reset()
        return self._measure(None if self.sensors is None else self.sensors.reset)

    def step(self, command: Actuators) -> TwoBodyMeasurement:
        on_a = 0.0  # N*m, the bearing friction on A (-: on the wheel)
        if self._drives is not None:
            command = self._drives.step(command, self.wheel_speed())
            on_a = self._drives.wheel_friction
        inputs = command.map_inputs()
        if on_a:
            inputs[1] += on_a  # U_A's slot in eq (49)'s order (F_y, U_A, U_B)
        n, dt = len(COORDINATES), self.control_dt
        _, states, _ = simulate(
            self.model, lambda t, q, q_dot: inputs, self._state[:n], self._state[n:], dt, dt
        )
        self._state = states[-1]
        self._time += dt
        self._wheel.advance(command.U_A + on_a if on_a else command.U_A)
        return self._measure(None if self.sensors is None else self.sensors.step)

    def applied(self, command: Actuators) -> Actuators:
        if self._drives is None:
            return command
        return self._drives.preview(command, self.wheel_speed())

    def wheel_speed(self) -> float:
        """rad/s, A's wheel relative to A."""
        n = len(COORDINATES)
        return self._wheel.speed(float(self._state[n + COORDINATES.index("theta_a")]))

    def time(self) -> float:
        return self._time

    def sample(self) -> PlantSample:
        n = len(COORDINATES)
        hub = None
        if self.sensors is not None:
            truth = TwoBodyMeasurement.from_state(self._state[:n], self._state[n:])
            hub = (truth.theta_b, truth.rate_b)
        return PlantSample(0.0, 0.0, self._state[:n].copy(), self.wheel_speed(), hub)


def build_plant(scenario: R2P2Scenario) -> TwoBodyPlant:
    """The scenario's plant, at rest with B at 0 and the joint at ``offset``."""
    if scenario.plant == "mujoco":
        return MujocoTwoBodyPlant(
            scenario.params,
            scenario.scenario,
            scenario.angle,
            scenario.offset,
            scenario.control_dt,
            scenario.n_segments,
            scenario.hardware,
        )
    return RigidTwoBodyPlant(
        scenario.params, scenario.offset, scenario.control_dt, scenario.hardware
    )
