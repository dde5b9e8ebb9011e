"""MuJoCo model (``mujoco.MjSpec``) of the R2P2 two-body system (paper, Fig 7).

Built from the shared MJCF pieces of :mod:`spaceslew.models.mjcf` (rigid-finite-element
appendages, reaction wheel, motors, sensors); a pure function of the frozen
:class:`~spaceslew.params.R2P2Params`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.models.linearize import mass_matrix, stiffness_matrix
from spaceslew.models.mjcf import (
    HINGE,
    SLIDE,
    VISUAL,
    VISUAL_THICKNESS,
    WHEEL_INERTIA_RATIO,
    WHEEL_MASS_RATIO,
    Z_AXIS,
    Beam,
    add_appendage,
    add_motor,
    add_sensor,
    add_wheel,
    check_params,
    checked_segments,
    disc_inertia,
    finish_spec,
    joint_sensors,
    new_spec,
    polar,
    set_inertial,
)
from spaceslew.models.segments import R2P2_DEFAULT_N_SEGMENTS
from spaceslew.models.timestep import DEFAULT_INTEGRATOR
from spaceslew.params import DEFAULT_R2P2, IDEAL_HARDWARE, R2P2Params, StructureParams

__all__ = [
    "CARRIAGE_INERTIA",
    "CARRIAGE_MASS",
    "R2P2_DEFAULT_N_SEGMENTS",
    "r2p2_beam",
    "r2p2_damping_tendons",
    "r2p2_model",
    "r2p2_spec",
]

#: kg, mass of R2P2's gimbal carriage (the body between the lateral slide and the
#: hinge). MuJoCo refuses massless moving bodies. ``r2p2_dynamics`` takes it into account
#: (``carriage_mass``); ignoring it changes the rigid acceleration map by 5.7e-8 relative.
CARRIAGE_MASS = 1e-6
#: kg*m^2, the carriage's (isotropic) inertia: a 1e-6 kg particle of ~1 cm.
CARRIAGE_INERTIA = 1e-10


def r2p2_beam(params: R2P2Params) -> Beam:
    """One of B's appendages as a :class:`Beam` (no tip mass)."""
    return Beam(params.appendage_length_b, params.linear_density_b, params.flexural_rigidity_b)


