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

Calibration (spacecraft only): the springs are corrected against the exact continuum
frequencies of :mod:`spaceslew.reference.frequency_equation` by
:mod:`spaceslew.models.hinge_fit` (``calibration=``): ``"per-hinge"`` (default) fits one
stiffness per spring so that modes 1-3 are exact with the hub participation factors
within 1 % of the modal model's, falling back to the single factor if the fit fails;
``"single-factor"`` scales every spring by one ``c_N`` that makes mode 1 exact (the
project's calibration before issue 17); ``"none"`` keeps ``EI/h``. The model carries
what was used as a custom text ``calibration`` (JSON, :func:`calibration_of`).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from spaceslew.errors import ParameterError, require_int, require_positive
from spaceslew.models import damping, hinge_fit
from spaceslew.models.linearize import antisymmetric_frequencies_hz
from spaceslew.models.segments import DEFAULT_N_SEGMENTS, MAX_N_SEGMENTS
from spaceslew.models.timestep import (
    DEFAULT_INTEGRATOR,
    INTEGRATORS,
    check_integrator,
    resolve_timestep,
)
from spaceslew.params import (
    DEFAULT_SPACECRAFT,
    IDEAL_HARDWARE,
    WHEEL_INERTIA_RATIO,
    SpacecraftParams,
    StructureParams,
)

#: The spring calibrations (:mod:`spaceslew.models.hinge_fit`) and the default one.
CALIBRATIONS = hinge_fit.CALIBRATIONS
DEFAULT_CALIBRATION = "per-hinge"

#: Reaction wheel mass as a fraction of the carrying body's mass (project choice). The
#: carrying body's own inertial mass is reduced by the same amount, so body + wheel have
#: exactly the parameter mass; the wheel sits on the spin axis.
WHEEL_MASS_RATIO = 0.02
#: Ratio of a slender segment's axial (local x) inertia to its bending inertia: only
#: keeps the inertia tensor positive definite, no degree of freedom rotates about x.
AXIAL_INERTIA_RATIO = 1e-3
#: m, height (z extent) of the visual geoms; visual only.
VISUAL_THICKNESS = 0.02

#: Visual-only geoms: no collisions (contacts are also disabled model-wide).
VISUAL = {"contype": 0, "conaffinity": 0, "group": 1}
HINGE = mujoco.mjtJoint.mjJNT_HINGE
SLIDE = mujoco.mjtJoint.mjJNT_SLIDE
Z_AXIS = (0.0, 0.0, 1.0)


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


#: Most hinges (appendages x segments) in one spacecraft model: the stiffness calibration
#: solves a dense eigenproblem of that size (measured: 1,282 DOF, 64 x 20, build 2.2 s;
#: cost ~n^3, memory ~n^2: 1,000 x 20 took minutes and 12.9 GB before failing).
MAX_HINGES = 1280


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


def set_inertial(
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


def rod_inertia(izz: float) -> list[float]:
    """Principal inertia of a slender piece along its local x with in-plane inertia ``izz``."""
    return [AXIAL_INERTIA_RATIO * izz, izz, izz]


def disc_inertia(izz: float) -> list[float]:
    """Principal inertia of a thin disc (or plate) in the xy plane with polar inertia ``izz``."""
    return [izz / 2.0, izz / 2.0, izz]


def polar(radius: float, angle: float) -> list[float]:
    """m, the point at ``radius`` and ``angle`` (rad) in the xy plane, round-off zeros
    (e.g. ``cos(pi/2)``) made exact."""
    point = [radius * math.cos(angle), radius * math.sin(angle), 0.0]
    return [0.0 if abs(x) < 1e-14 * radius else x for x in point]


def yaw_quat(angle: float) -> list[float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` rad about z."""
    return [math.cos(angle / 2.0), 0.0, 0.0, math.sin(angle / 2.0)]


def add_appendage(
    parent: mujoco.MjsBody,
    prefix: str,
    root: Sequence[float],
    angle: float,
    beam: Beam,
    n_segments: int,
    hinge_stiffness: Sequence[float] | None = None,
    hinge_damping: Sequence[float] | None = None,
) -> mujoco.MjsBody:
    """Attach one rigid-finite-element appendage to ``parent``; return its last segment.

    Args:
        parent: the body the appendage is clamped to.
        prefix: element name prefix, e.g. ``"app0"``.
        root: m, clamp position in the parent's frame.
        angle: rad, direction of the undeformed appendage in the parent's frame (about z).
        beam: the appendage's properties.
        n_segments: number of elements N (= springs = jointed segments).
        hinge_stiffness: N*m/rad, one per spring, root first; None: ``EI/h`` for all.
        hinge_damping: N*m*s/rad, a damper beside each spring, root first; None: none
            (:mod:`spaceslew.models.damping`).

    The tip site ``{prefix}_tip`` sits at the tip (the last segment's outer end).
    """
    pieces = element_layout(beam.length, n_segments)
    stiffness = _hinge_stiffnesses(beam, n_segments, hinge_stiffness)
    dampers = damping.checked_damping(hinge_damping, n_segments)
    body = parent.add_body(name=f"{prefix}_root", pos=list(root), quat=yaw_quat(angle))
    for index, piece in enumerate(pieces):
        is_tip = index == len(pieces) - 1
        if piece.jointed:
            j = index - 1
            offset = piece.start - pieces[index - 1].start
            body = body.add_body(name=f"{prefix}_seg{j}", pos=[offset, 0.0, 0.0])
            joint = body.add_joint(
                name=f"{prefix}_j{j}", type=HINGE, axis=list(Z_AXIS), stiffness=stiffness[j]
            )
            if dampers is not None:
                joint.damping = [dampers[j], 0.0, 0.0]  # linear (no polynomial terms)
        mass, com, izz = _piece_inertial(beam, piece, with_tip=is_tip)
        set_inertial(body, mass, [com, 0.0, 0.0], rod_inertia(izz))
        body.add_geom(
            name=f"{body.name}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[piece.length / 2.0, 0.0, 0.0],
            size=[piece.length / 2.0, VISUAL_THICKNESS / 2.0, VISUAL_THICKNESS / 2.0],
            rgba=[0.85, 0.75, 0.2, 1.0],
            **VISUAL,
        )
    body.add_site(name=f"{prefix}_tip", pos=[pieces[-1].length, 0.0, 0.0])
    return body


def _hinge_stiffnesses(
    beam: Beam, n_segments: int, hinge_stiffness: Sequence[float] | None
) -> list[float]:
    """N*m/rad per spring: ``EI/h`` for all, or ``hinge_stiffness`` checked."""
    if hinge_stiffness is None:
        return [spring_stiffness(beam, n_segments)] * n_segments
    values = [require_positive("hinge_stiffness", k) for k in hinge_stiffness]
    if len(values) != n_segments:
        raise ParameterError(
            f"hinge_stiffness needs one value per spring ({n_segments}), got {len(values)}"
        )
    return values


def new_spec(name: str, integrator: str) -> mujoco.MjSpec:
    """An empty planar model: no gravity, no contacts, energy on, explicit inertials."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = INTEGRATORS[check_integrator(integrator)]
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return spec


def add_wheel(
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
    wheel.add_joint(name=joint_name, type=HINGE, axis=list(Z_AXIS))
    set_inertial(wheel, mass, [0.0, 0.0, 0.0], disc_inertia(spin_inertia))
    wheel.add_geom(
        name=f"{body_name}_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[math.sqrt(2.0 * spin_inertia / mass), VISUAL_THICKNESS, 0.0],
        pos=[0.0, 0.0, 2.0 * VISUAL_THICKNESS],
        rgba=[0.3, 0.3, 0.35, 1.0],
        **VISUAL,
    )
    add_motor(spec, motor_name, joint_name, gear=-1.0, limit=max_torque)


def add_motor(spec: mujoco.MjSpec, name: str, joint: str, gear: float, limit: float) -> None:
    """A direct motor (force = gear * ctrl) on ``joint`` with ``ctrl`` clamped to +-limit."""
    spec.add_actuator(
        name=name,
        target=joint,
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        gear=[gear, 0.0, 0.0, 0.0, 0.0, 0.0],
        ctrllimited=1,
        ctrlrange=[-limit, limit],
    )


def add_sensor(
    spec: mujoco.MjSpec, name: str, kind: mujoco.mjtSensor, objtype: mujoco.mjtObj, obj: str
) -> None:
    spec.add_sensor(name=name, type=kind, objtype=objtype, objname=obj)


def joint_sensors(spec: mujoco.MjSpec, sensors: dict[str, tuple[str, str]]) -> None:
    """``{sensor name: ("pos" | "vel", joint)}`` as jointpos / jointvel sensors."""
    kinds = {"pos": mujoco.mjtSensor.mjSENS_JOINTPOS, "vel": mujoco.mjtSensor.mjSENS_JOINTVEL}
    for name, (kind, joint) in sensors.items():
        add_sensor(spec, name, kinds[kind], mujoco.mjtObj.mjOBJ_JOINT, joint)


def finish_spec(spec: mujoco.MjSpec, integrator: str, timestep: float | None) -> mujoco.MjSpec:
    """Add the ``rest`` keyframe and set the timestep from the compiled model's
    highest natural frequency (default) or validate the user's (TimestepError); with
    dampers, from :func:`spaceslew.models.damping.stable_frequency`."""
    nq = len(spec.joints)
    spec.add_key(
        name="rest", time=0.0, qpos=[0.0] * nq, qvel=[0.0] * nq, ctrl=[0.0] * len(spec.actuators)
    )
    omega_max = damping.stable_frequency(spec.compile(), integrator)
    spec.option.timestep = resolve_timestep(omega_max, integrator, timestep)
    return spec


def check_params(params: object, expected: type) -> None:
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


@functools.lru_cache(maxsize=128)
def spring_calibration(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    calibration: str = DEFAULT_CALIBRATION,
) -> hinge_fit.SpringCalibration:
    """The springs of the spacecraft's chain and their provenance (module docstring):
    ``calibration`` (one of :data:`CALIBRATIONS`) of the compiled ``EI/h`` chain.
    Deterministic; cached on the (frozen) arguments.

    Raises:
        ParameterError: bad ``params``, ``n_segments`` or ``calibration``.
    """
    check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    check_calibration(calibration)
    model = _spacecraft_spec(params, n_segments, None, DEFAULT_INTEGRATOR, None).compile()
    return hinge_fit.calibrate(model, params, n_segments, calibration)


def hinge_stiffness(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    calibration: str = DEFAULT_CALIBRATION,
) -> np.ndarray:
    """N*m/rad, the stiffness of each of the ``n_segments`` springs of every appendage,
    root first, as the spacecraft model uses them (:func:`spring_calibration`)."""
    return np.array(spring_calibration(params, n_segments, calibration).stiffness)


@functools.lru_cache(maxsize=128)
def modal_damping(
    params: SpacecraftParams,
    n_segments: int,
    calibration: str,
    structure: StructureParams,
) -> tuple[damping.DampingTendon, ...]:
    """The fixed tendons that give every flexible antisymmetric mode of the calibrated
    chain its ``zeta_i`` of ``structure`` (:mod:`spaceslew.models.damping`). Cached on the
    (frozen) arguments."""
    springs = spring_calibration(params, n_segments, calibration).stiffness
    model = _spacecraft_spec(params, n_segments, None, DEFAULT_INTEGRATOR, springs).compile()
    return damping.damping_tendons(model, params.n_appendages, n_segments, structure)


def stiffness_calibration(params: SpacecraftParams, n_segments: int) -> float:
    """The factor ``c_N = (f_1^RFE / f_1)^2`` on every ``EI/h`` spring that makes the
    first antisymmetric frequency exact (the ``"single-factor"`` calibration)."""
    check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    model = _spacecraft_spec(params, n_segments, None, DEFAULT_INTEGRATOR, None).compile()
    return hinge_fit.single_factor(model, params, n_segments)


def check_calibration(calibration: object) -> str:
    """``calibration`` if it is one of :data:`CALIBRATIONS`, else ParameterError."""
    if calibration not in CALIBRATIONS:
        raise ParameterError(f"calibration must be one of {CALIBRATIONS}, got {calibration!r}")
    return str(calibration)


def calibration_of(model: mujoco.MjModel) -> dict | None:
    """The calibration provenance a spacecraft model carries (its custom text
    ``calibration``, :meth:`SpringCalibration.provenance` plus ``n_segments``), or None
    for a model without one."""
    for i in range(model.ntext):
        if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TEXT, i) == "calibration":
            start = int(model.text_adr[i])
            data = bytes(model.text_data[start : start + int(model.text_size[i]) - 1])
            return dict(json.loads(data.decode("utf-8")))
    return None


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
    spec = _spacecraft_spec(
        params, n_segments, timestep, integrator, record.stiffness, wheel_inertia, tendons
    )
    provenance = {**record.provenance(), "n_segments": n_segments}
    spec.add_text(name="calibration", data=json.dumps(provenance, sort_keys=True))
    return spec


def _spacecraft_spec(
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
    spin_inertia = WHEEL_INERTIA_RATIO * params.hub_inertia
    if wheel_inertia is not None:
        spin_inertia = wheel_inertia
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
