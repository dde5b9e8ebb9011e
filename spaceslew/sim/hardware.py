"""The hardware around a plant's dynamics: :class:`HardwareWrapper`.

Basilisk keeps the reaction wheel, its motor and the sensors as modules of their own
around the dynamics, which never know them; so does this package. The dynamics (the
modal integrators, MuJoCo's ``SpacecraftPhysics``) take only the structure they
physically contain (the spacecraft, its modal damping and, in MuJoCo, the wheel's body).
One wrapper, for one run (Python floats) or a batch (``(nsim,)`` arrays), holds the rest:

============  =================================================  =========================
part          what it does                                        ideal
============  =================================================  =========================
drive         the law's torque command to the motor torque and   None: the command itself
              the bearing friction (:mod:`spaceslew.sim.actuator`)
wheel         follows the wheel of dynamics that have none        MuJoCo: None (its own)
              (:class:`~spaceslew.sim.actuator.WheelTracker`)
sensors       the true hub state to what the law sees            None: the true state
              (:mod:`spaceslew.sim.sensors`)
============  =================================================  =========================

Each control period a plant asks it for the torque to apply (:meth:`motor`, then
:meth:`on_hub` with the friction), advances its dynamics, tells it the torque the hub
felt (:meth:`advance_wheel`) and the true hub state (:meth:`sense`), and hands the law
what :meth:`sense` returns. What a result records of the hardware, ``torque_command``,
``wheel_speed`` and ``measured_*`` (:data:`spaceslew.sim.results.SERIES`), are the
command, :meth:`wheel_speed` and :meth:`sense`'s return. The modal adapter and both batch
plants use it so; MuJoCo's single run goes through dm_control, whose task hooks
(:class:`~spaceslew.sim.task.SlewTask`'s ``before_step`` and ``get_observation``) are the
wrapper's other adapter. Ideal parts build nothing (``IDEAL_HARDWARE``, the one spelling
of the paper's hardware).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from spaceslew.params import (
    ActuatorParams,
    SensorParams,
    SpacecraftParams,
    per_run,
    wheel_spin_inertia,
)
from spaceslew.sim.actuator import Drive, WheelTracker, build_batch_drive, build_drive
from spaceslew.sim.sensors import batch_sensor_model, sensor_model

__all__ = ["HardwareWrapper", "batch_hardware", "run_hardware"]


class HardwareWrapper:
    """The drive, the tracked wheel and the sensors of one run or of a batch.

    Args:
        drive: the reaction wheel's drive, or None (ideal actuator).
        sensors: the sensor model, or None (ideal sensors: the law reads the truth).
        wheel: the wheel followed from the applied torque, or None when the dynamics
            have their own (MuJoCo).
    """

    def __init__(
        self, drive: Drive | None, sensors: Any, wheel: WheelTracker | None = None
    ) -> None:
        self.drive = drive
        self.sensors = sensors
        self.wheel = wheel
        self.has_friction = drive is not None and drive.has_friction
        self._truth: Any = None

    def reset(self, hub_rate: Any) -> None:
        """t = 0 with the hub turning at ``hub_rate`` (rad/s): the drive holds nothing, the
        tracked wheel starts at its initial speed relative to the hub."""
        if self.wheel is not None:
            self.wheel.reset(hub_rate)
        if self.drive is not None:
            self.drive.reset()

    def motor(self, command: Any, wheel_speed: Any) -> Any:
        """N*m, the motor torque over the period for the law's ``command`` (N*m) at the
        wheel's speed relative to the hub (rad/s); advances the drive."""
        if self.drive is None:
            return command
        return self.drive.step(command, wheel_speed)

    @property
    def friction(self) -> Any:
        """N*m, the bearing friction on the hub over the period (``-friction`` on the
        wheel), set by :meth:`motor`."""
        return self.drive.friction

    def on_hub(self, motor: Any) -> Any:
        """N*m, the torque on the hub over the period: ``motor`` plus the friction."""
        return motor if self.drive is None else self.drive.on_hub(motor)

    def preview(self, command: Any, wheel_speed: Any) -> Any:
        """N*m, the torque :meth:`motor` would give now (the drive's state unchanged)."""
        if self.drive is None:
            return command
        return self.drive.preview(command, wheel_speed)

    def advance_wheel(self, hub_torque: Any) -> None:
        """One period of ``hub_torque`` (N*m) on the hub, reversed on the tracked wheel."""
        self.wheel.advance(hub_torque)

    def wheel_speed(self, hub_rate: Any) -> Any:
        """rad/s, the tracked wheel's speed relative to a hub turning at ``hub_rate``."""
        return self.wheel.speed(hub_rate)

    def sense(self, angle: Any, rate: Any, first: bool = False) -> tuple[Any, Any]:
        """What the law sees of the true hub (angle rad, rate rad/s): the sensors' sample
        (their reset when ``first``), or the truth itself; :attr:`truth` keeps it."""
        self._truth = (angle, rate)
        if self.sensors is None:
            return angle, rate
        read = self.sensors.reset if first else self.sensors.step
        return read(angle, rate)

    @property
    def truth(self) -> Any:
        """The true (hub angle rad, hub rate rad/s) of the last :meth:`sense`."""
        return self._truth


def run_hardware(
    spacecraft: SpacecraftParams,
    actuator: ActuatorParams,
    sensors: SensorParams,
    control_dt: float,
    track_wheel: bool,
) -> HardwareWrapper:
    """The hardware of one run (floats): ``actuator``'s drive on the wheel of
    ``spacecraft`` (its spin inertia :func:`~spaceslew.params.wheel_spin_inertia`),
    tracked if ``track_wheel``, and ``sensors`` at ``control_dt`` s."""
    inertia = wheel_spin_inertia(spacecraft, actuator)
    drive = build_drive(actuator, spacecraft.max_torque, control_dt, inertia)
    wheel = None
    if track_wheel:
        wheel = WheelTracker(inertia, actuator.initial_wheel_speed, control_dt)
    return HardwareWrapper(drive, sensor_model(sensors, control_dt), wheel)


def batch_hardware(
    spacecraft: Sequence[SpacecraftParams],
    actuator: ActuatorParams | Sequence[ActuatorParams],
    sensors: SensorParams | Sequence[SensorParams],
    control_dt: float,
    track_wheel: bool,
) -> HardwareWrapper:
    """The hardware of a batch (``(nsim,)`` arrays): each run's ``actuator`` (one for all,
    or one per run) on its spacecraft's wheel, tracked if ``track_wheel``, and each run's
    ``sensors``; an ideal run of a mixed batch passes through unchanged."""
    crafts = list(spacecraft)
    actuators = per_run(actuator, len(crafts))
    inertia = [wheel_spin_inertia(c, a) for c, a in zip(crafts, actuators, strict=True)]
    drive = build_batch_drive(actuators, [c.max_torque for c in crafts], control_dt, inertia)
    wheel = None
    if track_wheel:
        speed = np.array([a.initial_wheel_speed for a in actuators])
        wheel = WheelTracker(np.array(inertia), speed, control_dt)
    return HardwareWrapper(drive, batch_sensor_model(sensors, len(crafts), control_dt), wheel)
