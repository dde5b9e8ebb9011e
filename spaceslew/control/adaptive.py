"""Identify in flight, re-plan the minimum-time profile, track it: ``adaptive-time-optimal``.

==========  =================================================================  ==========
input       the hub's error ``e`` and rate ``e_dot`` to a fixed target, time   rad, rad/s, s
output      the hub torque, ``|u| <= u0``                                      N*m
==========  =================================================================  ==========

1. **Design phase.** The design spacecraft's time-optimal rest-to-rest profile of its
   first ``n_modes`` flexible modes (:func:`~spaceslew.control.time_optimal.
   time_optimal_profile`) at ``identification_torque u0`` is flown open loop (its mean
   over each hold), while the law keeps the attitude samples it reads and the torque it
   commanded.
2. **Identification** at ``t_id = identification_periods`` design first-mode periods (or
   just before the design's first switch if that comes earlier; then once more at the
   full window): :func:`~spaceslew.control.identify.identify` fits the flown spacecraft
   (total inertia, EI, density, damping, angle offset) to the samples under the known
   torque. A refused fit flies the design model (``identification_fallbacks``).
3. **Re-plan.** The state at ``t_eff = t_id + plan_delay_steps`` control periods is
   predicted exactly on the identified model (its response to the torque flown, from the
   fitted offset; the torque held during the delay is the current plan's feedforward, so
   it is known), and :func:`~spaceslew.control.replan.replan` gives the minimum-time
   bang-bang from that state to rest at ``(1 - torque_margin) u0`` (robust: zero
   frequency slope), warm-started by continuation from the current plan's remaining
   switches. It takes effect at ``t_eff``: the planning time is a setting.
4. **Tracking.** ``u = sat(u_ff + K_p (e_ref - e) + K_d (e_dot_ref - e_dot))``, ``e_ref``
   the identified model's hub motion under the plan (every mode it cancels), ``K_p = I
   omega_c^2``, ``K_d = 2 damping I omega_c``, ``omega_c = bandwidth omega_1`` on the
   identified total inertia and first mode (the structure of
   :class:`~spaceslew.control.tracked.TrackedTimeOptimal`). After the plan's end the
   reference is the target at rest: the same PD is the terminal regulator. With
   non-ideal sensors ``e, e_dot`` are the design estimator's
   (:mod:`spaceslew.control.estimator`), raw samples otherwise.

Every per-step operation is numpy arithmetic over ``(nsim,)`` arrays (a batch shares the
schedule: every run identifies and re-plans at the same steps); a single run is a batch
of one, returning floats.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from spaceslew.control.base import ErrorFeedback, Measurement, Target, fixed_target, rest_rate
from spaceslew.control.replan import Plan, WarmStart, plan_state, replan
from spaceslew.control.time_optimal import time_optimal_profile
from spaceslew.errors import ParameterError, require_finite, require_int, require_positive
from spaceslew.params import SpacecraftParams
from spaceslew.reference.modal import build_modal_model

#: Defaults (module docstring). ``n_modes`` 6: the residual at a plan's end is the modes
#: above its own (each torque step rings mode ``k`` with ``(du b_k / omega_k)^2 / 2`` J,
#: ``k^-6`` on a beam); on the 15 deg slew 3 modes leave 3.7e-3 of bang-bang's residual, 6
#: leave 1.1-2.7e-4, at no cost in time (docs/adaptive.md, scripts/adaptive_residual.py).
DEFAULTS: dict[str, Any] = {
    "n_modes": 6,
    "identification_torque": 0.97,
    "identification_periods": 0.9,
    "plan_delay_steps": 1,
    "torque_margin": 0.05,
    "bandwidth": 0.3,
    "damping": 0.9,
    "robust": False,
}
#: The law's settings (:mod:`spaceslew.control.registry`).
ADAPTIVE_SETTINGS = frozenset(DEFAULTS)
#: The relative 1-sigma error of the predicted modal state at the switch, added to the
#: estimator's modal covariance there (it learns the residual vibration from the sensors).
PREDICTION_ERROR = 0.02
#: 1, the relative model error (gains, frequencies) the estimator states on the identified
#: model (:mod:`~spaceslew.control.estimator_model`), so that it keeps listening to the
#: sensors; with none a small hub-angle bias holds the regulator off the target (nominal,
#: reference sensors, zeta 0.005: 0 settles at 1.17 t_rigid, 0.01 at 1.09, 0.03 at 1.047).
IDENTIFIED_MODEL_ERROR = 0.03
#: The flexible modes the identification fits (the first bang resolves them; a 6-mode fit
#: was refused on 6 of the 8 box corners); the plan's further modes follow from the fitted
#: hub inertia, EI and density (beam family).
FITTED_MODES = 3
#: The modes a re-plan cancels when no solver certifies one on ``n_modes``.
FALLBACK_MODES = 3
#: A short window's identification comes this share of the first switch time early.
SWITCH_LEAD = 0.95
#: s, the attitude samples the fit gets with ideal sensors (every control step's is exact).
IDEAL_SAMPLE_PERIOD = 0.01

#: ``(t, angle, torque, control_dt, angle_sigma, rows) -> Identification`` of the batch's
#: runs ``rows`` (the default ignores ``rows``: the samples are theirs already).
Identifier = Callable[[Any, Any, Any, float, Any, Any], Any]


class AdaptiveTimeOptimal(ErrorFeedback):
    """The ``adaptive-time-optimal`` law of the module docstring.

    Args:
        design: the design spacecraft (the fit's geometry and start, the first plan).
        control_dt: s, the control period.
        identifier: :data:`Identifier` (default: :func:`~spaceslew.control.identify.
            identify` on ``design``); a study may pass another (e.g. the truth).
        **settings: :data:`DEFAULTS`' keys.
    """

    name = "adaptive-time-optimal"
    rest_to_rest = True

    def __init__(
        self,
        design: SpacecraftParams,
        control_dt: float,
        identifier: Identifier | None = None,
        **settings: Any,
    ) -> None:
        super().__init__(design.total_inertia, design.max_torque)
        unknown = sorted(set(settings) - ADAPTIVE_SETTINGS)
        if unknown:
            raise ParameterError(f"{self.name} takes no setting(s) {unknown}")
        s = {**DEFAULTS, **settings}
        self.design = design
        self.n_modes = require_int("n_modes", s["n_modes"], minimum=1)
        self.identification_torque = _share("identification_torque", s["identification_torque"])
        self.torque_margin = require_finite("torque_margin", s["torque_margin"])
        if not 0.0 <= self.torque_margin < 1.0:
            raise ParameterError(f"torque_margin must be in [0, 1), got {self.torque_margin!r}")
        self.identification_periods = require_positive(
            "identification_periods", s["identification_periods"]
        )
        self.plan_delay_steps = require_int("plan_delay_steps", s["plan_delay_steps"], minimum=1)
        self.bandwidth = _share("bandwidth", s["bandwidth"])
        self.damping = require_positive("damping", s["damping"])
        self.robust = bool(s["robust"])
        self.control_dt = require_positive("control_dt (s)", control_dt)
        model = build_modal_model(design)
        self._design_omega = np.array(model.omega[: self.n_modes + 1])
        self._design_gain = np.array(model.modal_input[: self.n_modes + 1])
        fitted = _default_identifier(design, min(self.n_modes, FITTED_MODES))
        self.identifier = identifier or fitted
        self.identification_fallbacks = 0
        self.replan_fallbacks = 0
        #: Runs whose re-plan no solver certified: they fly their current plan on.
        self.replan_refusals = 0
        self.identifications: list[Any] = []

    # ------------------------------------------------------------------ plan
    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        super().plan(t0, measurement, fixed_target(self.name, target))

    def _plan(self, e0: Any, e_dot0: Any) -> None:
        self._scalar = not isinstance(e0, np.ndarray)
        e0 = np.atleast_1d(np.asarray(e0, dtype=float))
        for rate in np.atleast_1d(e_dot0):
            rest_rate(self.name, float(rate), self.rest_rate_sigma)
        nsim = e0.size
        u_id = self.identification_torque * float(np.max(self.max_torque))
        profiles = {v: _design_profile(self.design, u_id, -v, self._design_omega) for v in set(e0)}
        width = max(len(p.switch_times) for p in profiles.values())
        times, amplitudes = np.zeros((nsim, width)), np.zeros((nsim, width))
        for i, v in enumerate(e0):
            p = profiles[v]
            times[i, : len(p.switch_times)] = p.switch_times
            times[i, len(p.switch_times) :] = p.switch_times[-1]
            amplitudes[i, : len(p.amplitudes)] = p.amplitudes
        self._plan_now = Plan(
            times, amplitudes, np.full(nsim, u_id), np.ones(nsim), np.zeros(nsim, bool)
        )
        self._plan_start = np.zeros(nsim)
        self._omega = np.broadcast_to(self._design_omega, (nsim, self.n_modes + 1)).copy()
        self._gain = np.broadcast_to(self._design_gain, (nsim, self.n_modes + 1)).copy()
        rest = np.zeros((nsim, self.n_modes + 1, 2))
        rest[:, 0, 0] = e0
        self._plan_state0 = rest
        self._steps = self._identification_steps(times)
        self._pending: list[tuple[int, np.ndarray, Plan, np.ndarray, Any]] = []
        self._k, self._samples_t, self._samples = 0, [], []
        self._torques: list[np.ndarray] = []
        self._feedback = np.zeros(nsim, dtype=bool)
        self._waiting = np.zeros(nsim, dtype=bool)
        self._set_gains(np.full(nsim, self._design_omega[1]), np.full(nsim, self.inertia))

    def _identification_steps(self, times: np.ndarray) -> np.ndarray:
        """``(nsim, 2)``: each run's control steps whose data its fits use (a short
        window's two, else one and -1)."""
        period = 2.0 * math.pi / float(self._design_omega[1])
        window = int(self.identification_periods * period / self.control_dt)
        early = (SWITCH_LEAD * times[:, 1] / self.control_dt).astype(int)
        short = early < window
        return np.column_stack([np.where(short, early, window), np.where(short, window, -1)])

    def _set_gains(self, omega_1: Any, inertia: Any) -> None:
        omega_c = self.bandwidth * np.asarray(omega_1)
        self.kp = inertia * omega_c**2
        self.kd = 2.0 * self.damping * inertia * omega_c

    # ------------------------------------------------------------------ step
    def __call__(self, t: float, measurement: Measurement) -> Any:
        e, e_dot = self.error(t, measurement)
        if self.estimator is not None:
            self.estimator.update(t, measurement, self._last_torque)
        k = self._k
        self._collect(k, t, measurement)
        for item in [p for p in self._pending if p[0] == k]:
            self._pending.remove(item)
            self._switch(t, *item[1:])
        if self.estimator is not None:
            e, e_dot = self.error(t, Measurement(*self.estimator.estimate))
        e, e_dot = np.atleast_1d(e), np.atleast_1d(e_dot)
        rows = self._replannable(np.flatnonzero(np.any(self._steps == k, axis=1)), k)
        if rows.size:
            item = self._replanned(k, rows)
            if item[1].size:
                self._pending.append(item)
        torque = self._command(t - self._t0, e, e_dot)
        self._torques.append(torque)
        self._k = k + 1
        self._last_torque = torque[0] if self._scalar else torque
        return self._last_torque

    def _switch(
        self, t: float, rows: np.ndarray, plan: Plan, state: np.ndarray, model: Any
    ) -> None:
        """Fly ``plan`` from now in ``rows``, on the identified model (and estimator)."""
        omega, gain, zeta = model
        self._plan_now = self._plan_now.with_rows(rows, plan)
        self._plan_state0[rows] = state
        self._plan_start[rows], self._feedback[rows], self._waiting[rows] = (
            t - self._t0,
            True,
            False,
        )
        self._omega[rows], self._gain[rows] = omega, gain
        self._zeta = getattr(self, "_zeta", np.zeros((self._omega.shape[0], omega.shape[1] - 1)))
        self._zeta[rows] = zeta
        self._set_gains(self._omega[:, 1], 1.0 / self._gain[:, 0] ** 2)
        if self.estimator is not None:
            self._reinitialise(t, rows)

    def _reinitialise(self, t: float, rows: np.ndarray) -> None:
        """The estimator on the identified models' first modes (as many as it carries) from
        the predicted state in ``rows`` (the other runs' mean and covariance as they are)."""
        mean = np.atleast_2d(self.estimator.mean).copy()
        n = (mean.shape[1] - 3) // 2
        if n > self._omega.shape[1] - 1:
            return  # the estimator carries more modes than the plan: it stays as it is
        state = self._plan_state0[rows, : n + 1]
        mean[rows, 0] = state[:, 0, 0] + self._target.state(t)[0]
        mean[rows, 1] = state[:, 0, 1]
        mean[rows, 2 : 2 + 2 * n] = state[:, 1:, :].reshape(rows.size, 2 * n)
        covariance = np.array(self.estimator.covariance, dtype=float)
        covariance = covariance[None] if covariance.ndim == 2 else covariance
        omega = self._omega[rows, : n + 1]
        amplitude = np.hypot(state[:, 1:, 0], state[:, 1:, 1] / omega[:, 1:])
        spread = (PREDICTION_ERROR * amplitude) ** 2  # (rows, n)
        index = np.arange(n)
        covariance[rows[:, None], 2 + 2 * index, 2 + 2 * index] += spread
        covariance[rows[:, None], 3 + 2 * index, 3 + 2 * index] += spread * omega[:, 1:] ** 2
        self.estimator.reinitialise(
            self._omega[:, : n + 1], self._gain[:, : n + 1], self._zeta[:, :n], mean,
            covariance, IDENTIFIED_MODEL_ERROR,
        )  # fmt: skip

    def _collect(self, k: int, t: float, measurement: Measurement) -> None:
        """Keep the attitude samples at their taken instants (error coordinates)."""
        period, delay = self._sampling()
        if k >= delay and (k - delay) % period == 0:
            target_angle = self._target.state(t)[0] if self._target is not None else 0.0
            self._samples_t.append((k - delay) * self.control_dt)
            self._samples.append(np.atleast_1d(measurement.angle - target_angle).astype(float))

    def _sampling(self) -> tuple[int, int]:
        if self.estimator is None:
            return max(1, round(IDEAL_SAMPLE_PERIOD / self.control_dt)), 0
        attitude = self.estimator.channels.attitude
        return int(np.max(attitude.period_steps)), int(np.max(attitude.delay_steps))

    def _command(self, tau: float, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        local = tau - self._plan_start
        feedforward = self._plan_now.mean_torque(local, self.control_dt)
        closed = self._feedback & ~self._waiting
        if not closed.any():
            return np.clip(feedforward, -self.max_torque, self.max_torque)  # type: ignore[no-any-return]
        duration = self._plan_now.duration
        ref = plan_state(
            self._omega, self._gain, self._plan_now.switch_times, self._plan_now.amplitudes,
            self._plan_now.max_torque, np.minimum(local, duration), self._plan_state0,
        )  # fmt: skip
        after = local >= duration
        e_ref = np.where(after, 0.0, ref[:, 0, 0] + np.sum(self._gain[:, 1:] * ref[:, 1:, 0], 1))
        rate_ref = ref[:, 0, 1] + np.sum(self._gain[:, 1:] * ref[:, 1:, 1], 1)
        rate_ref = np.where(after, 0.0, rate_ref)
        command = feedforward + self.kp * (e_ref - e) + self.kd * (rate_ref - e_dot)
        command = np.where(closed, command, feedforward)
        return np.clip(command, -self.max_torque, self.max_torque)  # type: ignore[no-any-return]

    # ------------------------------------------------------------------ re-plan
    def _replanned(
        self, k: int, rows: np.ndarray
    ) -> tuple[int, np.ndarray, Plan, np.ndarray, Any]:
        """The plan of ``rows`` from the data of step ``k``, to take effect
        ``plan_delay_steps`` later (flown without feedback until then)."""
        k_eff = k + self.plan_delay_steps
        dt = self.control_dt
        self._waiting[rows] = True
        held = self._held_torques(k, k_eff)[:, rows]
        fit = self._fit(held, rows)
        omega, gain, zeta = (np.atleast_2d(a) for a in fit.modal(self.n_modes))
        eta, eta_dot = (
            np.atleast_2d(a) for a in fit.modal_state(k_eff * dt, held, dt, self.n_modes)
        )
        state = np.stack([eta, eta_dot], axis=-1)
        state[:, 0, :] *= gain[:, :1]  # the rigid mode as its angle and rate
        current = self._plan_now.rows(rows)
        local = k_eff * dt - self._plan_start[rows]
        start = plan_state(
            self._omega[rows], self._gain[rows], current.switch_times, current.amplitudes,
            current.max_torque, local, self._plan_state0[rows],
        )  # fmt: skip
        bound = (1.0 - self.torque_margin) * np.broadcast_to(self.max_torque, (rows.size,))
        flown = (self._omega[rows], self._gain[rows], start, current, local)
        args = (omega, gain, state, bound)
        everyone = np.arange(rows.size)
        parts, refused = self._plans(everyone, flown, args, self.n_modes)
        if refused and self.n_modes > FALLBACK_MODES:
            more, refused = self._plans(np.array(refused), flown, args, FALLBACK_MODES)
            parts += more
        ok = np.setdiff1d(everyone, np.array(refused, dtype=np.int64))
        lost = rows[refused]
        self._waiting[lost], self._feedback[lost] = False, True  # their current plan, tracked
        self.replan_refusals += len(refused)
        plan = Plan.joined(parts, rows.size).rows(ok)
        self.replan_fallbacks += int(np.sum(plan.fallback))
        model = (omega[ok], gain[ok], zeta[ok])
        return k_eff, rows[ok], plan, state[ok], model

    def _plans(
        self, pick: np.ndarray, flown: tuple[Any, ...], args: tuple[np.ndarray, ...], modes: int
    ) -> tuple[list[tuple[np.ndarray, Plan]], list[int]]:
        """The re-plans of ``pick`` (indices into the re-planned rows) cancelling their
        models' first ``modes`` modes, warm-started from ``flown``: ``(parts, refused)``."""
        omega_now, gain_now, start, current, local = flown
        cut = slice(0, modes + 1)
        model = tuple(a[:, cut] for a in args[:3]) + (args[3],)
        parts, refused = [], []
        for group, (times, first) in _remaining(current.rows(pick), local[pick]):
            runs = pick[group]
            warm = WarmStart(
                times, first, omega_now[runs][:, cut], gain_now[runs][:, cut],
                start[runs][:, cut], current.max_torque[runs],
            )  # fmt: skip
            done, lost = _replanned_runs(runs, warm, model, self.robust)
            parts += done
            refused += lost
        return parts, refused

    def _replannable(self, rows: np.ndarray, k: int) -> np.ndarray:
        """``rows`` whose plan still has a switch ahead at the re-plan's effect step (a
        plan in its last bang is flown to its end: nothing is left to re-plan)."""
        if rows.size == 0:
            return rows
        local = (k + self.plan_delay_steps) * self.control_dt - self._plan_start[rows]
        times = self._plan_now.switch_times[rows]
        ahead = (times[:, 1:-1] > local[:, None]) & (times[:, 1:-1] < times[:, -1:])
        ahead &= self._plan_now.amplitudes[rows][:, 1:-1] != 0.0
        return rows[np.any(ahead, axis=1)]

    def _held_torques(self, k: int, k_eff: int) -> np.ndarray:
        """``(k_eff, nsim)``: the torques commanded so far and, over the delay, the current
        plan's feedforward (flown without feedback, so known now)."""
        later = [
            self._plan_now.mean_torque(j * self.control_dt - self._plan_start, self.control_dt)
            for j in range(k, k_eff)
        ]
        return np.array(self._torques + later)

    def _fit(self, held: np.ndarray, rows: np.ndarray) -> Any:
        t = np.array(self._samples_t)
        angle = np.array(self._samples)[:, rows]
        sigma = 0.0
        if self.estimator is not None:
            sigma = np.broadcast_to(
                self.estimator.channels.attitude.sigma, (self._omega.shape[0],)
            )[rows]
        fit = self.identifier(t, angle, held, self.control_dt, sigma, rows)
        self.identification_fallbacks += int(np.sum(~np.atleast_1d(fit.accepted)))
        self.identifications.append(fit)
        return fit

    @property
    def manoeuvre_time(self) -> float:
        """s, the current plan's end from the start (0 before ``plan``)."""
        plan = getattr(self, "_plan_now", None)
        return 0.0 if plan is None else float(np.max(plan.duration + self._plan_start))

    def settings(self) -> dict[str, float | str | bool]:
        out: dict[str, Any] = dict(super().settings())
        for key in sorted(DEFAULTS):
            out[key] = getattr(self, key) if key != "torque_margin" else self.torque_margin
        out["identification_fallback"] = "design model"
        return out


def _remaining(plan: Plan, local: Any) -> list[tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]]:
    """The plan's interior switches after ``local`` s (each run's) and its end, from
    ``local``, and the
    level's sign there, for each group of runs with as many left: ``[(rows, (times,
    first))]`` (padded and zero steps dropped)."""
    times, amplitudes = plan.switch_times, plan.amplitudes
    local = np.broadcast_to(np.asarray(local, dtype=float), (times.shape[0],))
    last = times.shape[1] - 1
    groups: dict[int, list[tuple[int, np.ndarray]]] = {}
    for i in range(times.shape[0]):
        keep = (times[i] > local[i] + 1e-12) & (
            (amplitudes[i] != 0.0) | (np.arange(last + 1) == last)
        )
        keep[last] = True
        row = times[i][keep] - local[i]
        row = np.concatenate([row[:-1][row[:-1] < row[-1]], row[-1:]])
        groups.setdefault(row.size, []).append((i, row))
    level = np.sign(np.sum(np.where(times <= local[:, None], amplitudes, 0.0), axis=1))
    out = []
    for size, members in groups.items():
        if size < 2:
            raise ParameterError("adaptive-time-optimal: a plan ended before its re-plan")
        rows = np.array([i for i, _ in members])
        out.append((rows, (np.array([r for _, r in members]), level[rows])))
    return out


def _replanned_runs(
    group: np.ndarray, warm: WarmStart, args: tuple[np.ndarray, ...], robust: bool
) -> tuple[list[tuple[np.ndarray, Plan]], list[int]]:
    """``group``'s re-plans (all at once, else one by one) and the runs none certified."""
    omega, gain, state, bound = (a[group] for a in args)
    try:
        plan = replan(omega, gain, state, bound, robust, warm, refuse=True)
    except ParameterError:
        pass
    else:
        refused = np.asarray(plan.refused)
        kept = np.flatnonzero(~refused)
        return [(group[kept], plan.rows(kept))], [int(r) for r in group[refused]]
    done, lost = [], []
    for j, run in enumerate(group):
        one = WarmStart(*(np.asarray(getattr(warm, f))[j : j + 1] for f in _WARM_FIELDS))
        try:
            plan = replan(omega[j], gain[j], state[j], bound[j : j + 1], robust, one)
        except ParameterError:
            lost.append(int(run))
            continue
        done.append((np.array([run]), plan))
    return done, lost


_WARM_FIELDS = ("switch_times", "first", "omega", "gain", "state", "max_torque")


def _design_profile(design: SpacecraftParams, u: float, slew: float, omega: np.ndarray) -> Any:
    return time_optimal_profile(design.total_inertia, u, slew, omega[1:])


def _share(name: str, value: Any) -> float:
    x = require_finite(name, value)
    if not 0.0 < x <= 1.0:
        raise ParameterError(f"{name} must be in (0, 1], got {value!r}")
    return x


def _default_identifier(design: SpacecraftParams, n_modes: int) -> Identifier:
    def fit(t: Any, angle: Any, torque: Any, control_dt: float, sigma: Any, rows: Any) -> Any:
        from spaceslew.control.identify import identify

        return identify(design, t, angle, torque, control_dt, sigma, n_modes=n_modes)

    return fit
