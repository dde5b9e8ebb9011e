"""The spacecraft as flown: structural damping, the reaction wheel, the attitude sensors.

Three TOML tables beside ``[spacecraft]`` in a spacecraft file, each optional, each a
frozen parameter set validated on construction (SI units). Every default is the paper's
idealisation, so a file without them, or :data:`IDEAL_HARDWARE`, reproduces the ideal
results exactly:

.. code-block:: toml

    [structure]
    damping_ratio = 0.005          # 1, per flexible mode: a number, or a list for modes
                                   # 1, 2, ... (the last value holds for the modes after)
    [actuator]
    wheel_inertia = 0.05           # kg*m^2, spin inertia (0: 0.5 % of the hub inertia)
    max_wheel_speed = 600.0        # rad/s, relative to the hub (0: unlimited)
    initial_wheel_speed = 0.0      # rad/s, relative to the hub at t = 0
    max_torque_rate = 0.0          # N*m/s, slew-rate limit of the torque (0: none)
    motor_time_constant = 0.0      # s, first-order motor lag (0: none)
    torque_quantum = 0.0           # N*m, command resolution (0: continuous)
    deadband = 0.0                 # N*m, commands below it give no torque (0: none)
    coulomb_friction = 0.0         # N*m, the wheel bearing's dry friction (0: none)
    viscous_friction = 0.0         # N*m*s/rad, its viscous friction (0: none)
    [sensors]
    sample_period = 0.0            # s, a multiple of the control period (0: the period)
    attitude_sample_period = 0.0   # s, the attitude sensor's own (0: sample_period)
    gyro_sample_period = 0.0       # s, the gyro's own (0: sample_period)
    delay_samples = 0              # whole sample periods between sampling and use
    attitude_delay_samples = -1    # the attitude's, in its own samples (-1: delay_samples)
    gyro_delay_samples = -1        # the gyro's, in its own samples (-1: delay_samples)
    attitude_noise = 0.0           # rad, 1-sigma white noise of the attitude sensor
    attitude_quantum = 0.0         # rad, attitude sensor resolution
    gyro_angle_random_walk = 0.0   # rad/s^0.5, white rate noise (ARW)
    gyro_bias = 0.0                # rad/s, constant bias
    gyro_bias_instability = 0.0    # rad/s, the bias instability (flat Allan floor / 0.664)
    gyro_bias_correlation_time = 100.0  # s, correlation time of the bias instability
    gyro_scale_factor_error = 0.0  # 1, the gyro reads (1 + this) times the rate
    seed = 0                       # the sensor noise's seed
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import tomli_w

from spaceslew.errors import ParameterError, require_finite
from spaceslew.io.toml_file import read_toml
from spaceslew.params.spacecraft import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.params.table import TomlParams

P = TypeVar("P", bound=TomlParams)

__all__ = [
    "IDEAL_HARDWARE",
    "MAX_DELAY_SAMPLES",
    "WHEEL_INERTIA_RATIO",
    "ActuatorParams",
    "Hardware",
    "SensorParams",
    "StructureParams",
    "check_hardware",
    "load_spacecraft_file",
    "per_run",
    "wheel_spin_inertia",
]

#: Reaction wheel spin inertia as a fraction of the hub's inertia when ``[actuator]``
#: gives none (project choice; a wheel's spin inertia is ~0.1-1 % of a small
#: spacecraft's). It does not enter the hub dynamics (the motor torque acts on the hub
#: whatever the wheel inertia), only the wheel speed.
WHEEL_INERTIA_RATIO = 0.005
#: Most sample periods of sensor delay (a delay buffer is held per run).
MAX_DELAY_SAMPLES = 10_000
#: Largest damping ratio: the plants' damping models are those of under-damped modes.
MAX_DAMPING_RATIO = 1.0


@dataclass(frozen=True)
class StructureParams(TomlParams):
    """Structural damping of the appendages (``[structure]``).

    Attributes:
        damping_ratio: 1, the modal damping ratio zeta of flexible modes 1, 2, ...; the
            last value holds for every later mode. A TOML number is one value for all.
    """

    TOML_TABLE: ClassVar[str] = "structure"
    UNITS: ClassVar[Mapping[str, str]] = {"damping_ratio": "1"}

    damping_ratio: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        ratios = self.damping_ratio
        if not isinstance(ratios, list | tuple):
            ratios = (ratios,)
        if not ratios:
            raise ParameterError("damping_ratio must be a number or a non-empty list")
        checked = tuple(_damping_ratio(value) for value in ratios)
        object.__setattr__(self, "damping_ratio", checked)

    def ratio(self, mode: int) -> float:
        """1, zeta of flexible mode ``mode`` (1 = the first flexible mode)."""
        if mode < 1:
            raise ParameterError(f"flexible modes are numbered from 1, got {mode}")
        return self.damping_ratio[min(mode, len(self.damping_ratio)) - 1]

    @property
    def is_ideal(self) -> bool:
        """True when undamped, as in the paper."""
        return not any(self.damping_ratio)

    def to_dict(self) -> dict[str, Any]:
        ratios = self.damping_ratio
        return {"damping_ratio": ratios[0] if len(ratios) == 1 else list(ratios)}


def _damping_ratio(value: object) -> float:
    zeta = require_finite("damping_ratio", value)
    if not 0.0 <= zeta < MAX_DAMPING_RATIO:
        raise ParameterError(
            f"damping_ratio must satisfy 0 <= zeta < {MAX_DAMPING_RATIO:g} (under-damped "
            f"modes), got {value!r}"
        )
    return zeta


@dataclass(frozen=True)
class ActuatorParams(TomlParams):
    """The reaction wheel and its drive (``[actuator]``); zeros are the ideal actuator.

    The torque path, at every control step: deadband, quantisation, saturation at the
    spacecraft's ``max_torque``, rate limit, motor lag, then the wheel's speed limit
    (:mod:`spaceslew.sim.actuator`); the bearing's friction acts between the wheel and the
    hub besides.

    Attributes:
        wheel_inertia: kg*m^2, the wheel's spin inertia (0: WHEEL_INERTIA_RATIO times the
            hub inertia, the model's own wheel).
        max_wheel_speed: rad/s, the wheel's speed limit relative to the hub (its
            momentum capacity is ``wheel_inertia * max_wheel_speed``); at the limit the
            torque that would spin it faster falls to zero (0: unlimited).
        initial_wheel_speed: rad/s, the wheel's speed relative to the hub at t = 0.
        max_torque_rate: N*m/s, the most the torque changes per second (0: no limit).
        motor_time_constant: s, the first-order lag of the torque behind its command
            (0: none).
        torque_quantum: N*m, the command's resolution (0: continuous).
        deadband: N*m, commands smaller in magnitude give no torque (0: none).
        coulomb_friction: N*m, the bearing's dry friction ``T_c``, opposing the wheel's
            spin relative to the hub (linear within the speed one control period of it
            stops: :mod:`spaceslew.sim.actuator`; 0: none).
        viscous_friction: N*m*s/rad, the bearing's viscous friction ``c_v`` (0: none).
    """

    TOML_TABLE: ClassVar[str] = "actuator"
    UNITS: ClassVar[Mapping[str, str]] = {
        "wheel_inertia": "kg·m²",
        "max_wheel_speed": "rad/s",
        "initial_wheel_speed": "rad/s",
        "max_torque_rate": "N·m/s",
        "motor_time_constant": "s",
        "torque_quantum": "N·m",
        "deadband": "N·m",
        "coulomb_friction": "N·m",
        "viscous_friction": "N·m·s/rad",
    }
    NON_NEGATIVE: ClassVar[frozenset[str]] = frozenset(UNITS) - {"initial_wheel_speed"}
    SIGNED: ClassVar[frozenset[str]] = frozenset({"initial_wheel_speed"})

    wheel_inertia: float = 0.0
    max_wheel_speed: float = 0.0
    initial_wheel_speed: float = 0.0
    max_torque_rate: float = 0.0
    motor_time_constant: float = 0.0
    torque_quantum: float = 0.0
    deadband: float = 0.0
    coulomb_friction: float = 0.0
    viscous_friction: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        limit = self.max_wheel_speed
        if limit and abs(self.initial_wheel_speed) > limit:
            raise ParameterError(
                f"initial_wheel_speed = {self.initial_wheel_speed!r} rad/s is beyond "
                f"max_wheel_speed = {limit!r} rad/s"
            )

    @property
    def is_ideal(self) -> bool:
        """True when the torque applied is the command, clamped at ``max_torque``."""
        shaping = ("max_wheel_speed", "max_torque_rate", "motor_time_constant")
        friction = ("coulomb_friction", "viscous_friction")
        rounding = ("torque_quantum", "deadband")
        return not any(getattr(self, name) for name in (*shaping, *rounding, *friction))

    @property
    def has_friction(self) -> bool:
        """True when the bearing has friction."""
        return bool(self.coulomb_friction or self.viscous_friction)


@dataclass(frozen=True)
class SensorParams(TomlParams):
    """The attitude sensor and the rate gyro the laws read (``[sensors]``).

    Attributes:
        sample_period: s, the sensors' sample period, a whole multiple of the control
            period; the laws hold the newest sample between samples (0: every control step).
        attitude_sample_period: s, the attitude sensor's own sample period, a whole
            multiple of the control period (0: ``sample_period``).
        gyro_sample_period: s, the gyro's own sample period, likewise (0:
            ``sample_period``); its noise is drawn at this period.
        delay_samples: sample periods between a sample's instant and its use.
        attitude_delay_samples: the attitude's delay in its own sample periods (-1:
            ``delay_samples``).
        gyro_delay_samples: the gyro's delay in its own sample periods (-1:
            ``delay_samples``).
        attitude_noise: rad, 1-sigma white noise on the attitude.
        attitude_quantum: rad, the attitude's resolution (0: continuous).
        gyro_angle_random_walk: rad/s^0.5, the gyro's angle random walk N (white rate
            noise of two-sided density N^2: the angle walks as N sqrt(t)).
        gyro_bias: rad/s, the gyro's constant bias.
        gyro_bias_instability: rad/s, the gyro's bias instability B (its Allan deviation
            floor is about 0.664 B).
        gyro_bias_correlation_time: s, the longest correlation time of the bias
            instability's Gauss-Markov sum: its Allan floor ends near it
            (:mod:`spaceslew.sim.sensor_noise`).
        gyro_scale_factor_error: 1, the gyro's scale-factor error ``k``: it reads ``(1 +
            k)`` times the mean true rate (signed; 1e-4 is 100 ppm).
        seed: the seed of every noise sequence of a run.
    """

    TOML_TABLE: ClassVar[str] = "sensors"
    UNITS: ClassVar[Mapping[str, str]] = {
        "sample_period": "s",
        "attitude_sample_period": "s",
        "gyro_sample_period": "s",
        "delay_samples": "",
        "attitude_delay_samples": "",
        "gyro_delay_samples": "",
        "attitude_noise": "rad",
        "attitude_quantum": "rad",
        "gyro_angle_random_walk": "rad/s^0.5",
        "gyro_bias": "rad/s",
        "gyro_bias_instability": "rad/s",
        "gyro_bias_correlation_time": "s",
        "gyro_scale_factor_error": "1",
        "seed": "",
    }
    NON_NEGATIVE: ClassVar[frozenset[str]] = frozenset(
        {
            "sample_period",
            "attitude_sample_period",
            "gyro_sample_period",
            "attitude_noise",
            "attitude_quantum",
            "gyro_angle_random_walk",
            "gyro_bias_instability",
        }
    )
    SIGNED: ClassVar[frozenset[str]] = frozenset({"gyro_bias", "gyro_scale_factor_error"})
    INTEGER: ClassVar[Mapping[str, tuple[int, int]]] = {
        "delay_samples": (0, MAX_DELAY_SAMPLES),
        "attitude_delay_samples": (-1, MAX_DELAY_SAMPLES),
        "gyro_delay_samples": (-1, MAX_DELAY_SAMPLES),
        "seed": (0, 2**63 - 1),
    }

    sample_period: float = 0.0
    attitude_sample_period: float = 0.0
    gyro_sample_period: float = 0.0
    delay_samples: int = 0
    attitude_delay_samples: int = -1
    gyro_delay_samples: int = -1
    attitude_noise: float = 0.0
    attitude_quantum: float = 0.0
    gyro_angle_random_walk: float = 0.0
    gyro_bias: float = 0.0
    gyro_bias_instability: float = 0.0
    gyro_bias_correlation_time: float = 100.0
    gyro_scale_factor_error: float = 0.0
    seed: int = 0

    #: The largest plausible value of each noise and bias (SI): ten times the coarsest
    #: sensors flown for attitude control (a coarse sun sensor's 1 deg, about 0.017 rad;
    #: a consumer MEMS gyro's 0.3 deg/sqrt(s) angle random walk and 1 deg/s bias). A value
    #: beyond is a unit slip, not a sensor.
    PLAUSIBLE: ClassVar[Mapping[str, float]] = {
        "attitude_noise": 0.17,
        "attitude_quantum": 0.17,
        "gyro_angle_random_walk": 0.05,
        "gyro_bias": 0.17,
        "gyro_bias_instability": 0.17,
        "gyro_scale_factor_error": 0.5,
    }

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, largest in self.PLAUSIBLE.items():
            value = getattr(self, name)
            if abs(value) > largest:
                raise ParameterError(
                    f"[sensors] {name} = {value!r} {self.UNITS[name]} is beyond {largest:g} "
                    f"{self.UNITS[name]}, ten times the coarsest sensor flown (a unit slip?)"
                )

    def period_key(self, own: str) -> str:
        """The key that set a sensor's sample period: its ``own`` key
        (``attitude_sample_period``, ``gyro_sample_period``) when given, else the shared
        ``sample_period``."""
        return own if getattr(self, own) else "sample_period"

    @property
    def attitude_period_s(self) -> float:
        """s, the attitude sensor's sample period as given (0: every control step)."""
        return self.attitude_sample_period or self.sample_period

    @property
    def gyro_period_s(self) -> float:
        """s, the gyro's sample period as given (0: every control step)."""
        return self.gyro_sample_period or self.sample_period

    @property
    def attitude_delay(self) -> int:
        """The attitude's delay, in attitude sample periods."""
        own = self.attitude_delay_samples
        return self.delay_samples if own < 0 else own

    @property
    def gyro_delay(self) -> int:
        """The gyro's delay, in gyro sample periods."""
        own = self.gyro_delay_samples
        return self.delay_samples if own < 0 else own

    @property
    def is_ideal(self) -> bool:
        """True when the laws see the true hub state at every control step (the seed
        and the correlation time then change nothing)."""
        noise = ("attitude_noise", "attitude_quantum", "gyro_angle_random_walk")
        bias = ("gyro_bias", "gyro_bias_instability", "gyro_scale_factor_error")
        timing = (self.attitude_period_s, self.gyro_period_s, self.attitude_delay, self.gyro_delay)
        return not any(getattr(self, name) for name in (*noise, *bias)) and not any(timing)


