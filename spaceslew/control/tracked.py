"""Time-optimal feedforward tracked on the design model's predicted hub motion (hub only).

The law ``tracked-time-optimal``:

.. math::

    u(t) = \\operatorname{sat}_{u_0}\\Big(u_{ff}(\\tau)
        + K_p\\,[e_{ref}(\\tau) - e] + K_d\\,[\\dot e_{ref}(\\tau) - \\dot e]\\Big),
    \\qquad \\tau = t - t_0.

==========  =================================================================  ==========
input       the hub's error ``e`` and rate ``e_dot`` to a fixed target, time   rad, rad/s, s
output      the hub torque, ``|u| <= u0``                                      N*m
==========  =================================================================  ==========

* ``u_ff``, the feedforward: the (robust) time-optimal rest-to-rest profile of
  :mod:`spaceslew.control.time_optimal` for the first ``n_modes`` flexible modes of the
  DESIGN spacecraft's modal model (optionally also ``omega_1 (1 -+ band)``), designed for
  ``(1 - torque_margin) u0`` so that the feedback keeps ``torque_margin u0`` of authority
  while the feedforward is saturated, then convolved with a ZV/ZVD/EI shaper of flexible
  mode ``shaper_mode`` (default 2: the loop below cannot damp mode 2, closed-loop damping
  ratio about 0.02 on the default spacecraft, so its residual must be robust by design).
  Held as its mean over each control period (exact impulse per hold).
* ``e_ref, e_dot_ref``: the hub motion the design modal model predicts under ``u_ff``
  (:func:`predicted_hub_motion`), its flexible wobble included: the rigid mode and every
  mode the feedforward brings to rest, so the reference itself comes to rest at the
  target at ``T`` (a mode left out would be tracked ringing instead of being damped). On
  the design plant the measurement follows it and the feedback is zero up to the
  sampling of ``u_ff`` and the unmodelled modes: the manoeuvre is the feedforward's.
* A PD loop on the rigid inertia ``I`` of bandwidth ``omega_c = bandwidth * omega_1``
  (``omega_1`` the design first flexible mode, ``bandwidth < 1``) and damping ratio
  ``damping``: ``K_p = I omega_c^2``, ``K_d = 2 damping I omega_c``. Torque and sensor
  are collocated on the hub, so the loop is passive (stable for any positive gains);
  ``K_d`` also damps mode 1 (closed-loop damping ratio 0.42 with the defaults).
* Terminal phase: after ``T`` (the profile's duration) the reference is the target at
  rest, so the same PD is a regulator that removes the attitude error left by model
  error (inertia, stiffness) with no switch in the command.

Every per-step operation is numpy arithmetic that broadcasts: ``e`` and ``e_dot`` may be
arrays of shape ``(nsim,)`` sharing one planned profile.

Measured (default spacecraft, 15 deg, ``spaceslew limits``): see the README's limits
table; on the design plant it settles at 1.14 t_rigid with 9e-5 of the rigid bang-bang's
residual energy. Under dispersion it is limited by what a loop slower than mode 1 can do
with the mode-1 vibration and attitude error a +-13 % frequency error leaves.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.control.bang_bang_profile import BangBangProfile, ProfileBatch, row_dot
from spaceslew.control.base import (
    ErrorFeedback,
    HoldInterval,
    Measurement,
    Target,
    fixed_target,
    rest_rate,
    rest_to_rest_plans,
)
from spaceslew.control.shapers import Shaper, design_shaper
from spaceslew.control.time_optimal import time_optimal_profile
from spaceslew.errors import ParameterError, require_finite, require_int, require_positive
from spaceslew.reference.modal import ModalModel

FloatArray = NDArray[np.float64]

#: Defaults (see the module docstring): loop bandwidth as a fraction of the design first
#: mode, its damping ratio, the share of u0 kept for feedback, the flexible modes the
#: feedforward cancels, robust.
DEFAULT_BANDWIDTH = 0.3
DEFAULT_DAMPING = 0.9
DEFAULT_TORQUE_MARGIN = 0.05
DEFAULT_FEEDFORWARD_MODES = 3
DEFAULT_ROBUST = True
DEFAULT_SHAPER = "zv"


def predicted_hub_motion(
    profile: BangBangProfile, omega: ArrayLike, gain: ArrayLike, t: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(rad, rad/s): the hub's angle change and rate at ``t`` (s, any shape) on a modal
    model (``omega`` rad/s, rigid mode first at 0; ``gain`` its modal input ``b``,
    1/(kg^0.5*m)) at rest at ``t = 0`` under the profile's torque.

    A torque step ``A H(t - t_j)`` moves the hub by ``A sum_k b_k^2 g_k(s)``,
    ``s = t - t_j >= 0``, with ``g = s^2 / 2`` for the rigid mode and
    ``(1 - cos omega_k s) / omega_k^2`` for a flexible one (rate: ``s``, ``sin(omega_k s) /
    omega_k``); the hub angle is ``sum_k b_k eta_k`` (torque and angle collocated).
    """
    s = np.maximum(np.asarray(t, dtype=float)[..., None] - np.asarray(profile.switch_times), 0.0)
    steps = profile.max_torque * np.asarray(profile.amplitudes)
    angle, rate = _step_responses(s, omega, gain)
    return angle @ steps, rate @ steps  # type: ignore[no-any-return]


