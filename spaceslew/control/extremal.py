"""The extremal of a minimum-time bang-bang to rest, solved for a batch of runs.

The square system of :mod:`spaceslew.control.replan` (the conditions, the switching
function vanishing at each switch, ``|c| = 1``) in ``z = (t_1 .. t_M, T, c)``, its
analytic Jacobian, a damped Newton for every run at once, the switch structure
(:class:`Shape`: spare pairs opened where the certificate finds the switching function
with the wrong sign inside an interval, intervals closed where two switches meet), the
Pontryagin certificate and the continuation from one problem to another.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Accepted worst residual of the dimensionless conditions (angles in units of
#: ``b_0^2 u_max tau^2``, ``tau`` the warm-start duration).
RESIDUAL_TOL = 1e-10
#: Smallest gap between steps, relative to ``T``.
MIN_GAP = 1e-7
#: Newton iterations and backtracking factors.
MAX_ITERATIONS = 60
_STEPS = (1.0, 0.5, 0.25, 0.1, 0.03, 0.01)
#: Certificate grid points per unit of ``T`` and per radian of the highest mode's phase.
_GRID = 400

# ----------------------------------------------------------------------------- conditions


def amplitudes_of(first: FloatArray, m: int) -> FloatArray:
    """``(nsim, m + 2)``: ``s [1, -2, 2, ..., -+2, +-1]``."""
    j = np.arange(m + 2)
    a = np.where(j == 0, 1.0, 2.0 * (-1.0) ** j)
    a[-1] = -((-1.0) ** m)
    return first[:, None] * a


def basis(t: FloatArray, nu: FloatArray, robust: bool, derivative: bool = False) -> FloatArray:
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
class Problem:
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


def problem(
    omega: FloatArray, gain: FloatArray, state: FloatArray, u_max: FloatArray, tau: FloatArray,
    robust: bool,
) -> Problem:  # fmt: skip
    b0_2 = gain[:, 0] ** 2
    theta = b0_2 * u_max * tau**2
    nu = omega[:, 1:] * tau[:, None]
    x = gain[:, 1:] * state[:, 1:, 0] / theta[:, None]  # hub-angle share, dimensionless
    x_dot = gain[:, 1:] * state[:, 1:, 1] * (tau / theta)[:, None]
    return Problem(
        tau, nu, gain[:, 1:] ** 2 / b0_2[:, None], state[:, 0, 0] / theta,
        state[:, 0, 1] * tau / theta, x_dot + 1j * nu * x, robust,
    )  # fmt: skip


#: Spare (closed) switch pairs every run carries, to open where a pair appears.
SPARE_PAIRS = 2


@dataclass
class Shape:
    """The switch structure of a batch. ``first`` ``(nsim,)``: the first level's sign;
    per switch ``(nsim, M)``: ``pins`` (0 free: the switching function vanishes there; 1
    held at 0, the first interval closed; 2 held at ``T``, the last closed; 3 spare, held
    at ``mid`` with a partner of opposite step at the same time, so the two cancel) and
    ``rank``, the order in time of the switches that are not spare (``inf`` for spares).
    Amplitudes follow the index (:func:`amplitudes_of`); the time order is ``rank``'s."""

    first: FloatArray
    pins: NDArray[np.int64]
    mid: FloatArray
    rank: FloatArray

    @classmethod
    def free(cls, first: FloatArray, m: int, spare: int, duration: FloatArray) -> Shape:
        n, total = first.shape[0], m + 2 * spare
        pins = np.zeros((n, total), dtype=np.int64)
        pins[:, m:] = 3
        rank = np.where(pins == 3, np.inf, np.arange(1.0, total + 1.0))
        mid = np.where(pins == 3, duration[:, None], 0.0)
        return cls(first.copy(), pins, mid, rank)

    def rows(self, index: Any) -> Shape:
        return Shape(self.first[index], self.pins[index], self.mid[index], self.rank[index])