#: Relative tolerance of "a whole multiple of the control period".
MULTIPLE_RTOL = 1e-9


def period_steps(name: str, period: float, control_dt: float) -> int:
    """Control periods per sample of a sensor sampled every ``period`` s (1 for 0), the
    key ``name`` named when ``period`` is no whole multiple of ``control_dt`` s."""
    if period == 0.0:
        return 1
    steps = round(period / control_dt)
    if steps < 1 or abs(steps * control_dt - period) > MULTIPLE_RTOL * period:
        raise ParameterError(
            f"{name} = {period!r} s must be a whole multiple of the control period "
            f"{control_dt!r} s"
        )
    return steps


@dataclass(frozen=True)
class Hardware:
    """Everything of a spacecraft as flown besides its :class:`SpacecraftParams`."""

    structure: StructureParams = field(default_factory=StructureParams)
    actuator: ActuatorParams = field(default_factory=ActuatorParams)
    sensors: SensorParams = field(default_factory=SensorParams)

    #: The TOML table of each part, in file order.
    TABLES: ClassVar[tuple[str, ...]] = ("structure", "actuator", "sensors")

    @property
    def is_ideal(self) -> bool:
        """True when every part is the paper's idealisation."""
        return all(getattr(self, name).is_ideal for name in self.TABLES)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """One mapping per TOML table (what ``summary.json`` records)."""
        return {name: getattr(self, name).to_dict() for name in self.TABLES}

    @classmethod
    def from_dict(cls, document: Mapping[str, Any]) -> Hardware:
        """From a mapping of tables (missing tables are ideal; unknown ones an error)."""
        unknown = sorted(set(document) - set(cls.TABLES))
        if unknown:
            raise ParameterError(f"unknown hardware table(s) {unknown}; valid: {list(cls.TABLES)}")
        parts = {
            name: _PARTS[name].from_dict(_table(document[name], name))
            for name in cls.TABLES
            if name in document
        }
        return cls(**parts)  # type: ignore[arg-type]


