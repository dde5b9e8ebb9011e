"""MuJoCo models (``mujoco.MjSpec``) of the flexible spacecraft and of the R2P2 system.

Builders are pure functions of the frozen parameter objects of :mod:`spaceslew.params`.
Both models are planar (every joint is a z-hinge or an in-plane slide), have no gravity
and no contacts (visual geoms only), compute energy, and name every element.

Appendages are *rigid finite elements* (see ``models/README.md``, derivation steps 1-6):
a beam of length ``L`` is cut into ``N`` elements of length ``h = L/N``; each element's
flexibility is lumped into one rotational spring ``k = EI/h`` at the element's centre, and
the material between consecutive springs is one rigid body with the exact mass and
in-plane inertia of the beam piece it spans. The chain is therefore

* ``app{k}_root``: the root half-element ``[0, h/2]``, welded to its parent (no joint);
* ``app{k}_seg{j}`` for ``j = 0..N-2``: the full piece ``[(j+1/2)h, (j+3/2)h]``;
* ``app{k}_seg{N-1}``: the tip half-element ``[L - h/2, L]``, carrying the tip mass;

each ``app{k}_seg{j}`` hinged to its predecessor by ``app{k}_j{j}`` at ``(j+1/2)h``.
Frequencies converge to the Euler-Bernoulli beam as ``O(1/N^2)``; placing the springs
at the element roots instead converges only as ``O(1/N)``.

Calibration (spacecraft only, on by default): every spring is scaled by one factor
``c_N = (f_1 / f_1^RFE)^2`` that puts the first antisymmetric frequency on the exact
continuum value of :mod:`spaceslew.frequency_equation` (the frequencies scale as
``sqrt(c)`` when all springs do). The other modes keep an ``O(1/N^2)`` error, smaller
than uncalibrated (derivation step 6, convergence table).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from spaceslew.errors import ParameterError, require_int, require_positive
from spaceslew.frequency_equation import antisymmetric_frequencies_hz as exact_frequencies_hz
from spaceslew.linearize import antisymmetric_modes, highest_frequency
from spaceslew.params import DEFAULT_R2P2, DEFAULT_SPACECRAFT, R2P2Params, SpacecraftParams
from spaceslew.timestep import DEFAULT_INTEGRATOR, INTEGRATORS, check_integrator, resolve_timestep

#: Segments per appendage of the canonical spacecraft model (chosen by measurement:
#: models/README.md, "Convergence table"; scripts/integrator_study.py).
DEFAULT_N_SEGMENTS = 20
#: Segments per appendage of the canonical R2P2 model (stiffer, shorter beams: flexible
#: frequencies within 0.23-0.8 % of the N -> infinity extrapolation, models/README.md).
R2P2_DEFAULT_N_SEGMENTS = 10

#: Reaction wheel spin inertia as a fraction of the carrying body's inertia (project
#: choice; a wheel's spin inertia is ~0.1-1 % of a small spacecraft's). It does not enter
#: the hub dynamics (the motor torque acts on the hub whatever the wheel inertia), only
#: the wheel speed.
WHEEL_INERTIA_RATIO = 0.005
#: Reaction wheel mass as a fraction of the carrying body's mass (project choice). The
#: carrying body's own inertial mass is reduced by the same amount, so body + wheel have
#: exactly the parameter mass; the wheel sits on the spin axis.
WHEEL_MASS_RATIO = 0.02
#: kg, mass of R2P2's gimbal carriage (the body between the lateral slide and the
#: hinge). MuJoCo refuses massless moving bodies. ``r2p2_dynamics`` takes it into account
#: (``carriage_mass``); ignoring it changes the rigid acceleration map by 5.7e-8 relative.
CARRIAGE_MASS = 1e-6
#: kg*m^2, the carriage's (isotropic) inertia: a 1e-6 kg particle of ~1 cm.
CARRIAGE_INERTIA = 1e-10
#: Ratio of a slender segment's axial (local x) inertia to its bending inertia: only
#: keeps the inertia tensor positive definite, no degree of freedom rotates about x.
AXIAL_INERTIA_RATIO = 1e-3
#: m, height (z extent) of the visual geoms; visual only.
_VISUAL_THICKNESS = 0.02

#: Visual-only geoms: no collisions (contacts are also disabled model-wide).
_VISUAL = {"contype": 0, "conaffinity": 0, "group": 1}
_HINGE = mujoco.mjtJoint.mjJNT_HINGE
_SLIDE = mujoco.mjtJoint.mjJNT_SLIDE
_Z_AXIS = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Beam:
    """One uniform cantilevered appendage, in SI units.

    Attributes:
        length: m, root to tip.
        linear_density: kg/m.
        flexural_rigidity: N*m^2, EI for in-plane bending.
        tip_mass: kg, point mass at the tip.
    """

    length: float
    linear_density: float
    flexural_rigidity: float
    tip_mass: float = 0.0


@dataclass(frozen=True)
class RigidPiece:
    """A rigid piece ``[start, end]`` of a beam (m, from the root) and its joint.

    Attributes:
        start: m, inner end; the joint (if any) is here.
        end: m, outer end.
        jointed: whether a spring hinge joins the piece to its inner neighbour.
    """

    start: float
    end: float
    jointed: bool

    @property
    def length(self) -> float:
        return self.end - self.start


#: Most segments per appendage a model may have: stepping cost grows about as N^3 and
#: the timestep as 1/N^2 (N = 40 already runs ~2.3 s per simulated second).
MAX_N_SEGMENTS = 200


def checked_segments(n_segments: object) -> int:
    """``n_segments`` if it is an integer in [1, MAX_N_SEGMENTS]."""
    n = require_int("n_segments", n_segments, minimum=1)
    if n > MAX_N_SEGMENTS:
        raise ParameterError(f"n_segments must be <= {MAX_N_SEGMENTS}, got {n}")
    return n


def element_layout(length: float, n_segments: int) -> list[RigidPiece]:
    """The rigid pieces of the rigid-finite-element chain (derivation step 2).

    Springs at the element centres ``s_j = (j + 1/2) h``, ``h = length / n_segments``,
    split the beam into a welded root half ``[0, h/2]``, ``n_segments - 1`` full pieces
    and a tip half ``[length - h/2, length]``.

    Raises:
        ParameterError: if ``n_segments < 1`` or ``length <= 0``.
    """
    n = checked_segments(n_segments)
    h = require_positive("length", length) / n
    bounds = [0.0] + [(j + 0.5) * h for j in range(n)] + [length]
    return [
        RigidPiece(start=bounds[i], end=bounds[i + 1], jointed=i > 0)
        for i in range(len(bounds) - 1)
    ]


def spring_stiffness(beam: Beam, n_segments: int) -> float:
    """N*m/rad, ``k = EI / h`` of every spring (derivation step 3).

    One element ``[j h, (j+1) h]`` under a uniform bending moment ``m`` turns its end
    sections by ``m h / EI`` relative to each other: the spring at its centre with
    ``k = EI/h`` gives the same relative rotation.
    """
    n = checked_segments(n_segments)
    return beam.flexural_rigidity * n / beam.length


def _piece_inertial(beam: Beam, piece: RigidPiece, with_tip: bool) -> tuple[float, float, float]:
    """(mass kg, centre of mass m along the piece from its start, in-plane inertia kg*m^2).

    A slender uniform rod ``rho * l`` with in-plane inertia ``rho l^3 / 12`` about its
    centre (derivation step 4); the tip mass, a point at the piece's end, shifts the
    centre of mass and adds ``m_tip d^2`` (parallel axes).
    """
    rod_mass = beam.linear_density * piece.length
    rod_com = piece.length / 2.0
    rod_inertia = rod_mass * piece.length**2 / 12.0
    if not with_tip or beam.tip_mass == 0.0:
        return rod_mass, rod_com, rod_inertia
    mass = rod_mass + beam.tip_mass
    com = (rod_mass * rod_com + beam.tip_mass * piece.length) / mass
    inertia = (
        rod_inertia + rod_mass * (com - rod_com) ** 2 + beam.tip_mass * (piece.length - com) ** 2
    )
    return mass, com, inertia


def _set_inertial(
    body: mujoco.MjsBody, mass: float, com: Sequence[float], inertia: Sequence[float]
) -> None:
    """Explicit inertial (kg, m, kg*m^2 principal about the centre of mass, body axes).

    ``ipos`` must be set explicitly: MjSpec's XML writer silently drops the inertial
    clause of a body whose ``ipos`` was left undefined (tests/test_models_checked_in.py).
    """
    body.mass = mass
    body.ipos = list(com)
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = list(inertia)
    body.explicitinertial = True


def _rod_inertia(izz: float) -> list[float]:
    """Principal inertia of a slender piece along its local x with in-plane inertia ``izz``."""
    return [AXIAL_INERTIA_RATIO * izz, izz, izz]


def _disc_inertia(izz: float) -> list[float]:
    """Principal inertia of a thin disc (or plate) in the xy plane with polar inertia ``izz``."""
    return [izz / 2.0, izz / 2.0, izz]


def _polar(radius: float, angle: float) -> list[float]:
    """m, the point at ``radius`` and ``angle`` (rad) in the xy plane, round-off zeros
    (e.g. ``cos(pi/2)``) made exact."""
    point = [radius * math.cos(angle), radius * math.sin(angle), 0.0]
    return [0.0 if abs(x) < 1e-14 * radius else x for x in point]


def _yaw_quat(angle: float) -> list[float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` rad about z."""
    return [math.cos(angle / 2.0), 0.0, 0.0, math.sin(angle / 2.0)]


