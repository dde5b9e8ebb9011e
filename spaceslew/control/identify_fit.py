"""The identification's batched Levenberg-Marquardt fit and its verdicts (standard errors,
fit quality, refusals); the rules are stated in :mod:`spaceslew.control.identify`.

Every run of a batch is fitted at once: its normal equations
``(J^T J + lambda diag(J^T J)) dq = J^T r`` are stacked ``(k, 5, 5)`` and solved together,
``lambda`` is per run (x 0.3 after a step that lowers the cost, x 10 after one that does
not), and a run whose proposed step changes the model by less than ``step_tolerance`` of
its residual is converged and frozen; only the runs still active are evaluated, so a run
takes the same iterations in a batch as alone. A trial ``q`` is held within
:data:`TRIAL_LOG_RANGE` of the design (the logs) and ``zeta`` within
:data:`TRIAL_ZETA_RANGE`, so the model stays finite whatever the data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.beam_family import BeamFamily
from spaceslew.control.identify_model import N_PARAMETERS, HubAngleModel, ModelPoint

FloatArray = NDArray[np.float64]

__all__ = ["FitInputs", "fit", "summarise"]

#: Initial and limiting Levenberg-Marquardt damping.
INITIAL_LAMBDA = 1e-3
MAX_LAMBDA = 1e12
#: A trial's logs stay within this of the design's (ln 4: twice the refusal bound).
TRIAL_LOG_RANGE = math.log(4.0)
#: A trial's damping ratio stays in this range (the responses need |zeta| < 1).
TRIAL_ZETA_RANGE = (-0.5, 0.95)
#: Largest condition number of the normal matrix scaled to unit diagonal.
MAX_CONDITION = 1e12
#: rad, the residual floor of the convergence rule (round-off of the model).
ROUND_OFF_RAD = 1e-13


@dataclass(frozen=True)
class FitInputs:
    """The checked inputs of one identification (:func:`spaceslew.control.identify.identify`):
    ``angle`` is ``(nsim, m)``, ``torque`` ``(m_steps, nsim)``, ``sigma`` and
    ``initial_rate`` ``(nsim,)``."""

    family: BeamFamily
    t: FloatArray
    angle: FloatArray
    torque: FloatArray
    control_dt: float
    sigma: FloatArray
    initial_rate: FloatArray
    n_modes: int
    held_damping: float | None = None
    damping_exponent: float = 0.0

    @property
    def free(self) -> FloatArray:
        """Which of the five parameters are fitted (the damping ratio may be held)."""
        return np.array([True, True, True, self.held_damping is None, True])

    @property
    def design_q(self) -> FloatArray:
        """``q`` of the design, zero damping and zero offset, ``(5,)``."""
        d = self.family.design
        logs = np.log([d.hub_inertia, d.flexural_rigidity, d.linear_density])
        return np.concatenate([logs, [self.held_damping or 0.0, 0.0]])


class _State:
    """Per-run arrays of the fit at the current ``q`` (updated for the accepted runs)."""

    def __init__(self, q: FloatArray, point: ModelPoint, residual: FloatArray) -> None:
        self.q = q
        self.jacobian = point.jacobian
        self.d_log_omega = point.d_log_omega
        self.omega = point.omega
        self.inertia = point.total_inertia
        self.truncation = point.truncation
        self.residual = residual
        self.cost = np.sum(residual**2, axis=1)

    def update(
        self, runs: FloatArray, q: FloatArray, point: ModelPoint, residual: FloatArray
    ) -> None:
        self.q[runs] = q
        self.jacobian[runs] = point.jacobian
        self.d_log_omega[runs] = point.d_log_omega
        self.omega[runs] = point.omega
        self.inertia[runs] = point.total_inertia
        self.truncation[runs] = point.truncation
        self.residual[runs] = residual
        self.cost[runs] = np.sum(residual**2, axis=1)


def fit(inputs: FitInputs, max_iterations: int, skip: bool, step_tolerance: float) -> dict:
    """Fit every run; ``skip``: evaluate at the design only (a refused window)."""
    model = HubAngleModel(
        inputs.family,
        inputs.t,
        inputs.torque,
        inputs.control_dt,
        inputs.initial_rate,
        inputs.n_modes,
        inputs.damping_exponent,
    )
    nsim, m = inputs.angle.shape
    runs = np.arange(nsim)
    q = np.tile(inputs.design_q, (nsim, 1))
    point = model.evaluate(q, runs)
    offset = np.mean(inputs.angle - point.angle, axis=1)
    q[:, 4] = offset
    state = _State(q, point, inputs.angle - point.angle - offset[:, None])
    lam = np.full(nsim, INITIAL_LAMBDA)
    active = np.full(nsim, not skip)
    converged = np.zeros(nsim, dtype=bool)
    iterations = np.zeros(nsim, dtype=int)
    floor = m * ROUND_OFF_RAD**2
    for _ in range(max_iterations):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        step, change = _step(state.jacobian[idx], state.residual[idx], lam[idx], inputs.free)
        trial = _clipped(state.q[idx] + step, inputs.design_q)
        with np.errstate(invalid="ignore", over="ignore"):
            point = model.evaluate(trial, idx)
            residual = inputs.angle[idx] - point.angle
            cost = np.sum(residual**2, axis=1)
        better = np.isfinite(cost) & (cost < state.cost[idx])
        small = change <= step_tolerance**2 * (state.cost[idx] + floor)
        iterations[idx] += 1
        keep = np.flatnonzero(better)
        state.update(idx[keep], trial[keep], _rows(point, keep), residual[keep])
        lam[idx] = np.where(better, np.maximum(0.3 * lam[idx], 1e-15), 10.0 * lam[idx])
        converged[idx] |= small
        active[idx] = ~small & (lam[idx] <= MAX_LAMBDA)
    return {
        "state": state,
        "converged": converged,
        "iterations": iterations,
        "design_offset": offset,
    }


def _step(
    J: FloatArray, r: FloatArray, lam: FloatArray, free: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The damped Gauss-Newton step of each run and ``|J dq|^2``, the model's change
    (held parameters do not move)."""
    J = J * free
    A = _normal(J, free)
    g = np.einsum("kmp,km->kp", J, r)
    d = np.diagonal(A, axis1=1, axis2=2)
    d = np.maximum(d, 1e-12 * np.max(d, axis=1, keepdims=True) + 1e-300)
    damped = A + lam[:, None, None] * (d[:, :, None] * np.eye(N_PARAMETERS))
    step = np.linalg.solve(damped, g[:, :, None])[:, :, 0]
    change = np.sum((J @ step[:, :, None])[:, :, 0] ** 2, axis=1)
    return step, change