def describe_hardware(tables: Mapping[str, Mapping[str, Any]]) -> str:
    """The parts of :meth:`Hardware.to_dict`'s tables (as ``summary.json`` records them)
    that are not ideal, each key away from its default with its unit, for report
    headings: ``"[actuator] motor_time_constant 0.02 s; ..."`` (``"ideal"`` if none)."""
    parts = []
    for name in Hardware.TABLES:
        kind, table = _PARTS[name], tables.get(name, {})
        if kind.from_dict(table).is_ideal:
            continue
        defaults = kind().to_dict()
        units = {k: f" {u}" if u not in ("", "1") else "" for k, u in kind.UNITS.items()}
        changed = [
            f"{key} {value}{units[key]}"
            for key, value in table.items()
            if value != defaults[key] or key == "seed"
        ]
        parts.append(f"[{name}] " + ", ".join(changed))
    return "; ".join(parts) or "ideal"


def _table(value: Any, name: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ParameterError(f"[{name}] must be a table, got {value!r}")
    return value


IDEAL_HARDWARE = Hardware()
_PARTS: dict[str, type[TomlParams]] = {
    "structure": StructureParams,
    "actuator": ActuatorParams,
    "sensors": SensorParams,
}


def check_hardware(spacecraft: SpacecraftParams, hardware: object) -> Hardware:
    """``hardware`` if it is a :class:`Hardware` whose actuator can give torque on
    ``spacecraft``: a deadband below ``max_torque`` and a quantum at most ``max_torque``
    (beyond, every command gives none); else ParameterError."""
    if not isinstance(hardware, Hardware):
        raise ParameterError(f"hardware must be a Hardware, got {hardware!r}")
    actuator, u0 = hardware.actuator, spacecraft.max_torque
    if actuator.deadband >= u0:
        raise ParameterError(
            f"deadband = {actuator.deadband!r} N*m must be < max_torque = {u0!r} N*m"
        )
    if actuator.torque_quantum > u0:
        raise ParameterError(
            f"torque_quantum = {actuator.torque_quantum!r} N*m must be <= max_torque = {u0!r} N*m"
        )
    return hardware


def per_run(part: P | Sequence[P], nsim: int) -> list[P]:
    """One hardware part per run of a batch of ``nsim``: ``part`` repeated, or the
    sequence given (which must hold ``nsim``)."""
    if isinstance(part, TomlParams):
        return [part] * nsim  # type: ignore[list-item]
    parts = list(part)
    if len(parts) != nsim:
        kind = type(parts[0]).TOML_TABLE if parts else "hardware"
        raise ParameterError(f"[{kind}] needs one entry per run ({nsim}), got {len(parts)}")
    return parts


def wheel_spin_inertia(spacecraft: SpacecraftParams, actuator: ActuatorParams) -> float:
    """kg*m^2, the wheel's spin inertia: ``actuator.wheel_inertia``, or by default
    :data:`WHEEL_INERTIA_RATIO` times the hub inertia."""
    return actuator.wheel_inertia or WHEEL_INERTIA_RATIO * spacecraft.hub_inertia


#: The tables a spacecraft file may hold.
SPACECRAFT_FILE_TABLES = (SpacecraftParams.TOML_TABLE, *Hardware.TABLES)


def load_spacecraft_file(path: str | Path | None) -> tuple[SpacecraftParams, Hardware]:
    """The spacecraft and hardware of a spacecraft file (module docstring): each table
    optional, its defaults when missing; ``path`` None gives the defaults of both."""
    if path is None:
        return DEFAULT_SPACECRAFT, IDEAL_HARDWARE
    document = read_toml(Path(path), "parameter")
    extra = sorted(set(document) - set(SPACECRAFT_FILE_TABLES))
    if extra or not document:
        more = f" and {len(extra) - 5} more" if len(extra) > 5 else ""
        found = f"unknown table(s) {extra[:5]}{more}" if extra else "it is empty"
        raise ParameterError(
            f"{str(path)!r}: {found}; a spacecraft file holds {list(SPACECRAFT_FILE_TABLES)}"
        )
    table = document.get(SpacecraftParams.TOML_TABLE, {})
    spacecraft = SpacecraftParams.from_dict(_table(table, SpacecraftParams.TOML_TABLE))
    hardware = Hardware.from_dict({k: v for k, v in document.items() if k in Hardware.TABLES})
    return spacecraft, check_hardware(spacecraft, hardware)


def spacecraft_file_text(spacecraft: SpacecraftParams, hardware: Hardware) -> str:
    """The TOML text of a spacecraft file holding both (:func:`load_spacecraft_file`)."""
    return tomli_w.dumps({SpacecraftParams.TOML_TABLE: spacecraft.to_dict(), **hardware.to_dict()})
