"""A bang-bang torque profile ``u(t) = u0 sum_j a_j H(t - t_j)``: its torque, impulse, phasor
and the residual energy it leaves in undamped modes.

The profile designed by :mod:`spaceslew.control.time_optimal` (and flown by its law, the
tracked law and the adaptive one): steps ``0 = t_0 < ... < t_{m+1} = T`` of amplitudes
``a_j`` (in units of u0, summing to 0). After ``T`` an undamped mode ``eta_k'' +
omega_k^2 eta_k = b_k u`` keeps ``E = |b u0 Z(omega) / omega|^2 / 2`` (J), ``Z(omega) =
sum a_j exp(-i omega t_j)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.errors import ParameterError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class BangBangProfile:
    """``u(t) = max_torque * sum_j amplitudes[j] * H(t - switch_times[j])``.

    Attributes:
        switch_times: s, every step time: ``0``, the interior switches, the duration ``T``.
        amplitudes: in units of u0, ``+-[1, -2, 2, ..., -2, 1]`` (sign of the first push).
        max_torque: N*m, u0.
        inertia: kg*m^2, total rigid inertia I.
        angle: rad, the slew (signed).
        design_omega: rad/s, the flexible modes cancelled (empty: rigid bang-bang).
        robust: True if ``dZ/domega`` is also zero at every design mode.
    """

    switch_times: tuple[float, ...]
    amplitudes: tuple[float, ...]
    max_torque: float
    inertia: float
    angle: float
    design_omega: tuple[float, ...] = ()
    robust: bool = False

    @property
    def duration(self) -> float:
        """s, the manoeuvre time T."""
        return self.switch_times[-1]

    @property
    def n_modes(self) -> int:
        return len(self.design_omega)

    @property
    def sign_changes(self) -> FloatArray:
        """s, the interior switch times."""
        return np.array(self.switch_times[1:-1])

    @property
    def rigid_time(self) -> float:
        """s, ``t_r = 2 sqrt(I |angle| / u0)``, eq (10): the rigid minimum time."""
        return 2.0 * math.sqrt(self.inertia * abs(self.angle) / self.max_torque)

    def torque(self, t: ArrayLike) -> FloatArray:
        """N*m at times ``t`` (s, any shape): zero before 0 and from ``T`` on."""
        levels = np.concatenate([[0.0], np.cumsum(self.amplitudes)])
        index = np.searchsorted(self.switch_times, np.asarray(t, dtype=float), side="right")
        return self.max_torque * levels[index]  # type: ignore[no-any-return]

    def impulse(self, t: ArrayLike) -> FloatArray:
        """N*m*s, ``int_0^t u``, at times ``t`` (s, any shape)."""
        ramps = np.maximum(np.asarray(t, dtype=float)[..., None] - self.switch_times, 0.0)
        return self.max_torque * (ramps @ np.asarray(self.amplitudes))  # type: ignore[no-any-return]

    def mean_torque(self, start: ArrayLike, length: float) -> FloatArray:
        """N*m, the mean over ``[start, start + length]`` (s); the value if ``length`` is 0."""
        if length <= 0.0:
            return self.torque(start)
        start = np.asarray(start, dtype=float)
        return (self.impulse(start + length) - self.impulse(start)) / length  # type: ignore[no-any-return]

    def phasor(self, omega: ArrayLike) -> NDArray[np.complex128]:
        """``Z(omega) = sum_j a_j exp(-i omega t_j)`` (dimensionless), ``omega`` in rad/s."""
        phases = np.exp(-1j * np.asarray(omega, dtype=float)[..., None] * self.switch_times)
        return phases @ np.asarray(self.amplitudes, dtype=complex)  # type: ignore[no-any-return]

    def residual_energy(self, omega: ArrayLike, gain: ArrayLike) -> FloatArray:
        """J, ``0.5 |b u0 Z(omega) / omega|^2`` left in undamped modes after ``T``.

        Args:
            omega: rad/s (> 0), natural frequencies (broadcast with ``gain``).
            gain: 1/(kg^0.5*m), modal input gains ``b`` of mass-normalised modes.
        """
        omega = np.asarray(omega, dtype=float)
        if not np.all(omega > 0.0):
            raise ParameterError(f"omega must be > 0 rad/s, got {omega!r}")
        amplitude = np.asarray(gain, dtype=float) * self.max_torque * np.abs(self.phasor(omega))
        return 0.5 * (amplitude / omega) ** 2  # type: ignore[no-any-return]


class ProfileBatch:
    """One profile per run of a batch (None: no torque), evaluated on ``(nsim,)`` arrays.

    Runs with the same number of steps form a group whose switch times and amplitudes are
    ``(g, m)`` arrays; every group's arithmetic is :class:`BangBangProfile`'s, row by row
    (numpy's stacked products make the same BLAS call per row), so run ``i``'s values are
    bit for bit those of ``profiles[i]`` alone.
    """

    def __init__(self, profiles: Sequence[BangBangProfile | None]) -> None:
        self.size = len(profiles)
        by_length: dict[int, list[int]] = {}
        for i, profile in enumerate(profiles):
            if profile is not None:
                by_length.setdefault(len(profile.switch_times), []).append(i)
        self.groups = [_group(profiles, rows) for rows in by_length.values()]
        self.durations = np.zeros(self.size)
        for group in self.groups:
            self.durations[group.rows] = group.switch_times[:, -1]

    def mean_torque(self, start: ArrayLike, length: float) -> FloatArray:
        """N*m, each run's :meth:`BangBangProfile.mean_torque` (0 for a run without one)."""
        start = np.broadcast_to(np.asarray(start, dtype=float), (self.size,))
        out = np.zeros(self.size)
        for group in self.groups:
            out[group.rows] = group.mean_torque(start[group.rows], length)
        return out


@dataclass(frozen=True)
class ProfileGroup:
    """Profiles of one step count: ``rows`` of the batch, ``(g, m)`` times (s) and
    amplitudes (u0), ``(g,)`` torque limits (N*m)."""

    rows: NDArray[np.intp]
    switch_times: FloatArray
    amplitudes: FloatArray
    max_torque: FloatArray

    def torque(self, t: FloatArray) -> FloatArray:
        """N*m at ``(g,)`` times ``t`` (s)."""
        levels = np.concatenate([np.zeros((len(self.rows), 1)), np.cumsum(self.amplitudes, 1)], 1)
        index = np.sum(self.switch_times <= t[:, None], axis=1)
        return self.max_torque * levels[np.arange(len(self.rows)), index]  # type: ignore[no-any-return]

    def impulse(self, t: FloatArray) -> FloatArray:
        """N*m*s, ``int_0^t u`` at ``(g,)`` times ``t`` (s)."""
        ramps = np.maximum(t[:, None] - self.switch_times, 0.0)
        return self.max_torque * row_dot(ramps, self.amplitudes)

    def mean_torque(self, start: FloatArray, length: float) -> FloatArray:
        """N*m over ``[start, start + length]`` (s); the value if ``length`` is 0."""
        if length <= 0.0:
            return self.torque(start)
        return (self.impulse(start + length) - self.impulse(start)) / length  # type: ignore[no-any-return]


def row_dot(a: FloatArray, b: FloatArray) -> FloatArray:
    """``(g,)``: each row of ``a`` (g, m) dotted with the same row of ``b``, by the same BLAS
    call as ``a[i] @ b[i]``."""
    return np.matmul(a[:, None, :], b[:, :, None])[:, 0, 0]


def _group(profiles: Sequence[BangBangProfile | None], rows: list[int]) -> ProfileGroup:
    chosen = [profiles[i] for i in rows]
    return ProfileGroup(
        np.array(rows, dtype=np.intp),
        np.array([p.switch_times for p in chosen if p is not None]),
        np.array([p.amplitudes for p in chosen if p is not None]),
        np.array([p.max_torque for p in chosen if p is not None]),
    )
