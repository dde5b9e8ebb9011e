"""dm_control ``Physics`` of the spacecraft and of R2P2, with named physical accessors.

Accessors read the model by name (sensors through ``self.named.data.sensordata``) and
return floats or fresh arrays, never views into ``mjData``. Quantities derived from
body velocities (energies, momenta, tip deflections) assume ``mjData`` is in sync with
``qpos``/``qvel``: true after ``reset_context``, ``forward`` and ``step`` with
``legacy_step`` (dm_control's default, set here as the class default).

Elastic energy, one definition for both plants (ARCHITECTURE.md): the spring energy plus
the kinetic energy of the flexible structure minus the kinetic energy of its rigid
motion, ``H^2 / (2 I)`` for the spacecraft's rotation about the hub axis (``H`` the
structure's angular momentum about z, ``I`` its inertia with the appendages rigid).
For a linear modal model this is ``1/2 sum_{i>=2} (eta_dot_i^2 + omega_i^2 eta_i^2)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Self

import mujoco
import numpy as np
from dm_control.mujoco import Physics, wrapper

from spaceslew.models import mjcf, two_body
from spaceslew.models.damping import stable_frequency
from spaceslew.models.timestep import DEFAULT_INTEGRATOR, substeps_for_period
from spaceslew.params import (
    DEFAULT_R2P2,
    DEFAULT_SPACECRAFT,
    IDEAL_HARDWARE,
    R2P2Params,
    SpacecraftParams,
    StructureParams,
)


class BodySums(NamedTuple):
    """Mass properties and momenta of a set of bodies (SI, world frame).

    Attributes:
        mass: kg.
        com: m, centre of mass (3,).
        momentum: kg*m/s, linear momentum (3,).
        angular_momentum: kg*m^2/s, about the reference point given (3,).
        kinetic_energy: J.
    """

    mass: float
    com: np.ndarray
    momentum: np.ndarray
    angular_momentum: np.ndarray
    kinetic_energy: float


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (np.cross's axis handling costs ~10x more
    than the arithmetic for the few bodies here; this runs at every control step)."""
    return np.stack(
        (
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ),
        axis=1,
    )


def body_sums(
    model: mujoco.MjModel, data: mujoco.MjData, body_ids: np.ndarray, point: np.ndarray
) -> BodySums:
    """Sum mass, momentum, angular momentum about ``point`` and kinetic energy of bodies.

    Uses ``cvel`` (spatial velocity at the tree's centre of mass ``subtree_com[rootid]``),
    ``xipos``, ``ximat`` and ``body_inertia``:
    ``v_b = v + omega x (x_b - c)``, ``H = sum m_b (x_b - p) x v_b + R_b I_b R_b^T omega_b``,
    ``T = 1/2 sum m_b |v_b|^2 + omega_b . R_b I_b R_b^T omega_b``.
    """
    mass = model.body_mass[body_ids]
    pos = data.xipos[body_ids]
    omega = data.cvel[body_ids, :3]
    origin = data.subtree_com[model.body_rootid[body_ids]]
    velocity = data.cvel[body_ids, 3:] + _cross(omega, pos - origin)
    rot = data.ximat[body_ids].reshape(-1, 3, 3)
    local = np.matmul(omega[:, None, :], rot)[:, 0]  # R^T omega, per body
    spin = np.matmul(rot, (model.body_inertia[body_ids] * local)[:, :, None])[:, :, 0]
    total = float(mass.sum())
    return BodySums(
        mass=total,
        com=(mass[:, None] * pos).sum(axis=0) / total,
        momentum=(mass[:, None] * velocity).sum(axis=0),
        angular_momentum=(mass[:, None] * _cross(pos - point, velocity) + spin).sum(axis=0),
        kinetic_energy=0.5
        * float((mass * (velocity**2).sum(axis=1)).sum() + (omega * spin).sum()),
    )