def add_appendage(
    parent: mujoco.MjsBody,
    prefix: str,
    root: Sequence[float],
    angle: float,
    beam: Beam,
    n_segments: int,
    stiffness_factor: float = 1.0,
) -> mujoco.MjsBody:
    """Attach one rigid-finite-element appendage to ``parent``; return its last segment.

    Args:
        parent: the body the appendage is clamped to.
        prefix: element name prefix, e.g. ``"app0"``.
        root: m, clamp position in the parent's frame.
        angle: rad, direction of the undeformed appendage in the parent's frame (about z).
        beam: the appendage's properties.
        n_segments: number of elements N (= springs = jointed segments).
        stiffness_factor: calibration factor applied to every spring (1: ``EI/h``).

    The tip site ``{prefix}_tip`` sits at the tip (the last segment's outer end).
    """
    pieces = element_layout(beam.length, n_segments)
    stiffness = stiffness_factor * spring_stiffness(beam, n_segments)
    body = parent.add_body(name=f"{prefix}_root", pos=list(root), quat=_yaw_quat(angle))
    for index, piece in enumerate(pieces):
        is_tip = index == len(pieces) - 1
        if piece.jointed:
            j = index - 1
            offset = piece.start - pieces[index - 1].start
            body = body.add_body(name=f"{prefix}_seg{j}", pos=[offset, 0.0, 0.0])
            body.add_joint(
                name=f"{prefix}_j{j}", type=_HINGE, axis=list(_Z_AXIS), stiffness=stiffness
            )
        mass, com, izz = _piece_inertial(beam, piece, with_tip=is_tip)
        _set_inertial(body, mass, [com, 0.0, 0.0], _rod_inertia(izz))
        body.add_geom(
            name=f"{body.name}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[piece.length / 2.0, 0.0, 0.0],
            size=[piece.length / 2.0, _VISUAL_THICKNESS / 2.0, _VISUAL_THICKNESS / 2.0],
            rgba=[0.85, 0.75, 0.2, 1.0],
            **_VISUAL,
        )
    body.add_site(name=f"{prefix}_tip", pos=[pieces[-1].length, 0.0, 0.0])
    return body


