"""A two-body slew to run: :class:`R2P2Scenario`, as one frozen object, and the smooth-law
settings R2P2 uses by default.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.control.multibody import (
    SCENARIOS,
    TwoBodySlew,
    check_lateral_loop,
    default_cutoff,
)
from spaceslew.errors import ParameterError, require_finite, require_positive
from spaceslew.params import DEFAULT_R2P2, IDEAL_HARDWARE, Hardware, R2P2Params
from spaceslew.r2p2.hardware import check_r2p2_hardware

__all__ = [
    "DEFAULT_ANGLE_DEG",
    "PLANTS",
    "R2P2_SMOOTH_SETTINGS",
    "R2P2Scenario",
    "default_settings",
]

PLANTS = ("mujoco", "rigid")


#: deg, default rest-to-rest slew of body B (the paper's Fig 8).
DEFAULT_ANGLE_DEG = 10.0


#: The smooth law's settings for R2P2 (T1 s; alpha, beta dimensionless; phi rad/s),
#: chosen by measurement: see :func:`default_settings`.
R2P2_SMOOTH_SETTINGS = MappingProxyType(
    {"T1": 0.35, "alpha": 0.97, "beta": 0.97, "phi": 0.0, "tanh_unit": "rad"}
)


@dataclass(frozen=True)
class R2P2Scenario:
    """One closed-loop slew of the two-body system.

    Attributes:
        params: the system (plant and design).
        scenario: ``"synchronized"`` or ``"flexible-only"``.
        plant: ``"mujoco"`` or ``"rigid"``.
        angle: rad, B's rest-to-rest slew (target attitude; B starts at 0).
        offset: m, initial joint offset Y0.
        settings: keyword arguments of the smooth law (:data:`R2P2_SMOOTH_SETTINGS`).
        omega_n: rad/s, cutoff of the lateral damping, eq (57) (None: the default of
            :func:`spaceslew.control.multibody.default_cutoff`).
        n_segments: MuJoCo segments per appendage (None: the model default).
        duration: s (None: ``DURATION_FACTOR t_rigid + DURATION_MARGIN_S``).
        control_dt: s, control period.
        allow_unstable: run even if the sampled smooth profile is unstable at
            ``control_dt``.
        force: run even if the estimated wall time is above the limit.
        hardware: the motors' drives, B's sensors and B's structural damping, the
            tables of a spacecraft file (:mod:`spaceslew.r2p2.hardware`; default: the
            paper's ideal ones).
    """

    params: R2P2Params = DEFAULT_R2P2
    scenario: str = SCENARIOS[0]
    plant: str = "mujoco"
    angle: float = math.radians(DEFAULT_ANGLE_DEG)
    offset: float = 0.0
    settings: Mapping[str, Any] = field(default_factory=lambda: dict(R2P2_SMOOTH_SETTINGS))
    omega_n: float | None = None
    n_segments: int | None = None
    duration: float | None = None
    control_dt: float = DEFAULT_CONTROL_DT
    allow_unstable: bool = False
    force: bool = False
    hardware: Hardware = IDEAL_HARDWARE

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ParameterError(f"plant must be one of {list(PLANTS)}, got {self.plant!r}")
        if self.scenario not in SCENARIOS:
            raise ParameterError(
                f"unknown scenario {self.scenario!r}; available: {', '.join(SCENARIOS)}"
            )
        require_finite("angle", self.angle)
        require_finite("offset", self.offset)
        require_positive("control_dt", self.control_dt)
        if self.duration is not None:
            require_positive("duration", self.duration)
        object.__setattr__(self, "settings", dict(self.settings))  # own copy; picklable
        if self.omega_n is not None:
            require_positive("omega_n", self.omega_n)
        omega_n = default_cutoff(self.params) if self.omega_n is None else self.omega_n
        check_lateral_loop(self.params, omega_n, self.offset)
        check_r2p2_hardware(self.params, self.hardware)

    def controller(self) -> TwoBodySlew:
        """The scenario's controller (refuses limits beyond the physical ones)."""
        return TwoBodySlew(self.params, self.scenario, smooth=self.settings, omega_n=self.omega_n)

    def with_(self, **changes: Any) -> R2P2Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)


def default_settings() -> dict[str, Any]:
    """The smooth-law settings used for R2P2 unless given (:data:`R2P2_SMOOTH_SETTINGS`).

    Fig 3's T1 = 0.35 s, beta = 0.97 and phi = 0 with ``tanh_unit="rad"``, and
    ``alpha = 0.97`` instead of 0.93. Measured on 10 deg slews (MuJoCo, N = 10, 1 kHz):

    * ``alpha = 0.93``: ``1 - alpha = 0.07`` rad is not small against the 0.17 rad
      slew, so the torque leaves saturation long before the switch; the state reaches
      the switching line too fast, overshoots 2.8 % and creeps back along the line,
      whose slope near the origin has the time constant ``|e_switch| / (1 - beta)`` =
      2.9 s: settled only at 8.0 s (3.4 t_rigid), synchronised.
    * ``alpha >= 0.98`` (and ``tanh_unit="deg"``): the profile is at its limit for
      long stretches, and :class:`TwoBodySlew` adds the lateral damping of eq (57) on
      top, then clips each actuator at its physical limit. The saturating actuator's
      derived limit *is* its physical limit (U_A synchronised, U_B flexible-only), so
      any damping increment is cut from that actuator alone: the constant ratios break
      and the body no loop watches drifts (flexible-only, alpha = 0.99: A turned
      0.49 deg on MuJoCo, 5 % of the slew; alpha = 0.98: 0.008 deg but U_B pinned at
      its limit). ``tanh_unit="deg"`` with Fig 3's values is also unstable at 1 kHz
      (``max_stable_step`` = 0.1 ms).
    * ``alpha = 0.97``: the profile peaks at 0.995 of the limit, leaving room for the
      damping; on MuJoCo (N = 10, 1 kHz) the commands stay within their derived limits,
      the synchronised slew settles at 1.4 t_rigid with 0.6 % overshoot and ~1e-10 J of
      residual elastic energy, and A stays within 0.001 deg flexible-only.

    beta = 0.98-0.99 settles the synchronised slew sooner (2.6 s) but leaves ~1e-5 J
    of vibration at the settling time and slows the flexible-only one (the line's slope
    near the origin flattens as beta -> 1); beta = 0.95 overshoots 2.7 %.
    """
    return dict(R2P2_SMOOTH_SETTINGS)