def rigid_inertia_z(model: mujoco.MjModel, body_ids: np.ndarray, point: np.ndarray) -> float:
    """kg*m^2, inertia about the z axis through ``point`` of the bodies frozen at rest."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.ximat[body_ids].reshape(-1, 3, 3)
    izz = np.einsum("bi,bi->b", rot[:, 2, :] ** 2, model.body_inertia[body_ids])
    arm = data.xipos[body_ids, :2] - point[:2]
    return float((izz + model.body_mass[body_ids] * (arm**2).sum(axis=1)).sum())


def subtree_ids(model: mujoco.MjModel, root: int) -> np.ndarray:
    """Ids of body ``root`` and all its descendants."""
    ids = [root]
    for body in range(root + 1, model.nbody):
        if int(model.body_parentid[body]) in ids:
            ids.append(body)
    return np.array(ids)


@dataclass(frozen=True)
class _Springs:
    """qpos addresses, stiffnesses (N*m/rad or N/m) and references of the joint springs."""

    qpos: np.ndarray
    stiffness: np.ndarray
    reference: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> _Springs:
        joints = np.flatnonzero(model.jnt_stiffness > 0.0)
        adr = model.jnt_qposadr[joints]
        return cls(adr, model.jnt_stiffness[joints].copy(), model.qpos_spring[adr].copy())

    def energy(self, qpos: np.ndarray) -> float:
        """J, ``1/2 sum k (q - q_ref)^2``."""
        return 0.5 * float(np.sum(self.stiffness * (qpos[self.qpos] - self.reference) ** 2))


class _PlanarPhysics(Physics):
    """Shared accessors of the planar models."""

    #: dm_control steps with mj_step1 after mj_step so mjData stays in sync (see module doc).
    legacy_step = True

    def _reload_from_data(self, data: wrapper.MjData) -> None:
        super()._reload_from_data(data)
        self._springs = _Springs.of(self.model.ptr)
        model = self.model.ptr
        #: sensordata address of each named sensor, resolved once from its name
        self._sensor_adr = {
            model.sensor(i).name: int(model.sensor_adr[i]) for i in range(model.nsensor)
        }
        self._setup()

    def _setup(self) -> None:
        """Cache model-constant layout data (subclasses)."""

    @classmethod
    def from_mj_model(cls, model: mujoco.MjModel) -> Self:
        """A physics of a compiled ``mujoco.MjModel`` (dm_control wraps it)."""
        return cls.from_model(wrapper.MjModel(model))

    def _sensor(self, name: str, index: int = 0) -> float:
        """Component ``index`` of the sensor called ``name`` (address cached by name)."""
        return float(self.data.sensordata[self._sensor_adr[name] + index])

    def _bodies(self, ids: np.ndarray, point: np.ndarray) -> BodySums:
        return body_sums(self.model.ptr, self.data.ptr, ids, point)

    def strain_energy(self) -> float:
        """J, elastic energy stored in the joint springs."""
        return self._springs.energy(self.data.qpos)

    def generalised_coordinates(self) -> np.ndarray:
        """A copy of ``qpos`` (rad for hinges, m for slides; order of ``model.jnt_*``)."""
        return self.data.qpos.copy()


class SpacecraftPhysics(_PlanarPhysics):
    """The flexible spacecraft of :func:`spaceslew.models.mjcf.spacecraft_spec`."""

    def _setup(self) -> None:
        model = self.model.ptr
        self._hub = model.body("hub").id
        wheel = model.body("wheel").id
        self._all = np.arange(1, model.nbody)
        self._structure = self._all[self._all != wheel]
        self._origin = np.zeros(3)
        self._inertia = rigid_inertia_z(model, self._structure, self._origin)
        self._hub_dof = int(model.jnt_dofadr[model.joint("hub_hinge").id])
        self._wheel_dof = int(model.jnt_dofadr[model.joint("wheel_spin").id])
        self._wheel_spin_inertia = float(model.body_inertia[wheel][2])
        self._momenta = np.zeros(model.nv)
        self._n_segments = sum(model.joint(j).name.startswith("app0_j") for j in range(model.njnt))
        tips = [
            model.site(s).id for s in range(model.nsite) if model.site(s).name.endswith("_tip")
        ]
        self._tips = np.array(tips)
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        radial = data.site_xpos[self._tips, :2] / np.linalg.norm(
            data.site_xpos[self._tips, :2], axis=1, keepdims=True
        )
        self._lateral = np.column_stack([-radial[:, 1], radial[:, 0], np.zeros(len(tips))])

    @classmethod
    def from_params(
        cls,
        params: SpacecraftParams = DEFAULT_SPACECRAFT,
        n_segments: int | None = None,
        timestep: float | None = None,
        integrator: str = DEFAULT_INTEGRATOR,
        calibration: str | None = None,
        wheel_inertia: float | None = None,
        structure: StructureParams = IDEAL_HARDWARE.structure,
    ) -> SpacecraftPhysics:
        """Build from parameters (defaults: :data:`spaceslew.models.mjcf.DEFAULT_N_SEGMENTS`, the
        model's default timestep, :data:`spaceslew.models.mjcf.DEFAULT_CALIBRATION`, the
        default wheel spin inertia of :func:`spaceslew.models.mjcf.spacecraft_spec`, no
        structural damping)."""
        n = mjcf.DEFAULT_N_SEGMENTS if n_segments is None else n_segments
        springs = mjcf.DEFAULT_CALIBRATION if calibration is None else calibration
        model = mjcf.spacecraft_model(
            params, n, timestep, integrator, springs, wheel_inertia, structure
        )
        return cls.from_mj_model(model)

    @classmethod
    def for_control_period(
        cls,
        params: SpacecraftParams,
        control_dt: float,
        n_segments: int | None = None,
        integrator: str = DEFAULT_INTEGRATOR,
        calibration: str | None = None,
        wheel_inertia: float | None = None,
        structure: StructureParams = IDEAL_HARDWARE.structure,
    ) -> SpacecraftPhysics:
        """As :meth:`from_params`, the timestep the largest one at or below the default
        (for a damped model, that of its damped eigenvalues) that divides
        ``control_dt`` (s) into an integer number of steps."""
        n = mjcf.DEFAULT_N_SEGMENTS if n_segments is None else n_segments
        springs = mjcf.DEFAULT_CALIBRATION if calibration is None else calibration
        model = mjcf.spacecraft_model(params, n, None, integrator, springs, None, structure)
        omega_max = stable_frequency(model, integrator)
        steps = substeps_for_period(omega_max, integrator, control_dt)
        return cls.from_params(
            params, n, control_dt / steps, integrator, springs, wheel_inertia, structure
        )

    @property
    def n_segments(self) -> int:
        """Rigid finite elements per appendage."""
        return self._n_segments

    @property
    def calibration(self) -> dict | None:
        """The springs' calibration provenance the model carries (or None), from
        :func:`spaceslew.models.mjcf.calibration_of`."""
        return mjcf.calibration_of(self.model.ptr)

    @property
    def total_inertia(self) -> float:
        """kg*m^2, hub plus rigid appendages about the hub axis (wheel excluded)."""
        return self._inertia

    def set_rigid_state(self, angle: float, rate: float, wheel_speed: float = 0.0) -> None:
        """Hub at ``angle`` (rad) turning at ``rate`` (rad/s); appendages undeformed and
        turning rigidly with it; wheel spinning at ``wheel_speed`` (rad/s) relative to the
        hub. Runs ``forward``."""
        self.data.qpos[:] = 0.0
        self.data.qvel[:] = 0.0
        self.named.data.qpos["hub_hinge"] = angle
        self.named.data.qvel["hub_hinge"] = rate
        if wheel_speed:
            self.named.data.qvel["wheel_spin"] = wheel_speed
        self.forward()

    def set_wheel_friction(self, torque: float) -> None:
        """N*m, the wheel bearing's friction over the next steps: ``+torque`` on the hub,
        ``-torque`` on the wheel (the generalised force ``-torque`` on ``wheel_spin``, an
        internal torque between them, outside the motor's clamp)."""
        self.named.data.qfrc_applied["wheel_spin"] = -torque

    def hub_angle(self) -> float:
        """rad, the hub's attitude (sensor ``hub_angle``)."""
        return self._sensor("hub_angle")

    def hub_rate(self) -> float:
        """rad/s, the hub's angular rate: z component of the gyro ``hub_gyro``."""
        return self._sensor("hub_gyro", 2)

    def wheel_speed(self) -> float:
        """rad/s, the wheel's spin relative to the hub (sensor ``wheel_speed``)."""
        return self._sensor("wheel_speed")

    def tip_deflections(self) -> np.ndarray:
        """m, per appendage: the tip's lateral offset in the hub frame from the
        undeformed appendage line (positive in the direction of positive rotation)."""
        hub_rot = self.data.xmat[self._hub].reshape(3, 3)
        rel = (self.data.site_xpos[self._tips] - self.data.xpos[self._hub]) @ hub_rot
        return np.einsum("ki,ki->k", rel, self._lateral)

    def structure(self) -> BodySums:
        """Hub plus appendages (wheel excluded), angular momentum about the hub axis."""
        return self._bodies(self._structure, self._origin)

    def elastic_energy(self) -> float:
        """J, springs + structure kinetic energy - ``H_s^2 / (2 I_total)``.

        Computed from MuJoCo's own energies and generalised momenta ``p = M q_dot``
        (one ``mj_mulM``; this runs at every control step): the hub hinge rotates every
        body rigidly about the axis, so ``p_hub`` is the total angular momentum about it,
        and ``p_wheel = I_w omega_wheel`` the wheel's spin momentum. The wheel sits on the
        axis, so the structure's kinetic energy is the total minus ``p_wheel^2/(2 I_w)``
        and ``H_s = p_hub - p_wheel``. :meth:`elastic_energy_from_bodies` sums the same
        quantity body by body; the tests hold the two equal.
        """
        mujoco.mj_mulM(self.model.ptr, self.data.ptr, self._momenta, self.data.qvel)
        p_hub, p_wheel = self._momenta[self._hub_dof], self._momenta[self._wheel_dof]
        potential, kinetic = self.data.energy
        structure_kinetic = kinetic - p_wheel**2 / (2.0 * self._wheel_spin_inertia)
        rigid = (p_hub - p_wheel) ** 2 / (2.0 * self._inertia)
        return float(potential + structure_kinetic - rigid)

    def elastic_energy_from_bodies(self) -> float:
        """J, the same as :meth:`elastic_energy`, summed over the structure's bodies."""
        sums = self.structure()
        rigid = sums.angular_momentum[2] ** 2 / (2.0 * self._inertia)
        return self.strain_energy() + sums.kinetic_energy - rigid

    def total_angular_momentum(self) -> float:
        """kg*m^2/s, hub + appendages + wheel about the hub axis (z through the origin)."""
        return float(self._bodies(self._all, self._origin).angular_momentum[2])

    def total_energy(self) -> float:
        """J, kinetic energy of every body plus the spring energy."""
        return self._bodies(self._all, self._origin).kinetic_energy + self.strain_energy()


class R2P2Physics(_PlanarPhysics):
    """The R2P2 two-body system of :func:`spaceslew.models.two_body.r2p2_spec`."""

    def _setup(self) -> None:
        model = self.model.ptr
        self._all = np.arange(1, model.nbody)
        self._b = subtree_ids(model, model.body("body_b").id)
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        masses = model.body_mass[self._b]
        com = (masses[:, None] * data.xipos[self._b]).sum(axis=0) / masses.sum()
        self._inertia_b = rigid_inertia_z(model, self._b, com)

    @classmethod
    def from_params(
        cls,
        params: R2P2Params = DEFAULT_R2P2,
        n_segments: int | None = None,
        timestep: float | None = None,
        integrator: str = DEFAULT_INTEGRATOR,
    ) -> R2P2Physics:
        """Build from parameters (default segments:
        :data:`spaceslew.models.two_body.R2P2_DEFAULT_N_SEGMENTS`)."""
        n = two_body.R2P2_DEFAULT_N_SEGMENTS if n_segments is None else n_segments
        return cls.from_mj_model(two_body.r2p2_model(params, n, timestep, integrator))

    @property
    def inertia_b(self) -> float:
        """kg*m^2, body B with rigid appendages about its centre of mass."""
        return self._inertia_b

    def theta_a(self) -> float:
        """rad, body A's attitude."""
        return self._sensor("theta_a")

    def rate_a(self) -> float:
        """rad/s, body A's angular rate."""
        return self._sensor("rate_a")

    def phi(self) -> float:
        """rad, gimbal angle of B relative to A."""
        return self._sensor("phi")

    def phi_rate(self) -> float:
        """rad/s."""
        return self._sensor("phi_rate")

    def theta_b(self) -> float:
        """rad, body B's attitude ``theta_a + phi`` (continuous, not wrapped)."""
        return self.theta_a() + self.phi()

    def rate_b(self) -> float:
        """rad/s, body B's angular rate: z component of the gyro ``b_gyro``."""
        return self._sensor("b_gyro", 2)

    def lateral_y(self) -> float:
        """m, lateral offset Y of the gimbal along A's y."""
        return self._sensor("lateral_y")

    def lateral_y_rate(self) -> float:
        """m/s."""
        return self._sensor("lateral_y_rate")

    def wheel_a_speed(self) -> float:
        """rad/s, A's wheel relative to A."""
        return self._sensor("wheel_a_speed")

    def elastic_energy(self) -> float:
        """J, springs + B's kinetic energy - the kinetic energy of B's rigid motion,
        ``|P_B|^2 / (2 m_B) + H_B^2 / (2 I_B)`` (``H_B`` about B's centre of mass)."""
        com = self._bodies(self._b, np.zeros(3)).com
        sums = self._bodies(self._b, com)
        rigid = sums.momentum @ sums.momentum / (2.0 * sums.mass)
        rigid += sums.angular_momentum[2] ** 2 / (2.0 * self._inertia_b)
        return self.strain_energy() + sums.kinetic_energy - rigid

    def total_linear_momentum(self) -> np.ndarray:
        """kg*m/s, (P_x, P_y) of the whole system."""
        return self._bodies(self._all, np.zeros(3)).momentum[:2].copy()

    def total_angular_momentum(self) -> float:
        """kg*m^2/s, whole system about the world z axis through the origin."""
        return float(self._bodies(self._all, np.zeros(3)).angular_momentum[2])

    def total_energy(self) -> float:
        """J, kinetic energy of every body plus the spring energy."""
        return self._bodies(self._all, np.zeros(3)).kinetic_energy + self.strain_energy()