def _new_spec(name: str, integrator: str) -> mujoco.MjSpec:
    """An empty planar model: no gravity, no contacts, energy on, explicit inertials."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = INTEGRATORS[check_integrator(integrator)]
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return spec


def _add_wheel(
    spec: mujoco.MjSpec,
    carrier: mujoco.MjsBody,
    names: tuple[str, str, str],
    spin_inertia: float,
    mass: float,
    max_torque: float,
) -> None:
    """A reaction wheel on ``carrier``'s z axis, with a motor whose control is the torque on
    the carrier.

    The motor acts on the spin joint with gear -1: the wheel receives ``-ctrl`` and, by
    reaction, the carrier ``+ctrl``, whatever the wheel's inertia (``I_s theta_dd = ctrl``
    for the carrier, ``J (theta_dd + psi_dd) = -ctrl`` for the wheel). ``ctrl`` is clamped
    by MuJoCo to ``+-max_torque`` (ctrllimited): the saturation ``u0`` of the paper's eq 6.

    Args:
        names: (body, spin joint, motor) names.
    """
    body_name, joint_name, motor_name = names
    wheel = carrier.add_body(name=body_name, pos=[0.0, 0.0, 0.0])
    wheel.add_joint(name=joint_name, type=_HINGE, axis=list(_Z_AXIS))
    _set_inertial(wheel, mass, [0.0, 0.0, 0.0], _disc_inertia(spin_inertia))
    wheel.add_geom(
        name=f"{body_name}_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[math.sqrt(2.0 * spin_inertia / mass), _VISUAL_THICKNESS, 0.0],
        pos=[0.0, 0.0, 2.0 * _VISUAL_THICKNESS],
        rgba=[0.3, 0.3, 0.35, 1.0],
        **_VISUAL,
    )
    _add_motor(spec, motor_name, joint_name, gear=-1.0, limit=max_torque)


def _add_motor(spec: mujoco.MjSpec, name: str, joint: str, gear: float, limit: float) -> None:
    """A direct motor (force = gear * ctrl) on ``joint`` with ``ctrl`` clamped to +-limit."""
    spec.add_actuator(
        name=name,
        target=joint,
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        gear=[gear, 0.0, 0.0, 0.0, 0.0, 0.0],
        ctrllimited=1,
        ctrlrange=[-limit, limit],
    )


def _add_sensor(
    spec: mujoco.MjSpec, name: str, kind: mujoco.mjtSensor, objtype: mujoco.mjtObj, obj: str
) -> None:
    spec.add_sensor(name=name, type=kind, objtype=objtype, objname=obj)


def _joint_sensors(spec: mujoco.MjSpec, sensors: dict[str, tuple[str, str]]) -> None:
    """``{sensor name: ("pos" | "vel", joint)}`` as jointpos / jointvel sensors."""
    kinds = {"pos": mujoco.mjtSensor.mjSENS_JOINTPOS, "vel": mujoco.mjtSensor.mjSENS_JOINTVEL}
    for name, (kind, joint) in sensors.items():
        _add_sensor(spec, name, kinds[kind], mujoco.mjtObj.mjOBJ_JOINT, joint)


def _finish(spec: mujoco.MjSpec, integrator: str, timestep: float | None) -> mujoco.MjSpec:
    """Add the ``rest`` keyframe and set the timestep from the compiled model's
    highest natural frequency (default) or validate the user's (TimestepError)."""
    nq = len(spec.joints)
    spec.add_key(
        name="rest", time=0.0, qpos=[0.0] * nq, qvel=[0.0] * nq, ctrl=[0.0] * len(spec.actuators)
    )
    omega_max = highest_frequency(spec.compile())
    spec.option.timestep = resolve_timestep(omega_max, integrator, timestep)
    return spec


