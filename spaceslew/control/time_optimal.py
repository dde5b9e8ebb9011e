"""Time-optimal and robust time-optimal rest-to-rest bang-bang torque for flexible modes.

Rigid body ``I theta'' = u`` and undamped modes ``eta_k'' + omega_k^2 eta_k = b_k u``,
``|u| <= u0`` (Singh, Kabamba & McClamroch 1989; Singh & Vadali 1994). The profile
``u = u0 sum_j a_j H(t - t_j)``, steps ``0 = t_0 < ... < t_{m+1} = T``,
``a = +-[1, -2, 2, ..., -2, 1]``, is a time-delay filter on a step. Rest to rest needs
``Z(omega) = sum a_j exp(-i omega t_j) = 0`` at each mode (robust: ``dZ/domega = 0`` too),
``sum a_j t_j = 0`` and ``u0 sum a_j t_j^2 / (2 I) = angle``. After ``T`` (``sum a_j = 0``)
``eta = -(b u0/omega^2) Re(e^{i omega t} Z)``, ``eta' = (b u0/omega) Im(e^{i omega t} Z)``,
so a mode keeps ``E = (eta'^2 + omega^2 eta^2)/2 = |b u0 Z / omega|^2 / 2`` (J).

Symmetry. ``u(t) -> -u(T - t)`` maps rest-to-rest controls onto themselves and the optimum
is unique (below), so it is antisymmetric about ``T/2``: steps ``a_j`` at ``T/2 -+ d_j``
and one at ``T/2``. The rate condition and ``Im(e^{i omega T/2} Z)`` then vanish and the
half's ``d_j`` solve ``2 sum a_j d_j^2 = 2 I |angle| / u0``, ``a_mid + 2 sum a_j
cos(omega_k d_j) = 0`` and, robust, ``sum a_j d_j sin(omega_k d_j) = 0``.

Solution. The switch count is NOT always ``2n + 1`` (robust ``4n + 1``): at 15 deg on the
default spacecraft the two-mode optimum has 7, the robust one-mode one 7, and continuation
with the usual counts lands on non-optimal roots. The structure therefore comes from a
linear programme: ``v(d) = u(T/2 + d) / u0`` piecewise constant on the half maximises the
rigid rotation ``-int d v dd`` subject to ``int v sin(omega_k d) dd = 0`` (robust also
``int v d cos(omega_k d) dd = 0``); ``brentq`` finds the half that reaches the slew. Its
dual prices ``y`` give the switching function ``sigma(d) = d - sum y_k phi_k(d)``, whose
sign changes seed Newton on the continuous extremal (the conditions, ``sigma(d_j) = 0``,
``|c| = 1``). Internal times are in units of ``t_r = 2 sqrt(I |angle| / u0)``.

Certificate. The system (robust: augmented with ``d eta / d omega``) is linear and
controllable, ``0`` is inside ``[-u0, u0]`` and the target an equilibrium, so Pontryagin's
principle is also sufficient: a control reaching the target with the sign of a switching
function ``sigma(t) = B^T lambda(t)`` (span ``1, t, cos omega_k t, sin omega_k t``, robust
also ``t cos, t sin``) is THE time-optimal one. :func:`pontryagin_margin` checks that one
vanishes at every switch, with the sign of ``u`` between them (no symmetry assumed). Every
returned profile passes it and meets the conditions to ``RESIDUAL_TOL``, or design raises.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.control.bang_bang_profile import BangBangProfile, ProfileBatch
from spaceslew.control.base import (
    ErrorFeedback,
    HoldInterval,
    Measurement,
    Target,
    fixed_target,
    rest_rate,
    rest_to_rest_plans,
)
from spaceslew.errors import ParameterError, require_finite, require_int, require_positive
from spaceslew.reference.modal import ModalModel

FloatArray = NDArray[np.float64]

#: Accepted residual of :func:`rest_to_rest_conditions` (dimensionless).
RESIDUAL_TOL = 1e-10
#: Smallest gap between steps, relative to the duration (else switches coalesced).
_MIN_GAP = 1e-7
#: Intervals of the half manoeuvre in the linear programme, tried in turn.
_LP_INTERVALS = (2000, 8000)
_TIGHT = {"xtol": 1e-15, "ftol": 1e-15, "gtol": 1e-15}


class TimeOptimalDesignError(ParameterError):
    """No certified time-optimal profile found (solver or optimality check failed)."""


def _checked_inputs(
    inertia: float, max_torque: float, angle: float, omega: ArrayLike
) -> tuple[float, float, float, FloatArray]:
    inertia = require_positive("inertia (kg*m^2)", inertia)
    max_torque = require_positive("max_torque (N*m)", max_torque)
    if require_finite("angle (rad)", angle) == 0.0:
        raise ParameterError("angle must be non-zero (rad): a rest-to-rest slew has to move")
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise ParameterError(f"omega must be a 1-D array of finite rad/s > 0, got {omega!r}")
    if np.any(np.diff(w) <= 0.0):
        raise ParameterError(f"omega must be strictly ascending (rad/s), got {omega!r}")
    return inertia, max_torque, float(angle), w


# ----------------------------------------------------------------------------- conditions
# Internal units: t_r and nu = omega t_r. The first half is ``gaps`` (g_0 .. g_L, from 0
# to T/2) with the level ``first`` (+-1) on g_0; d_j = g_j + ... + g_L.


def _half_steps(gaps: FloatArray, first: float) -> tuple[FloatArray, FloatArray, float]:
    """(d, a, a_mid): first-half step distances to T/2, amplitudes, the step at T/2."""
    d = np.cumsum(gaps[::-1])[::-1]
    a = first * np.concatenate([[1.0], 2.0 * (-1.0) ** np.arange(1, gaps.size)])
    return d, a, 2.0 * first * (-1.0) ** gaps.size


def _symmetric_steps(gaps: FloatArray, first: float) -> tuple[FloatArray, FloatArray]:
    """(all step times, amplitudes) of the antisymmetric profile, in units of t_r."""
    d, a, a_mid = _half_steps(gaps, first)
    times = np.concatenate([d[0] - d, [d[0]], d[0] + d[::-1]])
    return times, np.concatenate([a, [a_mid], a[::-1]])


def _residual(gaps: FloatArray, first: float, nus: FloatArray, robust: bool) -> FloatArray:
    """Rigid (``2 I |angle| / (u0 t_r^2) = 1/2``), ``F_k`` and, robust, ``nu_k G_k``."""
    d, a, a_mid = _half_steps(gaps, first)
    phase = np.outer(nus, d)
    rows: list[FloatArray] = [
        np.array([2.0 * (a @ d**2) - 0.5]),
        2.0 * (np.cos(phase) @ a) + a_mid,
    ]
    if robust:
        rows.append(2.0 * nus * ((np.sin(phase) * d) @ a))
    return np.concatenate(rows)


def rest_to_rest_conditions(
    switch_times: ArrayLike,
    amplitudes: ArrayLike,
    inertia: float,
    max_torque: float,
    angle: float,
    omega: ArrayLike,
    robust: bool = False,
) -> FloatArray:
    """Dimensionless residuals of any candidate profile, no symmetry assumed (0: exact).

    ``[angle error / angle, sum a t / T, Re Z_1, Im Z_1, ...]`` and, robust,
    ``Re, Im (dZ_k/domega) / T`` after each mode's pair (times s, omega rad/s).
    """
    t, a = np.asarray(switch_times, dtype=float), np.asarray(amplitudes, dtype=float)
    rows = [[max_torque * (a @ t**2) / (2.0 * inertia * angle) - 1.0, (a @ t) / t[-1]]]
    for w in np.atleast_1d(np.asarray(omega, dtype=float)):
        z = np.exp(-1j * w * t) * a
        rows.append([z.sum().real, z.sum().imag])
        if robust:
            slope = (-1j * t * z).sum() / t[-1]
            rows.append([slope.real, slope.imag])
    return np.concatenate(rows)


# ----------------------------------------------------------------------------- solver


def _odd_basis(d: FloatArray, nus: FloatArray, robust: bool) -> FloatArray:
    """The antisymmetric switching function's basis at distances ``d``: d, sin, (d cos)."""
    phase = np.outer(d, nus)
    columns = [d[:, None], np.sin(phase)] + ([d[:, None] * np.cos(phase)] if robust else [])
    return np.hstack(columns)


