"""The modes of one geometry's spacecraft for many hub inertias, rigidities and densities.

For a fixed geometry (hub radius ``r``, appendage length ``L`` and count ``n``, tip mass
``m_t``) the finite-element matrices of :mod:`spaceslew.reference.modal` are linear in the
three remaining values:

.. math::

    M = I_h E_{00} + \\rho M_\\rho + m_t M_t, \\qquad K = EI\\, K_1,

so a run's matrices are combinations of fixed ones. The flexible problem
``K_ww psi = lambda S psi`` (``S = M_ww - M_tw M_tw^T / I_total``, the free-hub Schur
complement) is reduced once with the Cholesky factor ``K_1 = L L^T``: with
``phi = L^T psi``

.. math::

    C \\phi = \\mu \\phi, \\quad C = L^{-1} S L^{-T}
        = \\rho A_\\rho + A_t - w w^T / I_{total}, \\quad w = L^{-1} M_{tw},
    \\quad \\omega^2 = EI / \\mu,

a symmetric eigenproblem per run (``np.linalg.eigh`` on the stack; the low modes are the
largest ``mu``, as in the reference's own solve). With ``|phi| = 1``,
``psi^T S psi = mu``, so the mass-normalised mode is ``L^{-T} phi / sqrt(mu)`` and its
hub gain ``b = -(w . phi) / (sqrt(mu) I_total)``, signed for a positive tip deflection
(the reference's convention). ``b`` does not depend on ``EI`` and ``omega`` scales as
``sqrt(EI)``. Only antisymmetric modes are modelled: a hub torque excites no others.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.errors import ParameterError, require_int
from spaceslew.params import SpacecraftParams
from spaceslew.reference.modal import HubBeamSystem, assemble_matrices

FloatArray = NDArray[np.float64]

__all__ = ["BeamFamily", "beam_family"]


class BeamFamily:
    """The fixed matrices of one geometry (module docstring), then any runs' modes.

    Args:
        design: the spacecraft whose geometry (hub radius, appendage length and count,
            tip mass) is held.
        n_elements: Hermite elements per appendage (>= 1).
    """

    def __init__(self, design: SpacecraftParams, n_elements: int) -> None:
        self.n_elements = require_int("n_elements", n_elements, minimum=1)
        self.design = design
        bare = _matrices(design, n_elements, linear_density=1.0, tip_mass=0.0)
        tipped = _matrices(design, n_elements, linear_density=1.0, tip_mass=design.tip_mass)
        L = np.linalg.cholesky(bare[1][1:, 1:])  # K_1's appendage block, EI = 1
        reduce = functools.partial(_reduced, L)
        #: kg*m^2 per kg/m: the appendages' rigid inertia per unit density.
        self.inertia_per_density = float(bare[0][0, 0])
        #: kg*m^2: the tip masses' rigid inertia.
        self.tip_inertia = float(tipped[0][0, 0] - bare[0][0, 0])
        self._A_rho = reduce(bare[0][1:, 1:])
        self._A_tip = reduce(tipped[0][1:, 1:] - bare[0][1:, 1:])
        self._w_rho = np.linalg.solve(L, bare[0][0, 1:])
        self._w_tip = np.linalg.solve(L, tipped[0][0, 1:] - bare[0][0, 1:])
        self._L = L

    def total_inertia(self, hub_inertia: Any, linear_density: Any) -> Any:
        """kg*m^2, ``I_h + rho I_rho + I_tip``."""
        return hub_inertia + linear_density * self.inertia_per_density + self.tip_inertia

    def modes(
        self, hub_inertia: Any, flexural_rigidity: Any, linear_density: Any, n_modes: int
    ) -> tuple[FloatArray, FloatArray]:
        """``(omega, gain)`` of the rigid mode and the first ``n_modes`` flexible modes:
        rad/s and 1/(kg^0.5*m), shape ``(nsim, n_modes + 1)`` for ``(nsim,)`` values
        (``(n_modes + 1,)`` for floats); ``omega[..., 0] = 0``, ``gain[..., 0] =
        1 / sqrt(I_total)``."""
        scalar = all(np.ndim(v) == 0 for v in (hub_inertia, flexural_rigidity, linear_density))
        hub, ei, rho = (
            np.atleast_1d(np.asarray(v, dtype=float))
            for v in (hub_inertia, flexural_rigidity, linear_density)
        )
        n_w = self._A_rho.shape[0]
        require_int("n_modes", n_modes, minimum=1)
        if n_modes > n_w:
            raise ParameterError(f"n_modes must be <= {n_w} (2 n_elements), got {n_modes}")
        mu, phi, w, inertia = self.reduced_modes(hub, rho, n_modes)
        omega = np.sqrt(ei[:, None] / mu)
        gain = -np.einsum("nj,njk->nk", w, phi) / (np.sqrt(mu) * inertia[:, None])
        tip = np.einsum("j,njk->nk", np.linalg.solve(self._L, _tip_row(n_w)), phi)
        gain = np.where(tip < 0.0, -gain, gain)
        omega = np.concatenate([np.zeros((omega.shape[0], 1)), omega], axis=1)
        gain = np.concatenate([1.0 / np.sqrt(inertia)[:, None], gain], axis=1)
        return (omega[0], gain[0]) if scalar else (omega, gain)

    def reduced_modes(
        self, hub_inertia: FloatArray, linear_density: FloatArray, n_modes: int
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(mu, phi, w, I_total)`` of ``(nsim,)`` runs: the ``n_modes`` largest
        eigenvalues of ``C`` (descending, 1/EI-scaled: ``omega^2 = EI / mu``), their unit
        eigenvectors ``(nsim, n_w, n_modes)``, the coupling ``w`` and the total inertia."""
        mu, phi, w, inertia = self.spectrum(hub_inertia, linear_density)
        return mu[:, :n_modes], phi[:, :, :n_modes], w, inertia

    def spectrum(
        self, hub_inertia: FloatArray, linear_density: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """As :meth:`reduced_modes` with every mode of the model (``n_w = 2 n_elements``)."""
        inertia = self.total_inertia(hub_inertia, linear_density)
        w = linear_density[:, None] * self._w_rho + self._w_tip
        C = (
            self.reduced_mass(linear_density)
            - w[:, :, None] * w[:, None, :] / inertia[:, None, None]
        )
        mu, phi = np.linalg.eigh(C)
        return mu[:, ::-1], phi[:, :, ::-1], w, inertia

    def reduced_mass(self, linear_density: FloatArray) -> FloatArray:
        """``rho A_rho + A_t``, ``(nsim, n_w, n_w)``: ``C`` before the free-hub correction."""
        return linear_density[:, None, None] * self._A_rho + self._A_tip

    @property
    def density_coupling(self) -> FloatArray:
        """``dw / drho``, ``(n_w,)``."""
        return self._w_rho

    @property
    def density_mass(self) -> FloatArray:
        """``A_rho = dC / drho`` at fixed ``w`` and ``I_total``, ``(n_w, n_w)``."""
        return self._A_rho


@functools.lru_cache(maxsize=16)
def beam_family(design: SpacecraftParams, n_elements: int) -> BeamFamily:
    """The :class:`BeamFamily` of ``design``'s geometry (cached: one per design)."""
    return BeamFamily(design, n_elements)


def first_frequency_hz(omega: FloatArray) -> FloatArray:
    """Hz, the first flexible mode's frequency of ``omega`` arrays (rigid mode first)."""
    return omega[..., 1] / (2.0 * math.pi)


def _matrices(
    design: SpacecraftParams, n_elements: int, linear_density: float, tip_mass: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(M, K, V) of ``design``'s geometry with no hub, unit EI and the given density and
    tip mass (:func:`spaceslew.reference.modal.assemble_matrices`)."""
    system = HubBeamSystem(
        hub_inertia=0.0,
        hub_radius=design.hub_radius,
        n_appendages=design.n_appendages,
        appendage_length=design.appendage_length,
        linear_density=linear_density,
        flexural_rigidity=1.0,
        tip_mass=tip_mass,
    )
    return assemble_matrices(system, n_elements)


def _reduced(L: FloatArray, matrix: FloatArray) -> FloatArray:
    """``L^{-1} matrix L^{-T}``, symmetrised."""
    half = np.linalg.solve(L, np.linalg.solve(L, matrix).T)
    return 0.5 * (half + half.T)


def _tip_row(n_w: int) -> FloatArray:
    """The selector of the tip deflection ``w_N`` among the appendage coordinates."""
    row = np.zeros(n_w)
    row[-2] = 1.0
    return row
