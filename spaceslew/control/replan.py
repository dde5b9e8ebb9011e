"""Minimum-time bang-bang from a given modal state to rest, batched over runs: :func:`replan`.

The model (arrays, rigid mode first): ``theta'' = b_0^2 u`` for the rigid error angle and
``eta_k'' + omega_k^2 eta_k = b_k u`` for each flexible mode, ``|u| <= u_max``; the hub
angle error is ``theta + sum_k b_k eta_k``. From ``(theta, theta', eta_k, eta_k')`` at
``t = 0`` the profile ``u = u_max sum_j a_j H(t - t_j)``, ``t_0 = 0 < t_1 < ... < t_{m+1} =
T``, ``a = s [1, -2, 2, ..., +-1]`` (the level ``s (-1)^j`` after step ``j``, zero after
``T``), reaches rest at the target iff (``Z_k = sum_j a_j exp(-i omega_k t_j)``; the
variation of constants, with ``sum_j a_j = 0``)

.. math::

    \\theta_0 + \\tfrac{b_0^2 u_{max}}{2} \\sum_j a_j t_j^2 = 0, \\qquad
    \\dot\\theta_0 - b_0^2 u_{max} \\sum_j a_j t_j = 0, \\qquad
    p_k + \\frac{b_k u_{max}}{i \\omega_k} Z_k = 0,

``p_k = eta_k' + i omega_k eta_k``. The robust form also zeroes the frequency slope of
the last bracket with the state held, ``d/domega_k [b_k u_max Z_k / (i omega_k)] = 0``:
the remaining motion's first-order sensitivity to a frequency error.

Solution. With ``m`` interior switches, the extremal is the square system (the
conditions; the switching function ``sigma(t) = c . B(t)``, ``B = [1, t, cos omega_k t,
sin omega_k t]`` and, robust, ``t cos, t sin``, vanishing at every switch; ``|c| = 1``)
in ``(t_1 .. t_m, T, c)``, for any ``m``. A vectorised Newton with an analytic Jacobian
solves it for every run at once, warm-started from a given switch structure (the
design profile's remaining switches); ``c`` starts as the null vector of ``B`` at the
warm-start switches.

Certificate. The plant is linear and controllable, so Pontryagin's principle is
sufficient: a control that reaches the target with the sign of a switching function that
vanishes only at its switches is THE time-optimal one (as
:func:`~spaceslew.control.time_optimal.pontryagin_margin`). Every run is checked on a
dense grid.

Across structures. The switch structure changes over a dispersion box, so a batch is
solved in stages: every run continued from the warm start; each run that did not certify
from its nearest certified neighbours' plans (:mod:`spaceslew.control.replan_seeds`);
a run still unsolved alone (``Plan.fallback``: continuation in its state from its own
model's rest-to-rest profile, else a linear programme on a piecewise-constant torque
(``|u| <= 1``, the conditions as equalities) bisected on ``T`` for the shortest
feasible duration, whose sign changes seed the same Newton), which then seeds its
neighbours. Every plan is finally re-solved from itself rounded
(:func:`~spaceslew.control.replan_seeds.canonical`), so a batch equals its runs alone.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.extremal import (
    SPARE_PAIRS,
    Problem,
    Shape,
    certified,
    continued,
    null_vector,
    problem,
    with_spares,
)
from spaceslew.control.replan_seeds import Row, canonical, grow
from spaceslew.errors import ParameterError

FloatArray = NDArray[np.float64]

#: The fallback linear programme: intervals of its grids (bisected on ``LP_COARSE``, then
#: on ``LP_FINE``, or ``LP_FULL`` if that seed fails), bisections on the coarse grid and
#: on the fine one (its feasible point is bang-bang only at its own minimum time, so the
#: fine bisection is tight), and the fine grid's bracket below the coarse ``T``.
LP_COARSE, LP_FINE, LP_FULL, LP_FINE_BRACKET = 400, 1600, 3200, 0.02
LP_COARSE_BISECTIONS, LP_FINE_BISECTIONS = 14, 26


@dataclass(frozen=True)
class Plan:
    """Batched bang-bang plans: run ``i``'s torque is ``max_torque[i] * sum_j
    amplitudes[i, j] H(t - switch_times[i, j])`` (zero from ``T`` on).

    Attributes:
        switch_times: s, ``(nsim, m + 2)``: 0, the interior switches, ``T``.
        amplitudes: in units of ``max_torque``, ``(nsim, m + 2)``.
        max_torque: N*m, ``(nsim,)``.
        margin: ``(nsim,)``, the Pontryagin certificate's ``min sigma u / max |sigma|``
            (> 0: time-optimal).
        fallback: ``(nsim,)`` bool, the run was solved alone (continuation in its state,
            else the linear programme's seed).
        refused: ``(nsim,)`` bool, no solver certified the run (its row is a zero torque;
            only with ``replan(..., refuse=True)``), or None.
    """

    switch_times: FloatArray
    amplitudes: FloatArray
    max_torque: FloatArray
    margin: FloatArray
    fallback: NDArray[np.bool_]
    refused: NDArray[np.bool_] | None = None

    def rows(self, rows: Any) -> Plan:
        """The plans of runs ``rows``."""
        return Plan(
            self.switch_times[rows], self.amplitudes[rows], self.max_torque[rows],
            self.margin[rows], self.fallback[rows],
        )  # fmt: skip

    def with_rows(self, rows: NDArray[np.intp], new: Plan) -> Plan:
        """These plans with ``new`` in ``rows`` (both padded to one width with zero steps)."""
        nsim = self.switch_times.shape[0]
        others = np.setdiff1d(np.arange(nsim), rows)
        return Plan.joined([(others, self.rows(others)), (rows, new)], nsim)

    @staticmethod
    def joined(parts: list[tuple[NDArray[np.intp], Plan]], nsim: int) -> Plan:
        """One plan of ``nsim`` runs from plans of groups of them (padded with zero steps)."""
        width = max([2] + [p.switch_times.shape[1] for _, p in parts])
        times, amplitudes = np.zeros((nsim, width)), np.zeros((nsim, width))
        u, margin, fallback = np.zeros(nsim), np.zeros(nsim), np.zeros(nsim, dtype=bool)
        for rows, p in parts:
            if rows.size == 0:
                continue
            k = p.switch_times.shape[1]
            times[rows, :k], times[rows, k:] = p.switch_times, p.switch_times[:, -1:]
            amplitudes[rows, :k] = p.amplitudes
            u[rows], margin[rows], fallback[rows] = p.max_torque, p.margin, p.fallback
        return Plan(times, amplitudes, u, margin, fallback)

    @property
    def duration(self) -> FloatArray:
        """s, ``(nsim,)``, each run's ``T``."""
        return self.switch_times[:, -1]

    def impulse(self, t: Any) -> FloatArray:
        """N*m*s, ``int_0^t u`` of each run at ``t`` (s, float or ``(nsim,)``)."""
        ramps = np.maximum(np.asarray(t, dtype=float)[..., None] - self.switch_times, 0.0)
        return self.max_torque * np.sum(ramps * self.amplitudes, axis=-1)  # type: ignore[no-any-return]

    def mean_torque(self, t: Any, hold: float) -> FloatArray:
        """N*m, each run's mean torque over ``[t, t + hold]`` (the value at ``t`` if 0)."""
        if hold <= 0.0:
            levels = np.cumsum(self.amplitudes, axis=-1)
            after = np.asarray(t, dtype=float)[..., None] >= self.switch_times
            index = np.sum(after, axis=-1) - 1
            value = np.take_along_axis(levels, np.maximum(index, 0)[..., None], axis=-1)[..., 0]
            return self.max_torque * np.where(index >= 0, value, 0.0)  # type: ignore[no-any-return]
        return (self.impulse(np.asarray(t) + hold) - self.impulse(t)) / hold  # type: ignore[no-any-return]


# ----------------------------------------------------------------------------- fallback


def _lp_seed(
    pr: Problem, i: int, estimate: float, grids: tuple[int, int]
) -> tuple[FloatArray, float] | None:
    """Run ``i``'s shortest feasible piecewise-constant torque (dimensionless): its sign
    changes (interior switches and ``T``) and first level, or None. Feasibility grows with
    ``T`` (rest at the target can be held), so ``T`` is bisected: on ``LP_COARSE``
    intervals from a bracket about ``estimate``, then on the fine grid (a multiple, so the
    coarse optimum is feasible there too) within ``LP_FINE_BRACKET`` of the coarse one;
    ``grids``: the coarse and fine grids' intervals."""
    from scipy.optimize import linprog

    nu, g, p = pr.nu[i], pr.g[i], pr.p[i]
    coarse, fine = grids

    def feasible(duration: float, intervals: int) -> Any:
        edges = np.linspace(0.0, duration, intervals + 1)
        phase = np.outer(nu, edges)
        e_int = np.diff(np.exp(-1j * phase) / (-1j * nu[:, None]), axis=1)  # int e^{-i nu s}
        rows = [np.diff(edges**2 / 2.0)[None, :], np.diff(edges)[None, :]]
        rhs = [np.array([pr.e[i]]), np.array([-pr.r[i]])]
        rows += [(g[:, None] * e_int).real, (g[:, None] * e_int).imag]
        rhs += [-p.real, -p.imag]
        if pr.robust:
            ramp = np.exp(-1j * phase) * (1j * edges / nu[:, None] + 1.0 / nu[:, None] ** 2)
            s_int = -1j * g[:, None] * np.diff(ramp, axis=1)  # -i g int s e^{-i nu s}
            rows += [s_int.real, s_int.imag]
            rhs += [np.zeros(nu.size), np.zeros(nu.size)]
        fit = linprog(
            np.zeros(intervals), A_eq=np.vstack(rows), b_eq=np.concatenate(rhs),
            bounds=(-1.0, 1.0), method="highs",
        )  # fmt: skip
        return fit if fit.status == 0 else None

    low, high = 0.0, estimate
    for _ in range(30):
        if feasible(high, coarse) is not None:
            break
        low, high = high, 1.3 * high
    else:
        return None
    if feasible(0.5 * high, coarse) is None:
        low = max(low, 0.5 * high)
    else:
        low, high = 0.0, 0.5 * high
    for _ in range(LP_COARSE_BISECTIONS):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if feasible(mid, coarse) is not None else (mid, high)
    low = (1.0 - LP_FINE_BRACKET) * high
    for _ in range(LP_FINE_BISECTIONS):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if feasible(mid, fine) is not None else (mid, high)
    u = feasible(high, fine).x
    centres = (np.arange(fine) + 0.5) * high / fine
    signs = np.sign(np.where(np.abs(u) < 1e-9, 0.0, u))
    nonzero = np.flatnonzero(signs)
    changes = nonzero[1:][np.diff(signs[nonzero]) != 0]
    switches = 0.5 * (centres[changes] + centres[changes - 1])
    return np.concatenate([switches, [high]]), float(signs[nonzero[0]])


# ----------------------------------------------------------------------------- replan


@dataclass(frozen=True)
class WarmStart:
    """A known time-optimal plan to continue from: ``switch_times`` (s, ``(m + 1,)`` or
    ``(nsim, m + 1)``: the interior switches and ``T``) and ``first`` (the first level's
    sign), exact for the problem ``(omega, gain, state, max_torque)`` (arrays as
    :func:`replan`'s); those None: a guess for the problem solved itself (no continuation).
    """

    switch_times: Any
    first: Any
    omega: Any = None
    gain: Any = None
    state: Any = None
    max_torque: Any = None


@dataclass(frozen=True)
class _Inputs:
    omega: FloatArray
    gain: FloatArray
    state: FloatArray
    u_max: FloatArray

    def toward(self, end: _Inputs, lam: Any) -> _Inputs:
        """The inputs a share ``lam`` (float or ``(nsim,)``) of the way to ``end``."""

        def mix(a: FloatArray, b: FloatArray) -> FloatArray:
            share = np.reshape(lam, np.shape(lam) + (1,) * (a.ndim - np.ndim(lam)))
            return (1.0 - share) * a + share * b

        return _Inputs(*(mix(getattr(self, f), getattr(end, f)) for f in _FIELDS))

    def rows(self, index: Any) -> _Inputs:
        return _Inputs(*(getattr(self, f)[index] for f in _FIELDS))

    def row(self, i: int) -> _Inputs:
        return self.rows(slice(i, i + 1))

    def problem(self, tau: FloatArray, robust: bool) -> Problem:
        return problem(self.omega, self.gain, self.state, self.u_max, tau, robust)


_FIELDS = ("omega", "gain", "state", "u_max")


def _inputs(omega: Any, gain: Any, state: Any, max_torque: Any, nsim: int | None) -> _Inputs:
    """Checked inputs broadcast to one batch size."""
    w = np.atleast_2d(np.asarray(omega, dtype=float))
    b = np.atleast_2d(np.asarray(gain, dtype=float))
    x = np.asarray(state, dtype=float)
    x = x[None] if x.ndim == 2 else x
    u = np.atleast_1d(np.asarray(max_torque, dtype=float))
    n = nsim or max(w.shape[0], b.shape[0], x.shape[0], u.shape[0])
    try:
        w, b = np.broadcast_to(w, (n, w.shape[1])), np.broadcast_to(b, (n, w.shape[1]))
        x, u = np.broadcast_to(x, (n, w.shape[1], 2)), np.broadcast_to(u, (n,))
    except ValueError:
        raise ParameterError(
            f"replan needs omega and gain (nsim, n + 1), state (nsim, n + 1, 2) and max_torque "
            f"(nsim,), got {w.shape}, {b.shape}, {x.shape}, {u.shape}"
        ) from None
    for name, value in (("omega", w), ("gain", b), ("state", x), ("max_torque", u)):
        if not np.all(np.isfinite(value)):
            raise ParameterError(f"replan: {name} must be finite, got {value!r}")
    if np.any(w[:, 0] != 0.0) or np.any(w[:, 1:] <= 0.0) or np.any(b == 0.0):
        raise ParameterError(f"replan: omega must be 0 then > 0 rad/s, gains non-zero: {w!r}")
    if np.any(u <= 0.0):
        raise ParameterError(f"replan: max_torque must be > 0 N*m, got {u!r}")
    return _Inputs(w.copy(), b.copy(), x.copy(), u.copy())


def replan(
    omega: Any,
    gain: Any,
    state: Any,
    max_torque: Any,
    robust: bool = False,
    warm_start: WarmStart | None = None,
    steps: int = 4,
    refuse: bool = False,
) -> Plan:
    """The time-optimal bang-bang from ``state`` to rest, for every run (module docstring).

    Args:
        omega: rad/s, ``(n + 1,)`` or ``(nsim, n + 1)``, rigid mode first (0).
        gain: 1/(kg^0.5*m), the modal gains ``b_k``, same shape.
        state: ``(n + 1, 2)`` or ``(nsim, n + 1, 2)``: the rigid error angle (rad) and rate
            (rad/s), then each flexible mode's ``eta`` (kg^0.5*m) and ``eta_dot``.
        max_torque: N*m, float or ``(nsim,)``, the plan's ``|u|`` bound.
        robust: also zero each mode's frequency slope (with the state held).
        warm_start: the switch structure to start from (:class:`WarmStart`); with its own
            problem, Newton follows the straight line from that problem to this one in
            ``steps`` steps. None: every run from the linear programme.
        steps: continuation steps (>= 1).
        refuse: a run no solver certifies is marked in ``Plan.refused`` instead of raising.

    Raises:
        ParameterError: bad shapes or values, or (unless ``refuse``) a run no solver
            certifies.
    """
    end = _inputs(omega, gain, state, max_torque, None)
    nsim = end.omega.shape[0]
    if warm_start is None:
        rows = [_fallback_run(end, i, None, robust) for i in range(nsim)]
        return _assemble(rows, np.ones(nsim, dtype=bool))
    guess = np.atleast_2d(np.asarray(warm_start.switch_times, dtype=float))
    guess = np.broadcast_to(guess, (nsim, guess.shape[1])).copy()
    first = np.broadcast_to(np.sign(np.asarray(warm_start.first, dtype=float)), (nsim,)).copy()
    start, n_steps = end, 1
    if warm_start.omega is not None:
        start = _inputs(
            warm_start.omega, warm_start.gain, warm_start.state, warm_start.max_torque, nsim
        )
        n_steps = steps
    tau = guess[:, -1].copy()
    rows = _continued_rows(start, end, guess, first, tau, robust, n_steps)
    rows = grow(end, rows, tau, robust)
    alone, refused = np.zeros(nsim, dtype=bool), np.zeros(nsim, dtype=bool)
    while any(row is None and not refused[k] for k, row in enumerate(rows)):
        i = next(k for k, row in enumerate(rows) if row is None and not refused[k])
        alone[i] = True
        seed = (guess[i], first[i], start.row(i)) if warm_start.omega is not None else None
        try:
            rows[i] = _fallback_run(end, i, seed, robust)
        except ParameterError:
            if not refuse:
                raise
            refused[i] = True
            continue
        rows = grow(end, rows, tau, robust, along=False)
    kept = np.flatnonzero(~refused)
    done = canonical(end.rows(kept), [rows[k] for k in kept], tau[kept], robust)  # type: ignore[misc]
    every: list[Row] = [(np.array([0.0, 0.0]), np.zeros(2), -1.0, 0.0)] * nsim
    for k, row in zip(kept, done, strict=True):
        every[k] = row
    plan = _assemble(every, alone)
    return replace(plan, refused=refused) if refuse else plan


def _continued_rows(
    start: _Inputs, end: _Inputs, guess: FloatArray, first: FloatArray, tau: FloatArray,
    robust: bool, n_steps: int,
) -> list[Row | None]:  # fmt: skip
    """Each run's plan continued from the warm start (None where not certified)."""
    shape = Shape.free(first, guess.shape[1] - 1, SPARE_PAIRS, tau / tau)
    c0 = null_vector(guess[:, :-1] / tau[:, None], start.problem(tau, robust), first)
    z = with_spares(guess / tau[:, None], c0)
    z, worst = continued(start, end, z, shape, tau, robust, n_steps)
    full, amplitudes, margin, ok, _, _ = certified(z, shape, end.problem(tau, robust), worst)
    return [
        (full[i] * tau[i], amplitudes[i], float(margin[i]), float(end.u_max[i])) if ok[i] else None
        for i in range(z.shape[0])
    ]


#: Continuation steps of a run the batch could not solve.
FALLBACK_STEPS = 8


def _one(
    start: _Inputs, end: _Inputs, times: FloatArray, first: float, tau: float, robust: bool,
    steps: int,
) -> Row | None:  # fmt: skip
    """One run from ``times`` (s) along ``start -> end``; None unless certified."""
    tau_arr = np.array([tau])
    shape = Shape.free(np.array([first]), times.size - 1, SPARE_PAIRS, np.ones(1))
    c0 = null_vector(times[None, :-1] / tau, start.problem(tau_arr, robust), shape.first)
    z = with_spares(times[None] / tau, c0)
    z, worst = continued(start, end, z, shape, tau_arr, robust, steps)
    full, amplitudes, margin, ok, _, _ = certified(z, shape, end.problem(tau_arr, robust), worst)
    if not ok[0]:
        return None
    return full[0] * tau, amplitudes[0], float(margin[0]), float(end.u_max[0])


def plan_state(
    omega: Any, gain: Any, switch_times: Any, amplitudes: Any, max_torque: Any, t: Any,
    state: Any,
) -> FloatArray:  # fmt: skip
    """``(nsim, n + 1, 2)``: the modal state (as :func:`replan`'s) at ``t`` s (float or
    ``(nsim,)``) of the undamped model from ``state`` at 0 under ``max_torque sum_j a_j
    H(t - t_j)`` (times s, amplitudes in units of ``max_torque``, ``(nsim, k)``), exactly:
    the rigid ``theta += theta' t + (b_0^2/2) sum A_j s_j^2``, ``theta' += b_0^2 sum A_j
    s_j`` (``s_j = max(t - t_j, 0)``); a mode's ``p = eta' + i omega eta`` turns by
    ``exp(i omega t)`` and gains ``b sum A_j (exp(i omega s_j) - 1) / (i omega)``."""
    w, b = np.atleast_2d(omega), np.atleast_2d(gain)
    x = np.asarray(state, dtype=float)
    x = x[None] if x.ndim == 2 else x
    times, a = np.atleast_2d(switch_times), np.atleast_2d(amplitudes)
    t = np.asarray(t, dtype=float).reshape(-1, 1)
    n = max(w.shape[0], b.shape[0], x.shape[0], times.shape[0], t.shape[0])
    w, b = np.broadcast_to(w, (n, w.shape[1])), np.broadcast_to(b, (n, w.shape[1]))
    x, t = np.broadcast_to(x, (n, *x.shape[1:])), np.broadcast_to(t, (n, 1))
    steps = np.broadcast_to(np.reshape(max_torque, (-1, 1)) * a, (n, a.shape[1]))
    times = np.broadcast_to(times, steps.shape)
    s = np.maximum(t - times, 0.0)
    b0_2 = b[:, 0] ** 2
    out = np.empty(x.shape)
    out[:, 0, 0] = x[:, 0, 0] + x[:, 0, 1] * t[:, 0] + 0.5 * b0_2 * np.sum(steps * s**2, 1)
    out[:, 0, 1] = x[:, 0, 1] + b0_2 * np.sum(steps * s, 1)
    wf, bf = w[:, 1:, None], b[:, 1:, None]
    p0 = x[:, 1:, 1] + 1j * w[:, 1:] * x[:, 1:, 0]
    forced = bf[..., 0] * np.sum(steps[:, None, :] * (np.exp(1j * wf * s[:, None, :]) - 1.0), -1)
    p = p0 * np.exp(1j * w[:, 1:] * t) + forced / (1j * w[:, 1:])
    out[:, 1:, 0], out[:, 1:, 1] = p.imag / w[:, 1:], p.real
    return out


def _rest_start(one: _Inputs, robust: bool) -> tuple[_Inputs, FloatArray, float] | None:
    """A start for one run's continuation in its state alone: the time-optimal
    rest-to-rest profile of its own model whose first bang (at the plan's bound) gives
    the run's rigid rate, at that instant: ``(inputs, remaining switches and T, first)``,
    or None if the rigid state is not inside a first bang toward the target."""
    from spaceslew.control.time_optimal import time_optimal_profile

    e, r = float(one.state[0, 0, 0]), float(one.state[0, 0, 1])
    inertia, u = 1.0 / float(one.gain[0, 0]) ** 2, float(one.u_max[0])
    elapsed = abs(r) * inertia / u
    slew = -(e - np.sign(r) * u * elapsed**2 / (2.0 * inertia))
    if r * e > 0.0 or slew * r <= 0.0:
        return None
    profile = time_optimal_profile(inertia, u, slew, one.omega[0, 1:], robust)
    times, a = np.array(profile.switch_times), np.array(profile.amplitudes)
    rest = np.zeros_like(one.state)
    rest[0, 0, 0] = -slew
    state = plan_state(one.omega, one.gain, times, a, u, elapsed, rest)
    later = times[times > elapsed] - elapsed
    level = np.sum(a[times <= elapsed])
    return _Inputs(one.omega, one.gain, state, one.u_max), later, float(np.sign(level))


def _fallback_run(end: _Inputs, i: int, seed: Any, robust: bool) -> Row:
    """Run ``i`` alone: continuation in its state from :func:`_rest_start`, then, if
    still uncertified, Newton from the linear programme's seed."""
    one = end.row(i)
    start = _rest_start(one, robust)
    if start is not None and start[1].size > 0:
        inputs, times, first = start
        row = _one(inputs, one, times, first, times[-1], robust, FALLBACK_STEPS)
        if row is not None:
            return row
    estimate = float(seed[0][-1]) if seed is not None else 1.0
    row = None
    for grids in ((LP_COARSE, LP_FINE), (LP_COARSE, LP_FULL)):  # the cheap seed, then the fine
        lp = _lp_seed(one.problem(np.ones(1), robust), 0, estimate, grids)
        row = None if lp is None else _one(one, one, lp[0], lp[1], 1.0, robust, 1)
        if row is not None:
            break
    if row is None:
        raise ParameterError(
            f"replan: run {i} has no certified time-optimal plan (continuation and Newton "
            "from the linear programme's seed both failed)"
        )
    return row


def _assemble(rows: list[Row], fallback: NDArray[np.bool_]) -> Plan:
    """One Plan: rows of fewer steps padded with zero steps at ``T``."""
    width = max(row[0].size for row in rows)
    times, amplitudes = np.zeros((len(rows), width)), np.zeros((len(rows), width))
    for i, (t_i, a_i, _, _) in enumerate(rows):
        times[i, : t_i.size], times[i, t_i.size :] = t_i, t_i[-1]
        amplitudes[i, : a_i.size] = a_i
    margin = np.array([row[2] for row in rows])
    u_max = np.array([row[3] for row in rows])
    return Plan(times, amplitudes, u_max, margin, fallback)
