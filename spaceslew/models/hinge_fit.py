"""Spring calibration of the rigid-finite-element appendages against the frequency equation.

The chain of :mod:`spaceslew.models.mjcf` lumps each element's flexibility into one spring
``EI/h``; its antisymmetric frequencies then err by ``O(1/N^2)`` (``models/README.md``,
derivation step 5). Two calibrations correct the springs of a compiled ``EI/h`` model
(passed in: this module builds no model, so :mod:`~spaceslew.models.mjcf` can call it):

* ``"single-factor"``: every spring times ``c_N = (omega_1^RFE / omega_1)^2``: mode 1 is
  exact (frequencies scale as ``sqrt(c)`` when all springs do), modes 2, 3 keep
  ``O(1/N^2)`` errors (+0.16 %, +0.29 % at N = 20);
* ``"per-hinge"``: each of the ``N`` springs of an appendage gets its own stiffness
  ``k_j`` (the same on every appendage, so the antisymmetric family stays invariant),
  fitted so that modes ``1..k`` equal the roots of the closed-form frequency equation
  (:mod:`spaceslew.reference.frequency_equation`) while the hub participation factors
  ``|V'|`` stay close to the modal model's (:mod:`spaceslew.reference.modal`).

Per-hinge method
----------------
1. **Linear problem from one compile.** ``M(q0)`` (``mj_fullM``) does not depend on the
   springs; spring ``j`` of every appendage sits on known degrees of freedom ``S_j``, so
   ``K(k) = sum_j k_j diag(S_j)`` and the family's modes are those of
   ``(T^T K T, T^T M T)`` (``T``: :func:`~spaceslew.models.linearize.antisymmetric_basis`),
   solved in numpy for every trial ``k`` without recompiling.
2. **Parametrisation and targets.** ``log(k_j / k_j^0) = sum_p a_p P_p(x_j)``, ``k^0 =
   EI/h``, ``P_p`` Legendre polynomials, ``x_j = 2 s_j / L - 1 = (2 j + 1)/N - 1`` the
   spring position: positive by construction, smooth along the beam; ``a = (log c_N,)`` is
   the single factor. ``k + 1`` coefficients (``N > k``), ``k + 1`` conditions: the ``k``
   frequencies, and mode 1's ``|V'|`` exact. Why mode 1: the hub's static flexible
   compliance ``sum_i V'_i^2 / omega_i^2`` is 98.7 % mode 1's on the default spacecraft
   (mode 2's term is 1/82 of mode 1's, mode 3's 1/2300), and the closed-loop hub angle and
   residual energy follow mode 1's ``V'`` error: at N = 10, modes 1-3 exact with |V'| errors
   (-0.48, +0.27, -0.46) % (least squares over the three)
   give 0.0074 deg and 11 % in ``validate``'s Fig 3 checks, with mode 1's exact 0.00024 deg
   and 2.3 % (the single factor: 0.0028 deg, 4.2 %). If mode 1 exact puts mode 2 or 3 beyond
   :data:`PARTICIPATION_TOLERANCE` (N <= 13 on the default spacecraft, N <= 11 with the tip
   mass), that mode is held on :data:`PARTICIPATION_BOUND` instead (the worst first) and
   mode 1's error is as small as the family then allows (an active set of ``min |dV'_1|``
   subject to ``|dV'_i| <= bound``). More coefficients than conditions (least squares on the
   rest) made modes 2-5 worse and the profile rough.
3. **Solver.** Gauss-Newton with the conditions as equality constraints (the KKT system of
   the linearised problem each step; least squares on any |V'| not held). Analytic
   derivatives, with ``phi_i = T v_i`` M-normalised: ``d lambda_i / d k_j = phi_i^T S_j
   phi_i`` and ``d phi_i / d k_j = sum_{m != i} phi_m (phi_m^T S_j phi_i) / (lambda_i -
   lambda_m)`` (``M`` does not depend on ``k``), chained through ``d k_j / d a_p = k_j
   P_p(x_j)``.
4. **Verification and fallback.** The fitted springs are put into a copy of the compiled
   model and its modes recomputed by :func:`~spaceslew.models.linearize.antisymmetric_modes`.
   If a matched frequency misses :data:`FREQUENCY_TOLERANCE`, a ``|V'|``
   :data:`PARTICIPATION_TOLERANCE`, or the iteration does not converge, the result is the
   single factor, and :class:`SpringCalibration` says why.

Hub participation factors
-------------------------
The modal model's ``V' = Phi^T e_theta`` is the hub entry of each M-normalised mode. In
the chain the hub torque enters through the wheel motor (gear -1 on ``wheel_spin``);
column 0 of ``T`` turns the hub by 1 rad with the wheel joint at -1 rad, so the torque's
reduced input is ``e_0`` and column 0's mass is ``I_total`` (tested): the same ``V`` and
rigid inertia as the modal model. The chain's ``V'_i`` is thus the ``hub_hinge`` entry of
the M-normalised shape (mass normalisation makes it independent of the elastic
coordinates: slopes and deflections in the FEM, joint angles here). The hub dynamics
depend only on ``V'_i^2`` (``theta / u = sum_i V'_i^2 / (s^2 + omega_i^2)``), so
``|V'|`` is compared.
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import scipy.linalg
from numpy.polynomial import legendre

from spaceslew.errors import ParameterError, require_int
from spaceslew.models.hinge_chain import (
    ChainProblem,
    FloatArray,
    chain_modes,
    chain_problem,
    frequency_jacobian,
    hub_row,
    participation_jacobian,
    profile,
    reference_modes,
)
from spaceslew.models.linearize import antisymmetric_modes
from spaceslew.params import SpacecraftParams

#: The calibrations, by name: per-hinge fit, one factor on every spring, plain ``EI/h``.
CALIBRATIONS = ("per-hinge", "single-factor", "none")
#: Antisymmetric flexible modes the per-hinge fit matches by default.
DEFAULT_MATCHED_MODES = 3
#: Largest accepted relative error of a matched frequency, on the verified model.
FREQUENCY_TOLERANCE = 1e-10
#: Largest accepted relative error of a matched mode's |V'| against the modal model.
PARTICIPATION_TOLERANCE = 0.01
#: The bound the fit holds a mode's |V'| error on when mode 1's cannot be exact (inside
#: the tolerance, so the verified model passes with margin for round-off).
PARTICIPATION_BOUND = 0.009
#: Gauss-Newton iterations allowed per parametrisation.
MAX_ITERATIONS = 50
#: Converged when no coefficient moves more than this (a relative stiffness change) in a
#: step; eigenvalue round-off (~1e-11 relative at N = 40) keeps steps near 1e-10.
STEP_TOLERANCE = 1e-8
#: Ridge on the shape coefficients a_1.. when they outnumber the equations (uniqueness
#: only: squared relative V' errors are ~1e-5, the coefficients ~1e-2).
SHAPE_RIDGE = 1e-8
#: Largest change of any coefficient per step (a factor e^0.5 = 1.65 in stiffness).
MAX_STEP = 0.5


@dataclass(frozen=True)
class SpringCalibration:
    """The springs of one spacecraft and segment count, and where they come from.

    Attributes:
        stiffness: N*m/rad, one per spring, root first (the same on every appendage).
        requested: the calibration asked for (one of :data:`CALIBRATIONS`).
        method: the one in force: ``requested``, or ``"single-factor"`` if the per-hinge
            fit fell back.
        matched_modes: flexible modes the per-hinge fit was asked to match (0 otherwise).
        frequency_error: relative errors of modes 1..min(3, N) against the frequency
            equation, measured on the model with these springs.
        participation_error: relative errors of their ``|V'|`` against the modal model.
        coefficients: Legendre coefficients of ``log(k_j / (EI/h))``.
        iterations: Gauss-Newton iterations of the last parametrisation tried.
        reason: why this method is in force, in words.
    """

    stiffness: tuple[float, ...]
    requested: str
    method: str
    matched_modes: int
    frequency_error: tuple[float, ...]
    participation_error: tuple[float, ...]
    coefficients: tuple[float, ...]
    iterations: int
    reason: str

    @property
    def fell_back(self) -> bool:
        """Whether the per-hinge fit was requested and the single factor is in force."""
        return self.method != self.requested

    def provenance(self) -> dict:
        """A JSON-ready summary (no stiffness array: that is in the model). The relative
        errors are given to :data:`PROVENANCE_ERROR_DIGITS` decimals: below, they are the
        fit's convergence noise, whose digits follow the BLAS build and thread count."""
        return {
            "requested": self.requested,
            "method": self.method,
            "matched_modes": self.matched_modes,
            "frequency_error": _rounded(self.frequency_error),
            "participation_error": _rounded(self.participation_error),
            "coefficients": list(self.coefficients),
            "reason": self.reason,
        }


