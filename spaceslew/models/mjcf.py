"""MuJoCo models (``mujoco.MjSpec``) of the flexible spacecraft, calibrated.

Builders are pure functions of the frozen parameter objects of :mod:`spaceslew.params`,
in three modules besides this one: the building blocks shared with the two-body model
(:mod:`spaceslew.models.mjcf_blocks`: rigid finite elements, wheel, sensors, options),
the spacecraft's MJCF from its springs (:mod:`spaceslew.models.spacecraft_mjcf`), and the
calibration front end (:mod:`spaceslew.models.calibration`: which stiffness each spring
gets, and the modal damping tendons). :func:`spacecraft_spec` puts them together; the
names of all three are also read from here.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np

from spaceslew.models import damping
from spaceslew.models.calibration import (
    CALIBRATIONS,
    DEFAULT_CALIBRATION,
    calibration_of,
    check_calibration,
    hinge_stiffness,
    modal_damping,
    spring_calibration,
    stiffness_calibration,
)
from spaceslew.models.linearize import antisymmetric_frequencies_hz
from spaceslew.models.mjcf_blocks import (
    AXIAL_INERTIA_RATIO,
    HINGE,
    SLIDE,
    VISUAL,
    VISUAL_THICKNESS,
    WHEEL_INERTIA_RATIO,
    WHEEL_MASS_RATIO,
    Z_AXIS,
    Beam,
    RigidPiece,
    add_appendage,
    add_motor,
    add_sensor,
    add_wheel,
    check_params,
    checked_segments,
    disc_inertia,
    element_layout,
    finish_spec,
    joint_sensors,
    new_spec,
    polar,
    rod_inertia,
    set_inertial,
    spring_stiffness,
    yaw_quat,
)
from spaceslew.models.segments import DEFAULT_N_SEGMENTS, MAX_N_SEGMENTS
from spaceslew.models.spacecraft_mjcf import (
    MAX_HINGES,
    hub_mass,
    spacecraft_beam,
    spacecraft_chain_spec,
)
from spaceslew.models.timestep import DEFAULT_INTEGRATOR, INTEGRATORS, check_integrator
from spaceslew.params import DEFAULT_SPACECRAFT, IDEAL_HARDWARE, SpacecraftParams, StructureParams

__all__ = [
    "AXIAL_INERTIA_RATIO", "CALIBRATIONS", "DEFAULT_CALIBRATION", "DEFAULT_N_SEGMENTS",
    "HINGE", "INTEGRATORS", "MAX_HINGES", "MAX_N_SEGMENTS", "SLIDE", "VISUAL",
    "VISUAL_THICKNESS", "WHEEL_INERTIA_RATIO", "WHEEL_MASS_RATIO", "Z_AXIS", "Beam",
    "RigidPiece", "add_appendage", "add_motor", "add_sensor", "add_wheel",
    "calibration_of", "check_calibration", "check_params", "checked_segments",
    "disc_inertia", "element_layout", "finish_spec", "hinge_stiffness", "hub_mass",
    "joint_sensors", "modal_damping", "mujoco_frequencies_hz", "new_spec", "polar",
    "rod_inertia", "set_inertial", "spacecraft_beam", "spacecraft_chain_spec",
    "spacecraft_model", "spacecraft_spec", "spring_calibration", "spring_stiffness",
    "stiffness_calibration", "yaw_quat",
]  # fmt: skip


def spacecraft_spec(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    calibration: str = DEFAULT_CALIBRATION,
    wheel_inertia: float | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> mujoco.MjSpec:
    """The flexible spacecraft: hub on ``hub_hinge``, reaction wheel, segmented appendages.

    Args:
        params: the spacecraft.
        n_segments: rigid finite elements per appendage (>= 1).
        timestep: s; None picks :func:`spaceslew.models.timestep.default_timestep` of the
            model's highest natural frequency, a value is validated against the limit.
        integrator: one of :data:`spaceslew.models.timestep.INTEGRATORS`.
        calibration: the springs, one of :data:`CALIBRATIONS` (module docstring).
        wheel_inertia: kg*m^2, the wheel's spin inertia (None: WHEEL_INERTIA_RATIO times
            the hub inertia, :func:`spaceslew.params.wheel_spin_inertia`'s default). It
            does not change the structure's modes (the wheel spins freely about the hub
            axis), so the springs' calibration does not depend on it.
        structure: structural damping: ideal (no dampers, the canonical models), or
            one fixed tendon per flexible mode giving it its ``zeta_i``
            (:func:`modal_damping`).

    Raises:
        ParameterError: bad ``params``, ``n_segments``, ``integrator`` or ``calibration``.
        TimestepError: ``timestep`` above the integrator's stability limit.
    """
    check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    check_integrator(integrator)
    record = spring_calibration(params, n_segments, check_calibration(calibration))
    tendons: tuple[damping.DampingTendon, ...] = ()
    if not structure.is_ideal:
        tendons = modal_damping(params, n_segments, calibration, structure)
    spec = spacecraft_chain_spec(
        params, n_segments, timestep, integrator, record.stiffness, wheel_inertia, tendons
    )
    provenance = {**record.provenance(), "n_segments": n_segments}
    spec.add_text(name="calibration", data=json.dumps(provenance, sort_keys=True))
    return spec


def spacecraft_model(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    calibration: str = DEFAULT_CALIBRATION,
    wheel_inertia: float | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> mujoco.MjModel:
    """The compiled :func:`spacecraft_spec`."""
    spec = spacecraft_spec(
        params, n_segments, timestep, integrator, calibration, wheel_inertia, structure
    )
    return spec.compile()


def mujoco_frequencies_hz(
    params: SpacecraftParams,
    n_segments: int | None = None,
    n_modes: int = 7,
    calibration: str = DEFAULT_CALIBRATION,
) -> np.ndarray:
    """Hz, antisymmetric frequencies of the linearised MuJoCo spacecraft (entry 0 = 0 Hz).

    Same length and ordering as the modal model's ``frequencies_hz`` for ``n_modes``;
    ``calibration`` as in :func:`spacecraft_spec`.
    """
    n = DEFAULT_N_SEGMENTS if n_segments is None else n_segments
    model = spacecraft_model(params, n_segments=n, calibration=calibration)
    return antisymmetric_frequencies_hz(model, params.n_appendages, n, n_modes)