def _optimize() -> Any:
    """``scipy.optimize``, imported on first use: importing this module (and so the law
    registry, and ``spaceslew slew --help``) stays free of SciPy."""
    import scipy.optimize

    return scipy.optimize


def _max_angle(
    half: float, nus: FloatArray, robust: bool, n_intervals: int
) -> tuple[float, FloatArray]:
    """LP on ``n_intervals`` of ``0 < d < half``: the largest ``-int d v dd`` (the slew is
    1/8) under the modes' conditions, ``|v| <= 1``. Returns it and sigma's coefficients."""
    edges = np.linspace(0.0, half, n_intervals + 1)
    phase, w = np.outer(nus, edges), nus[:, None]
    primitives = [edges[None, :] ** 2 / 2.0, -np.cos(phase) / w]  # of d, sin(nu d)
    if robust:
        primitives.append(edges * np.sin(phase) / w + np.cos(phase) / w**2)  # of d cos(nu d)
    moments = np.diff(np.vstack(primitives), axis=1)
    scale = np.max(np.abs(moments[1:]), axis=1)
    fit = _optimize().linprog(
        moments[0],
        A_eq=moments[1:] / scale[:, None],
        b_eq=np.zeros(scale.size),
        bounds=(-1.0, 1.0),
        method="highs-ds",
    )
    if fit.status != 0:
        raise TimeOptimalDesignError(f"the linear programme failed: {fit.message}")
    return -fit.fun, np.concatenate([[1.0], -fit.eqlin.marginals / scale])


