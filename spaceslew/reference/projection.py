"""Modal coordinates of a plant's state, for the one law allowed them (the LQR baseline).

A basis is a :class:`~spaceslew.reference.modal.ModalModel` (the controller's DESIGN model): its
mass-normalised modes ``Phi`` and its consistent mass matrix ``M`` in the generalised
coordinates ``q = [theta, w_1, w'_1, ..., w_N, w'_N]`` (hub angle, then one appendage's
nodal deflection and slope in the rotating hub frame). Any physical state written in
those coordinates has the modal coordinates of the M-orthogonal projection

.. math:: \\eta = \\Phi^T M q, \\qquad \\dot\\eta = \\Phi^T M \\dot q

(``Phi^T M Phi = I``, eq 2), which gives ``eta`` back exactly for a state made of the
basis's own modes. Each plant only has to write its state as ``q``:

* the modal plant: ``q = Phi_p eta_p`` with its own modes (the identity when the plant
  is the design model);
* the MuJoCo plant: the chain's hinge angles, mapped to ``q`` by
  :mod:`spaceslew.models.projection`.

Accuracy. A rigid rotation gives ``eta_1 = sqrt(I_total) theta`` and zero flexible
coordinates to round-off (``q = theta e_0`` and M-orthogonality), on both plants.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from spaceslew.errors import ParameterError
from spaceslew.reference.modal import ModalModel

__all__ = ["GEOMETRY_RTOL", "check_geometry", "modal_to_basis", "projector"]

FloatArray = NDArray[np.float64]

#: Relative tolerance on the geometry shared by a basis and a plant (hub radius,
#: appendage length): the generalised coordinates must describe the same points.
GEOMETRY_RTOL = 1e-9


def projector(basis: ModalModel) -> FloatArray:
    """``Phi^T M``, shape (n_modes, n_q): generalised coordinates to modal coordinates."""
    return basis.mode_shapes.T @ basis.mass_matrix


def check_geometry(basis: ModalModel, hub_radius: float, length: float, who: str) -> None:
    """Refuse a plant (``who``) whose hub radius or appendage length (m) differ from the
    basis's: its state could not be written in the basis's coordinates."""
    params = basis.params
    for name, ours, theirs in (
        ("hub_radius", hub_radius, params.hub_radius),
        ("appendage_length", length, params.appendage_length),
    ):
        if not math.isclose(ours, theirs, rel_tol=GEOMETRY_RTOL):
            raise ParameterError(
                f"the modal basis has {name} = {theirs!r} m but the {who} has {ours!r} m: "
                "its state cannot be written in the basis's coordinates"
            )


def modal_to_basis(
    model: ModalModel, basis: ModalModel, eta: FloatArray, eta_dot: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """A modal plant's state ``(eta, eta_dot)`` in ``model``'s modes, in ``basis``'s modes.

    ``q = Phi_model eta``, then ``Phi_basis^T M_basis q``. Both models need the same
    element count and geometry (the same nodes); their masses and stiffnesses may
    differ (a dispersed plant and its nominal design).
    """
    if basis is model:
        return np.array(eta, dtype=float), np.array(eta_dot, dtype=float)
    if basis.n_elements != model.n_elements:
        raise ParameterError(
            f"the modal basis has {basis.n_elements} elements, the plant's model "
            f"{model.n_elements}: their nodal coordinates differ"
        )
    check_geometry(basis, model.params.hub_radius, model.params.appendage_length, "plant")
    to_basis = projector(basis) @ model.mode_shapes
    return to_basis @ eta, to_basis @ eta_dot