def _step_responses(s: FloatArray, omega: ArrayLike, gain: ArrayLike) -> tuple[Any, Any]:
    """(rad, rad/s) per unit torque step: the hub's angle and rate ``s`` s (>= 0, any
    shape) after each step (:func:`predicted_hub_motion`)."""
    w, b2 = np.asarray(omega, dtype=float), np.asarray(gain, dtype=float) ** 2
    flexible = w > 0.0
    rigid_b2 = float(np.sum(b2[~flexible]))
    wf, bf = w[flexible], b2[flexible]
    phase = s[..., None] * wf
    angle = rigid_b2 * s**2 / 2.0 + ((1.0 - np.cos(phase)) / wf**2) @ bf
    rate = rigid_b2 * s + (np.sin(phase) / wf) @ bf
    return angle, rate


def batch_hub_motion(
    profiles: ProfileBatch, omega: ArrayLike, gain: ArrayLike, t: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(rad, rad/s), ``(nsim,)``: :func:`predicted_hub_motion` of each run's profile at
    its time ``t`` (s; 0 for a run without one), bit for bit the run's own."""
    t = np.broadcast_to(np.asarray(t, dtype=float), (profiles.size,))
    angle, rate = np.zeros(profiles.size), np.zeros(profiles.size)
    for group in profiles.groups:
        s = np.maximum(t[group.rows][:, None] - group.switch_times, 0.0)
        steps = group.max_torque[:, None] * group.amplitudes
        step_angle, step_rate = _step_responses(s, omega, gain)
        angle[group.rows], rate[group.rows] = row_dot(step_angle, steps), row_dot(step_rate, steps)
    return angle, rate


def shaped_profile(profile: BangBangProfile, shaper: Shaper) -> BangBangProfile:
    """``profile`` convolved with ``shaper``: each step ``a_j`` at ``t_j`` becomes steps
    ``a_j A_i`` at ``t_j + s_i``. Still within ``+-u0`` (``A_i > 0``, sum 1) and rest to
    rest; its phasor is the product of both (the zeros of both)."""
    times = np.add.outer(profile.switch_times, shaper.times).ravel()
    steps = np.multiply.outer(profile.amplitudes, shaper.amplitudes).ravel()
    order = np.argsort(times, kind="stable")
    return replace(
        profile,
        switch_times=tuple(times[order].tolist()),
        amplitudes=tuple(steps[order].tolist()),
    )


class TrackedTimeOptimal(ErrorFeedback):
    """The ``tracked-time-optimal`` law of the module docstring.

    Args:
        model: the DESIGN spacecraft's modal model (its total inertia, torque limit,
            frequencies and modal gains); measurements are hub-only.
        n_modes: flexible modes the time-optimal feedforward cancels (>= 1).
        robust: the robust (zero-slope) time-optimal feedforward.
        band: relative half-width of two extra cancelled frequencies
            ``omega_1 (1 -+ band)`` about the first mode (0: none), for frequency errors.
        shaper: ``"none"``, ``"zv"``, ``"zvd"`` or ``"ei"``: the feedforward convolved with
            that shaper of flexible mode ``shaper_mode`` (the loop cannot damp mode 2).
        shaper_mode: the shaped flexible mode (1-based, >= 1).
        bandwidth: loop bandwidth over the design first-mode frequency, in (0, 1).
        damping: the loop's damping ratio (> 0).
        torque_margin: share of u0 the feedforward leaves to the feedback, in [0, 1).
        control_dt: s, the hold over which the feedforward's mean is taken (None: the
            spacing of the calls, the first call giving the value at ``t``).
    """

    name = "tracked-time-optimal"
    rest_to_rest = True

    def __init__(
        self,
        model: ModalModel,
        n_modes: int = DEFAULT_FEEDFORWARD_MODES,
        robust: bool = DEFAULT_ROBUST,
        band: float = 0.0,
        shaper: str = DEFAULT_SHAPER,
        shaper_mode: int = 2,
        bandwidth: float = DEFAULT_BANDWIDTH,
        damping: float = DEFAULT_DAMPING,
        torque_margin: float = DEFAULT_TORQUE_MARGIN,
        control_dt: float | None = None,
    ) -> None:
        p = model.params
        super().__init__(p.total_inertia, p.max_torque)
        flexible = model.n_modes - 1
        self.n_modes = _mode_count("n_modes", n_modes, flexible)
        self.shaper_mode = _mode_count("shaper_mode", shaper_mode, flexible)
        self.robust = bool(robust)
        self.band = _fraction("band (relative frequency half-width)", band, 0.0)
        self.bandwidth = _fraction("bandwidth (of the first mode's frequency)", bandwidth, 1.0)
        self.damping = require_positive("damping (ratio)", damping)
        self.torque_margin = _fraction("torque_margin (share of u0)", torque_margin, 0.0)
        omega = np.array(model.omega, dtype=float)
        self.shaper = None if shaper == "none" else design_shaper(shaper, omega[self.shaper_mode])
        self.shaper_kind = str(shaper)
        cancelled = [*omega[1 : self.n_modes + 1]]
        if self.band > 0.0:
            cancelled += [omega[1] * (1.0 - self.band), omega[1] * (1.0 + self.band)]
        self.design_omega = np.unique(cancelled)
        modes = slice(0, 1 + max(self.n_modes, self.shaper_mode if self.shaper else 0))
        self._omega, self._gain = omega[modes], np.array(model.modal_input[modes])
        omega_c = self.bandwidth * float(omega[1])
        self.kp = self.inertia * omega_c**2  # N*m/rad
        self.kd = 2.0 * self.damping * self.inertia * omega_c  # N*m*s/rad
        self.control_dt = None
        if control_dt is not None:
            self.control_dt = require_positive("control_dt (s)", control_dt)
        self._holds = HoldInterval()
        self.profile: BangBangProfile | None = None
        #: A batch's feedforwards (one per run), when planned from ``(nsim,)`` arrays.
        self.profiles: ProfileBatch | None = None
        #: Runs of a batch refused at ``plan`` (index -> why): not at rest; no torque.
        self.failures: dict[int, str] = {}
        self._e0: Any = 0.0

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        super().plan(t0, measurement, fixed_target(self.name, target))

    def _design(self, e0: float) -> BangBangProfile:
        profile = time_optimal_profile(
            self.inertia,
            (1.0 - self.torque_margin) * self.max_torque,
            -e0,
            self.design_omega,
            self.robust,
        )
        return profile if self.shaper is None else shaped_profile(profile, self.shaper)

    def _plan(self, e0: float, e_dot0: float) -> None:
        self._e0, self.profile, self.profiles = e0, None, None
        self._holds = HoldInterval()
        if np.ndim(e0) or np.ndim(e_dot0):
            sigma = self.rest_rate_sigma
            plans, self.failures = rest_to_rest_plans(self.name, e0, e_dot0, sigma, self._design)
            self.profiles = ProfileBatch(plans)
            return
        rest_rate(self.name, e_dot0, self.rest_rate_sigma)  # planned from rest
        if e0 != 0.0:
            self.profile = self._design(e0)

    def reference(self, tau: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(rad, rad/s): the predicted error and its rate at ``tau`` s after ``t0`` (of a
        batch, each run's)."""
        tau = np.asarray(tau, dtype=float)
        if self.profiles is not None:
            angle, rate = batch_hub_motion(self.profiles, self._omega, self._gain, tau)
            return self._e0 + angle, rate
        if self.profile is None:
            return np.full_like(tau, self._e0), np.zeros_like(tau)
        angle, rate = predicted_hub_motion(self.profile, self._omega, self._gain, tau)
        return self._e0 + angle, rate

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        hold = self._holds.update(tau) if self.control_dt is None else self.control_dt
        feedforward: Any = 0.0
        if self.profiles is not None:
            feedforward = self.profiles.mean_torque(tau, hold)
        elif self.profile is not None:
            feedforward = self.profile.mean_torque(tau, hold)
        e_ref, e_dot_ref = self.reference(tau)
        command = feedforward + self.kp * (e_ref - e) + self.kd * (e_dot_ref - e_dot)
        torque = np.clip(command, -self.max_torque, self.max_torque)
        if self.failures:
            torque[list(self.failures)] = 0.0  # refused at plan: no torque
        return torque  # type: ignore[no-any-return]

    @property
    def manoeuvre_time(self) -> Any:
        """s, the feedforward's duration (0 before ``plan`` or for a zero error; of a
        batch, each run's)."""
        if self.profiles is not None:
            return self.profiles.durations
        return 0.0 if self.profile is None else self.profile.duration

    def settings(self) -> dict[str, float | str | bool]:
        return super().settings() | {
            "n_modes": self.n_modes,
            "robust": self.robust,
            "band": self.band,
            "shaper": self.shaper_kind,
            "shaper_mode": self.shaper_mode,
            "bandwidth": self.bandwidth,
            "damping": self.damping,
            "torque_margin": self.torque_margin,
            "kp": self.kp,
            "kd": self.kd,
            "design_omegas": ",".join(f"{w!r}" for w in self.design_omega.tolist()),
        }


def _mode_count(name: str, value: object, flexible: int) -> int:
    count = require_int(name, value, minimum=1)
    if count > flexible:
        raise ParameterError(
            f"{name} must be <= {flexible} (the design model's flexible modes), got {value!r}"
        )
    return count


def _fraction(name: str, value: object, top: float) -> float:
    """``value`` in ``[0, 1)`` (``top`` 0) or ``(0, 1)`` (``top`` 1)."""
    x = require_finite(name, value)
    low_ok = x > 0.0 if top == 1.0 else x >= 0.0
    if not (low_ok and x < 1.0):
        interval = "(0, 1)" if top == 1.0 else "[0, 1)"
        raise ParameterError(f"{name} must be in {interval}, got {value!r}")
    return x
