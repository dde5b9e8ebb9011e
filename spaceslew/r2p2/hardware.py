"""The R2P2 two-body system as flown: its actuators' drives and body B's sensors.

The same three tables as a spacecraft file (:mod:`spaceslew.params.hardware`, the same
keys and units), read beside ``[r2p2]`` (:func:`load_r2p2_file`), and applied, with one
rule per actuator, by the same pieces the spacecraft's plants use
(:mod:`spaceslew.sim.actuator`, :mod:`spaceslew.sim.sensors`):

- ``U_A`` (N*m), A's reaction wheel: the whole ``[actuator]`` drive, as on the
  spacecraft's hub (deadband, quantum, saturation at ``max_torque_a``, rate limit, motor
  lag, the wheel's speed limit relative to A, the bearing's friction between the wheel
  and A; ``wheel_inertia``: A's wheel, 0 the model's own ``WHEEL_INERTIA_RATIO *
  inertia_a``; ``initial_wheel_speed``).
- ``U_B`` (N*m), the gimbal's torque motor between A and B: the drive's torque path
  (deadband, quantum, saturation at ``max_torque_b``, rate limit, motor lag); it turns no
  wheel, so it has no wheel speed limit and no bearing friction.
- ``F_y`` (N), the gimbal's lateral force motor: the motor lag alone (the table's other
  drive keys are torques, N*m); saturation at ``max_force_y`` as before.

One motor time constant for all three keeps the law's fixed ratios between them (a
linear lag of three proportional commands is proportional), so the scenario's premises
(phi or A held still) still hold on the rigid model while the lag acts.

Sensors (``[sensors]``): the attitude sensor and the gyro are B's, the body the law slews
(:class:`~spaceslew.control.multibody.TwoBodySlew` feeds back B's angle and rate): what
the law reads as ``theta_b``, ``rate_b`` is sampled, delayed and noisy exactly as a
spacecraft hub's (:class:`~spaceslew.sim.sensors.SensorModel`). A's attitude and rate and
the joint's encoders (``phi``, ``Y``, ``Y_dot``) are read true: the table describes one
attitude sensor and one gyro.

Structure (``[structure]``): B's appendages get the modal damping tendons on the MuJoCo
plant (:func:`spaceslew.models.two_body.r2p2_damping_tendons`); the rigid plant has no
flexible mode to damp.

Ideal parts build nothing: :func:`build_drives` and the sensors give None, and the plants
run as before, bit for bit.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from spaceslew.control.multibody import Actuators
from spaceslew.errors import ParameterError
from spaceslew.io.toml_file import read_toml
from spaceslew.params import (
    DEFAULT_R2P2,
    IDEAL_HARDWARE,
    WHEEL_INERTIA_RATIO,
    ActuatorParams,
    Hardware,
    R2P2Params,
)
from spaceslew.sim.actuator import Drive, WheelTracker, build_drive

__all__ = [
    "R2P2_FILE_TABLES",
    "TwoBodyDrives",
    "build_drives",
    "check_r2p2_hardware",
    "gimbal_force_actuator",
    "gimbal_torque_actuator",
    "load_r2p2_file",
    "wheel_a_inertia",
    "wheel_a_tracker",
]

#: The tables an R2P2 file may hold: the system, then the hardware as a spacecraft's.
R2P2_FILE_TABLES = (R2P2Params.TOML_TABLE, *Hardware.TABLES)


def wheel_a_inertia(params: R2P2Params, actuator: ActuatorParams) -> float:
    """kg*m^2, A's wheel spin inertia: ``actuator.wheel_inertia``, or by default
    :data:`~spaceslew.params.WHEEL_INERTIA_RATIO` times A's inertia (the model's own)."""
    return actuator.wheel_inertia or WHEEL_INERTIA_RATIO * params.inertia_a


def gimbal_torque_actuator(actuator: ActuatorParams) -> ActuatorParams:
    """The drive of ``U_B``: ``actuator``'s torque path without the wheel's keys."""
    return dataclasses.replace(
        actuator,
        max_wheel_speed=0.0,
        initial_wheel_speed=0.0,
        coulomb_friction=0.0,
        viscous_friction=0.0,
    )


def gimbal_force_actuator(actuator: ActuatorParams) -> ActuatorParams:
    """The drive of ``F_y``: ``actuator``'s motor lag alone."""
    return ActuatorParams(motor_time_constant=actuator.motor_time_constant)