def _check_params(params: object, expected: type) -> None:
    if not isinstance(params, expected):
        raise ParameterError(
            f"expected {expected.__name__}, got {type(params).__name__} ({params!r})"
        )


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


def stiffness_calibration(params: SpacecraftParams, n_segments: int) -> float:
    """The factor ``c_N = (f_1 / f_1^RFE)^2`` that makes the first antisymmetric frequency
    of the chain model exact (module docstring)."""
    _check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    model = _spacecraft_spec(params, n_segments, None, DEFAULT_INTEGRATOR, 1.0).compile()
    omega, _ = antisymmetric_modes(model, params.n_appendages, n_segments)
    exact = 2.0 * math.pi * float(exact_frequencies_hz(params, 1)[0])
    return (exact / float(omega[1])) ** 2


def spacecraft_spec(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    calibrated: bool = True,
) -> mujoco.MjSpec:
    """The flexible spacecraft: hub on ``hub_hinge``, reaction wheel, segmented appendages.

    Args:
        params: the spacecraft.
        n_segments: rigid finite elements per appendage (>= 1).
        timestep: s; None picks :func:`spaceslew.timestep.default_timestep` of the
            model's highest natural frequency, a value is validated against the limit.
        integrator: one of :data:`spaceslew.timestep.INTEGRATORS`.
        calibrated: scale the springs by :func:`stiffness_calibration` (default) or
            use ``k = EI/h`` as derived.

    Raises:
        ParameterError: bad ``params``, ``n_segments`` or ``integrator``.
        TimestepError: ``timestep`` above the integrator's stability limit.
    """
    _check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    check_integrator(integrator)
    factor = stiffness_calibration(params, n_segments) if calibrated else 1.0
    return _spacecraft_spec(params, n_segments, timestep, integrator, factor)


