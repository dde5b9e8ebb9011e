"""The MuJoCo spacecraft of many runs at once, on ``mujoco.batch.Batch``.

Run ``i`` simulates the single-run plant's own model
(:class:`~spaceslew.sim.plants.MujocoPlant`: ``SpacecraftPhysics.for_control_period``
of its spacecraft), so every per-run parameter reaches every model field exactly as
the builder maps it: joint stiffness from EI (through whatever stiffness map
:mod:`spaceslew.models.mjcf` applies), segment mass and inertia from the linear density,
hub inertia, tip mass, the torque limit as the motor's control range, and the timestep.
The models share one layout (one spec, other numbers), which is what
``Batch.set_models`` needs; runs with equal spacecraft share one model.

Each control period, the runs with the same number of physics steps per period step
together (``Batch.step(ids, nstep, stage=mjSTAGE_VEL)``, the ``mj_step`` +
``mj_step1`` of dm_control's legacy step), and the law sees what
:class:`~spaceslew.sim.task.SlewTask` observes: the ``hub_angle`` and ``hub_gyro`` (z)
sensors. A run that MuJoCo reports invalid is reported for that run
(:meth:`BatchMujocoPlant.failures`) and stepped no more; the others go on.

Each run's torque command goes through its own hardware (the batch
:class:`~spaceslew.sim.hardware.HardwareWrapper`: its reaction-wheel drive, fed the
``wheel_spin`` joint's speed, none when every run's actuator is ideal; its sensors), on a
wheel of the run's spin inertia
(:func:`~spaceslew.params.wheel_spin_inertia`) started at its ``initial_wheel_speed``.

The elastic energy is :meth:`~spaceslew.models.physics.SpacecraftPhysics.elastic_energy`
for every run: MuJoCo's potential and kinetic energies, and the hub's and wheel's
generalised momenta read from the bound mass matrix ``M`` (CSR, lower triangle).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.params import (
    IDEAL_HARDWARE,
    ActuatorParams,
    SensorParams,
    SpacecraftParams,
    StructureParams,
    per_run,
    wheel_spin_inertia,
)
from spaceslew.reference.modal import ModalModel
from spaceslew.sim.batch_plant import BatchPlantBase
from spaceslew.sim.hardware import batch_hardware

__all__ = ["BatchMujocoPlant"]

_VEL = mujoco.mjtStage.mjSTAGE_VEL.value


def _row_entry(model: mujoco.MjModel, row: int, column: int) -> int:
    """Index in ``d.M`` of the lower-triangle entry (row, column)."""
    start = int(model.M_rowadr[row])
    columns = model.M_colind[start : start + int(model.M_rownnz[row])]
    return start + int(np.flatnonzero(columns == column)[0])


class BatchMujocoPlant(BatchPlantBase):
    """``nsim`` MuJoCo spacecraft stepped together (module docstring).

    Args:
        spacecraft: each run's spacecraft.
        initial_angle, initial_rate: rad, rad/s, (nsim,): each run's hub state at t = 0.
        control_dt: s, the zero-order-hold period.
        n_segments: segments per appendage (None: the model default).
        threads: MuJoCo threads (None: all cores).
        calibration: the springs' calibration (:data:`spaceslew.models.mjcf.CALIBRATIONS`;
            None: the model default), as :class:`~spaceslew.sim.plants.MujocoPlant`'s.
        basis: the design model a law that needs the modal state reads; the MuJoCo batch
            has no modal projection, so it must be None.
        actuator: every run's actuator, or one for all.
        structure: the modal damping tendons (:mod:`spaceslew.models.damping`), one for
            every run or one per run (default ideal: none).
        sensors: the sensors of every run, or of each (:mod:`spaceslew.sim.sensors`);
            :meth:`reset` and :meth:`step` return what they measure, :meth:`hub_state`
            the truth.
    """

    name = "mujoco"
    coordinate_name = "qpos"

    def __init__(
        self,
        spacecraft: Sequence[SpacecraftParams],
        initial_angle: np.ndarray,
        initial_rate: np.ndarray,
        control_dt: float,
        n_segments: int | None = None,
        threads: int | None = None,
        calibration: str | None = None,
        basis: ModalModel | None = None,
        actuator: ActuatorParams | Sequence[ActuatorParams] = IDEAL_HARDWARE.actuator,
        structure: StructureParams | Sequence[StructureParams] = IDEAL_HARDWARE.structure,
        sensors: SensorParams | Sequence[SensorParams] = IDEAL_HARDWARE.sensors,
    ) -> None:
        if basis is not None:
            raise ParameterError(
                "the MuJoCo batch has no modal projection: a law that needs the modal state "
                "runs on the modal batch, or one run at a time"
            )
        self.spacecraft = list(spacecraft)
        self.nsim = len(self.spacecraft)
        self.control_dt = control_dt
        self.actuators = per_run(actuator, self.nsim)
        self.hardware = batch_hardware(
            self.spacecraft, self.actuators, sensors, control_dt, track_wheel=False
        )
        structures = per_run(structure, self.nsim)
        cache: dict[tuple[SpacecraftParams, float, StructureParams], SpacecraftPhysics] = {}
        keys = [
            (c, wheel_spin_inertia(c, a), s)
            for c, a, s in zip(self.spacecraft, self.actuators, structures, strict=True)
        ]
        for key in keys:
            if key not in cache:
                craft, wheel_inertia, damping = key
                cache[key] = SpacecraftPhysics.for_control_period(
                    craft, control_dt, n_segments, calibration=calibration,
                    wheel_inertia=wheel_inertia, structure=damping,
                )  # fmt: skip
        physics = [cache[key] for key in keys]
        self._wheel_speed0 = np.array([a.initial_wheel_speed for a in self.actuators])
        models = [p.model.ptr for p in physics]
        base = models[0]
        self.n_segments = physics[0].n_segments
        self.n_dof = int(base.nv)
        self.timestep = np.array([m.opt.timestep for m in models])
        self.substeps = np.rint(control_dt / self.timestep).astype(int)
        self.batch = mujoco.batch.Batch(base, self.nsim, nthread=threads or 0, persistent=True)
        self.batch.set_models(models)
        self._physics = physics
        self.calibration = physics[0].calibration
        self._fields = {
            name: self.batch.bind(name)
            for name in (
                "qpos",
                "qvel",
                "ctrl",
                "sensordata",
                "energy",
                "M",
                "qfrc_applied",
                "xpos",
                "xmat",
                "time",
            )
        }
        self._fields["site_xpos"] = self.batch.bind("site_xpos")
        self._layout(base, physics)
        self._initial = (np.asarray(initial_angle, float), np.asarray(initial_rate, float))
        self._failed: dict[int, str] = {}
        self.reset()

    def _layout(self, base: mujoco.MjModel, physics: list[SpacecraftPhysics]) -> None:
        hub = base.joint("hub_hinge")
        wheel = base.joint("wheel_spin")
        self._hub_q, self._hub_v = int(hub.qposadr[0]), int(hub.dofadr[0])
        self._wheel_v = int(wheel.dofadr[0])
        self._angle_adr = int(base.sensor("hub_angle").adr[0])
        self._gyro_adr = int(base.sensor("hub_gyro").adr[0]) + 2
        rows = range(base.nv)
        self._hub_column = np.array([_row_entry(base, j, self._hub_v) for j in rows])
        self._wheel_row = (
            _row_entry(base, self._wheel_v, self._hub_v),
            _row_entry(base, self._wheel_v, self._wheel_v),
        )
        self._inertia = np.array([p.total_inertia for p in physics])
        wheel_body = base.body("wheel").id
        self._wheel_inertia = np.array(
            [float(p.model.ptr.body_inertia[wheel_body][2]) for p in physics]
        )
        self._hub_body = base.body("hub").id
        self._tip_site = base.site("app0_tip").id
        self._lateral = physics[0]._lateral[0]  # noqa: SLF001 (the rest layout: one per model)

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        """t = 0: each hub at its angle and rate, appendages undeformed, wheel at its
        initial speed relative to the hub (``SpacecraftPhysics.set_rigid_state``);
        mj_forward."""
        self.batch.reset()
        qpos, qvel = self._fields["qpos"], self._fields["qvel"]
        qpos[:] = 0.0
        qvel[:] = 0.0
        qpos[:, self._hub_q] = self._initial[0]
        qvel[:, self._hub_v] = self._initial[1]
        if self._wheel_speed0.any():
            qvel[:, self._wheel_v] = self._wheel_speed0
        self.hardware.reset(self._initial[1])
        self.batch.forward()
        self._steps = 0
        self._failed = {}
        kept = (qpos[:, self._hub_q] == self._initial[0]) & (
            qvel[:, self._hub_v] == self._initial[1]
        )
        self._fail(np.flatnonzero(~kept), "MuJoCo refused the initial state (reset it)")
        return self.hardware.sense(*self.measure(), first=True)

    def _fail(self, runs: np.ndarray, reason: str) -> None:
        for i in runs:
            if int(i) not in self._failed:
                self._failed[int(i)] = f"{reason} at t = {self.time():.6g} s"

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The true (hub angle rad, hub rate rad/s): the ``hub_angle`` and ``hub_gyro`` z
        sensors."""
        sensors = self._fields["sensordata"]
        return sensors[:, self._angle_adr].copy(), sensors[:, self._gyro_adr].copy()

    def wheel_speed(self) -> np.ndarray:
        """rad/s, (nsim,): each run's wheel relative to its hub (``wheel_spin`` speed)."""
        return self._fields["qvel"][:, self._wheel_v].copy()

    def step(self, torque: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control period with each run's torque command (N*m) on the wheel motor."""
        hardware = self.hardware
        if hardware.drive is not None:
            torque = hardware.motor(np.asarray(torque, dtype=float), self.wheel_speed())
            if hardware.has_friction:  # between the wheel and the hub, outside the clamp
                self._fields["qfrc_applied"][:, self._wheel_v] = -hardware.friction
        self._fields["ctrl"][:, 0] = torque
        live = np.array([i not in self._failed for i in range(self.nsim)])
        expected = self._fields["time"] + self.substeps * self.timestep
        for nstep in np.unique(self.substeps[live]):
            ids = np.flatnonzero(live & (self.substeps == nstep))
            try:
                self.batch.step(ids, int(nstep), _VEL)
            except mujoco.batch.SimulationError:
                for i in ids[self.batch.status[ids] != 0]:
                    self._fail(np.array([i]), f"MuJoCo error {self.batch.error(int(i))!r}")
        self._steps += 1
        # MuJoCo resets a simulation whose qpos, qvel or qacc is non-finite or huge (its
        # mjWARN_BAD* warnings): the reset run's clock falls back to 0 and so ends the
        # period at least one physics step behind.
        behind = self._fields["time"] < expected - 0.5 * self.timestep
        self._fail(np.flatnonzero(live & behind), "MuJoCo found an invalid state (and reset it)")
        return hardware.sense(*self.measure())

    def elastic_energy(self) -> np.ndarray:
        """J, (nsim,): springs + structure kinetic energy - ``H_s^2 / (2 I_total)``."""
        M, qvel = self._fields["M"], self._fields["qvel"]
        hub_column = M[:, self._hub_column]
        p_hub = hub_column[:, 0] * qvel[:, 0]
        for j in range(1, qvel.shape[1]):
            p_hub = p_hub + hub_column[:, j] * qvel[:, j]
        cross, diagonal = self._wheel_row
        p_wheel = M[:, cross] * qvel[:, self._hub_v] + M[:, diagonal] * qvel[:, self._wheel_v]
        potential, kinetic = self._fields["energy"][:, 0], self._fields["energy"][:, 1]
        structure = kinetic - p_wheel**2 / (2.0 * self._wheel_inertia)
        return potential + structure - (p_hub - p_wheel) ** 2 / (2.0 * self._inertia)

    def tip_deflection(self) -> np.ndarray:
        """m, (nsim,): appendage 0's tip offset in the hub frame from its rest line."""
        hub = self._hub_body
        rotation = self._fields["xmat"][:, hub].reshape(-1, 3, 3)
        offset = self._fields["site_xpos"][:, self._tip_site] - self._fields["xpos"][:, hub]
        local = np.einsum("ni,nij->nj", offset, rotation)
        return local @ self._lateral

    def coordinates(self) -> np.ndarray:
        """(nsim, nq) qpos, a copy."""
        return self._fields["qpos"].copy()

    def modal_state(self, basis: ModalModel) -> tuple[np.ndarray, np.ndarray]:
        """Not provided: the MuJoCo batch has no modal projection (refused when built)."""
        raise ParameterError("the MuJoCo batch has no modal projection")

    def failures(self) -> dict[int, str]:
        """Runs MuJoCo reported invalid, with its message."""
        return dict(self._failed)