def _lp_half(
    nus: FloatArray, robust: bool, n_intervals: int
) -> tuple[FloatArray, FloatArray, float] | None:
    """(gaps, sigma's coefficients, first) of the LP's time-optimum (module docstring),
    or None if the LP cannot reach the slew."""
    high = 1.05 * (0.5 + np.sum((2.0 if robust else 1.0) * np.pi / nus) / 2)  # ZV/ZVD-shaped
    for _ in range(20):
        if _max_angle(high, nus, robust, n_intervals)[0] >= 0.125:
            break
        high *= 1.2
    else:
        return None
    half = _optimize().brentq(
        lambda h: _max_angle(h, nus, robust, n_intervals)[0] - 0.125, 0.5, high, xtol=1e-12
    )
    coefficients = _max_angle(half, nus, robust, n_intervals)[1]

    def sigma(d: FloatArray) -> FloatArray:
        return _odd_basis(np.atleast_1d(d), nus, robust) @ coefficients  # type: ignore[no-any-return]

    grid = np.linspace(0.0, half, 8 * n_intervals + 1)
    values = sigma(grid)
    changes = np.nonzero(values[1:-1] * values[2:] < 0.0)[0] + 1
    zeros = [_optimize().brentq(lambda d: sigma(d)[0], grid[i], grid[i + 1]) for i in changes]
    d = np.concatenate([[half], np.sort(zeros)[::-1], [0.0]])
    return -np.diff(d), coefficients / np.linalg.norm(coefficients), float(np.sign(values[-1]))


def _polish(
    gaps: FloatArray, coefficients: FloatArray, first: float, nus: FloatArray, robust: bool
) -> FloatArray | None:
    """Newton on the extremal's square system (conditions, sigma = 0 at the switches,
    |c| = 1) for the gaps and sigma's coefficients c; None unless converged and ordered."""
    n = gaps.size

    def equations(z: FloatArray) -> FloatArray:
        sigma = _odd_basis(_half_steps(z[:n], first)[0][1:], nus, robust) @ z[n:]
        return np.concatenate([_residual(z[:n], first, nus, robust), sigma, [z[n:] @ z[n:] - 1]])

    start = np.concatenate([gaps, coefficients])
    fit = _optimize().least_squares(equations, start, method="lm", **_TIGHT)
    g = fit.x[:n]
    converged = np.max(np.abs(equations(fit.x))) < 1e-11
    return g if converged and np.min(g) > _MIN_GAP * g.sum() else None


def _optimal_half(nus: FloatArray, robust: bool) -> tuple[FloatArray, float]:
    """(gaps, first) of the certified time-optimal half, refining the LP grid if needed."""
    if nus.size == 0:
        return np.array([0.5]), 1.0  # rigid bang-bang: one switch at t_r / 2
    for n_intervals in _LP_INTERVALS:
        try:
            seed = _lp_half(nus, robust, n_intervals)
        except TimeOptimalDesignError:  # the LP solver failed on this grid; try the next
            seed = None
        if seed is None:
            continue
        gaps, coefficients, first = seed
        polished = _polish(gaps, coefficients, first, nus, robust)
        if polished is not None and _margin(*_symmetric_steps(polished, first), nus, robust) > 0:
            return polished, first
    raise TimeOptimalDesignError(
        f"no {'robust ' if robust else ''}time-optimal profile found for nu = omega t_r = "
        f"{np.round(nus, 4).tolist()}: Newton from the linear programme's optimum (up to "
        f"{_LP_INTERVALS[-1]} intervals) gave no certified extremal, or the programme failed"
    )