#: Decimals of the relative errors in :meth:`SpringCalibration.provenance` (1e-9: the fit
#: converges to ~1e-11; measured 3.7e-11 between 1 and 2 OpenBLAS threads).
PROVENANCE_ERROR_DIGITS = 9


def _rounded(errors: Sequence[float]) -> list[float]:
    """``errors`` to PROVENANCE_ERROR_DIGITS decimals (+ 0.0 turns -0.0 into 0.0)."""
    return [round(float(e), PROVENANCE_ERROR_DIGITS) + 0.0 for e in errors]


@dataclass(frozen=True)
class _Residuals:
    frequency: FloatArray  # lambda_i / lambda_i* - 1
    participation: FloatArray  # |V'_i| / |V'_i*| - 1
    frequency_jac: FloatArray  # d / d a
    participation_jac: FloatArray  # d / d a


def _residuals(problem: ChainProblem, a: FloatArray) -> _Residuals:
    stiffness = profile(problem, a)
    lam, shapes = chain_modes(problem, stiffness)
    chain_rule = stiffness[:, None] * legendre.legvander(problem.positions, a.size - 1)
    k = problem.n_matched
    target_v = problem.target_participation
    return _Residuals(
        frequency=lam[1 : 1 + k] / problem.target_lambda - 1.0,
        participation=shapes[hub_row(problem), 1 : 1 + k] / target_v - 1.0,
        frequency_jac=frequency_jacobian(problem, shapes)
        @ chain_rule
        / problem.target_lambda[:, None],
        participation_jac=participation_jacobian(problem, lam, shapes)
        @ chain_rule
        / target_v[:, None],
    )


