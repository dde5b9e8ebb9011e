"""Structural damping of the modal models: ``2 zeta_i omega_i eta_dot_i`` per flexible mode.

The paper's modal model (eqs 4-5) is undamped. ``[structure] damping_ratio``
(:class:`~spaceslew.params.StructureParams`) gives each flexible mode ``i`` (1 = the first
flexible mode) a viscous modal damping ratio ``zeta_i``; the rigid mode stays undamped
(no structural force resists a rigid rotation, so the angular momentum is still changed by
the hub torque alone). With ``D = diag(2 zeta omega)`` (1/s) eq (4) becomes
``eta_dd + D eta_dot + Lambda eta = V' u``, i.e. in eq (5)

.. math:: A = \\begin{bmatrix} 0 & I \\\\ -\\Lambda & -D \\end{bmatrix},

still block diagonal mode by mode, so the integrators (exact ZOH, RK4) and the batch
plant's per-mode 2 x 2 period maps keep their form. A free flexible mode decays as
``e^(-zeta omega t)`` and rings at ``omega sqrt(1 - zeta^2)``. The elastic energy keeps its
one definition (``1/2 sum_{i>=2} (eta_dot_i^2 + omega_i^2 eta_i^2)``); it decays at the
rate ``-eta_dot^T D eta_dot`` (the damping's power).

Ideal structure (every ``zeta = 0``) is bypassed, not emulated: callers use
:meth:`~spaceslew.reference.modal.ModalModel.state_space` unchanged.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spaceslew.params import StructureParams
from spaceslew.reference.modal import ModalModel

__all__ = ["damped_state_space", "damping_rates", "modal_damping_ratios"]

FloatArray = NDArray[np.float64]


def modal_damping_ratios(structure: StructureParams, n_modes: int) -> FloatArray:
    """1, ``zeta`` of each of ``n_modes`` retained modes: 0 for the rigid mode (index 0),
    ``structure.ratio(i)`` for flexible mode ``i`` (index ``i``)."""
    return np.array([0.0] + [structure.ratio(i) for i in range(1, n_modes)])


def damping_rates(model: ModalModel, structure: StructureParams) -> FloatArray:
    """1/s, ``2 zeta_i omega_i`` of each retained mode (0 for the rigid mode)."""
    return 2.0 * modal_damping_ratios(structure, model.n_modes) * model.omega


def damped_state_space(
    model: ModalModel, structure: StructureParams
) -> tuple[FloatArray, FloatArray]:
    """(A, B) of eq (5) with the modal damping ``-2 zeta omega eta_dot`` (module docstring)."""
    A, B = model.state_space()
    m = model.n_modes
    A[m:, m:] = -np.diag(damping_rates(model, structure))
    return A, B