def total(x: FloatArray) -> FloatArray:
    """The sum over the last axis in index order (so that steps padded with zeros change
    no run's rounding: a batch sums as each run alone)."""
    return np.cumsum(x, axis=-1)[..., -1]  # type: ignore[no-any-return]


def conditions_and_derivatives(
    t: FloatArray, a: FloatArray, pr: Problem
) -> tuple[FloatArray, FloatArray]:
    """The final conditions ``(nsim, nc)`` of steps ``a`` at times ``t`` (``(nsim, k)``,
    ``t_0 = 0`` first; dimensionless) and their derivatives in each step time
    ``(nsim, nc, k)``."""
    nu, g = pr.nu[:, :, None], pr.g[:, :, None]
    phasors = a[:, None, :] * np.exp(-1j * nu * t[:, None, :])  # (nsim, n, k)
    z_k = total(phasors)
    rows = [pr.e + 0.5 * total(a * t**2), pr.r - total(a * t)]
    jac = [(a * t)[:, None, :], -a[:, None, :]]
    blocks, d_blocks = [pr.p + (pr.g / (1j * pr.nu)) * z_k], [-g * phasors]
    if pr.robust:
        slope = total(-1j * t[:, None, :] * phasors)
        blocks.append(-(pr.g / (1j * pr.nu)) * z_k + (pr.g / 1j) * slope)
        d_blocks.append(1j * g * nu * t[:, None, :] * phasors)
    for block, d_block in zip(blocks, d_blocks, strict=True):
        rows += [block.real, block.imag]
        jac += [d_block.real, d_block.imag]
    conditions = np.column_stack([r[:, None] if r.ndim == 1 else r for r in rows])
    return conditions, np.concatenate(jac, axis=1)


def _equations(z: FloatArray, shape: Shape, pr: Problem) -> tuple[FloatArray, FloatArray]:
    """Residuals ``(nsim, N)`` and Jacobian ``(nsim, N, N)`` of the square system in
    ``z = (t_1 .. t_m, T, c)`` (dimensionless)."""
    nsim, nb = z.shape[0], pr.n_basis
    m = z.shape[1] - nb - 1
    t = np.concatenate([np.zeros((nsim, 1)), z[:, : m + 1]], axis=1)
    c = z[:, m + 1 :]
    a = amplitudes_of(shape.first, m)
    conditions, d_times = conditions_and_derivatives(t, a, pr)
    nc = conditions.shape[1]
    switches = t[:, 1 : m + 1]
    at_switches = basis(switches, pr.nu, pr.robust)
    sigma = np.einsum("igk,ik->ig", at_switches, c)
    d_sigma = np.einsum("igk,ik->ig", basis(switches, pr.nu, pr.robust, True), c)
    residual = np.concatenate([conditions, sigma, (np.sum(c * c, -1) - 1.0)[:, None]], axis=1)
    n = residual.shape[1]
    jacobian = np.zeros((nsim, n, n))
    jacobian[:, :nc, : m + 1] = d_times[:, :, 1:]  # t_0 is fixed
    jacobian[:, np.arange(nc, nc + m), np.arange(m)] = d_sigma
    jacobian[:, nc : nc + m, m + 1 :] = at_switches
    jacobian[:, -1, m + 1 :] = 2.0 * c
    _pinproblem_rows(residual, jacobian, shape, switches, t[:, -1], nc)
    return residual, jacobian


def _pinproblem_rows(
    residual: FloatArray, jacobian: FloatArray, shape: Shape, switches: FloatArray,
    duration: FloatArray, nc: int,
) -> None:  # fmt: skip
    """Replace a held switch's ``sigma = 0`` row by its pin (:class:`Shape`)."""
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


