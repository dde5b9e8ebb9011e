"""Structural damping of the MuJoCo chain: fixed tendons carrying the modal damping matrix.

``[structure] damping_ratio`` gives every flexible mode ``i`` a viscous ratio ``zeta_i``
(the last value of the list holding for the modes after it). The modal damping matrix of
the chain's antisymmetric family,

.. math:: C = M \\Phi \\operatorname{diag}(2 \\zeta_i \\omega_i) \\Phi^T M
          = \\sum_{i=1}^{N} 2 \\zeta_i \\omega_i\\, (M \\phi_i)(M \\phi_i)^T,

(``M`` the joint-space mass matrix at rest, ``phi_i`` the M-normalised mode shapes and
``omega_i`` (rad/s) the frequencies of :func:`~spaceslew.models.linearize.antisymmetric_modes`,
computed on the calibrated, undamped chain) is positive semi-definite and a sum of
rank-one terms. A MuJoCo *fixed tendon* of length ``L = v^T q`` (coefficients ``v`` on
joints) and damping ``d`` applies the generalised force ``-d v v^T q_dot``: one rank-one
term. So ``C`` is built of tendons, and then ``Phi^T C Phi = diag(2 zeta omega)``: every one
of the family's ``N`` flexible modes gets exactly its ``zeta_i`` and keeps its undamped
shape and frequency; the stiffness calibration is not touched and no damper is negative.

Which rank-one terms. ``M phi_i`` is the same on every appendage's hinges, so on the
hinges ``C = 1 1^T (x) C_a``, ``C_a = sum_i 2 zeta_i omega_i l_i l_i^T`` (N x N, ``l_i`` one
appendage's rows of ``M phi_i``). The tendon per mode (``v = M phi_i``, ``d = 2 zeta_i
omega_i``, whose length rate is the modal velocity ``eta_i'``) would span all ``n N``
hinges; MuJoCo 4.0.1's ``mj_tendon`` costs about the square of a tendon's joints (measured:
one 56-joint tendon 23 us, fourteen 14-joint ones 17 us together), so the tendons are the
columns of the Cholesky factor ``C_a = L L^T`` instead (damping 1): tendon ``j`` spans
hinges ``j .. N - 1`` of every appendage, 420 coefficients instead of 784 at N = 14 and
about half the tendon cost. The matrix is the same to round-off (tested: ``Phi^T C Phi``
within 1e-9 of ``diag(2 zeta omega)``). A mode at ``zeta = 0`` makes ``C_a`` singular; then
the tendons are the damped modes' own (``v = sqrt(2 zeta_i omega_i) M phi_i``).

What the tendons do not cover: the hub and wheel coefficients of ``M phi_i`` are zero (the
rigid rotation ``(hub 1, wheel -1)`` is M-orthogonal to every flexible mode, and the wheel
row of ``M phi_i`` is ``J (phi_hub + phi_wheel) = 0``), so the tendons span the hinges
only: the rigid mode is undamped and the tendon forces are internal (the angular momentum
changes by the hub torque alone). The other families of the chain (appendages bending
against each other, hub still) are M-orthogonal to every tendon and stay undamped; the
hub torque cannot excite them (the cyclic symmetry of identical, equally spaced
appendages is kept by the full nonlinear dynamics), and the modal plants have no such
modes. The tendon coefficients are those of the rest configuration; at large
deflections the modes change at second order.

Integrators (tests/test_hardware_damping.py). MuJoCo's ``RK4`` evaluates passive forces,
tendon damping included, at each stage: damping is explicit, one step is RK4's polynomial
of ``[[0, I], [-M^-1 K, -M^-1 C]] dt``. ``Euler`` is implicit in *joint* damping only, so
tendon damping is explicit there too; ``implicit`` drops tendons that join different
branches of the tree (these do). The timestep rule is given the frequency that puts every
damped eigenvalue inside the integrator's region (:func:`stable_frequency`): for RK4 the
region's boundary along the eigenvalue's own ray (beyond ``2 sqrt(2)`` for ``zeta`` up to
about 0.3, so lightly damped chains keep the undamped timestep), for the semi-implicit
integrators the explicit-damping limit ``omega dt < 2 (sqrt(1 + zeta^2) - zeta)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.models.linearize import (
    antisymmetric_basis,
    antisymmetric_modes,
    highest_frequency,
    mass_matrix,
    rest_data,
    stiffness_matrix,
)
from spaceslew.models.timestep import STABILITY_LIMIT, check_integrator
from spaceslew.params import StructureParams
from spaceslew.reference.rk4 import rk4_ray_limit

__all__ = [
    "DampingTendon",
    "add_damping_tendons",
    "appendage_damping",
    "chain_damping_ratios",
    "damped_eigenvalues",
    "damping_matrix",
    "damping_tendons",
    "is_damped",
    "stable_frequency",
]

#: |lambda| below this (rad/s) is a rigid (zero) mode: no damping ratio.
_RIGID_RATE = 1e-6
#: A damping ratio below this is round-off of an undamped mode.
_UNDAMPED = 1e-9


@dataclass(frozen=True)
class DampingTendon:
    """One fixed tendon of the chain's damping (module docstring).

    Attributes:
        first_joint: the root-most hinge it spans, on every appendage (it spans
            ``first_joint .. N - 1``).
        coefficients: its coefficient on each of those hinges, root first (the same on
            every appendage), in sqrt(N*m*s)/rad units: its damping is 1 N*m*s/rad per
            unit length rate squared.
    """

    first_joint: int
    coefficients: tuple[float, ...]

    #: The tendon's linear damping (the coefficients carry the scale).
    DAMPING = 1.0


def _modal_rows(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, structure: StructureParams
) -> tuple[np.ndarray, np.ndarray]:
    """(1/s, kg^0.5*m): each flexible mode's ``2 zeta_i omega_i`` and, in column ``i - 1``,
    the hinge rows of ``M phi_i`` on one appendage (the same on every one)."""
    omega, shapes = antisymmetric_modes(model, n_appendages, n_segments)
    loads = mass_matrix(model) @ shapes  # column i: M phi_i
    first = [int(model.jnt_dofadr[model.joint(f"app0_j{j}").id]) for j in range(n_segments)]
    rates = np.array(
        [2.0 * structure.ratio(i) * float(omega[i]) for i in range(1, n_segments + 1)]
    )
    return rates, loads[first, 1:]


def appendage_damping(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, structure: StructureParams
) -> np.ndarray:
    """N*m*s/rad, ``C_a = sum_i 2 zeta_i omega_i l_i l_i^T`` (N x N), the block of the
    modal damping matrix between two appendages' hinges (every block is the same), ``l_i``
    the hinge rows of ``M phi_i`` on one appendage, from the compiled, undamped ``model``."""
    rates, rows = _modal_rows(model, n_appendages, n_segments, structure)
    return np.asarray((rows * rates) @ rows.T)


def damping_tendons(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, structure: StructureParams
) -> tuple[DampingTendon, ...]:
    """The fixed tendons whose damping is the modal damping matrix (module docstring):
    the Cholesky factor's columns of :func:`appendage_damping` (tendon ``j`` spans hinges
    ``j .. N - 1``); where a mode is undamped (a singular ``C_a``), one tendon per damped
    mode along ``sqrt(2 zeta_i omega_i) l_i`` instead."""
    rates, rows = _modal_rows(model, n_appendages, n_segments, structure)
    try:
        factor = np.linalg.cholesky((rows * rates) @ rows.T)  # lower: zero above row j
        columns = [(j, factor[j:, j]) for j in range(n_segments)]
    except np.linalg.LinAlgError:
        columns = [(0, math.sqrt(r) * rows[:, i]) for i, r in enumerate(rates) if r > 0.0]
    return tuple(DampingTendon(j, tuple(float(c) for c in column)) for j, column in columns)


def add_damping_tendons(
    spec: mujoco.MjSpec, tendons: tuple[DampingTendon, ...], n_appendages: int
) -> None:
    """Each of ``tendons`` as the fixed tendon ``damper{index}`` of ``spec`` over its
    hinges ``app{k}_j{j}`` of every appendage."""
    for index, tendon in enumerate(tendons):
        element = spec.add_tendon(name=f"damper{index}")
        element.damping = [tendon.DAMPING, 0.0, 0.0]  # linear (no polynomial terms)
        for k in range(n_appendages):
            for j, coefficient in enumerate(tendon.coefficients, start=tendon.first_joint):
                element.wrap_joint(f"app{k}_j{j}", coefficient)


def damping_matrix(model: mujoco.MjModel) -> np.ndarray:
    """N*m*s/rad: ``C = diag(dof damping) + J^T diag(tendon damping) J`` (nv x nv), the
    joint dampers and the tendons' (``J`` the tendon Jacobian at rest)."""
    damping = np.diag(np.array(model.dof_damping, dtype=np.float64))
    if model.ntendon:
        jacobian = tendon_jacobian(model)
        damping += jacobian.T @ (np.asarray(model.tendon_damping)[:, None] * jacobian)
    return damping