def _spacecraft_spec(
    params: SpacecraftParams,
    n_segments: int,
    timestep: float | None,
    integrator: str,
    stiffness_factor: float,
) -> mujoco.MjSpec:
    spec = _new_spec("spacecraft", integrator)
    hub = spec.worldbody.add_body(name="hub", pos=[0.0, 0.0, 0.0])
    hub.add_joint(name="hub_hinge", type=_HINGE, axis=list(_Z_AXIS))
    wheel_mass = WHEEL_MASS_RATIO * hub_mass(params)
    _set_inertial(
        hub, hub_mass(params) - wheel_mass, [0.0, 0.0, 0.0], _disc_inertia(params.hub_inertia)
    )
    hub.add_geom(
        name="hub_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[params.hub_radius, _VISUAL_THICKNESS, 0.0],
        rgba=[0.55, 0.6, 0.7, 1.0],
        **_VISUAL,
    )
    hub.add_site(name="hub_site", pos=[0.0, 0.0, 0.0])
    spin_inertia = WHEEL_INERTIA_RATIO * params.hub_inertia
    names = ("wheel", "wheel_spin", "wheel_motor")
    _add_wheel(spec, hub, names, spin_inertia, wheel_mass, params.max_torque)
    beam = spacecraft_beam(params)
    for k in range(params.n_appendages):
        angle = 2.0 * math.pi * k / params.n_appendages
        root = _polar(params.hub_radius, angle)
        add_appendage(hub, f"app{k}", root, angle, beam, n_segments, stiffness_factor)
    _add_sensor(
        spec, "hub_angle", mujoco.mjtSensor.mjSENS_JOINTPOS, mujoco.mjtObj.mjOBJ_JOINT, "hub_hinge"
    )
    _add_sensor(
        spec, "hub_gyro", mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtObj.mjOBJ_SITE, "hub_site"
    )
    _add_sensor(
        spec,
        "wheel_speed",
        mujoco.mjtSensor.mjSENS_JOINTVEL,
        mujoco.mjtObj.mjOBJ_JOINT,
        "wheel_spin",
    )
    return _finish(spec, integrator, timestep)


def spacecraft_model(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    calibrated: bool = True,
) -> mujoco.MjModel:
    """The compiled :func:`spacecraft_spec`."""
    return spacecraft_spec(params, n_segments, timestep, integrator, calibrated).compile()


def r2p2_beam(params: R2P2Params) -> Beam:
    """One of B's appendages as a :class:`Beam` (no tip mass)."""
    return Beam(params.appendage_length_b, params.linear_density_b, params.flexural_rigidity_b)