def check_r2p2_hardware(params: R2P2Params, hardware: object) -> Hardware:
    """``hardware`` if it is a :class:`~spaceslew.params.Hardware` whose drives can give
    torque on both torque motors: a deadband below, and a quantum at most, the smaller of
    ``max_torque_a`` and ``max_torque_b`` (beyond, a motor gives none); else
    ParameterError."""
    if not isinstance(hardware, Hardware):
        raise ParameterError(f"hardware must be a Hardware, got {hardware!r}")
    actuator = hardware.actuator
    smaller = min(params.max_torque_a, params.max_torque_b)
    if actuator.deadband >= smaller:
        raise ParameterError(
            f"deadband = {actuator.deadband!r} N*m must be < {smaller!r} N*m, the smaller "
            "of max_torque_a and max_torque_b (U_A and U_B both go through it)"
        )
    if actuator.torque_quantum > smaller:
        raise ParameterError(
            f"torque_quantum = {actuator.torque_quantum!r} N*m must be <= {smaller!r} N*m, "
            "the smaller of max_torque_a and max_torque_b"
        )
    return hardware


class TwoBodyDrives:
    """The three motors' drives of one run (module docstring), each None when ideal.

    :meth:`step` takes the law's command and A's wheel speed relative to A (rad/s) and
    gives the actuators applied over the period; :attr:`wheel_friction` is then the
    bearing's torque on A (N*m, ``-`` on the wheel) over it.
    """

    def __init__(self, u_a: Drive | None, u_b: Drive | None, f_y: Drive | None) -> None:
        self._drives = (u_a, u_b, f_y)

    @property
    def has_friction(self) -> bool:
        u_a = self._drives[0]
        return u_a is not None and u_a.has_friction

    @property
    def wheel_friction(self) -> float:
        """N*m, the bearing friction on A over the period of the last :meth:`step`."""
        u_a = self._drives[0]
        return float(u_a.friction) if u_a is not None and u_a.has_friction else 0.0

    def reset(self) -> None:
        for drive in self._drives:
            if drive is not None:
                drive.reset()

    def _each(self, command: Actuators, wheel_speed: float, advance: bool) -> Actuators:
        values = []
        for drive, value in zip(self._drives, command, strict=True):
            if drive is None:
                values.append(value)
            else:
                act = drive.step if advance else drive.preview
                values.append(float(act(value, wheel_speed)))
        return Actuators(*values)

    def step(self, command: Actuators, wheel_speed: float) -> Actuators:
        """The actuators applied over the period starting now (the drives advance)."""
        return self._each(command, wheel_speed, advance=True)

    def preview(self, command: Actuators, wheel_speed: float) -> Actuators:
        """What :meth:`step` would apply now, the drives' state unchanged."""
        return self._each(command, wheel_speed, advance=False)


def build_drives(
    params: R2P2Params, actuator: ActuatorParams, control_dt: float
) -> TwoBodyDrives | None:
    """The drives of ``actuator`` on R2P2's three motors at ``control_dt`` s (None when
    the actuator is ideal: the commands are applied as they are)."""
    if actuator.is_ideal:
        return None
    return TwoBodyDrives(
        build_drive(actuator, params.max_torque_a, control_dt, wheel_a_inertia(params, actuator)),
        build_drive(gimbal_torque_actuator(actuator), params.max_torque_b, control_dt),
        build_drive(gimbal_force_actuator(actuator), params.max_force_y, control_dt),
    )


def wheel_a_tracker(
    params: R2P2Params, actuator: ActuatorParams, control_dt: float
) -> WheelTracker:
    """A's wheel for a plant that has none (the rigid model)."""
    inertia = wheel_a_inertia(params, actuator)
    return WheelTracker(inertia, actuator.initial_wheel_speed, control_dt)


def load_r2p2_file(path: str | Path | None) -> tuple[R2P2Params, Hardware]:
    """The system and hardware of an R2P2 file: ``[r2p2]`` and the spacecraft file's
    ``[structure]``, ``[actuator]``, ``[sensors]`` (docs/hardware.md), each optional, its
    defaults when missing; ``path`` None gives the defaults of both."""
    if path is None:
        return DEFAULT_R2P2, IDEAL_HARDWARE
    document = read_toml(Path(path), "parameter")
    extra = sorted(set(document) - set(R2P2_FILE_TABLES))
    if extra or not document:
        found = f"unknown table(s) {extra[:5]}" if extra else "it is empty"
        raise ParameterError(
            f"{str(path)!r}: {found}; an R2P2 file holds {list(R2P2_FILE_TABLES)}"
        )
    table = document.get(R2P2Params.TOML_TABLE, {})
    if not isinstance(table, dict):
        raise ParameterError(f"[{R2P2Params.TOML_TABLE}] must be a table, got {table!r}")
    params = R2P2Params.from_dict(table)
    hardware = Hardware.from_dict({k: v for k, v in document.items() if k in Hardware.TABLES})
    return params, check_r2p2_hardware(params, hardware)