# ----------------------------------------------------------------------------- certificate


def _margin(times: FloatArray, a: FloatArray, nus: FloatArray, robust: bool) -> float:
    """``min sigma u / max |sigma|`` on a dense grid (switches excluded), sigma the null
    vector of the full basis at the switches; minus its relative singular value if none."""
    t, nus = times / times[-1], nus * times[-1]

    def basis(x: FloatArray) -> FloatArray:
        columns = [np.ones_like(x), x]
        for c, s in zip(np.cos(np.outer(nus, x)), np.sin(np.outer(nus, x)), strict=True):
            columns += [c, s] + ([x * c, x * s] if robust else [])
        return np.column_stack(columns)

    _, singular, vt = np.linalg.svd(basis(t[1:-1]))
    if singular.size >= vt.shape[0] and singular[-1] > 1e-9 * singular[0]:
        return -float(singular[-1] / singular[0])
    grid = np.linspace(0.0, 1.0, int(400 + 40 * t.size + 40 * nus.max(initial=0.0)))[1:-1]
    grid = grid[np.min(np.abs(grid[:, None] - t[1:-1]), axis=1) > 1e-9]
    sigma = basis(grid) @ vt[-1]
    u = np.concatenate([[0.0], np.cumsum(a)])[np.searchsorted(t, grid, side="right")]
    product = sigma * u * np.sign(sigma[0] * u[0])
    return float(np.min(product) / np.max(np.abs(sigma)))


def pontryagin_margin(profile: BangBangProfile) -> float:
    """> 0 iff a switching function vanishes at every switch and has the sign of ``u``
    between them (the profile is then time-optimal): ``min sigma u / max |sigma|``."""
    return _margin(
        np.asarray(profile.switch_times),
        np.asarray(profile.amplitudes),
        np.asarray(profile.design_omega),
        profile.robust,
    )


# ----------------------------------------------------------------------------- design


def time_optimal_profile(
    inertia: float, max_torque: float, angle: float, omega: ArrayLike = (), robust: bool = False
) -> BangBangProfile:
    """The (robust) time-optimal rest-to-rest profile cancelling the modes ``omega``.

    Args:
        inertia: kg*m^2, total rigid inertia I (> 0).
        max_torque: N*m, u0 (> 0).
        angle: rad, the slew (non-zero; a negative slew mirrors the positive one).
        omega: rad/s, flexible modes to cancel, strictly ascending (empty: rigid).
        robust: also zero ``dZ/domega`` at each mode.

    Raises:
        ParameterError: bad input; TimeOptimalDesignError (a ParameterError) if no
            converged, certified profile is found.
    """
    inertia, max_torque, angle, omega = _checked_inputs(inertia, max_torque, angle, omega)
    t_r = 2.0 * math.sqrt(inertia * abs(angle) / max_torque)
    times, a = _symmetric_steps(*_optimal_half(omega * t_r, robust))
    signed = math.copysign(1.0, angle) * a
    robust = robust and omega.size > 0
    residual = rest_to_rest_conditions(
        times * t_r, signed, inertia, max_torque, angle, omega, robust
    )
    worst = float(np.max(np.abs(residual)))
    if not worst <= RESIDUAL_TOL or np.any(np.diff(times) <= _MIN_GAP * times[-1]):
        raise TimeOptimalDesignError(
            f"time-optimal design did not converge: worst residual {worst:.3g} (tolerance "
            f"{RESIDUAL_TOL:g}) or switch times not increasing: {times * t_r}"
        )
    return BangBangProfile(
        tuple((times * t_r).tolist()),
        tuple(signed.tolist()),
        max_torque,
        inertia,
        angle,
        tuple(omega.tolist()),
        robust,
    )


def rigid_profile(inertia: float, max_torque: float, angle: float) -> BangBangProfile:
    """The rigid-body bang-bang: ``u0 sgn(angle)`` for ``t_r / 2``, then the opposite."""
    return time_optimal_profile(inertia, max_torque, angle)


