"""What a batch plant provides: the :class:`BatchPlant` protocol, and what its forms share.

A batch plant is ``nsim`` runs of one plant stepped in lockstep by
:func:`spaceslew.sim.batch_loop.run_batch`, each run with its own spacecraft, hardware
and initial state; every quantity is an ``(nsim,)`` array (or ``(nsim, n)`` for
coordinates), and a run's numbers do not depend on the batch it is in. The plants are
:class:`~spaceslew.sim.batch_modal.BatchModalPlant` and
:class:`~spaceslew.sim.batch_mujoco.BatchMujocoPlant`, built by name with
:func:`spaceslew.sim.plant_registry.build_batch_plant`. A new plant with a batch form
provides this protocol (it may inherit :class:`BatchPlantBase`, which implements the
hardware-facing part on its :class:`~spaceslew.sim.hardware.HardwareWrapper`) and names
its class in its registry entry.

The loop calls, in this order: :meth:`~BatchPlant.reset` once, then at each control step
the measurement's consumers (:meth:`~BatchPlant.applied_torque`,
:meth:`~BatchPlant.hub_state`, the recorded quantities) and :meth:`~BatchPlant.step`,
then :meth:`~BatchPlant.failures`.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from spaceslew.reference.modal import ModalModel
from spaceslew.sim.hardware import HardwareWrapper

__all__ = ["BatchPlant", "BatchPlantBase"]

Pair = tuple[np.ndarray, np.ndarray]


class BatchPlant(Protocol):
    """``nsim`` runs of one plant, driven by a torque command per run, one control period
    at a time (module docstring).

    Attributes:
        name: the plant's registry name.
        coordinate_name: the name of :meth:`coordinates` (``qpos``, ``eta``).
        nsim: runs.
        control_dt: s, the zero-order-hold period shared by every run.
        timestep: s, each run's physics step ((nsim,) array).
        n_segments: segments per appendage (None: not a segmented model).
        hardware: each run's drive, tracked wheel and sensors.
        sensors: ``hardware.sensors``; None when every run's sensors are ideal (the
            measurement is then the truth).
    """

    name: str
    coordinate_name: str
    nsim: int
    control_dt: float
    timestep: np.ndarray
    n_segments: int | None
    hardware: HardwareWrapper
    sensors: Any

    def reset(self) -> Pair:
        """Every run at t = 0; returns what the laws see, (angle rad, rate rad/s)."""
        ...

    def step(self, torque: np.ndarray) -> Pair:
        """One control period with each run's torque command (N*m) held; returns what the
        laws see. A failed run (:meth:`failures`) is stepped no more."""
        ...

    def applied_torque(self, command: np.ndarray) -> np.ndarray:
        """N*m, what :meth:`step` would apply for ``command`` (nothing changes)."""
        ...

    def hub_state(self) -> Pair:
        """The true (hub angle rad, hub rate rad/s) of the last reset or step."""
        ...

    def time(self) -> float:
        """s, the shared clock: control steps since reset times the control period."""
        ...

    def wheel_speed(self) -> np.ndarray:
        """rad/s, each run's reaction wheel relative to its hub."""
        ...

    def elastic_energy(self) -> np.ndarray:
        """J, each run's elastic energy (:mod:`spaceslew.models.physics`'s definition)."""
        ...

    def tip_deflection(self) -> np.ndarray:
        """m, each run's appendage 0 elastic tip deflection in the hub frame."""
        ...

    def coordinates(self) -> np.ndarray:
        """(nsim, n) generalised coordinates, a copy."""
        ...

    def modal_state(self, basis: ModalModel) -> Pair:
        """(eta, eta_dot) of every run in ``basis``'s modes (privileged: the LQR's)."""
        ...

    def failures(self) -> dict[int, str]:
        """Runs that failed (a non-finite or invalid state), with the reason."""
        ...


class BatchPlantBase:
    """The part of :class:`BatchPlant` that faces the hardware, once for every batch
    plant: a subclass sets ``hardware``, ``control_dt`` and ``_steps`` (control steps
    since reset) and defines ``wheel_speed()``."""

    hardware: HardwareWrapper
    control_dt: float
    _steps: int

    def wheel_speed(self) -> np.ndarray:
        raise NotImplementedError

    @property
    def sensors(self) -> Any:
        """Every run's sensor model (None: all ideal, the laws read the truth)."""
        return self.hardware.sensors

    def applied_torque(self, command: np.ndarray) -> np.ndarray:
        """N*m, (nsim,): what :meth:`step` would apply for ``command`` (changes nothing)."""
        if self.hardware.drive is None:
            return command
        return self.hardware.preview(np.asarray(command, dtype=float), self.wheel_speed())

    def hub_state(self) -> Pair:
        """The true (hub angle rad, hub rate rad/s) of the last reset or step."""
        return self.hardware.truth

    def time(self) -> float:
        """s, the shared clock: control steps since reset times the control period."""
        return self._steps * self.control_dt