def r2p2_spec(
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int = R2P2_DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
) -> mujoco.MjSpec:
    """The planar two-body R2P2 system (paper Fig 7).

    Body A (``body_a``) floats in the plane on ``a_x``, ``a_y``, ``a_theta`` at its
    centroid and carries reaction wheel ``wheel_a`` (motor ``U_A``: torque on A). The
    gimbal carriage ``gimbal`` at ``(arm_a, 0)`` in A slides along A's y on ``gimbal_y``
    (motor ``F_y``: force on B's side, reaction on A); ``body_b`` turns on ``gimbal_phi``
    about the interface point (motor ``U_B``: torque on B, reaction on A), its centroid at
    ``(arm_b, 0)`` from the interface point. B is a rigid core with ``n_appendages_b``
    rigid-finite-element appendages, the first along B's +y, equally spaced.

    Raises:
        ParameterError: bad ``params`` (fewer than 2 appendages on B: B's centroid must be
            its centre of mass), ``n_segments`` or ``integrator``.
        TimestepError: ``timestep`` above the integrator's stability limit.
    """
    _check_params(params, R2P2Params)
    checked_segments(n_segments)
    if params.n_appendages_b < 2:
        raise ParameterError(
            f"n_appendages_b must be >= 2 (equally spaced, so B's centroid is its centre of "
            f"mass), got {params.n_appendages_b}"
        )
    spec = _new_spec("r2p2", integrator)
    body_a = spec.worldbody.add_body(name="body_a", pos=[0.0, 0.0, 0.0])
    body_a.add_joint(name="a_x", type=_SLIDE, axis=[1.0, 0.0, 0.0])
    body_a.add_joint(name="a_y", type=_SLIDE, axis=[0.0, 1.0, 0.0])
    body_a.add_joint(name="a_theta", type=_HINGE, axis=list(_Z_AXIS))
    wheel_mass = WHEEL_MASS_RATIO * params.mass_a
    _set_inertial(
        body_a, params.mass_a - wheel_mass, [0.0, 0.0, 0.0], _disc_inertia(params.inertia_a)
    )
    body_a.add_geom(
        name="body_a_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[math.sqrt(2.0 * params.inertia_a / params.mass_a), _VISUAL_THICKNESS, 0.0],
        rgba=[0.55, 0.6, 0.7, 1.0],
        **_VISUAL,
    )
    body_a.add_site(name="a_site", pos=[0.0, 0.0, 0.0])
    names = ("wheel_a", "wheel_a_spin", "U_A")
    spin_inertia = WHEEL_INERTIA_RATIO * params.inertia_a
    _add_wheel(spec, body_a, names, spin_inertia, wheel_mass, params.max_torque_a)
    gimbal = body_a.add_body(name="gimbal", pos=[params.arm_a, 0.0, 0.0])
    gimbal.add_joint(name="gimbal_y", type=_SLIDE, axis=[0.0, 1.0, 0.0])
    _set_inertial(gimbal, CARRIAGE_MASS, [0.0, 0.0, 0.0], [CARRIAGE_INERTIA] * 3)
    gimbal.add_geom(
        name="gimbal_geom",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.05, 0.0, 0.0],
        rgba=[0.8, 0.2, 0.2, 1.0],
        **_VISUAL,
    )
    body_b = gimbal.add_body(name="body_b", pos=[params.arm_b, 0.0, 0.0])
    body_b.add_joint(
        name="gimbal_phi", type=_HINGE, axis=list(_Z_AXIS), pos=[-params.arm_b, 0.0, 0.0]
    )
    _set_inertial(
        body_b, params.core_mass_b, [0.0, 0.0, 0.0], _disc_inertia(params.core_inertia_b)
    )
    body_b.add_geom(
        name="body_b_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[params.core_radius_b, _VISUAL_THICKNESS, 0.0],
        rgba=[0.45, 0.5, 0.65, 1.0],
        **_VISUAL,
    )
    body_b.add_site(name="b_site", pos=[0.0, 0.0, 0.0])
    beam = r2p2_beam(params)
    for k in range(params.n_appendages_b):
        angle = math.pi / 2.0 + 2.0 * math.pi * k / params.n_appendages_b
        root = _polar(params.core_radius_b, angle)
        add_appendage(body_b, f"app{k}", root, angle, beam, n_segments)
    _add_motor(spec, "F_y", "gimbal_y", gear=1.0, limit=params.max_force_y)
    _add_motor(spec, "U_B", "gimbal_phi", gear=1.0, limit=params.max_torque_b)
    _joint_sensors(
        spec,
        {
            "theta_a": ("pos", "a_theta"),
            "rate_a": ("vel", "a_theta"),
            "phi": ("pos", "gimbal_phi"),
            "phi_rate": ("vel", "gimbal_phi"),
            "lateral_y": ("pos", "gimbal_y"),
            "lateral_y_rate": ("vel", "gimbal_y"),
            "wheel_a_speed": ("vel", "wheel_a_spin"),
        },
    )
    _add_sensor(
        spec, "b_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, mujoco.mjtObj.mjOBJ_SITE, "b_site"
    )
    _add_sensor(spec, "b_gyro", mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtObj.mjOBJ_SITE, "b_site")
    return _finish(spec, integrator, timestep)


