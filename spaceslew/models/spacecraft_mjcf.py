"""The spacecraft's MJCF from its springs: hub on ``hub_hinge``, reaction wheel, segmented
appendages (the building blocks of :mod:`spaceslew.models.mjcf_blocks`).

:func:`spacecraft_chain_spec` builds the model with given spring stiffnesses (or the
uncalibrated ``EI/h``) and damping tendons; the calibration front end
(:mod:`spaceslew.models.calibration`) fits the springs on it, and
:func:`spaceslew.models.mjcf.spacecraft_spec` puts the two together.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco

from spaceslew.errors import ParameterError
from spaceslew.models import damping
from spaceslew.models.mjcf_blocks import (
    HINGE,
    VISUAL,
    VISUAL_THICKNESS,
    WHEEL_MASS_RATIO,
    Z_AXIS,
    Beam,
    add_appendage,
    add_sensor,
    add_wheel,
    disc_inertia,
    finish_spec,
    new_spec,
    polar,
    set_inertial,
)
from spaceslew.params import IDEAL_HARDWARE, SpacecraftParams, wheel_spin_inertia

__all__ = ["MAX_HINGES", "hub_mass", "spacecraft_beam", "spacecraft_chain_spec"]

#: Most hinges (appendages x segments) in one spacecraft model: the stiffness calibration
#: solves a dense eigenproblem of that size (measured: 1,282 DOF, 64 x 20, build 2.2 s;
#: cost ~n^3, memory ~n^2: 1,000 x 20 took minutes and 12.9 GB before failing).
MAX_HINGES = 1280


def spacecraft_beam(params: SpacecraftParams) -> Beam:
    """The appendage of ``params`` as a :class:`Beam`."""
    return Beam(
        params.appendage_length, params.linear_density, params.flexural_rigidity, params.tip_mass
    )


def hub_mass(params: SpacecraftParams) -> float:
    """kg, the hub's mass: a uniform disc of radius ``hub_radius`` with ``hub_inertia``.

    A project choice: with the hub on a hinge about a fixed axis through its centre the
    hub mass enters no equation of the planar dynamics.
    """
    return 2.0 * params.hub_inertia / params.hub_radius**2


def spacecraft_chain_spec(
    params: SpacecraftParams,
    n_segments: int,
    timestep: float | None,
    integrator: str,
    hinge_stiffness: Sequence[float] | None,
    wheel_inertia: float | None = None,
    tendons: tuple[damping.DampingTendon, ...] = (),
) -> mujoco.MjSpec:
    """The spacecraft with springs ``hinge_stiffness`` (N*m/rad per spring, root first,
    the same on every appendage; None: ``EI/h``), the wheel's spin inertia
    ``wheel_inertia`` (kg*m^2; None: the default of :func:`spacecraft_spec`) and the
    modal damping ``tendons`` (none: undamped)."""
    hinges = params.n_appendages * n_segments
    if hinges > MAX_HINGES:
        raise ParameterError(
            f"n_appendages x n_segments = {params.n_appendages} x {n_segments} = {hinges} "
            f"hinges; the MuJoCo model allows at most {MAX_HINGES} (fewer segments?)"
        )
    spec = new_spec("spacecraft", integrator)
    hub = spec.worldbody.add_body(name="hub", pos=[0.0, 0.0, 0.0])
    hub.add_joint(name="hub_hinge", type=HINGE, axis=list(Z_AXIS))
    wheel_mass = WHEEL_MASS_RATIO * hub_mass(params)
    set_inertial(
        hub, hub_mass(params) - wheel_mass, [0.0, 0.0, 0.0], disc_inertia(params.hub_inertia)
    )
    hub.add_geom(
        name="hub_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[params.hub_radius, VISUAL_THICKNESS, 0.0],
        rgba=[0.55, 0.6, 0.7, 1.0],
        **VISUAL,
    )
    hub.add_site(name="hub_site", pos=[0.0, 0.0, 0.0])
    spin_inertia = wheel_inertia
    if spin_inertia is None:
        spin_inertia = wheel_spin_inertia(params, IDEAL_HARDWARE.actuator)
    names = ("wheel", "wheel_spin", "wheel_motor")
    add_wheel(spec, hub, names, spin_inertia, wheel_mass, params.max_torque)
    beam = spacecraft_beam(params)
    for k in range(params.n_appendages):
        angle = 2.0 * math.pi * k / params.n_appendages
        root = polar(params.hub_radius, angle)
        add_appendage(hub, f"app{k}", root, angle, beam, n_segments, hinge_stiffness)
    damping.add_damping_tendons(spec, tendons, params.n_appendages)
    add_sensor(
        spec, "hub_angle", mujoco.mjtSensor.mjSENS_JOINTPOS, mujoco.mjtObj.mjOBJ_JOINT, "hub_hinge"
    )
    add_sensor(
        spec, "hub_gyro", mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtObj.mjOBJ_SITE, "hub_site"
    )
    add_sensor(
        spec,
        "wheel_speed",
        mujoco.mjtSensor.mjSENS_JOINTVEL,
        mujoco.mjtObj.mjOBJ_JOINT,
        "wheel_spin",
    )
    return finish_spec(spec, integrator, timestep)
