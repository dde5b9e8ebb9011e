"""The MuJoCo spacecraft's state in a modal basis: ``eta = P qpos``, ``eta_dot = P qvel``.

The modal side (a basis's ``Phi^T M`` and the geometry check) is
:mod:`spaceslew.reference.projection`; this module writes the MuJoCo chain's state in the
basis's generalised coordinates ``q = T qpos``.

The rigid-finite-element chain (spring hinges at ``s_j``, the root
piece welded to the hub) has, to first order in the hinge angles ``phi_j``, the
deflection and slope of one appendage

.. math:: w(s) = \\sum_j \\varphi_j (s - s_j)_+, \\qquad
          w'(s) = \\sum_j \\varphi_j H(s - s_j)

(``H`` the unit step, ``1/2`` exactly at a spring), averaged over the appendages (the
antisymmetric part, the only one the modal model has); ``theta`` is the hub hinge.
The map is linear and constant, so ``eta = P qpos`` and ``eta_dot = P qvel`` with one
precomputed ``P = Phi^T M T``; the wheel's spin does not enter (its inertia is not
part of the hub's).

Accuracy: a MuJoCo chain bent into a mode's shape projects back onto that mode with an
error of order ``h^2`` (``h = L / N`` the segment length: the chain is the
piecewise-linear interpolant of the curve between its springs;
tests/test_modal_projection.py measures the order). The linearised kinematics add an
error of order ``phi^2`` relative.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from spaceslew.errors import ParameterError
from spaceslew.reference.modal import ModalModel
from spaceslew.reference.projection import check_geometry, projector

__all__ = ["MujocoModalProjection", "chain_map"]

FloatArray = NDArray[np.float64]


def chain_map(model: mujoco.MjModel, basis: ModalModel) -> FloatArray:
    """T with ``q = T qpos`` for the MuJoCo spacecraft (module docstring), (n_q, nq).

    Reads the hub hinge and the appendage hinges ``app{k}_j{j}`` by name; the springs'
    distances from the root come from the model's rest kinematics.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    hub = model.joint("hub_hinge")
    hub_radius, length, n_appendages = _chain_geometry(model, data)
    check_geometry(basis, hub_radius, length, "MuJoCo model")
    h = basis.element_length
    nodes = h * np.arange(1, basis.n_elements + 1)  # s of the basis's free nodes
    T = np.zeros((1 + 2 * basis.n_elements, model.nq))
    T[0, int(hub.qposadr[0])] = 1.0
    for joint in _appendage_joints(model):
        anchor = data.xanchor[joint.id]
        s_j = float(np.linalg.norm(anchor[:2])) - hub_radius
        lever = np.clip(nodes - s_j, 0.0, None)
        step = np.where(np.isclose(nodes, s_j, rtol=0.0, atol=1e-12 * length), 0.5, 1.0)
        step = np.where(nodes >= s_j - 1e-12 * length, step, 0.0)
        adr = int(joint.qposadr[0])
        T[1::2, adr] = lever / n_appendages
        T[2::2, adr] = step / n_appendages
    return T


def _appendage_joints(model: mujoco.MjModel) -> list:
    joints = [model.joint(j) for j in range(model.njnt)]
    found = [j for j in joints if j.name.startswith("app") and "_j" in j.name]
    if not found:
        raise ParameterError("the MuJoCo model has no appendage hinges named app{k}_j{j}")
    return found


def _chain_geometry(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float, int]:
    """(hub radius m, appendage length m, number of appendages) of the rest model."""
    roots = [b for b in range(model.nbody) if model.body(b).name.endswith("_root")]
    tips = [s for s in range(model.nsite) if model.site(s).name.endswith("_tip")]
    if not roots or len(roots) != len(tips):
        raise ParameterError("the MuJoCo model's appendages need app{k}_root and app{k}_tip")
    radius = float(np.linalg.norm(data.xpos[roots[0], :2]))
    tip = float(np.linalg.norm(data.site_xpos[tips[0], :2]))
    return radius, tip - radius, len(roots)


class MujocoModalProjection:
    """``eta = P qpos``, ``eta_dot = P qvel`` for one MuJoCo spacecraft and one basis."""

    def __init__(self, model: mujoco.MjModel, basis: ModalModel) -> None:
        if model.nq != model.nv:
            raise ParameterError(
                f"the projection needs hinge joints only (nq == nv), got nq={model.nq}, "
                f"nv={model.nv}"
            )
        self.basis = basis
        self.matrix = projector(basis) @ chain_map(model, basis)

    def __call__(self, qpos: FloatArray, qvel: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self.matrix @ qpos, self.matrix @ qvel
