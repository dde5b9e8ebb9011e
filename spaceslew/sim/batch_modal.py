"""The modal plant of many runs at once: :class:`BatchModalPlant`.

Run ``i`` integrates its own truncated modal model (eqs 1-5, from its own, possibly
dispersed, spacecraft), with the single-run plant's discretisation
(:class:`~spaceslew.sim.plants.ModalReferencePlant`): the exact zero-order hold, or RK4
with that run's own substep count. The modes are uncoupled (``A`` is block diagonal
mode by mode), so one control period of run ``i`` is, per mode ``j``,

.. math:: \\begin{bmatrix}\\eta\\\\ \\dot\\eta\\end{bmatrix}_{k+1} = M_{ij}
          \\begin{bmatrix}\\eta\\\\ \\dot\\eta\\end{bmatrix}_k + b_{ij} u_k,

the 2 x 2 blocks ``M_ij`` and the input ``b_ij`` read off the single-run plant's own
discrete matrices (:func:`~spaceslew.reference.modal_plant.discrete_matrices`; the
off-block entries of both the ``expm`` and the RK4 polynomial are exact zeros), with the
RK4 substeps of a period composed into one map. Every step is a few element-wise numpy
operations on ``(nsim, n_modes)`` arrays and row-wise sums over the modes, so a run's
numbers do not depend on which batch, or batch size, it is in (tested).

Each run's torque command goes through its own hardware (the batch
:class:`~spaceslew.sim.hardware.HardwareWrapper`: its reaction-wheel drive, none when
every run's actuator is ideal; its wheel, followed from the applied torque; its sensors).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.params import (
    IDEAL_HARDWARE,
    ActuatorParams,
    SensorParams,
    SpacecraftParams,
    StructureParams,
    per_run,
)
from spaceslew.reference.modal import DEFAULT_N_MODES, ModalModel, build_modal_model
from spaceslew.reference.modal_plant import discrete_matrices, system_matrices
from spaceslew.reference.projection import modal_to_basis
from spaceslew.sim.batch_plant import BatchPlantBase
from spaceslew.sim.hardware import batch_hardware
from spaceslew.sim.plant_registry import modal_substeps

__all__ = ["BatchModalPlant", "period_map"]


def period_map(
    model: ModalModel,
    control_dt: float,
    method: str,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> tuple[np.ndarray, int]:
    """``(coefficients (6, n_modes), substeps)``: one control period of ``model`` (with
    ``structure``'s modal damping, which keeps ``A`` block diagonal) as the per-mode
    ``M11 M12 M21 M22 b1 b2`` (module docstring) and the substeps composed."""
    substeps = modal_substeps(float(model.omega[-1]), control_dt, method)
    A_d, B_d = discrete_matrices(*system_matrices(model, structure), control_dt / substeps, method)
    A_n, B_n = A_d, B_d
    for _ in range(substeps - 1):
        A_n, B_n = A_d @ A_n, A_d @ B_n + B_d
    m = model.n_modes
    j = np.arange(m)
    coefficients = np.array(
        [A_n[j, j], A_n[j, m + j], A_n[m + j, j], A_n[m + j, m + j], B_n[j], B_n[m + j]]
    )
    return coefficients, substeps


def _run_rows(
    model: ModalModel,
    control_dt: float,
    method: str,
    basis: ModalModel | None,
    structure: StructureParams,
) -> tuple[np.ndarray, ...]:
    """What a run keeps of its modal model: its period map, substeps, hub and tip rows,
    omega^2, and (with a basis) the map of its modal coordinates onto the basis's."""
    coefficients, substeps = period_map(model, control_dt, method, structure)
    shapes = model.mode_shapes
    rows = (coefficients, np.array(substeps), shapes[0], shapes[-2], model.omega**2)
    if basis is None:
        return rows
    identity = np.eye(model.n_modes)
    return (*rows, modal_to_basis(model, basis, identity, identity)[0])


def _rowdot(weights: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``sum_j weights[:, j] * values[:, j]``: each row reduced on its own (a reduction
    along the contiguous last axis), so a run's sum does not depend on the batch."""
    return np.add.reduce(weights * values, axis=1)


class BatchModalPlant(BatchPlantBase):
    """``nsim`` modal plants stepped together (module docstring).

    Args:
        spacecraft: each run's spacecraft (its own modal model; equal spacecraft share one).
        initial_angle: rad, (nsim,), each run's hub angle at t = 0.
        initial_rate: rad/s, (nsim,).
        control_dt: s, the zero-order-hold period.
        method: ``"zoh"`` or ``"rk4"``.
        n_modes: modes kept, the rigid mode included.
        basis: the design model whose modes :meth:`modal_state` reports (for a law that
            needs the privileged modal state), or None.
        threads: unused (every step is a few element-wise numpy operations in this
            thread); taken as every batch plant takes it.
        actuator: every run's actuator, or one for all.
        structure: the modal damping, one for every run or one per run (default ideal).
        sensors: the sensors of every run, or of each (:mod:`spaceslew.sim.sensors`);
            :meth:`reset` and :meth:`step` return what they measure, :meth:`hub_state`
            the truth.

    Only what stepping and measuring need is kept per run (a few (n_modes,) rows), not
    the runs' modal models (their 241 x 241 matrices would be ~1 MB a run).
    """

    name = "modal"
    coordinate_name = "eta"
    n_segments: int | None = None

    def __init__(
        self,
        spacecraft: Sequence[SpacecraftParams],
        initial_angle: np.ndarray,
        initial_rate: np.ndarray,
        control_dt: float,
        method: str = "zoh",
        n_modes: int = DEFAULT_N_MODES,
        basis: ModalModel | None = None,
        threads: int | None = None,
        actuator: ActuatorParams | Sequence[ActuatorParams] = IDEAL_HARDWARE.actuator,
        structure: StructureParams | Sequence[StructureParams] = IDEAL_HARDWARE.structure,
        sensors: SensorParams | Sequence[SensorParams] = IDEAL_HARDWARE.sensors,
    ) -> None:
        self.spacecraft = list(spacecraft)
        self.nsim = len(self.spacecraft)
        self.control_dt = control_dt
        self.actuators = per_run(actuator, self.nsim)
        self.hardware = batch_hardware(
            self.spacecraft, self.actuators, sensors, control_dt, track_wheel=True
        )
        keys = list(zip(self.spacecraft, per_run(structure, self.nsim), strict=True))
        cache: dict[tuple[SpacecraftParams, StructureParams], tuple[np.ndarray, ...]] = {}
        for params, damping in keys:
            if (params, damping) not in cache:
                model = build_modal_model(params, n_modes=n_modes)
                cache[params, damping] = _run_rows(model, control_dt, method, basis, damping)
        runs = [cache[key] for key in keys]
        self._coefficients = np.stack([r[0] for r in runs], axis=1)  # (6, nsim, m)
        self.substeps = np.array([int(r[1]) for r in runs])
        self.timestep = control_dt / self.substeps  # s, each run's integrator step
        self._hub, self._tip, self._omega2 = (np.array([r[k] for r in runs]) for k in (2, 3, 4))
        self._basis = basis
        self._to_basis = None if basis is None else np.array([r[5] for r in runs])
        self._root = 1.0 / self._hub[:, 0]  # sqrt(I_total): the rigid mode per unit angle
        self._initial = (np.asarray(initial_angle, float), np.asarray(initial_rate, float))
        self.reset()

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        """t = 0, each run a rigid rotation with quiescent modes; (angle, rate) rad, rad/s."""
        self.eta = np.zeros((self.nsim, self._hub.shape[1]))
        self.eta_dot = np.zeros_like(self.eta)
        self.eta[:, 0] = self._root * self._initial[0]
        self.eta_dot[:, 0] = self._root * self._initial[1]
        self._steps = 0
        self.hardware.reset(self._initial[1])
        return self.hardware.sense(*self.measure(), first=True)

    def step(self, torque: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control period with each run's torque command (N*m, (nsim,)) held; the
        measured (angle rad, rate rad/s)."""
        m11, m12, m21, m22, b1, b2 = self._coefficients
        hardware = self.hardware
        torque = np.asarray(torque, dtype=float)
        torque = hardware.on_hub(hardware.motor(torque, self.wheel_speed()))
        u = torque[:, None]
        eta, eta_dot = self.eta, self.eta_dot
        self.eta = m11 * eta + m12 * eta_dot + b1 * u
        self.eta_dot = m21 * eta + m22 * eta_dot + b2 * u
        hardware.advance_wheel(torque)
        self._steps += 1
        return hardware.sense(*self.measure())

    def wheel_speed(self) -> np.ndarray:
        """rad/s, (nsim,): each run's wheel relative to its hub."""
        return self.hardware.wheel_speed(self._measured[1])

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """The true (hub angle rad, hub rate rad/s), (nsim,) each."""
        self._measured = _rowdot(self._hub, self.eta), _rowdot(self._hub, self.eta_dot)
        return self._measured

    def elastic_energy(self) -> np.ndarray:
        """J, (nsim,): ``1/2 sum_{j>=2} (eta_dot_j^2 + omega_j^2 eta_j^2)``."""
        energy = self.eta_dot[:, 1:] ** 2 + self._omega2[:, 1:] * self.eta[:, 1:] ** 2
        return 0.5 * np.add.reduce(energy, axis=1)

    def tip_deflection(self) -> np.ndarray:
        """m, (nsim,): appendage 0's elastic tip deflection in the hub frame."""
        return _rowdot(self._tip, self.eta)

    def coordinates(self) -> np.ndarray:
        """(nsim, n_modes) modal displacements eta (kg^0.5*m), a copy."""
        return self.eta.copy()

    def modal_state(self, basis: ModalModel) -> tuple[np.ndarray, np.ndarray]:
        """(eta, eta_dot), (nsim, n_basis_modes), of every run in ``basis``'s modes
        (privileged, for the LQR); ``basis`` must be the one the plant was built with."""
        if basis is not self._basis or self._to_basis is None:
            raise ParameterError("BatchModalPlant.modal_state needs the basis it was built with")
        to_basis = self._to_basis
        return (
            np.einsum("nij,nj->ni", to_basis, self.eta),
            np.einsum("nij,nj->ni", to_basis, self.eta_dot),
        )

    def failures(self) -> dict[int, str]:
        """Runs whose hub measurement is no longer finite, with the reason (a linear model
        under finite torques does not diverge; kept for the plant protocol)."""
        angle, rate = self._measured
        bad = ~np.isfinite(angle + rate)
        return {
            int(i): f"non-finite modal state at t = {self.time():.6g} s"
            for i in np.flatnonzero(bad)
        }
