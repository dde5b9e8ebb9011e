"""The linear antisymmetric problem of a compiled rigid-finite-element chain, for the
spring fit of :mod:`spaceslew.models.hinge_fit` (its method steps 1 and 3).

``M(q0)`` (``mj_fullM``) does not depend on the springs; spring ``j`` of every appendage
sits on known degrees of freedom ``S_j``, so ``K(k) = sum_j k_j diag(S_j)`` and the
antisymmetric family's modes are those of ``(T^T K T, T^T M T)`` (``T``:
:func:`~spaceslew.models.linearize.antisymmetric_basis`), solved in numpy for every trial
``k`` without recompiling, with the analytic derivatives of the eigenvalues and of the
hub entries of the M-normalised shapes. The stiffness profile along the beam is
``k_j^0 exp(sum_p a_p P_p(x_j))`` (Legendre polynomials ``P_p``, spring positions ``x_j``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np
import scipy.linalg
from numpy.polynomial import legendre
from numpy.typing import NDArray

from spaceslew.models.linearize import antisymmetric_basis, mass_matrix
from spaceslew.params import SpacecraftParams
from spaceslew.reference.frequency_equation import antisymmetric_frequencies_hz
from spaceslew.reference.modal import build_modal_model

__all__ = [
    "ChainProblem",
    "FloatArray",
    "chain_modes",
    "chain_problem",
    "frequency_jacobian",
    "hub_row",
    "participation_jacobian",
    "profile",
    "reference_modes",
    "spring_indicator",
    "spring_positions",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ChainProblem:
    """The linear antisymmetric problem of one compiled chain (method step 1).

    Attributes:
        mass: kg*m^2, reduced mass matrix ``T^T M T``, (1 + N) x (1 + N).
        basis: ``T``, nv x (1 + N).
        springs: nv x N indicator, 1 where a degree of freedom carries spring j.
        base_stiffness: N*m/rad, the compiled model's springs ``k^0`` (N,).
        positions: Legendre coordinates ``x_j`` of the springs, in (-1, 1).
        target_lambda: (rad/s)^2, exact ``omega_i^2`` of modes 1..k.
        target_participation: |V'| of modes 1..k of the modal model.
    """

    mass: FloatArray
    basis: FloatArray
    springs: FloatArray
    base_stiffness: FloatArray
    positions: FloatArray
    target_lambda: FloatArray
    target_participation: FloatArray

    @property
    def n_matched(self) -> int:
        return int(self.target_lambda.shape[0])


@functools.lru_cache(maxsize=64)
def reference_modes(params: SpacecraftParams, n_modes: int) -> tuple[FloatArray, FloatArray]:
    """rad/s of flexible modes 1..n_modes (frequency equation) and their |V'| (modal
    model), read-only."""
    omega = 2.0 * math.pi * antisymmetric_frequencies_hz(params, n_modes)
    participation = np.abs(build_modal_model(params, n_modes=1 + n_modes).modal_input[1:])
    omega.setflags(write=False)
    participation.setflags(write=False)
    return omega, participation


def spring_indicator(model: mujoco.MjModel, n_appendages: int, n_segments: int) -> FloatArray:
    """nv x N: 1 on the degrees of freedom of spring ``j`` (``app{k}_j{j}``, every k)."""
    springs = np.zeros((model.nv, n_segments))
    for j in range(n_segments):
        for k in range(n_appendages):
            springs[model.jnt_dofadr[model.joint(f"app{k}_j{j}").id], j] = 1.0
    return springs


def spring_positions(n_segments: int) -> FloatArray:
    """Legendre coordinates ``x_j = (2 j + 1) / N - 1`` of the springs (at ``(j + 1/2) h``)."""
    return np.asarray((2.0 * np.arange(n_segments) + 1.0) / n_segments - 1.0)


def chain_problem(
    model: mujoco.MjModel, params: SpacecraftParams, n_segments: int, n_modes: int
) -> ChainProblem:
    """What the fit needs of a compiled chain: reduced mass, basis, springs, targets."""
    basis = antisymmetric_basis(model, params.n_appendages, n_segments)
    springs = spring_indicator(model, params.n_appendages, n_segments)
    omega, participation = reference_modes(params, n_modes)
    first = [model.joint(f"app0_j{j}").id for j in range(n_segments)]
    return ChainProblem(
        mass=basis.T @ mass_matrix(model) @ basis,
        basis=basis,
        springs=springs,
        base_stiffness=np.array(model.jnt_stiffness[first], dtype=np.float64),
        positions=spring_positions(n_segments),
        target_lambda=omega**2,
        target_participation=participation,
    )


def chain_modes(problem: ChainProblem, stiffness: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(rad/s)^2 and full-coordinate M-normalised shapes (nv x (1 + N)) of the family for
    springs ``stiffness`` (N*m/rad, N); hub entries made >= 0, ``lambda_0`` set to 0."""
    joint_stiffness = problem.springs @ stiffness
    reduced = problem.basis.T @ (joint_stiffness[:, None] * problem.basis)
    lam, vectors = scipy.linalg.eigh(reduced, problem.mass)
    lam[0] = 0.0
    vectors *= np.where(vectors[0] < 0.0, -1.0, 1.0)
    return lam, problem.basis @ vectors


def hub_row(problem: ChainProblem) -> int:
    """Full-coordinate index of the hub (+1 in column 0 of T; the wheel holds -1)."""
    return int(np.argmax(problem.basis[:, 0]))


def frequency_jacobian(problem: ChainProblem, shapes: FloatArray) -> FloatArray:
    """(rad/s)^2 per N*m/rad, k x N: ``d lambda_i / d k_j = phi_i^T S_j phi_i``."""
    matched = shapes[:, 1 : 1 + problem.n_matched]
    return np.asarray((matched**2).T @ problem.springs)


def participation_jacobian(
    problem: ChainProblem, lam: FloatArray, shapes: FloatArray
) -> FloatArray:
    """k x N: ``d phi_i[hub] / d k_j`` of modes 1..k (method step 3), per N*m/rad."""
    hub = shapes[hub_row(problem)]
    rows = []
    for i in range(1, 1 + problem.n_matched):
        gaps = lam[i] - lam
        gaps[i] = np.inf
        weights = shapes @ (hub / gaps)  # sum_m phi_m phi_m[hub] / (lambda_i - lambda_m)
        rows.append(problem.springs.T @ (shapes[:, i] * weights))
    return np.array(rows)


def profile(problem: ChainProblem, coefficients: FloatArray) -> FloatArray:
    """N*m/rad, ``k_j^0 exp(sum_p a_p P_p(x_j))``."""
    shape = legendre.legvander(problem.positions, coefficients.size - 1) @ coefficients
    return np.asarray(problem.base_stiffness * np.exp(shape))
