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
dense grid; a run whose Newton did not converge, whose switches are not ordered or whose
certificate fails is solved again alone (``Plan.fallback``): a linear programme on a
piecewise-constant torque (``|u| <= 1``, the conditions as equalities) bisected on ``T``
for the shortest feasible duration, whose sign changes seed the same Newton.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Accepted worst residual of the dimensionless conditions (angles in units of
#: ``b_0^2 u_max tau^2``, ``tau`` the warm-start duration).
RESIDUAL_TOL = 1e-10
#: Smallest gap between steps, relative to ``T``.
MIN_GAP = 1e-7
#: Newton iterations and backtracking factors.
MAX_ITERATIONS = 60
_STEPS = (1.0, 0.5, 0.25, 0.1, 0.03, 0.01)
#: Intervals of the fallback linear programme.
LP_INTERVALS = 3000
#: Certificate grid points per unit of ``T`` and per radian of the highest mode's phase.
_GRID = 400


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
        fallback: ``(nsim,)`` bool, the run was solved by the linear programme's seed.
    """

    switch_times: FloatArray
    amplitudes: FloatArray
    max_torque: FloatArray
    margin: FloatArray
    fallback: NDArray[np.bool_]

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


# ----------------------------------------------------------------------------- conditions


def _amplitudes(first: FloatArray, m: int) -> FloatArray:
    """``(nsim, m + 2)``: ``s [1, -2, 2, ..., -+2, +-1]``."""
    j = np.arange(m + 2)
    a = np.where(j == 0, 1.0, 2.0 * (-1.0) ** j)
    a[-1] = -((-1.0) ** m)
    return first[:, None] * a


def _basis(t: FloatArray, nu: FloatArray, robust: bool, derivative: bool = False) -> FloatArray:
    """The switching function's basis (or its time derivative) at ``t`` (nsim, g):
    ``(nsim, g, nb)``, ``nu`` (nsim, n) the dimensionless frequencies."""
    phase = t[..., None] * nu[:, None, :]
    c, s = np.cos(phase), np.sin(phase)
    one = np.ones_like(t)[..., None]
    if not derivative:
        columns = [one, t[..., None], c, s]
        if robust:
            columns += [t[..., None] * c, t[..., None] * s]
    else:
        w = nu[:, None, :]
        columns = [0.0 * one, one, -w * s, w * c]
        if robust:
            tt = t[..., None]
            columns += [c - tt * w * s, s + tt * w * c]
    return np.concatenate(columns, axis=-1)


@dataclass(frozen=True)
class _Problem:
    """The dimensionless problem of a batch: time unit ``tau`` (s), angle unit ``theta``
    (rad, ``b_0^2 u_max tau^2``), frequencies ``nu = omega tau``, gains ``g = b_k^2/b_0^2``
    and the initial state (``e``, ``r``, the modes' ``p``)."""

    tau: FloatArray
    nu: FloatArray
    g: FloatArray
    e: FloatArray
    r: FloatArray
    p: NDArray[np.complex128]
    robust: bool

    @property
    def n_basis(self) -> int:
        return 2 + (4 if self.robust else 2) * self.nu.shape[1]


def _problem(
    omega: FloatArray, gain: FloatArray, state: FloatArray, u_max: FloatArray, tau: FloatArray,
    robust: bool,
) -> _Problem:  # fmt: skip
    b0_2 = gain[:, 0] ** 2
    theta = b0_2 * u_max * tau**2
    nu = omega[:, 1:] * tau[:, None]
    x = gain[:, 1:] * state[:, 1:, 0] / theta[:, None]  # hub-angle share, dimensionless
    x_dot = gain[:, 1:] * state[:, 1:, 1] * (tau / theta)[:, None]
    return _Problem(
        tau, nu, gain[:, 1:] ** 2 / b0_2[:, None], state[:, 0, 0] / theta,
        state[:, 0, 1] * tau / theta, x_dot + 1j * nu * x, robust,
    )  # fmt: skip


#: Spare (closed) switch pairs every run carries, to open where a pair appears.
SPARE_PAIRS = 2


@dataclass
class _Shape:
    """The switch structure of a batch. ``first`` ``(nsim,)``: the first level's sign;
    per switch ``(nsim, M)``: ``pins`` (0 free: the switching function vanishes there; 1
    held at 0, the first interval closed; 2 held at ``T``, the last closed; 3 spare, held
    at ``mid`` with a partner of opposite step at the same time, so the two cancel) and
    ``rank``, the order in time of the switches that are not spare (``inf`` for spares).
    Amplitudes follow the index (:func:`_amplitudes`); the time order is ``rank``'s."""

    first: FloatArray
    pins: NDArray[np.int64]
    mid: FloatArray
    rank: FloatArray

    @classmethod
    def free(cls, first: FloatArray, m: int, spare: int, duration: FloatArray) -> _Shape:
        n, total = first.shape[0], m + 2 * spare
        pins = np.zeros((n, total), dtype=np.int64)
        pins[:, m:] = 3
        rank = np.where(pins == 3, np.inf, np.arange(1.0, total + 1.0))
        mid = np.where(pins == 3, duration[:, None], 0.0)
        return cls(first.copy(), pins, mid, rank)

    def rows(self, index: Any) -> _Shape:
        return _Shape(self.first[index], self.pins[index], self.mid[index], self.rank[index])


def _equations(z: FloatArray, shape: _Shape, pr: _Problem) -> tuple[FloatArray, FloatArray]:
    """Residuals ``(nsim, N)`` and Jacobian ``(nsim, N, N)`` of the square system in
    ``z = (t_1 .. t_m, T, c)`` (dimensionless)."""
    nsim, nb = z.shape[0], pr.n_basis
    m = z.shape[1] - nb - 1
    t = np.concatenate([np.zeros((nsim, 1)), z[:, : m + 1]], axis=1)
    c = z[:, m + 1 :]
    a = _amplitudes(shape.first, m)
    nu, g = pr.nu[:, :, None], pr.g[:, :, None]
    phasors = a[:, None, :] * np.exp(-1j * nu * t[:, None, :])  # (nsim, n, m + 2)
    z_k = phasors.sum(-1)
    rows = [pr.e + 0.5 * np.sum(a * t**2, -1), pr.r - np.sum(a * t, -1)]
    jac = [(a * t)[:, None, :], -a[:, None, :]]  # d/dt_j, j = 0 .. m + 1
    blocks, d_blocks = [pr.p + (pr.g / (1j * pr.nu)) * z_k], [-g * phasors]
    if pr.robust:
        slope = (-1j * t[:, None, :] * phasors).sum(-1)
        blocks.append(-(pr.g / (1j * pr.nu)) * z_k + (pr.g / 1j) * slope)
        d_blocks.append(1j * g * nu * t[:, None, :] * phasors)
    for block, d_block in zip(blocks, d_blocks, strict=True):
        rows += [block.real, block.imag]
        jac += [d_block.real, d_block.imag]
    conditions = np.column_stack([r[:, None] if r.ndim == 1 else r for r in rows])
    nc = conditions.shape[1]
    switches = t[:, 1 : m + 1]
    basis = _basis(switches, pr.nu, pr.robust)
    sigma = np.einsum("igk,ik->ig", basis, c)
    d_sigma = np.einsum("igk,ik->ig", _basis(switches, pr.nu, pr.robust, True), c)
    residual = np.concatenate([conditions, sigma, (np.sum(c * c, -1) - 1.0)[:, None]], axis=1)
    n = residual.shape[1]
    jacobian = np.zeros((nsim, n, n))
    jacobian[:, :nc, : m + 1] = np.concatenate(jac, axis=1)[:, :, 1:]  # t_0 is fixed
    jacobian[:, np.arange(nc, nc + m), np.arange(m)] = d_sigma
    jacobian[:, nc : nc + m, m + 1 :] = basis
    jacobian[:, -1, m + 1 :] = 2.0 * c
    _pin_rows(residual, jacobian, shape, switches, t[:, -1], nc)
    return residual, jacobian


def _pin_rows(
    residual: FloatArray, jacobian: FloatArray, shape: _Shape, switches: FloatArray,
    duration: FloatArray, nc: int,
) -> None:  # fmt: skip
    """Replace a held switch's ``sigma = 0`` row by its pin (:class:`_Shape`)."""
    m = switches.shape[1]
    values = {1: switches, 2: switches - duration[:, None], 3: switches - shape.mid}
    for code, value in values.items():
        runs, j = np.nonzero(shape.pins == code)
        if runs.size == 0:
            continue
        row = nc + j
        residual[runs, row] = value[runs, j]
        jacobian[runs, row, :] = 0.0
        jacobian[runs, row, j] = 1.0
        if code == 2:
            jacobian[runs, row, m] = -1.0


# ----------------------------------------------------------------------------- Newton


def _null_vector(switches: FloatArray, pr: _Problem, first: FloatArray) -> FloatArray:
    """``(nsim, nb)``: the basis combination closest to vanishing at ``switches``, signed
    so that it has the first level's sign just after ``t = 0``."""
    _, _, vt = np.linalg.svd(_basis(switches, pr.nu, pr.robust))
    c = vt[:, -1, :]
    probe = _basis(np.full((c.shape[0], 1), 1e-3 * switches[:, :1].clip(1e-3)), pr.nu, pr.robust)
    sign = np.sign(np.einsum("igk,ik->i", probe, c)) * first
    return c * np.where(sign == 0.0, 1.0, sign)[:, None]


def _in_order(
    z: FloatArray, shape: _Shape, nb: int
) -> tuple[NDArray[np.int64], FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
    """The steps in time order: ``(index (0 = t_0, M + 1 = T; spares last), times,
    active, the interval ending there held closed)``, ``(nsim, M + 2)`` each."""
    n, total = shape.pins.shape
    times = np.concatenate([np.zeros((n, 1)), z[:, : total + 1]], axis=1)
    rank = np.concatenate([np.full((n, 1), -np.inf), shape.rank, np.full((n, 1), 1e300)], 1)
    order = np.argsort(rank, axis=1, kind="stable")
    active = np.take_along_axis(rank, order, 1) < np.inf
    codes = np.concatenate([np.zeros((n, 1), np.int64), shape.pins, np.zeros((n, 1), np.int64)], 1)
    sorted_codes = np.take_along_axis(codes, order, 1)
    closed = sorted_codes == 1
    closed[:, 1:] |= (sorted_codes[:, :-1] == 2) & active[:, 1:]
    return order, np.take_along_axis(times, order, 1), active, closed


def _ordered(z: FloatArray, shape: _Shape, nb: int) -> NDArray[np.bool_]:
    _, times, active, closed = _in_order(z, shape, nb)
    gaps = np.diff(times, axis=1) / z[:, shape.pins.shape[1] : shape.pins.shape[1] + 1]
    ok = np.where(closed[:, 1:], gaps > -1e-12, gaps > MIN_GAP) | ~active[:, 1:]
    return np.all(ok, axis=1)  # type: ignore[no-any-return]


def _newton(z: FloatArray, shape: _Shape, pr: _Problem) -> tuple[FloatArray, FloatArray]:
    """Damped Newton for every run at once; returns ``z`` and each run's worst residual."""
    nb = pr.n_basis
    residual, jacobian = _equations(z, shape, pr)
    worst = np.max(np.abs(residual), axis=1)
    for _ in range(MAX_ITERATIONS):
        active = worst > 1e-13
        if not active.any():
            break
        step = np.zeros_like(z)
        try:
            step[active] = np.linalg.solve(jacobian[active], -residual[active][..., None])[..., 0]
        except np.linalg.LinAlgError:  # a singular run: least squares for all active runs
            pinv = np.linalg.pinv(jacobian[active])
            step[active] = -np.einsum("ijk,ik->ij", pinv, residual[active])
        best_z, best = z.copy(), np.sum(residual**2, 1)
        taken = ~active
        for alpha in _STEPS:
            trial = z + alpha * step
            norm = np.sum(_equations(trial, shape, pr)[0] ** 2, 1)
            better = ~taken & _ordered(trial, shape, nb) & np.isfinite(norm) & (norm < best)
            best_z[better] = trial[better]
            taken |= better
        if not np.any(taken & active):
            break
        z = best_z
        residual, jacobian = _equations(z, shape, pr)
        worst = np.max(np.abs(residual), axis=1)
    return z, worst


def _close_narrowest(z: FloatArray, shape: _Shape, nb: int, runs: Any, limit: float) -> Any:
    """Hold closed each run's narrowest open interval if shorter than ``limit`` (of
    ``T``), in place (two switches meeting become spares); the runs where one closed."""
    order, times, active, closed = _in_order(z, shape, nb)
    total = shape.pins.shape[1]
    gaps = np.diff(times, axis=1) / z[:, total : total + 1]
    gaps = np.where(closed[:, 1:] | ~active[:, 1:], np.inf, gaps)
    done = []
    for i in np.flatnonzero(runs):
        k = int(np.argmin(gaps[i]))  # between the k-th and (k+1)-th steps in time
        p, q = int(order[i, k]), int(order[i, k + 1])
        if not gaps[i, k] < limit or (p == 0 and q == total + 1):
            continue
        if p == 0:
            shape.pins[i, q - 1], z[i, q - 1] = 1, 0.0
        elif q == total + 1:
            shape.pins[i, p - 1], z[i, p - 1] = 2, z[i, total]
        else:
            mid = 0.5 * (z[i, p - 1] + z[i, q - 1])
            for j in (p - 1, q - 1):
                shape.pins[i, j], shape.mid[i, j], shape.rank[i, j], z[i, j] = 3, mid, np.inf, mid
        done.append(i)
    return np.array(done, dtype=np.int64)


def _open_pair(z: FloatArray, shape: _Shape, i: int, start: float, end: float) -> bool:
    """Open two spares of run ``i`` as switches at ``start < end`` (dimensionless), the
    first reversing the level there; False if none is left."""
    total = shape.pins.shape[1]
    order, times, active, _ = _in_order(z[i : i + 1], shape.rows(slice(i, i + 1)), 0)
    amplitudes = _amplitudes(shape.first[i : i + 1], total)[0]
    steps = order[0][active[0]]
    level = np.cumsum(amplitudes[steps])
    k = int(np.searchsorted(times[0][active[0]], start, side="right")) - 1
    spares = np.flatnonzero(shape.pins[i] == 3) + 1
    down = [j for j in spares if amplitudes[j] == -2.0 * level[k]]
    up = [j for j in spares if amplitudes[j] == 2.0 * level[k]]
    if not down or not up:
        return False
    low, high = shape.rank[i, steps[k] - 1] if steps[k] else 0.0, None
    high = shape.rank[i, steps[k + 1] - 1] if steps[k + 1] <= total else low + 1.0
    for j, t, share in ((down[0], start, 1.0 / 3.0), (up[0], end, 2.0 / 3.0)):
        shape.pins[i, j - 1], z[i, j - 1] = 0, t
        shape.rank[i, j - 1] = low + share * (high - low)
    return True


def _certificate(
    switch_times: FloatArray, amplitudes: FloatArray, nu: FloatArray, c: FloatArray, robust: bool
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(margin, start, end)``, ``(nsim,)`` each: ``min sigma u / max |sigma|`` on a
    dense grid of ``(0, T)`` (switches excluded; > 0: the plan is time-optimal) and the
    grid points bounding the widest-reaching run of wrong-sign points around the worst."""
    top = float(np.max(switch_times[:, -1] * (1.0 + nu.max(axis=1, initial=0.0))))
    count = int(_GRID + 40 * switch_times.shape[1] + 40 * top)
    grid = switch_times[:, -1:] * np.linspace(0.0, 1.0, count)[None, 1:-1]
    near = np.min(np.abs(grid[:, :, None] - switch_times[:, None, 1:-1]), axis=2, initial=np.inf)
    sigma = np.einsum("igk,ik->ig", _basis(grid, nu, robust), c)
    index = np.sum(grid[:, :, None] >= switch_times[:, None, :], axis=2) - 1
    u = np.take_along_axis(np.cumsum(amplitudes, axis=1), index, axis=1)
    product = np.where(near > 1e-9 * switch_times[:, -1:], sigma * u, np.inf)
    margin = np.min(product, axis=1) / np.max(np.abs(sigma), axis=1)
    start, end = np.zeros(margin.shape), np.zeros(margin.shape)
    for i in np.flatnonzero(margin <= 0.0):
        low = high = int(np.argmin(product[i]))
        while low > 0 and product[i, low - 1] <= 0.0:
            low -= 1
        while high < grid.shape[1] - 1 and product[i, high + 1] <= 0.0:
            high += 1
        start[i], end[i] = grid[i, low], grid[i, high]
    return margin, start, end


def certificate_margin(
    switch_times: FloatArray, amplitudes: FloatArray, nu: FloatArray, c: FloatArray, robust: bool
) -> FloatArray:
    """``(nsim,)``: the certificate's margin (:func:`_certificate`), dimensionless time."""
    return _certificate(switch_times, amplitudes, nu, c, robust)[0]


# ----------------------------------------------------------------------------- fallback


def _lp_seed(pr: _Problem, i: int) -> tuple[FloatArray, float] | None:
    """Run ``i``'s shortest feasible piecewise-constant torque (dimensionless): its sign
    changes (interior switches and ``T``) and first level, or None."""
    from scipy.optimize import linprog

    nu, g, p = pr.nu[i], pr.g[i], pr.p[i]

    def feasible(duration: float) -> Any:
        edges = np.linspace(0.0, duration, LP_INTERVALS + 1)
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
            np.zeros(LP_INTERVALS), A_eq=np.vstack(rows), b_eq=np.concatenate(rhs),
            bounds=(-1.0, 1.0), method="highs",
        )  # fmt: skip
        return fit if fit.status == 0 else None

    low, high = 0.0, 1.0
    for _ in range(30):
        if feasible(high) is not None:
            break
        low, high = high, 1.3 * high
    else:
        return None
    for _ in range(40):  # bisection on feasibility
        mid = 0.5 * (low + high)
        low, high = (low, mid) if feasible(mid) is not None else (mid, high)
    fit = feasible(high)
    u = fit.x
    centres = (np.arange(LP_INTERVALS) + 0.5) * high / LP_INTERVALS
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

    def problem(self, tau: FloatArray, robust: bool) -> _Problem:
        return _problem(self.omega, self.gain, self.state, self.u_max, tau, robust)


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


def _certified(
    z: FloatArray, shape: _Shape, pr: _Problem, worst: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], FloatArray, FloatArray]:
    """(step times incl. 0 and amplitudes, sorted, spares as zero steps at ``T``;
    margin; ok; the worst wrong-sign region's start and end) of Newton's ``z``."""
    nb = pr.n_basis
    m = z.shape[1] - nb - 1
    full = np.concatenate([np.zeros((z.shape[0], 1)), z[:, : m + 1]], axis=1)
    amplitudes = _amplitudes(shape.first, m)
    spare = np.concatenate([np.zeros((z.shape[0], 1), bool), shape.pins == 3,
                            np.zeros((z.shape[0], 1), bool)], axis=1)  # fmt: skip
    full, amplitudes = np.where(spare, full[:, -1:], full), np.where(spare, 0.0, amplitudes)
    order = np.argsort(full, axis=1, kind="stable")
    full, amplitudes = np.take_along_axis(full, order, 1), np.take_along_axis(amplitudes, order, 1)
    margin, start, end = _certificate(full, amplitudes, pr.nu, z[:, m + 1 :], pr.robust)
    ok = (worst <= RESIDUAL_TOL) & _ordered(z, shape, nb) & (margin > 0.0)
    return full, amplitudes, margin, ok, start, end


#: An interval narrower than this share of ``T`` is closed when Newton fails on it.
CLOSE_LIMIT = 0.01
#: Continuation: first and largest step, the step below which an interval is closed
#: rather than the step halved, and the iterations allowed.
FIRST_STEP, MAX_STEP, CLOSE_STEP, MAX_ROUNDS = 0.125, 0.25, 1.0 / 64.0, 200


def _continued(
    start: _Inputs, end: _Inputs, z: FloatArray, shape: _Shape, tau: FloatArray,
    robust: bool, steps: int,
) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """Newton along ``start -> end``, every run at once with its own step, each accepted
    point certified. Where Newton fails, the step halves, and once small the run's
    narrowest interval is held closed (two switches have met); where the certificate
    fails inside an interval, a spare pair opens there (the switching function has two
    new zeros). ``steps`` sets the first step (``1 / steps``). Returns ``z`` and each
    run's worst residual (inf where the continuation failed)."""
    n = z.shape[0]
    nb = z.shape[1] - shape.pins.shape[1] - 1
    lam, step = np.zeros(n), np.full(n, min(1.0, 1.0 / steps))
    worst = np.full(n, np.inf)
    todo = np.ones(n, dtype=bool)
    for _ in range(MAX_ROUNDS):
        index = np.flatnonzero(todo)
        if index.size == 0:
            break
        target = np.minimum(1.0, lam[index] + step[index])
        pr = start.rows(index).toward(end.rows(index), target).problem(tau[index], robust)
        sub = shape.rows(index)
        trial, w = _newton(z[index], sub, pr)
        converged = (w <= RESIDUAL_TOL) & _ordered(trial, sub, nb)
        _, _, _, ok, low, high = _certified(trial, sub, pr, w)
        accept = index[ok]
        z[accept], lam[accept], worst[accept] = trial[ok], target[ok], w[ok]
        step[accept] = np.minimum(MAX_STEP, 1.5 * step[accept])
        todo[accept[lam[accept] >= 1.0]] = False
        for k in np.flatnonzero(converged & ~ok):  # a missing pair: open it there
            i = int(index[k])
            z[i] = trial[k]
            if not _open_pair(z, shape, i, float(low[k]), float(high[k])):
                todo[i], worst[i] = False, np.inf
        failed = index[~converged]
        step[failed] *= 0.5
        small = failed[step[failed] < CLOSE_STEP]
        closed = _close_narrowest(z, shape, nb, _mask(small, n), CLOSE_LIMIT)
        step[closed] = CLOSE_STEP
        lost = np.setdiff1d(small, closed)
        todo[lost], worst[lost] = False, np.inf
    worst[todo] = np.inf
    return z, worst


def _with_spares(times: FloatArray, c: FloatArray) -> FloatArray:
    """``z``: the interior switches, the spares (at the first ``T``), ``T``, ``c``."""
    spares = np.repeat(times[:, -1:], 2 * SPARE_PAIRS, axis=1)
    return np.concatenate([times[:, :-1], spares, times[:, -1:], c], axis=1)


def _mask(index: Any, size: int) -> NDArray[np.bool_]:
    out = np.zeros(size, dtype=bool)
    out[index] = True
    return out


def _rows(pr: _Problem, index: Any) -> _Problem:
    return _Problem(
        pr.tau[index], pr.nu[index], pr.g[index], pr.e[index], pr.r[index], pr.p[index],
        pr.robust,
    )  # fmt: skip


def replan(
    omega: Any,
    gain: Any,
    state: Any,
    max_torque: Any,
    robust: bool = False,
    warm_start: WarmStart | None = None,
    steps: int = 4,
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

    Raises:
        ParameterError: bad shapes or values, or a run no solver certifies.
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
    shape = _Shape.free(first, guess.shape[1] - 1, SPARE_PAIRS, tau / tau)
    c0 = _null_vector(guess[:, :-1] / tau[:, None], start.problem(tau, robust), first)
    z = _with_spares(guess / tau[:, None], c0)
    z, worst = _continued(start, end, z, shape, tau, robust, n_steps)
    full, amplitudes, margin, ok, _, _ = _certified(z, shape, end.problem(tau, robust), worst)
    rows = [(full[i] * tau[i], amplitudes[i], margin[i], end.u_max[i]) for i in range(nsim)]
    for i in np.flatnonzero(~ok):
        seed = (guess[i], first[i], start.row(i)) if warm_start.omega is not None else None
        rows[i] = _fallback_run(end, int(i), seed, robust)
    return _assemble(rows, ~ok)


Row = tuple[FloatArray, FloatArray, float, float]
#: Continuation steps of a run the batch could not solve.
FALLBACK_STEPS = 8


def _one(
    start: _Inputs, end: _Inputs, times: FloatArray, first: float, tau: float, robust: bool,
    steps: int,
) -> Row | None:  # fmt: skip
    """One run from ``times`` (s) along ``start -> end``; None unless certified."""
    tau_arr = np.array([tau])
    shape = _Shape.free(np.array([first]), times.size - 1, SPARE_PAIRS, np.ones(1))
    c0 = _null_vector(times[None, :-1] / tau, start.problem(tau_arr, robust), shape.first)
    z = _with_spares(times[None] / tau, c0)
    z, worst = _continued(start, end, z, shape, tau_arr, robust, steps)
    full, amplitudes, margin, ok, _, _ = _certified(z, shape, end.problem(tau_arr, robust), worst)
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
    lp = _lp_seed(one.problem(np.ones(1), robust), 0)
    row = None if lp is None else _one(one, one, lp[0], lp[1], 1.0, robust, 1)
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