def _step(a: FloatArray, r: _Residuals, targets: dict[int, float]) -> FloatArray:
    """Gauss-Newton step: frequencies and the ``targets`` (mode index from 0 -> relative
    |V'| error) as equality constraints, the other |V'| errors (and a ridge on the shape
    coefficients) least squares: min |r_o + J_o d|^2 + ridge |a_s + d_s|^2 s.t.
    r_c + J_c d = 0."""
    held = sorted(targets)
    free = [i for i in range(r.participation.size) if i not in targets]
    jac_c = np.vstack([r.frequency_jac, r.participation_jac[held]])
    res_c = np.concatenate([r.frequency, r.participation[held] - [targets[i] for i in held]])
    jac_o, res_o = r.participation_jac[free], r.participation[free]
    n, k = a.size, res_c.size
    ridge = np.full(n, SHAPE_RIDGE)
    ridge[0] = 0.0
    hessian = jac_o.T @ jac_o + np.diag(ridge)
    gradient = jac_o.T @ res_o + ridge * a
    kkt = np.block([[hessian, jac_c.T], [jac_c, np.zeros((k, k))]])
    step = scipy.linalg.solve(kkt, -np.concatenate([gradient, res_c]))[:n]
    largest = float(np.max(np.abs(step)))
    return np.asarray(step * (MAX_STEP / largest) if largest > MAX_STEP else step)


def fit_coefficients(
    problem: ChainProblem,
    start: FloatArray,
    targets: dict[int, float] | None = None,
    max_iterations: int = MAX_ITERATIONS,
) -> tuple[FloatArray, int, bool]:
    """Legendre coefficients from ``start`` (zeros: the compiled springs) with modes
    1..k on the frequency equation and the |V'| errors of ``targets`` (mode index from
    0 -> relative error) held; iterations used; whether the steps converged (False also
    if the eigenproblem broke down: non-finite numbers)."""
    a = np.array(start, dtype=np.float64)
    for iteration in range(max_iterations):
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)  # judged below
            residuals = _residuals(problem, a)
            finite = all(np.all(np.isfinite(x)) for x in vars(residuals).values())
            step = _step(a, residuals, targets or {}) if finite else np.full(a.size, np.nan)
        if not np.all(np.isfinite(step)):
            return a, iteration, False
        a = a + step
        if float(np.max(np.abs(step))) < STEP_TOLERANCE:
            return a, iteration + 1, True
    return a, max_iterations, False