def from_modal_model(
    model: ModalModel, angle: float, n_modes: int, robust: bool = False
) -> BangBangProfile:
    """The profile for the first ``n_modes`` flexible modes of a modal model
    (``model.omega[1 : n_modes + 1]``; ``params.total_inertia``, ``params.max_torque``)."""
    require_int("n_modes", n_modes, minimum=0)
    if n_modes > model.n_modes - 1:
        raise ParameterError(
            f"n_modes must be <= {model.n_modes - 1} (the model's flexible modes), got {n_modes}"
        )
    p = model.params
    return time_optimal_profile(
        p.total_inertia, p.max_torque, angle, model.omega[1 : n_modes + 1], robust
    )


# ----------------------------------------------------------------------------- controller


class TimeOptimalBangBang(ErrorFeedback):
    """Open-loop (robust) time-optimal rest-to-rest profile as a sampled controller.

    ``plan`` designs :func:`time_optimal_profile` for the slew ``-e0`` (a moving target
    or a non-zero initial rate is refused; a zero error gives zero torque); measurements
    are not used afterwards. Each call returns the profile's MEAN torque over the coming
    hold ``[t, t + h]`` (``h = control_dt``, else the spacing of the last two calls, the
    first call giving the value at ``t``, as :class:`~spaceslew.control.shaping.
    ShapedBangBang`): every hold carries the profile's exact impulse and the cancellation
    error is ``O((omega h)^2)``. ``|u| <= u0`` (a mean of values in ``[-u0, u0]``, clipped
    against round-off).

    Args:
        inertia: kg*m^2, design total rigid inertia I.
        max_torque: N*m, u0.
        omega: rad/s, design flexible modes to cancel (strictly ascending).
        robust: the robust (repeated-zero) profile.
        control_dt: s, the hold, or None to take it from the calls' spacing.
    """

    rest_to_rest = True

    def __init__(
        self,
        inertia: float,
        max_torque: float,
        omega: ArrayLike,
        robust: bool = False,
        control_dt: float | None = None,
    ) -> None:
        super().__init__(inertia, max_torque)
        self.omega = _checked_inputs(inertia, max_torque, 1.0, omega)[3]
        self.robust = bool(robust)
        self.name = "robust-time-optimal" if self.robust else "time-optimal"
        self.control_dt = None
        if control_dt is not None:
            self.control_dt = require_positive("control_dt (s)", control_dt)
        self.profile: BangBangProfile | None = None
        #: A batch's profiles (one per run), when planned from ``(nsim,)`` arrays.
        self.profiles: ProfileBatch | None = None
        #: Runs of a batch refused at ``plan`` (index -> why): not at rest; no torque.
        self.failures: dict[int, str] = {}
        self._holds = HoldInterval()

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        super().plan(t0, measurement, fixed_target(self.name, target))

    def _design(self, e0: float) -> BangBangProfile:
        return time_optimal_profile(self.inertia, self.max_torque, -e0, self.omega, self.robust)

    def _plan(self, e0: float, e_dot0: float) -> None:
        self._holds, self.profile, self.profiles = HoldInterval(), None, None
        if np.ndim(e0) or np.ndim(e_dot0):
            sigma = self.rest_rate_sigma
            plans, self.failures = rest_to_rest_plans(self.name, e0, e_dot0, sigma, self._design)
            self.profiles = ProfileBatch(plans)
            return
        rest_rate(self.name, e_dot0, self.rest_rate_sigma)  # planned from rest
        if e0 != 0.0:
            self.profile = self._design(e0)

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        hold = self.control_dt
        if hold is None:
            hold = self._holds.update(tau)
        if self.profiles is not None:
            mean = self.profiles.mean_torque(tau, hold)
            return np.minimum(np.maximum(mean, -self.max_torque), self.max_torque)  # type: ignore[no-any-return]
        if self.profile is None:
            return 0.0
        mean = float(self.profile.mean_torque(tau, hold))
        return min(max(mean, -self.max_torque), self.max_torque)

    @property
    def manoeuvre_time(self) -> Any:
        """s, the planned profile's duration (0 before ``plan`` or for a zero error; of a
        batch, each run's)."""
        if self.profiles is not None:
            return self.profiles.durations
        return 0.0 if self.profile is None else self.profile.duration

    def settings(self) -> dict[str, float | str | bool]:
        extra: dict[str, float | str | bool] = {
            "robust": self.robust,
            "design_omegas": ",".join(f"{w!r}" for w in self.omega.tolist()),
            "sampled": self.control_dt is not None,
        }
        if self.control_dt is not None:
            extra["control_dt"] = self.control_dt
        return super().settings() | extra