def tendon_jacobian(model: mujoco.MjModel) -> np.ndarray:
    """The tendons' Jacobian ``dL/dq`` at rest, dense (ntendon x nv; MuJoCo keeps it
    sparse)."""
    dense = np.zeros((model.ntendon, model.nv))
    mujoco.mju_sparse2dense(
        dense, rest_data(model).ten_J, model.ten_J_rownnz, model.ten_J_rowadr, model.ten_J_colind
    )
    return dense


def is_damped(model: mujoco.MjModel) -> bool:
    """True when the model has a joint or tendon damper."""
    return bool(np.any(model.dof_damping) or np.any(model.tendon_damping))


def _state_matrix(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """``[[0, I], [-M^-1 K, -M^-1 C]]`` of ``M q'' + C q' + K q = 0``."""
    n = mass.shape[0]
    top = np.hstack([np.zeros((n, n)), np.eye(n)])
    bottom = -np.linalg.solve(mass, np.hstack([stiffness, damping]))
    return np.vstack([top, bottom])


def damped_eigenvalues(model: mujoco.MjModel) -> np.ndarray:
    """1/s, the eigenvalues of the model linearised about rest with its dampers
    (``M q'' + C q' + K q = 0``, :mod:`spaceslew.models.linearize`), 2 nv of them."""
    state = _state_matrix(mass_matrix(model), stiffness_matrix(model), damping_matrix(model))
    return np.asarray(np.linalg.eigvals(state))


def _ray_ratio(lam: np.ndarray) -> np.ndarray:
    """1, ``-Re lambda / |lambda|`` in [0, 1] (round-off of undamped modes set to 0)."""
    zeta = np.clip(-lam.real / np.abs(lam), 0.0, 1.0)
    return np.where(zeta < _UNDAMPED, 0.0, zeta)


def stable_frequency(model: mujoco.MjModel, integrator: str) -> float:
    """rad/s, the ``omega_max`` the timestep rule (:mod:`spaceslew.models.timestep`) is
    given: the highest natural frequency for an undamped model (bypassed: exactly
    :func:`~spaceslew.models.linearize.highest_frequency`); with dampers, also every
    damped eigenvalue's ``|lambda|`` scaled so that the rule's limit keeps it inside the
    region: ``2 sqrt(2) / r(zeta)`` (:func:`~spaceslew.reference.rk4.rk4_ray_limit`) for
    RK4, ``1 / (sqrt(1 + zeta^2) - zeta)`` (explicit damping) for the others."""
    omega_max = highest_frequency(model)
    if not is_damped(model):
        return omega_max
    lam = damped_eigenvalues(model)
    lam = lam[np.abs(lam) > _RIGID_RATE]
    zeta = _ray_ratio(lam)
    if check_integrator(integrator) == "RK4":
        scale = STABILITY_LIMIT["RK4"] / rk4_ray_limit(zeta)
    else:
        scale = 1.0 / (np.sqrt(1.0 + zeta**2) - zeta)
    return max(omega_max, float(np.max(np.abs(lam) * scale)))


def chain_damping_ratios(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, n_modes: int
) -> np.ndarray:
    """1, ``-Re lambda / |lambda|`` of the first ``n_modes`` under-damped antisymmetric
    modes of the linearised damped chain (by ascending ``|lambda|``; rigid mode excluded),
    measured from its damped eigenvalues (no use of the modal form).

    Raises:
        ParameterError: fewer than ``n_modes`` under-damped modes in the family.
    """
    basis = antisymmetric_basis(model, n_appendages, n_segments)
    reduced = [basis.T @ m @ basis for m in (mass_matrix(model), stiffness_matrix(model))]
    damping = basis.T @ damping_matrix(model) @ basis
    lam = np.linalg.eigvals(_state_matrix(*reduced, damping))
    lam = lam[(lam.imag > 0.0) & (np.abs(lam) > _RIGID_RATE)]
    lam = lam[np.argsort(np.abs(lam))]
    if lam.size < n_modes:
        raise ParameterError(
            f"the chain has {lam.size} under-damped antisymmetric modes, {n_modes} asked"
        )
    return np.asarray(-lam.real[:n_modes] / np.abs(lam[:n_modes]))


def checked_damping(values: Sequence[float] | None, n_segments: int) -> list[float] | None:
    """N*m*s/rad per spring, checked (>= 0, one per spring), or None (no dampers)."""
    if values is None:
        return None
    checked = [float(c) for c in values]
    if len(checked) != n_segments or not all(np.isfinite(checked)) or min(checked) < 0.0:
        raise ParameterError(
            f"hinge_damping needs {n_segments} finite values >= 0 N*m*s/rad, got {values!r}"
        )
    return checked