def null_vector(switches: FloatArray, pr: Problem, first: FloatArray) -> FloatArray:
    """``(nsim, nb)``: the basis combination closest to vanishing at ``switches``, signed
    so that it has the first level's sign just after ``t = 0``."""
    _, _, vt = np.linalg.svd(basis(switches, pr.nu, pr.robust))
    c = vt[:, -1, :]
    probe = basis(np.full((c.shape[0], 1), 1e-3 * switches[:, :1].clip(1e-3)), pr.nu, pr.robust)
    sign = np.sign(np.einsum("igk,ik->i", probe, c)) * first
    return c * np.where(sign == 0.0, 1.0, sign)[:, None]


def _in_order(
    z: FloatArray, shape: Shape, nb: int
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


def _ordered(z: FloatArray, shape: Shape, nb: int) -> NDArray[np.bool_]:
    _, times, active, closed = _in_order(z, shape, nb)
    gaps = np.diff(times, axis=1) / z[:, shape.pins.shape[1] : shape.pins.shape[1] + 1]
    ok = np.where(closed[:, 1:], gaps > -1e-12, gaps > MIN_GAP) | ~active[:, 1:]
    return np.all(ok, axis=1)  # type: ignore[no-any-return]


def newton(z: FloatArray, shape: Shape, pr: Problem) -> tuple[FloatArray, FloatArray]:
    """Damped Newton for every run at once, each on its own (a run's iterates do not depend
    on the batch); returns ``z`` and each run's worst residual."""
    nb = pr.n_basis
    residual, jacobian = _equations(z, shape, pr)
    worst = np.max(np.abs(residual), axis=1)
    alive = np.ones(z.shape[0], dtype=bool)
    for _ in range(MAX_ITERATIONS):
        active = np.flatnonzero(alive & (worst > 1e-13))
        if active.size == 0:
            break
        step = _steps(jacobian[active], residual[active])
        norm0 = np.sum(residual[active] ** 2, axis=1)
        pending = np.ones(active.size, dtype=bool)
        for alpha in _STEPS:
            k = np.flatnonzero(pending)
            if k.size == 0:
                break
            rows, sub = active[k], shape.rows(active[k])
            trial = z[rows] + alpha * step[k]
            norm = np.sum(_equations(trial, sub, problem_rows(pr, rows))[0] ** 2, 1)
            better = _ordered(trial, sub, nb) & np.isfinite(norm) & (norm < norm0[k])
            z[rows[better]] = trial[better]
            pending[k[better]] = False
        alive[active[pending]] = False
        moved = active[~pending]
        if moved.size == 0:
            break
        r_m, j_m = _equations(z[moved], shape.rows(moved), problem_rows(pr, moved))
        residual[moved], jacobian[moved] = r_m, j_m
        worst[moved] = np.max(np.abs(r_m), axis=1)
    return z, worst


def _steps(jacobian: FloatArray, residual: FloatArray) -> FloatArray:
    """Each run's Newton step (least squares for a singular matrix), run by run."""
    try:
        return -np.linalg.solve(jacobian, residual[..., None])[..., 0]  # type: ignore[no-any-return]
    except np.linalg.LinAlgError:
        pairs = zip(jacobian, residual, strict=True)
        return np.stack([-np.linalg.lstsq(j, r, rcond=None)[0] for j, r in pairs])


def _close_narrowest(z: FloatArray, shape: Shape, nb: int, runs: Any, limit: float) -> Any:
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


def _open_pair(z: FloatArray, shape: Shape, i: int, start: float, end: float) -> bool:
    """Open two spares of run ``i`` as switches at ``start < end`` (dimensionless), the
    first reversing the level there; False if none is left."""
    total = shape.pins.shape[1]
    order, times, active, _ = _in_order(z[i : i + 1], shape.rows(slice(i, i + 1)), 0)
    amplitudes = amplitudes_of(shape.first[i : i + 1], total)[0]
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
    switch_times: FloatArray, amplitudes: FloatArray, nu: FloatArray, c: FloatArray, robust: bool,
    per_radian: int = 40,
) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """``(margin, start, end)``, ``(nsim,)`` each: ``min sigma u / max |sigma|`` on a
    dense grid of ``(0, T)`` (switches excluded; > 0: the plan is time-optimal) and the
    grid points bounding the widest-reaching run of wrong-sign points around the worst."""
    top = float(np.max(switch_times[:, -1] * (1.0 + nu.max(axis=1, initial=0.0))))
    count = int(_GRID + 40 * switch_times.shape[1] + per_radian * top)
    grid = switch_times[:, -1:] * np.linspace(0.0, 1.0, count)[None, 1:-1]
    near = np.min(np.abs(grid[:, :, None] - switch_times[:, None, 1:-1]), axis=2, initial=np.inf)
    sigma = np.einsum("igk,ik->ig", basis(grid, nu, robust), c)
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


