"""A slew scenario: everything needed to run one closed-loop slew, as one frozen object.

The CLI, the figure script, the comparison and the cross-validation all describe a run
as a :class:`Scenario` and hand it to :func:`spaceslew.sim.simulate.run`; nothing else
builds plants or controllers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from spaceslew.control import smooth as _smooth
from spaceslew.control.base import DEFAULT_CONTROL_DT, Measurement, Target
from spaceslew.errors import require_finite, require_positive
from spaceslew.params import DEFAULT_SPACECRAFT, IDEAL_HARDWARE, Hardware, SpacecraftParams
from spaceslew.params.hardware import check_hardware
from spaceslew.sim.plant_registry import PLANT_NAMES, plant_entry

#: The plants' names (:data:`spaceslew.sim.plant_registry.PLANT_TABLE`): "modal" is the
#: paper's linear modal model; "modal-rotating" adds the first-order effect of the hub
#: rate on the appendages (centrifugal stiffening, in-plane softening), the reference at
#: slew rates where (rate / omega_1)^2 is no longer negligible.
PLANTS = PLANT_NAMES
#: Default run length as a multiple of the rigid-body minimum time, plus a margin in s,
#: so a run is long enough to show settling: duration = factor * t_rigid + margin.
DURATION_FACTOR = 2.5
DURATION_MARGIN_S = 5.0

# The paper's Fig 3 and Fig 4 smooth-law settings live with the law; re-exported here.
FIG3_SETTINGS = MappingProxyType(_smooth.FIG3_SETTINGS)
FIG4_SETTINGS = MappingProxyType(_smooth.FIG4_SETTINGS)


@dataclass(frozen=True)
class Scenario:
    """One closed-loop slew to run.

    Attributes:
        spacecraft: the plant's (and, unless ``design`` says otherwise, the controller's)
            parameters.
        plant: ``"mujoco"`` (dm_control environment), ``"modal"`` (the paper's linear
            reference model) or ``"modal-rotating"`` (with the rate-induced stiffness).
        law: controller name (``"bang-bang"``, ``"smooth"``, ... see spaceslew.control.registry).
        settings: the law's design settings (e.g. T1, alpha, beta, phi, tanh_unit).
        initial_error: rad, e0 = theta0 - theta_target(0) (a rest-to-rest slew of angle A
            is e0 = -A).
        initial_error_rate: rad/s, e_dot0.
        target_acceleration: rad/s^2, constant target acceleration (0: fixed/constant rate).
        n_segments: MuJoCo segments per appendage (None: the model default).
        calibration: the MuJoCo springs' calibration, one of
            :data:`spaceslew.models.mjcf.CALIBRATIONS` (None: the model default).
            ``n_segments``, ``calibration`` and ``modal_method`` are the plants' options:
            each plant takes those its registry entry lists
            (:mod:`spaceslew.sim.plant_registry`), in a single run and a batch alike.
        duration: s (None: DURATION_FACTOR * t_rigid + DURATION_MARGIN_S).
        control_dt: s, control period (zero-order hold between control steps).
        design: parameters the controller is designed on (None: ``spacecraft``); the
            robustness study disperses ``spacecraft`` while keeping ``design`` nominal.
        modal_method: ``"zoh"`` or ``"rk4"`` for the modal plant.
        allow_unstable: run even if the sampled law is unstable at ``control_dt``
            (:func:`spaceslew.sim.loop.check_sampled_stability`).
        force: run even if the estimated wall time is above the limit of
            :mod:`spaceslew.sim.cost` (the physics-step cap still holds).
        hardware: the plant's structural damping, actuator and sensors
            (:mod:`spaceslew.params.hardware`; default: the paper's ideal ones). The law
            is designed on ``design`` alone and sees the hub through the sensors.
    """

    spacecraft: SpacecraftParams = DEFAULT_SPACECRAFT
    plant: str = "mujoco"
    law: str = "smooth"
    settings: Mapping[str, Any] = field(default_factory=lambda: dict(FIG3_SETTINGS))
    initial_error: float = -math.radians(15.0)
    initial_error_rate: float = 0.0
    target_acceleration: float = 0.0
    n_segments: int | None = None
    calibration: str | None = None
    duration: float | None = None
    control_dt: float = DEFAULT_CONTROL_DT
    design: SpacecraftParams | None = None
    modal_method: str = "zoh"
    allow_unstable: bool = False
    force: bool = False
    hardware: Hardware = IDEAL_HARDWARE

    def __post_init__(self) -> None:
        plant_entry(self.plant)
        for name in ("initial_error", "initial_error_rate", "target_acceleration"):
            require_finite(name, getattr(self, name))
        require_positive("control_dt", self.control_dt)
        if self.duration is not None:
            require_positive("duration", self.duration)
        object.__setattr__(self, "settings", dict(self.settings))  # own copy; picklable
        check_hardware(self.spacecraft, self.hardware)

    @property
    def design_params(self) -> SpacecraftParams:
        return self.spacecraft if self.design is None else self.design

    def target(self) -> Target:
        """The target: at 0 rad and rest at t = 0, accelerating at ``target_acceleration``."""
        return Target(acceleration=self.target_acceleration)

    def start(self) -> Measurement:
        """The hub's measurement at t = 0: the target's state plus the initial error."""
        angle, rate, _ = self.target().state(0.0)
        return Measurement(angle + self.initial_error, rate + self.initial_error_rate)

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)


def rest_to_rest(angle_deg: float, **kwargs: Any) -> Scenario:
    """A rest-to-rest slew of ``angle_deg`` degrees (e0 = -angle, as the paper's figures)."""
    return Scenario(initial_error=-math.radians(angle_deg), **kwargs)


#: s, the Fig 6 run: after the interception (~5.4 s) the tracking error slides in with a
#: ~9 s time constant, so the slew settles (0.05 deg, 0.05 deg/s) only at ~33 s.
FIG6_DURATION_S = 40.0


def fig6_tracking(**kwargs: Any) -> Scenario:
    """The paper's Fig 6 case: e0 = -57.3 deg, e_dot0 = 2 deg/s, target accel 5 deg/s^2,
    run for FIG6_DURATION_S unless ``duration`` is given."""
    kwargs.setdefault("duration", FIG6_DURATION_S)
    return Scenario(
        initial_error=-math.radians(57.3),
        initial_error_rate=math.radians(2.0),
        target_acceleration=math.radians(5.0),
        **kwargs,
    )
