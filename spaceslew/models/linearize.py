"""The MuJoCo models linearised about rest: mass and stiffness matrices, frequencies.

About the rest configuration (``qpos0``, zero velocity, springs at their reference, no
gravity) the equations of motion of a model built by :mod:`spaceslew.models.mjcf` are exactly

.. math:: M(q_0)\\,\\ddot q + K q = B u, \\qquad K = \\operatorname{diag}(k_{\\text{joint}}),

to first order: the velocity-product terms are quadratic and the springs have no
preload. ``M`` comes from ``mj_fullM``, ``K`` from the joint stiffnesses and ``B`` from
the actuators' generalised forces.
"""

from __future__ import annotations

import mujoco
import numpy as np
import scipy.linalg

from spaceslew.errors import ParameterError, require_int

#: |omega^2| below this fraction of the largest one counts as a zero (rigid) mode.
_ZERO_MODE_TOL = 1e-10
#: Actuator order of the R2P2 rigid acceleration map (inputs F_y, U_A, U_B).


def rest_data(model: mujoco.MjModel) -> mujoco.MjData:
    """A fresh ``MjData`` at ``qpos0`` with zero velocity, position stage computed."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def mass_matrix(model: mujoco.MjModel) -> np.ndarray:
    """kg, kg*m, kg*m^2: the dense joint-space mass matrix ``M(q0)`` (nv x nv)."""
    data = rest_data(model)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    return dense


def stiffness_matrix(model: mujoco.MjModel) -> np.ndarray:
    """N/m, N*m/rad: ``K = diag(joint stiffness)`` over the degrees of freedom (nv x nv).

    Raises:
        ParameterError: if the model has a ball or free joint (not linearised here).
    """
    simple = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
    if any(int(t) not in [int(s) for s in simple] for t in model.jnt_type):
        raise ParameterError("stiffness_matrix: only hinge and slide joints are supported")
    stiffness = np.zeros(model.nv)
    stiffness[model.jnt_dofadr] = model.jnt_stiffness
    return np.diag(stiffness)


def squared_frequencies(mass: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """(rad/s)^2, ascending eigenvalues of ``K v = omega^2 M v``; zero modes set to 0."""
    lam = scipy.linalg.eigvalsh(stiffness, mass)
    lam[np.abs(lam) < _ZERO_MODE_TOL * max(float(np.max(np.abs(lam))), 1.0)] = 0.0
    if np.any(lam < 0.0):
        raise ParameterError(f"linearised model has negative stiffness eigenvalues {lam[lam < 0]}")
    return lam


def natural_frequencies(model: mujoco.MjModel) -> np.ndarray:
    """rad/s, every natural frequency of the linearised model, ascending (zeros included)."""
    return np.sqrt(squared_frequencies(mass_matrix(model), stiffness_matrix(model)))


def highest_frequency(model: mujoco.MjModel) -> float:
    """rad/s, ``omega_max``, the highest natural frequency (sets the stable timestep)."""
    omega = float(natural_frequencies(model)[-1])
    if omega <= 0.0:
        raise ParameterError("model has no elastic mode: no spring stiffness to bound dt")
    return omega


def _dof(model: mujoco.MjModel, joint: str) -> int:
    return int(model.jnt_dofadr[model.joint(joint).id])


def antisymmetric_basis(model: mujoco.MjModel, n_appendages: int, n_segments: int) -> np.ndarray:
    """The ``nv x (1 + N)`` basis of the antisymmetric family of the spacecraft model.

    Column 0 turns the hub by one radian with the wheel's absolute angle fixed (wheel
    joint ``-1``): a torque-free wheel is a decoupled zero mode (it sits on the axis,
    its kinetic energy is ``J (theta_dot + psi_dot)^2 / 2``), so fixing its absolute angle
    is exact. Column ``1 + j`` bends joint ``j`` of every appendage alike. The family is
    invariant (the appendages are identical and equally spaced), so the Galerkin
    projection ``T^T M T``, ``T^T K T`` gives its frequencies exactly; the other families
    leave the hub still.
    """
    basis = np.zeros((model.nv, 1 + n_segments))
    basis[_dof(model, "hub_hinge"), 0] = 1.0
    basis[_dof(model, "wheel_spin"), 0] = -1.0
    for j in range(n_segments):
        for k in range(n_appendages):
            basis[_dof(model, f"app{k}_j{j}"), 1 + j] = 1.0
    return basis


def antisymmetric_modes(
    model: mujoco.MjModel, n_appendages: int, n_segments: int
) -> tuple[np.ndarray, np.ndarray]:
    """rad/s and mode shapes (nv x (1 + N), columns M-normalised) of the antisymmetric
    family, ascending; the first is the rigid rotation (0 rad/s).

    Raises:
        ParameterError: if the family does not have exactly one zero mode.
    """
    basis = antisymmetric_basis(model, n_appendages, n_segments)
    mass = basis.T @ mass_matrix(model) @ basis
    lam, vectors = scipy.linalg.eigh(basis.T @ stiffness_matrix(model) @ basis, mass)
    lam[np.abs(lam) < _ZERO_MODE_TOL * float(np.max(np.abs(lam)))] = 0.0
    if lam[0] != 0.0 or lam[1] <= 0.0:
        raise ParameterError(f"expected exactly one rigid mode, got eigenvalues {lam[:3]}")
    return np.sqrt(lam), basis @ vectors


def antisymmetric_frequencies_hz(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, n_modes: int
) -> np.ndarray:
    """Hz, the first ``n_modes`` antisymmetric frequencies, entry 0 the rigid mode (0 Hz).

    Raises:
        ParameterError: if the chain has fewer than ``n_modes - 1`` flexible modes.
    """
    require_int("n_modes", n_modes, minimum=1)
    if n_modes - 1 > n_segments:
        raise ParameterError(
            f"n_modes = {n_modes} needs n_segments >= {n_modes - 1} (a chain of N segments "
            f"has N flexible modes per family), got n_segments = {n_segments}"
        )
    omega, _ = antisymmetric_modes(model, n_appendages, n_segments)
    return omega[:n_modes] / (2.0 * np.pi)


def actuator_matrix(model: mujoco.MjModel) -> np.ndarray:
    """``B`` (nv x nu): generalised force per unit control of each actuator, at rest."""
    data = rest_data(model)
    columns = []
    for i in range(model.nu):
        scale = 0.5 * float(np.max(np.abs(model.actuator_ctrlrange[i]))) or 1.0
        data.ctrl[:] = 0.0
        data.ctrl[i] = scale
        mujoco.mj_forward(model, data)
        columns.append(data.qfrc_actuator.copy() / scale)
    return np.column_stack(columns)


def mode_qpos(
    model: mujoco.MjModel, n_appendages: int, n_segments: int, mode: int, tip_deflection: float
) -> np.ndarray:
    """rad, a ``qpos`` along antisymmetric mode ``mode`` (1 = first flexible mode).

    Scaled so that the linearised tip deflection of ``app0`` (``sum_j q_j d_j``, ``d_j``
    the distance from joint ``j`` to the tip at rest) equals ``tip_deflection`` (m).
    """
    _, shapes = antisymmetric_modes(model, n_appendages, n_segments)
    shape = shapes[:, require_int("mode", mode, minimum=1)]
    data = rest_data(model)
    tip = data.site_xpos[model.site("app0_tip").id]
    dofs = [_dof(model, f"app0_j{j}") for j in range(n_segments)]
    anchors = data.xanchor[[model.joint(f"app0_j{j}").id for j in range(n_segments)]]
    deflection = float(shape[dofs] @ np.linalg.norm(tip - anchors, axis=1))
    qpos = np.zeros(model.nq)
    qpos[: model.nv] = shape * (tip_deflection / deflection)  # hinge/slide only: nq == nv
    return qpos
