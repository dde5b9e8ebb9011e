"""The MJCF building blocks shared by the spacecraft and the two-body (R2P2) models.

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

Besides the appendage (:func:`add_appendage`): the reaction wheel and its motor
(:func:`add_wheel`, :func:`add_motor`), sensors, a new spec with the model-wide options
and its ``rest`` keyframe and timestep (:func:`new_spec`, :func:`finish_spec`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco

from spaceslew.errors import ParameterError, require_int, require_positive
from spaceslew.models import damping
from spaceslew.models.segments import MAX_N_SEGMENTS
from spaceslew.models.timestep import INTEGRATORS, check_integrator, resolve_timestep
from spaceslew.params import WHEEL_INERTIA_RATIO

__all__ = [
    "AXIAL_INERTIA_RATIO", "HINGE", "SLIDE", "VISUAL", "VISUAL_THICKNESS",
    "WHEEL_INERTIA_RATIO", "WHEEL_MASS_RATIO", "Z_AXIS", "Beam", "RigidPiece",
    "add_appendage", "add_motor", "add_sensor", "add_wheel", "check_params",
    "checked_segments", "disc_inertia", "element_layout", "finish_spec", "joint_sensors",
    "new_spec", "polar", "rod_inertia", "set_inertial", "spring_stiffness", "yaw_quat",
]  # fmt: skip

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