def _clipped(q: FloatArray, design_q: FloatArray) -> FloatArray:
    logs = np.clip(q[:, :3], design_q[:3] - TRIAL_LOG_RANGE, design_q[:3] + TRIAL_LOG_RANGE)
    zeta = np.clip(q[:, 3:4], *TRIAL_ZETA_RANGE)
    return np.concatenate([logs, zeta, q[:, 4:]], axis=1)


def _rows(point: ModelPoint, keep: FloatArray) -> ModelPoint:
    """The runs ``keep`` of a model point."""
    return ModelPoint(*(getattr(point, f.name)[keep] for f in fields(ModelPoint)))


def _normal(J: FloatArray, free: FloatArray) -> FloatArray:
    """``J^T J`` with the rows and columns of held parameters those of the identity."""
    A = np.swapaxes(J, 1, 2) @ J
    held = np.flatnonzero(~free)
    A[:, held, :] = 0.0
    A[:, :, held] = 0.0
    A[:, held, held] = 1.0
    return A


def covariance(
    J: FloatArray, sigma: FloatArray, free: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``(cov, condition)``: ``sigma^2 (J^T J)^{-1}`` per run over the fitted parameters
    (zero for held ones; NaN where singular) and the condition number of ``J^T J`` scaled
    to unit diagonal."""
    A = _normal(J * free, free)
    d = np.sqrt(np.diagonal(A, axis1=1, axis2=2))
    safe = np.where(d > 0.0, d, 1.0)
    scaled = A / (safe[:, :, None] * safe[:, None, :])
    eig, vec = np.linalg.eigh(scaled)
    singular = (eig[:, 0] <= 0.0) | np.any(d == 0.0, axis=1)
    condition = np.where(singular, np.inf, eig[:, -1] / np.where(singular, 1.0, eig[:, 0]))
    inv_eig = np.where(eig > 0.0, 1.0 / np.where(eig > 0.0, eig, 1.0), np.nan)
    inverse = (vec * inv_eig[:, None, :]) @ np.swapaxes(vec, 1, 2)
    cov = inverse / (safe[:, :, None] * safe[:, None, :]) * (sigma**2)[:, None, None]
    cov[singular] = np.nan
    cov[:, ~free, :] = 0.0
    cov[:, :, ~free] = 0.0
    return cov, condition


def summarise(
    inputs: FitInputs, fitted: dict, limits: dict[str, float], short: str | None
) -> dict[str, Any]:
    """The columns of the :class:`~spaceslew.control.identify.Identification` of a fit."""
    state = fitted["state"]
    nsim, m = inputs.angle.shape
    sigma = np.sqrt(inputs.sigma**2 + state.truncation**2 + limits["model_error"] ** 2)
    cov, condition = covariance(state.jacobian, sigma, inputs.free)
    q = state.q
    values = np.exp(q[:, :3])
    ips = inputs.family.inertia_per_density
    total = inputs.family.total_inertia(values[:, 0], values[:, 2])
    first = state.omega[:, 0] / (2.0 * math.pi)
    grad_total = np.zeros((nsim, N_PARAMETERS))
    grad_total[:, 0], grad_total[:, 2] = values[:, 0], values[:, 2] * ips
    grad_first = first[:, None] * state.d_log_omega[:, 0, :]
    se_q = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
    scale = np.concatenate([values, np.ones((nsim, 2))], axis=1)
    errors = {name: (scale * se_q)[:, i] for i, name in enumerate(_NAMES)}
    errors["total_inertia"] = _delta(cov, grad_total)
    errors["first_frequency"] = _delta(cov, grad_first)
    nu = max(m - int(np.sum(inputs.free)), 1)
    chi2 = state.cost / (nu * sigma**2)
    columns = {
        name: (np.concatenate([values, q[:, 3:]], axis=1))[:, i] for i, name in enumerate(_NAMES)
    }
    columns.update(
        model_error=state.truncation,
        total_inertia=total,
        first_frequency=first,
        std_error=errors,
        correlation=_correlation(cov, se_q, inputs.free),
        reduced_chi2=chi2,
        residual_rms=np.sqrt(state.cost / m),
        iterations=fitted["iterations"],
        design_angle_offset=fitted["design_offset"],
        initial_rate=inputs.initial_rate,
    )
    reasons = _reasons(inputs, columns, fitted["converged"], condition, nu, limits, short)
    columns["reason"] = reasons
    columns["accepted"] = np.array([not r for r in reasons])
    return columns


_NAMES = ("hub_inertia", "flexural_rigidity", "linear_density", "damping_ratio", "angle_offset")
_UNITS = {"hub_inertia": "kg*m^2", "flexural_rigidity": "N*m^2", "linear_density": "kg/m"}


def _correlation(cov: FloatArray, se: FloatArray, free: FloatArray) -> FloatArray:
    """``cov_ij / (se_i se_j)``; 0 off the diagonal and 1 on it for a held parameter."""
    safe = np.where(free, se, 1.0)
    correlation = cov / (safe[:, :, None] * safe[:, None, :])
    held = np.flatnonzero(~free)
    correlation[:, held, held] = 1.0
    return correlation


def _delta(cov: FloatArray, grad: FloatArray) -> FloatArray:
    """The delta method's standard error of a derived value of gradient ``grad``."""
    return np.sqrt(np.einsum("kp,kpq,kq->k", grad, cov, grad))


def _reasons(
    inputs: FitInputs,
    columns: dict[str, Any],
    converged: FloatArray,
    condition: FloatArray,
    nu: int,
    limits: dict[str, float],
    short: str | None,
) -> list[str]:
    """One reason per run ("" when accepted), the first rule broken (module docstring of
    :mod:`spaceslew.control.identify`)."""
    chi2_limit = 1.0 + limits["chi2_sigmas"] * math.sqrt(2.0 / nu)
    errors = columns["std_error"]
    design = inputs.family.design
    out = []
    for i in range(inputs.angle.shape[0]):
        out.append(
            short
            or _run_reason(i, columns, errors, converged, condition, chi2_limit, limits, design)
        )
    return out


def _run_reason(
    i: int,
    columns: dict[str, Any],
    errors: dict[str, FloatArray],
    converged: FloatArray,
    condition: FloatArray,
    chi2_limit: float,
    limits: dict[str, float],
    design: Any,
) -> str:
    if not converged[i]:
        return f"no convergence in {columns['iterations'][i]} iterations"
    chi2 = columns["reduced_chi2"][i]
    if not chi2 <= chi2_limit:
        rms = columns["residual_rms"][i]
        return (
            f"residual RMS {rms:.3g} rad is inconsistent with the stated noise "
            f"(reduced chi-square {chi2:.3g} > {chi2_limit:.3g})"
        )
    if not condition[i] <= MAX_CONDITION:
        return f"ill-conditioned: normal-matrix condition {condition[i]:.3g} > {MAX_CONDITION:g}"
    for name in ("total_inertia", "first_frequency"):
        relative = errors[name][i] / columns[name][i]
        if not relative <= limits["max_relative_std_error"]:
            return (
                f"ill-conditioned: {name} standard error {relative:.3g} of its value > "
                f"{limits['max_relative_std_error']:g}"
            )
    factor = limits["bound_factor"]
    for name, unit in _UNITS.items():
        value, nominal = columns[name][i], getattr(design, name)
        if not nominal / factor <= value <= nominal * factor:
            return (
                f"{name} {value:.4g} {unit} is outside [{nominal / factor:.4g}, "
                f"{nominal * factor:.4g}] {unit} (a factor {factor:g} of the design's)"
            )
    zeta = columns["damping_ratio"][i]
    low = -limits["chi2_sigmas"] * errors["damping_ratio"][i]
    if not low <= zeta <= limits["max_damping_ratio"]:
        return f"damping_ratio {zeta:.3g} is outside [{low:.3g}, {limits['max_damping_ratio']:g}]"
    return ""