def r2p2_model(
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int = R2P2_DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
) -> mujoco.MjModel:
    """The compiled :func:`r2p2_spec`."""
    return r2p2_spec(params, n_segments, timestep, integrator).compile()


#: File names of the canonical models under ``models/`` (scripts/generate_models.py).
CANONICAL_FILES = ("spacecraft.xml", "r2p2.xml")


#: First line of every canonical model file.
CANONICAL_COMMENT = (
    "Generated by scripts/generate_models.py from spaceslew.mjcf (default parameters and "
    "segment count); do not edit. Provenance of every number: models/README.md"
)


def canonical_specs() -> dict[str, mujoco.MjSpec]:
    """The checked-in models: default spacecraft and R2P2, default segment counts."""
    return {
        "spacecraft.xml": spacecraft_spec(DEFAULT_SPACECRAFT, DEFAULT_N_SEGMENTS),
        "r2p2.xml": r2p2_spec(DEFAULT_R2P2, R2P2_DEFAULT_N_SEGMENTS),
    }


def canonical_xml() -> dict[str, str]:
    """File name -> full-precision MJCF text of the checked-in models."""
    return {
        name: full_precision_xml(spec, CANONICAL_COMMENT)
        for name, spec in canonical_specs().items()
    }


#: Numeric attributes patched by :func:`full_precision_xml`, by MJCF tag: attribute ->
#: the spec element's values. ``inertial`` reads its parent body.
_NUMERIC_ATTRIBUTES: dict[str, dict[str, Callable[[Any], Any]]] = {
    "body": {"pos": lambda e: e.pos, "quat": lambda e: e.quat},
    "inertial": {
        "pos": lambda b: b.ipos,
        "mass": lambda b: [b.mass],
        "diaginertia": lambda b: b.inertia,
    },
    "joint": {
        "pos": lambda e: e.pos,
        "axis": lambda e: e.axis,
        "stiffness": lambda e: np.atleast_1d(e.stiffness),
    },
    "geom": {"size": lambda e: e.size, "pos": lambda e: e.pos},
    "site": {"pos": lambda e: e.pos},
    "general": {"ctrlrange": lambda e: e.ctrlrange, "gear": lambda e: e.gear},
}
_FINDERS: dict[str, Callable[[mujoco.MjSpec, str], Any]] = {
    "body": lambda spec, name: spec.body(name),
    "joint": lambda spec, name: spec.joint(name),
    "geom": lambda spec, name: spec.geom(name),
    "site": lambda spec, name: spec.site(name),
    "general": lambda spec, name: spec.actuator(name),
}


def _number(value: float) -> str:
    """Shortest text that reads back as exactly ``value`` (``repr``), ``1.0`` as ``1``."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _patch(element: ElementTree.Element, source: Any, attributes: dict) -> None:
    for attribute, values in attributes.items():
        if attribute in element.attrib:
            count = len(element.attrib[attribute].split())
            element.set(attribute, " ".join(_number(v) for v in list(values(source))[:count]))


def full_precision_xml(spec: mujoco.MjSpec, comment: str | None = None) -> str:
    """``spec.to_xml()`` with every number the builders set written to full precision.

    MuJoCo 4.0.1's XML writer prints 6 significant digits (a stiffness 199.87705916
    becomes 199.877, the timestep loses its last digits), so a saved model would not
    compile to the spec's values. Every element here is named, so each numeric attribute
    the builders set is rewritten from the spec element of the same name. ``comment``,
    if given, becomes the model's first child.
    """
    root = ElementTree.fromstring(spec.to_xml())
    if comment is not None:
        root.insert(0, ElementTree.Comment(f" {comment} "))
    timestep = root.find("option")
    if timestep is not None:
        timestep.set("timestep", _number(spec.option.timestep))
    for tag, find in _FINDERS.items():
        for element in root.iter(tag):
            source = find(spec, element.attrib["name"])
            _patch(element, source, _NUMERIC_ATTRIBUTES[tag])
            inertial = element.find("inertial") if tag == "body" else None
            if inertial is not None:
                _patch(inertial, source, _NUMERIC_ATTRIBUTES["inertial"])
    ElementTree.indent(root, space="  ")
    return ElementTree.tostring(root, encoding="unicode") + "\n"