def r2p2_spec(
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int = R2P2_DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    wheel_inertia: float | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> mujoco.MjSpec:
    """The planar two-body R2P2 system (paper Fig 7).

    Body A (``body_a``) floats in the plane on ``a_x``, ``a_y``, ``a_theta`` at its
    centroid and carries reaction wheel ``wheel_a`` (motor ``U_A``: torque on A). The
    gimbal carriage ``gimbal`` at ``(arm_a, 0)`` in A slides along A's y on ``gimbal_y``
    (motor ``F_y``: force on B's side, reaction on A); ``body_b`` turns on ``gimbal_phi``
    about the interface point (motor ``U_B``: torque on B, reaction on A), its centroid at
    ``(arm_b, 0)`` from the interface point. B is a rigid core with ``n_appendages_b``
    rigid-finite-element appendages, the first along B's +y, equally spaced.
    ``wheel_inertia`` (kg*m^2) is the wheel's spin inertia (None: ``WHEEL_INERTIA_RATIO *
    inertia_a``); a damped ``structure`` adds B's modal damping tendons
    (:func:`r2p2_damping_tendons`), an ideal one nothing.

    Raises:
        ParameterError: bad ``params`` (fewer than 2 appendages on B: B's centroid must be
            its centre of mass), ``n_segments`` or ``integrator``.
        TimestepError: ``timestep`` above the integrator's stability limit.
    """
    check_params(params, R2P2Params)
    checked_segments(n_segments)
    if params.n_appendages_b < 2:
        raise ParameterError(
            f"n_appendages_b must be >= 2 (equally spaced, so B's centroid is its centre of "
            f"mass), got {params.n_appendages_b}"
        )
    spec = new_spec("r2p2", integrator)
    body_a = spec.worldbody.add_body(name="body_a", pos=[0.0, 0.0, 0.0])
    body_a.add_joint(name="a_x", type=SLIDE, axis=[1.0, 0.0, 0.0])
    body_a.add_joint(name="a_y", type=SLIDE, axis=[0.0, 1.0, 0.0])
    body_a.add_joint(name="a_theta", type=HINGE, axis=list(Z_AXIS))
    wheel_mass = WHEEL_MASS_RATIO * params.mass_a
    set_inertial(
        body_a, params.mass_a - wheel_mass, [0.0, 0.0, 0.0], disc_inertia(params.inertia_a)
    )
    body_a.add_geom(
        name="body_a_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[math.sqrt(2.0 * params.inertia_a / params.mass_a), VISUAL_THICKNESS, 0.0],
        rgba=[0.55, 0.6, 0.7, 1.0],
        **VISUAL,
    )
    body_a.add_site(name="a_site", pos=[0.0, 0.0, 0.0])
    names = ("wheel_a", "wheel_a_spin", "U_A")
    spin_inertia = wheel_inertia or WHEEL_INERTIA_RATIO * params.inertia_a
    add_wheel(spec, body_a, names, spin_inertia, wheel_mass, params.max_torque_a)
    gimbal = body_a.add_body(name="gimbal", pos=[params.arm_a, 0.0, 0.0])
    gimbal.add_joint(name="gimbal_y", type=SLIDE, axis=[0.0, 1.0, 0.0])
    set_inertial(gimbal, CARRIAGE_MASS, [0.0, 0.0, 0.0], [CARRIAGE_INERTIA] * 3)
    gimbal.add_geom(
        name="gimbal_geom",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.05, 0.0, 0.0],
        rgba=[0.8, 0.2, 0.2, 1.0],
        **VISUAL,
    )
    body_b = gimbal.add_body(name="body_b", pos=[params.arm_b, 0.0, 0.0])
    body_b.add_joint(
        name="gimbal_phi", type=HINGE, axis=list(Z_AXIS), pos=[-params.arm_b, 0.0, 0.0]
    )
    set_inertial(body_b, params.core_mass_b, [0.0, 0.0, 0.0], disc_inertia(params.core_inertia_b))
    body_b.add_geom(
        name="body_b_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[params.core_radius_b, VISUAL_THICKNESS, 0.0],
        rgba=[0.45, 0.5, 0.65, 1.0],
        **VISUAL,
    )
    body_b.add_site(name="b_site", pos=[0.0, 0.0, 0.0])
    beam = r2p2_beam(params)
    for k in range(params.n_appendages_b):
        angle = math.pi / 2.0 + 2.0 * math.pi * k / params.n_appendages_b
        root = polar(params.core_radius_b, angle)
        add_appendage(body_b, f"app{k}", root, angle, beam, n_segments)
    add_motor(spec, "F_y", "gimbal_y", gear=1.0, limit=params.max_force_y)
    add_motor(spec, "U_B", "gimbal_phi", gear=1.0, limit=params.max_torque_b)
    joint_sensors(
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
    add_sensor(
        spec, "b_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, mujoco.mjtObj.mjOBJ_SITE, "b_site"
    )
    add_sensor(spec, "b_gyro", mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtObj.mjOBJ_SITE, "b_site")
    if not structure.is_ideal:
        for index, (joints, coefficients) in enumerate(
            r2p2_damping_tendons(spec.compile(), structure)
        ):
            tendon = spec.add_tendon(name=f"damper{index}")
            tendon.damping = [1.0, 0.0, 0.0]  # N*m*s/rad per unit length rate (linear)
            for joint, coefficient in zip(joints, coefficients, strict=True):
                tendon.wrap_joint(joint, coefficient)
    return finish_spec(spec, integrator, timestep)


#: |omega| below this (rad/s) is a rigid mode of the linearised system.
_RIGID_RATE = 1e-6


def _flexible_modes(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rad/s, M-normalised shapes in columns, hinge dof indices): the flexible modes of
    the undamped ``model`` linearised at rest, ascending, and the dofs of B's hinges."""
    import scipy.linalg

    mass, stiffness = mass_matrix(model), stiffness_matrix(model)
    squared, shapes = scipy.linalg.eigh(stiffness, mass)
    flexible = squared > _RIGID_RATE**2
    hinges = np.array(
        [
            int(model.jnt_dofadr[j])
            for j in range(model.njnt)
            if model.joint(j).name.startswith("app")
        ]
    )
    return np.sqrt(squared[flexible]), shapes[:, flexible], hinges


def r2p2_damping_tendons(
    model: mujoco.MjModel, structure: StructureParams
) -> list[tuple[list[str], list[float]]]:
    """B's modal damping as fixed tendons: ``(joints, coefficients)`` each, damping 1.

    As the spacecraft's chain (:mod:`spaceslew.models.damping`), the modal damping matrix
    ``C = sum_i 2 zeta_i omega_i (M phi_i)(M phi_i)^T`` over every flexible mode of the
    linearised two-body system (``phi_i`` M-normalised, ascending ``omega_i``; mode ``i``
    gets ``structure.ratio(i)``: B's two appendages bending together and against each
    other are numbered in one sequence, as they come). The joint stiffness is B's hinges
    alone, so every rigid degree of freedom (A's three, the slide, the gimbal, the wheel)
    is a zero mode, and ``M phi_i`` is zero on each of them (M-orthogonality): ``C`` lies
    on the hinges, its forces are internal, the rigid motion is undamped. The tendons are
    the columns of the Cholesky factor of ``C``'s hinge block (tendon ``j`` spans hinges
    ``j ..`` in dof order), or one per damped mode where a ``zeta = 0`` makes it singular.
    """
    omega, shapes, hinges = _flexible_modes(model)
    rates = np.array([2.0 * structure.ratio(i + 1) * w for i, w in enumerate(omega)])
    rows = (mass_matrix(model) @ shapes)[hinges]  # column i: M phi_i on the hinges
    names = [model.joint(int(model.dof_jntid[d])).name for d in hinges]
    try:
        factor = np.linalg.cholesky((rows * rates) @ rows.T)
        columns = [(j, factor[j:, j]) for j in range(len(hinges))]
    except np.linalg.LinAlgError:
        columns = [(0, math.sqrt(r) * rows[:, i]) for i, r in enumerate(rates) if r > 0.0]
    return [(names[j:], [float(c) for c in column]) for j, column in columns]


def r2p2_model(
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int = R2P2_DEFAULT_N_SEGMENTS,
    timestep: float | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    wheel_inertia: float | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> mujoco.MjModel:
    """The compiled :func:`r2p2_spec`."""
    return r2p2_spec(params, n_segments, timestep, integrator, wheel_inertia, structure).compile()