def with_springs(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, stiffness: FloatArray
) -> mujoco.MjModel:
    """A copy of ``model`` whose spring ``j`` of every appendage is ``stiffness[j]``."""
    changed = copy.copy(model)
    for j in range(n_segments):
        for k in range(n_appendages):
            changed.jnt_stiffness[changed.joint(f"app{k}_j{j}").id] = stiffness[j]
    return changed


def model_errors(
    model: mujoco.MjModel, params: SpacecraftParams, n_segments: int, n_modes: int
) -> tuple[FloatArray, FloatArray]:
    """Relative errors of modes 1..min(n_modes, N) of a compiled spacecraft model: their
    frequencies against the frequency equation, their |V'| (the ``hub_hinge`` entry of
    the M-normalised shape; module docstring) against the modal model."""
    omega, shapes = antisymmetric_modes(model, params.n_appendages, n_segments)
    hub = shapes[int(model.jnt_dofadr[model.joint("hub_hinge").id])]
    m = min(n_modes, n_segments)
    exact, participation = reference_modes(params, m)
    return omega[1 : 1 + m] / exact - 1.0, np.abs(hub[1 : 1 + m]) / participation - 1.0


def single_factor(model: mujoco.MjModel, params: SpacecraftParams, n_segments: int) -> float:
    """``c_N = (omega_1^RFE / omega_1)^2`` of a compiled chain: the factor on every spring
    that puts mode 1 on the frequency equation."""
    omega, _ = antisymmetric_modes(model, params.n_appendages, n_segments)
    return (float(reference_modes(params, 1)[0][0]) / float(omega[1])) ** 2


def _record(
    model: mujoco.MjModel,
    params: SpacecraftParams,
    n_segments: int,
    stiffness: FloatArray,
    **provenance: object,
) -> SpringCalibration:
    """The record of springs ``stiffness``, errors measured on ``model`` carrying them."""
    changed = with_springs(model, params.n_appendages, n_segments, stiffness)
    n_modes = max(DEFAULT_MATCHED_MODES, int(provenance["matched_modes"]))  # type: ignore[call-overload]
    frequency, participation = model_errors(changed, params, n_segments, n_modes)
    return SpringCalibration(
        stiffness=tuple(float(k) for k in stiffness),
        frequency_error=tuple(float(e) for e in frequency),
        participation_error=tuple(float(e) for e in participation),
        **provenance,  # type: ignore[arg-type]
    )


def uniform_calibration(
    model: mujoco.MjModel,
    params: SpacecraftParams,
    n_segments: int,
    method: str,
    requested: str | None = None,
    reason: str = "",
) -> SpringCalibration:
    """``"single-factor"`` (``c_N`` times the compiled springs) or ``"none"`` (them as
    they are) of a compiled ``EI/h`` chain."""
    base = chain_problem(model, params, n_segments, 1).base_stiffness
    factor = single_factor(model, params, n_segments) if method == "single-factor" else 1.0
    return _record(
        model,
        params,
        n_segments,
        factor * base,
        requested=requested or method,
        method=method,
        matched_modes=0,
        coefficients=(math.log(factor),),
        iterations=0,
        reason=reason or ("mode 1 on the frequency equation" if factor != 1.0 else "k = EI/h"),
    )


def _rejection(record: SpringCalibration, frequency_tol: float, participation_tol: float) -> str:
    """Empty if the verified errors are within the tolerances, else why not."""
    f_err = max(abs(e) for e in record.frequency_error[: record.matched_modes])
    v_err = max(abs(e) for e in record.participation_error[: record.matched_modes])
    if f_err > frequency_tol:
        return f"frequency error {f_err:.3g} > {frequency_tol:.3g}"
    if v_err > participation_tol:
        return f"V' error {v_err:.3g} > {participation_tol:.3g}"
    return ""