def certified(
    z: FloatArray, shape: Shape, pr: Problem, worst: FloatArray, per_radian: int = 40
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], FloatArray, FloatArray]:
    """(step times incl. 0 and amplitudes, sorted, spares as zero steps at ``T``;
    margin; ok; the worst wrong-sign region's start and end) of Newton's ``z``."""
    nb = pr.n_basis
    m = z.shape[1] - nb - 1
    full = np.concatenate([np.zeros((z.shape[0], 1)), z[:, : m + 1]], axis=1)
    amplitudes = amplitudes_of(shape.first, m)
    spare = np.concatenate([np.zeros((z.shape[0], 1), bool), shape.pins == 3,
                            np.zeros((z.shape[0], 1), bool)], axis=1)  # fmt: skip
    full, amplitudes = np.where(spare, full[:, -1:], full), np.where(spare, 0.0, amplitudes)
    order = np.argsort(full, axis=1, kind="stable")
    full, amplitudes = np.take_along_axis(full, order, 1), np.take_along_axis(amplitudes, order, 1)
    margin, start, end = _certificate(
        full, amplitudes, pr.nu, z[:, m + 1 :], pr.robust, per_radian
    )
    ok = (worst <= RESIDUAL_TOL) & _ordered(z, shape, nb) & (margin > 0.0)
    return full, amplitudes, margin, ok, start, end


#: Certificate grid points per radian of the highest mode at the continuation's own
#: points (the end point is certified on the full grid by the caller).
COARSE_PER_RADIAN = 10
#: An interval narrower than this share of ``T`` is closed when Newton fails on it.
CLOSE_LIMIT = 0.01
#: Continuation: first and largest step, the step below which an interval is closed
#: rather than the step halved, and the iterations allowed.
FIRST_STEP, MAX_STEP, CLOSE_STEP, MAX_ROUNDS = 0.125, 0.25, 1.0 / 64.0, 200


def continued(
    start: Any, end: Any, z: FloatArray, shape: Shape, tau: FloatArray,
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
        trial, w = newton(z[index], sub, pr)
        converged = (w <= RESIDUAL_TOL) & _ordered(trial, sub, nb)
        _, _, _, ok, low, high = certified(trial, sub, pr, w, COARSE_PER_RADIAN)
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


def with_spares(times: FloatArray, c: FloatArray) -> FloatArray:
    """``z``: the interior switches, the spares (at the first ``T``), ``T``, ``c``."""
    spares = np.repeat(times[:, -1:], 2 * SPARE_PAIRS, axis=1)
    return np.concatenate([times[:, :-1], spares, times[:, -1:], c], axis=1)


def _mask(index: Any, size: int) -> NDArray[np.bool_]:
    out = np.zeros(size, dtype=bool)
    out[index] = True
    return out


def problem_rows(pr: Problem, index: Any) -> Problem:
    return Problem(
        pr.tau[index], pr.nu[index], pr.g[index], pr.e[index], pr.r[index], pr.p[index],
        pr.robust,
    )  # fmt: skip