def per_hinge_calibration(
    model: mujoco.MjModel,
    params: SpacecraftParams,
    n_segments: int,
    n_modes: int = DEFAULT_MATCHED_MODES,
    max_iterations: int = MAX_ITERATIONS,
    tolerances: tuple[float, float] = (FREQUENCY_TOLERANCE, PARTICIPATION_TOLERANCE),
) -> SpringCalibration:
    """Per-hinge springs of a compiled ``EI/h`` chain (module docstring, method step 2):
    modes 1..``n_modes`` on the frequency equation, mode 1's |V'| exact if the others
    then stay within :data:`PARTICIPATION_TOLERANCE`, else as close as holding the worst
    on :data:`PARTICIPATION_BOUND` allows; or
    the single factor, with the reason, if no candidate passes verification.
    Deterministic.

    Raises:
        ParameterError: ``n_modes`` not an integer >= 1, or ``max_iterations`` < 0.
    """
    require_int("n_modes", n_modes, minimum=1)
    require_int("max_iterations", max_iterations, minimum=0)
    if n_modes >= n_segments:
        reason = f"{n_modes} modes need a chain of more than {n_modes} springs, got {n_segments}"
        return uniform_calibration(model, params, n_segments, "single-factor", "per-hinge", reason)
    problem = chain_problem(model, params, n_segments, n_modes)
    reasons = []
    for targets, a, iterations, converged in _candidates(problem, max_iterations):
        held = ", ".join(f"V'{i + 1} {100 * t:+.2g} %" for i, t in targets.items())
        if not converged:
            reasons.append(f"{held}: not converged ({iterations} steps)")
            continue
        record = _record(
            model,
            params,
            n_segments,
            profile(problem, a),
            requested="per-hinge",
            method="per-hinge",
            matched_modes=n_modes,
            coefficients=tuple(float(c) for c in a),
            iterations=iterations,
            reason=f"modes 1-{n_modes} fitted with {held} ({n_modes + 1} Legendre "
            f"coefficients, {iterations} iterations)",
        )
        rejection = _rejection(record, *tolerances)
        if not rejection:
            return record
        reasons.append(f"{held}: {rejection}")
    fallback = "per-hinge fit rejected (" + "; ".join(reasons) + ")"
    return uniform_calibration(model, params, n_segments, "single-factor", "per-hinge", fallback)


def _candidates(
    problem: ChainProblem, max_iterations: int
) -> Iterator[tuple[dict[int, float], FloatArray, int, bool]]:
    """(|V'| constraints, coefficients, iterations, converged) of the fits to try, in
    order (method step 2's active set): mode 1 exact (from ``EI/h``); then each mode
    that this puts beyond :data:`PARTICIPATION_BOUND` held on the bound (the worst
    first, continued from the first fit), mode 1 then as close as the family allows.
    The caller takes the first that verifies within :data:`PARTICIPATION_TOLERANCE`."""
    first: dict[int, float] = {0: 0.0}
    a, iterations, converged = fit_coefficients(
        problem, np.zeros(problem.n_matched + 1), first, max_iterations
    )
    yield first, a, iterations, converged
    if not converged:
        return
    errors = _residuals(problem, a).participation
    for i in np.argsort(-np.abs(errors)):
        if abs(errors[i]) > PARTICIPATION_BOUND:
            bound = {int(i): math.copysign(PARTICIPATION_BOUND, errors[i])}
            yield (bound, *fit_coefficients(problem, a, bound, max_iterations))


def calibrate(
    model: mujoco.MjModel, params: SpacecraftParams, n_segments: int, calibration: str
) -> SpringCalibration:
    """The ``calibration`` (one of :data:`CALIBRATIONS`) of a compiled ``EI/h`` chain.

    Raises:
        ParameterError: unknown ``calibration``.
    """
    if calibration not in CALIBRATIONS:
        raise ParameterError(f"calibration must be one of {CALIBRATIONS}, got {calibration!r}")
    if calibration == "per-hinge":
        return per_hinge_calibration(model, params, n_segments)
    return uniform_calibration(model, params, n_segments, calibration)
