"""The linear modal reference model of the paper's eqs (1)-(5).

A rigid hub (inertia ``I_h`` about the slew axis, radius ``r``) carries ``n`` identical
Euler-Bernoulli appendages (length ``L``, density ``rho``, rigidity ``EI``, tip mass
``m_t``) clamped to its rim. Only antisymmetric motion is modelled (every appendage
bends alike), so one appendage's nodal displacements describe them all.

Model
-----
Generalised coordinates ``q = [theta, w_1, w'_1, ..., w_N, w'_N]``: the hub angle (rad)
and the nodal deflection (m) and slope (rad) of ONE appendage, measured in the rotating
hub frame, at the nodes ``s_j = j L / N`` of ``N`` equal Hermite cubic elements (``s`` is
the distance from the root; the root node is clamped, ``w_0 = w'_0 = 0``). The physical
transverse displacement at radius ``x = r + s`` is ``y = x theta + w(s)``, so

.. math::

    T = \\tfrac12 I_h \\dot\\theta^2 + \\tfrac n2 \\int_0^L \\rho\\,((r+s)\\dot\\theta
        + \\dot w)^2 ds + \\tfrac n2 m_t ((r+L)\\dot\\theta + \\dot w(L))^2, \\qquad
    U = \\tfrac n2 \\int_0^L EI\\, w''^2 ds,

and the hub torque ``u`` does the virtual work ``u delta theta``. With ``w = N(s) q_w``
this gives eq (1), ``M q'' + K q = V u``, with

* ``M_tt = I_total`` (hub plus rigid appendages and tip masses, ``params.total_inertia``),
* ``M_tw = n [rho int (r+s) N ds + m_t (r+L) N(L)]`` (rigid-elastic coupling),
* ``M_ww = n [rho int N^T N ds + m_t N(L)^T N(L)]``, ``K_ww = n EI int N''^T N'' ds``,
* ``K_tt = K_tw = 0`` and ``V = [1, 0, ..., 0]``.

Modes
-----
``K e_0 = 0``, so the rigid mode is exactly the pure rotation ``e_0 / sqrt(I_total)``.
The flexible modes are solved on the appendage coordinates alone: eliminating ``theta``
with the free-hub condition ``I_total theta + M_tw w = 0`` (zero angular momentum, which
is M-orthogonality to the rigid mode) leaves the positive-definite problem
``K_ww psi = lambda (M_ww - M_tw^T M_tw / I_total) psi``; the full mode is
``[-M_tw psi / I_total, psi]``. Hence ``lambda_1 = 0`` exactly (no round-off in the
rigid eigenvalue) and ``Phi^T M Phi = I`` (eq 2), ``Lambda = diag(omega^2)`` (eq 3),
``V' = Phi^T V`` (eq 3), and ``z = [eta, eta_dot]``, ``A = [[0, I], [-Lambda, 0]]``,
``B = [0, V']`` (eqs 4-5).

Note on the paper: it says ``eta_1 = theta``. With mass-normalised modes
``eta_1 = sqrt(I_total) * theta_rigid`` (kg^0.5 m rad), not ``theta``; the hub angle is
``theta = Phi[0, :] @ eta`` and includes the (small) hub motion of the flexible modes.

Hermite cubic elements converge as ``h^4`` in frequency, deflections and energies; the
root bending moment, a second derivative of the shape functions, as ``h^2``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.errors import ParameterError, require_finite, require_int, require_positive
from spaceslew.params import SpacecraftParams

#: Elements per appendage. 120 puts the first six flexible frequencies within 1e-6
#: relative of the frequency equation for the default spacecraft and a tip-mass one
#: (worst: the 6th flexible mode, 3.0e-7; 100 elements would give 6.2e-7, 90 give 9.4e-7;
#: tests/test_modal.py). ``n_q = 241``; assembly and the 7-mode eigensolve take about
#: 10 ms on one core (a multi-threaded BLAS on a busy machine can be much slower).
DEFAULT_N_ELEMENTS = 120
#: Modes kept, the rigid mode included: the paper's "first seven modes".
DEFAULT_N_MODES = 7

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class HubBeamSystem:
    """Raw numbers of a hub with identical clamped appendages (SI units).

    Unlike :class:`~spaceslew.params.SpacecraftParams` this allows ``hub_inertia = 0``
    and ``hub_radius = 0``, the analytic limit of a bare pinned-free beam, and has no
    actuator limit. Used by the FEM and by :mod:`spaceslew.reference.frequency_equation`.

    Attributes:
        hub_inertia: kg*m^2, hub alone about the slew axis (>= 0).
        hub_radius: m, slew axis to appendage root (>= 0).
        n_appendages: number of identical appendages (>= 1).
        appendage_length: m, root to tip (> 0).
        linear_density: kg/m (> 0).
        flexural_rigidity: N*m^2 (> 0).
        tip_mass: kg, point mass at each tip (>= 0).
    """

    NON_NEGATIVE: ClassVar[frozenset[str]] = frozenset({"hub_inertia", "hub_radius", "tip_mass"})

    hub_inertia: float
    hub_radius: float
    n_appendages: int
    appendage_length: float
    linear_density: float
    flexural_rigidity: float
    tip_mass: float = 0.0

    def __post_init__(self) -> None:
        require_int("n_appendages", self.n_appendages, minimum=1)
        for field in fields(self):
            if field.name != "n_appendages":
                value = getattr(self, field.name)
                allow_zero = field.name in self.NON_NEGATIVE
                object.__setattr__(
                    self, field.name, require_positive(field.name, value, allow_zero=allow_zero)
                )

    @classmethod
    def from_params(cls, params: SpacecraftParams) -> HubBeamSystem:
        """The numbers of a validated spacecraft."""
        return cls(
            hub_inertia=params.hub_inertia,
            hub_radius=params.hub_radius,
            n_appendages=params.n_appendages,
            appendage_length=params.appendage_length,
            linear_density=params.linear_density,
            flexural_rigidity=params.flexural_rigidity,
            tip_mass=params.tip_mass,
        )

    @property
    def total_inertia(self) -> float:
        """kg*m^2, hub plus rigid appendages and tip masses about the slew axis."""
        r, tip = self.hub_radius, self.hub_radius + self.appendage_length
        one = self.linear_density * (tip**3 - r**3) / 3.0 + self.tip_mass * tip**2
        return self.hub_inertia + self.n_appendages * one


# ----------------------------------------------------------------------------- elements


def _element_mass(h: float) -> FloatArray:
    """Consistent mass of a unit-density Hermite element, DOFs (w_a, w'_a, w_b, w'_b)."""
    return (h / 420.0) * np.array(
        [
            [156.0, 22.0 * h, 54.0, -13.0 * h],
            [22.0 * h, 4.0 * h * h, 13.0 * h, -3.0 * h * h],
            [54.0, 13.0 * h, 156.0, -22.0 * h],
            [-13.0 * h, -3.0 * h * h, -22.0 * h, 4.0 * h * h],
        ]
    )


def _element_stiffness(h: float) -> FloatArray:
    """Bending stiffness of a unit-rigidity Hermite element, ``int N''^T N'' ds``."""
    return (1.0 / h**3) * np.array(
        [
            [12.0, 6.0 * h, -12.0, 6.0 * h],
            [6.0 * h, 4.0 * h * h, -6.0 * h, 2.0 * h * h],
            [-12.0, -6.0 * h, 12.0, -6.0 * h],
            [6.0 * h, 2.0 * h * h, -6.0 * h, 4.0 * h * h],
        ]
    )


def _element_moment(h: float, x_a: float) -> FloatArray:
    """``int x N ds`` over an element starting at radius ``x_a`` (m), exact.

    With ``s = s_a + h xi``: ``int N dxi = [1/2, h/12, 1/2, -h/12]`` and
    ``int xi N dxi = [3/20, h/30, 7/20, -h/20]``.
    """
    zeroth = np.array([0.5, h / 12.0, 0.5, -h / 12.0])
    first = np.array([0.15, h / 30.0, 0.35, -h / 20.0])
    return h * (x_a * zeroth + h * first)


def hermite_basis(xi: FloatArray, h: float) -> FloatArray:
    """Hermite cubic shape functions at local coordinates ``xi`` in [0, 1], shape (m, 4)."""
    xi = np.asarray(xi, dtype=float)
    xi2, xi3 = xi * xi, xi * xi * xi
    return np.stack(
        [1 - 3 * xi2 + 2 * xi3, h * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, h * (xi3 - xi2)],
        axis=-1,
    )


# ----------------------------------------------------------------------------- assembly


@functools.lru_cache(maxsize=32)
def _unit_beam(n_el: int, length: float, radius: float) -> tuple[FloatArray, ...]:
    """(mass, stiffness, moment) of one unit-density, unit-rigidity appendage of
    ``n_el`` elements, root node included (read-only; cached: a campaign builds one
    modal model per dispersed run, most with the same geometry)."""
    h = length / n_el
    n_beam = 2 * (n_el + 1)
    mass, stiff, moment = np.zeros((n_beam, n_beam)), np.zeros((n_beam, n_beam)), np.zeros(n_beam)
    m_e, k_e = _element_mass(h), _element_stiffness(h)
    for e in range(n_el):
        dofs = slice(2 * e, 2 * e + 4)
        mass[dofs, dofs] += m_e
        stiff[dofs, dofs] += k_e
        moment[dofs] += _element_moment(h, radius + e * h)
    return _readonly(mass), _readonly(stiff), _readonly(moment)


def assemble_matrices(
    system: HubBeamSystem, n_elements: int = DEFAULT_N_ELEMENTS
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """M, K, V of eq (1) in ``q = [theta, w_1, w'_1, ..., w_N, w'_N]`` (module docstring).

    Returns:
        ``(M, K, V)``: (n_q, n_q) kg*m^2-consistent mass, N*m-consistent stiffness and
        the (n_q,) torque influence vector, ``n_q = 1 + 2 n_elements``.
    """
    require_int("n_elements", n_elements, minimum=1)
    n_el, n = n_elements, system.n_appendages
    unit_mass, stiff, unit_moment = _unit_beam(n_el, system.appendage_length, system.hub_radius)
    rho, tip_x = system.linear_density, system.hub_radius + system.appendage_length
    mass = unit_mass * rho
    moment = unit_moment * rho
    mass[-2, -2] += system.tip_mass
    moment[-2] += system.tip_mass * tip_x
    n_q = 1 + 2 * n_el
    M, K = np.zeros((n_q, n_q)), np.zeros((n_q, n_q))
    M[0, 0] = system.total_inertia
    M[0, 1:] = M[1:, 0] = n * moment[2:]
    M[1:, 1:] = n * mass[2:, 2:]
    K[1:, 1:] = (n * system.flexural_rigidity) * stiff[2:, 2:]
    V = np.zeros(n_q)
    V[0] = 1.0
    return M, K, V


def normal_modes(
    M: FloatArray, K: FloatArray, n_modes: int | None = None
) -> tuple[FloatArray, FloatArray]:
    """The first ``n_modes`` (default all) modes of ``M q'' + K q = 0`` for a free hub
    (``K[0, :] = 0``): eqs (2)-(3).

    Returns:
        ``(omega, Phi)``: rad/s ascending with ``omega[0] = 0`` exactly, and the
        mass-normalised modes as columns (``Phi^T M Phi = I``). The rigid mode is
        ``e_0 / sqrt(M_00)``; flexible modes have a positive tip deflection ``q[-2]``.
    """
    if np.any(K[0] != 0.0) or np.any(K[:, 0] != 0.0):
        raise ParameterError("normal_modes needs a free hub: K's theta row/column must be 0")
    n_q = M.shape[0]
    n_flexible = n_q - 1 if n_modes is None else n_modes - 1
    if not 0 <= n_flexible <= n_q - 1:
        raise ParameterError(f"n_modes must be in 1..{n_q}, got {n_modes!r}")
    inertia, coupling = M[0, 0], M[0, 1:]
    lam, psi = _flexible_modes(M[1:, 1:] - np.outer(coupling, coupling) / inertia, K, n_flexible)
    Phi = np.zeros((n_q, 1 + n_flexible))
    Phi[0, 0] = 1.0 / math.sqrt(inertia)
    Phi[0, 1:] = -(coupling @ psi) / inertia
    Phi[1:, 1:] = psi
    return np.concatenate([[0.0], np.sqrt(lam)]), Phi


def _flexible_modes(
    schur: FloatArray, K: FloatArray, n_flexible: int
) -> tuple[FloatArray, FloatArray]:
    """Lowest ``n_flexible`` of ``K_ww psi = lambda schur psi``, ``psi^T schur psi = 1``.

    Solved as ``schur psi = (1 / lambda) K_ww psi``: the low modes are then the dominant
    eigenvalues, accurate to ~1e-9 relative instead of ~1e-8 (K's condition ~ N^4).
    """
    import scipy.linalg  # deferred: keeps `spaceslew --help` fast

    n_w = schur.shape[0]
    if n_flexible == 0:
        return np.zeros(0), np.zeros((n_w, 0))
    try:
        mu, psi = scipy.linalg.eigh(schur, K[1:, 1:], subset_by_index=[n_w - n_flexible, n_w - 1])
    except np.linalg.LinAlgError as exc:
        raise ParameterError(f"appendage stiffness is not positive definite: {exc}") from None
    mu, psi = mu[::-1], psi[:, ::-1]
    psi /= np.sqrt(np.einsum("ij,ik,kj->j", psi, schur, psi))
    psi *= np.where(psi[-2] < 0.0, -1.0, 1.0)  # positive tip deflection
    return 1.0 / mu, psi


# ----------------------------------------------------------------------------- model


def _readonly(array: FloatArray) -> FloatArray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ModalModel:
    """The truncated modal model of eqs (1)-(5) (see the module docstring).

    Attributes:
        params: the spacecraft.
        n_elements: Hermite elements per appendage.
        mass_matrix: M of eq (1), (n_q, n_q), full.
        stiffness_matrix: K of eq (1), (n_q, n_q), full.
        input_vector: V of eq (1), (n_q,), 1 at theta (the hub torque's virtual work).
        mode_shapes: Phi, (n_q, n_modes), mass-normalised, by ascending frequency; rigid
            mode ``e_0 / sqrt(I_total)``, flexible modes with a positive tip deflection.
        omega: rad/s, (n_modes,), ``omega[0] = 0`` exactly (rigid mode).

    Modal coordinates ``eta`` (kg^0.5*m, ``q = Phi eta``; ``eta_1 = sqrt(I_total)
    theta_rigid``, not ``theta`` as the paper writes). Methods taking ``eta`` accept a
    leading time axis: shape (n_modes,) or (n_t, n_modes).
    """

    params: SpacecraftParams
    n_elements: int
    mass_matrix: FloatArray
    stiffness_matrix: FloatArray
    input_vector: FloatArray
    mode_shapes: FloatArray
    omega: FloatArray

    @property
    def n_modes(self) -> int:
        return int(self.omega.shape[0])

    @property
    def modal_input(self) -> FloatArray:
        """V' = Phi^T V of eq (3), (n_modes,), 1/(kg^0.5*m)."""
        return self.mode_shapes.T @ self.input_vector

    def static_elastic_energy(self, torque: float) -> float:
        """J, the elastic energy of the flexible modes held deflected by a constant hub
        ``torque`` (N*m): in the frame accelerating with the rigid mode each flexible mode
        settles at ``eta_i = V'_i u / omega_i^2``, so ``E = 1/2 sum_i (V'_i u / omega_i)^2``.

        This is the plateau of a slew that keeps tracking an accelerating target (the
        paper's Fig 6: "manifest as potential strain energy as a result of continued
        control input to sustain tracking").
        """
        flexible = self.modal_input[1:] * torque / self.omega[1:]
        return 0.5 * float(flexible @ flexible)

    @property
    def frequencies_hz(self) -> FloatArray:
        """Hz, omega / (2 pi); entry 0 is the rigid mode (0)."""
        return self.omega / (2.0 * math.pi)

    @property
    def element_length(self) -> float:
        """m, length of one Hermite element."""
        return self.params.appendage_length / self.n_elements

    def state_space(self) -> tuple[FloatArray, FloatArray]:
        """(A, B) of eq (5) for ``z = [eta, eta_dot]``: ``z' = A z + B u``."""
        m = self.n_modes
        A = np.zeros((2 * m, 2 * m))
        A[:m, m:] = np.eye(m)
        A[m:, :m] = -np.diag(self.omega**2)
        B = np.concatenate([np.zeros(m), self.modal_input])
        return A, B

    def generalised(self, eta: ArrayLike) -> FloatArray:
        """q = Phi eta (eq 2), shape (..., n_q)."""
        return np.asarray(eta, dtype=float) @ self.mode_shapes.T

    def modal_coordinates(self, q: ArrayLike) -> FloatArray:
        """eta = Phi^T M q, the M-orthogonal projection of q on the retained modes."""
        return np.asarray(q, dtype=float) @ (self.mass_matrix @ self.mode_shapes)

    def hub_angle(self, eta: ArrayLike) -> FloatArray | float:
        """rad, theta = Phi[0, :] eta."""
        return np.asarray(eta, dtype=float) @ self.mode_shapes[0]  # type: ignore[no-any-return]

    def hub_rate(self, eta_dot: ArrayLike) -> FloatArray | float:
        """rad/s, theta_dot = Phi[0, :] eta_dot."""
        return self.hub_angle(eta_dot)

    def modal_energies(self, eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
        """J, per mode ``(eta_dot_i^2 + omega_i^2 eta_i^2) / 2``, shape (..., n_modes)."""
        eta, eta_dot = np.asarray(eta, dtype=float), np.asarray(eta_dot, dtype=float)
        return 0.5 * (eta_dot**2 + (self.omega * eta) ** 2)

    def total_energy(self, eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray | float:
        """J, kinetic plus strain energy of the truncated model, rigid rotation included."""
        return self.modal_energies(eta, eta_dot).sum(axis=-1)  # type: ignore[no-any-return]

    def elastic_energy(self, eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray | float:
        """J, ``1/2 sum_{i>=2} (eta_dot_i^2 + omega_i^2 eta_i^2)``.

        Equals the total energy minus ``H^2 / (2 I_total)``, H the angular momentum.
        """
        return self.modal_energies(eta, eta_dot)[..., 1:].sum(axis=-1)  # type: ignore[no-any-return]

    def tip_deflection(self, eta: ArrayLike) -> FloatArray | float:
        """m, elastic tip deflection w(L) in the rotating hub frame (no ``x theta``)."""
        return np.asarray(eta, dtype=float) @ self.mode_shapes[-2]  # type: ignore[no-any-return]

    def root_bending_moment(self, eta: ArrayLike) -> FloatArray | float:
        """N*m, ``EI w''(0)`` of one appendage, from the first element's shape functions.

        On the root element ``w = N_3 w_1 + N_4 w'_1``, so ``w''(0) = 6 w_1 / h^2 -
        2 w'_1 / h``. Converges as ``h^2``.
        """
        h = self.element_length
        row = (6.0 / h**2) * self.mode_shapes[1] - (2.0 / h) * self.mode_shapes[2]
        return self.params.flexural_rigidity * (np.asarray(eta, dtype=float) @ row)  # type: ignore[no-any-return]

    def displacement_matrix(self, radius: ArrayLike) -> FloatArray:
        """H with ``w(x) = H q`` at radii ``x`` (m) in [r, r + L]; shape (m, n_q)."""
        x = np.atleast_1d(np.asarray(radius, dtype=float))
        r, length = self.params.hub_radius, self.params.appendage_length
        s = x - r
        if not np.all(np.isfinite(s)) or np.any(s < 0.0) or np.any(s > length * (1 + 1e-12)):
            raise ParameterError(f"radii must lie in [{r}, {r + length}] m, got {x!r}")
        h = self.element_length
        element = np.minimum((s / h).astype(int), self.n_elements - 1)
        basis = hermite_basis(s / h - element, h)
        H = np.zeros((x.size, 2 * self.n_elements + 3))  # with the clamped root DOFs first
        rows = np.arange(x.size)[:, None]
        H[rows, 1 + 2 * element[:, None] + np.arange(4)] = basis
        return np.delete(H, [1, 2], axis=1)  # drop the root DOFs (w_0 = w'_0 = 0)

    def modal_displacement_field(self, eta: ArrayLike, radius: ArrayLike) -> FloatArray:
        """m, elastic deflection w(x) at radii x (m, in [r, r+L]), shape (..., m).

        Hermite interpolation of the nodal values; the physical displacement is
        ``x theta + w(x)``.
        """
        field = self.displacement_matrix(radius) @ self.mode_shapes
        return np.asarray(eta, dtype=float) @ field.T

    def initial_state(self, angle: float, rate: float) -> tuple[FloatArray, FloatArray]:
        """(eta, eta_dot) of a rigid rotation (rad, rad/s) with quiescent elastic modes.

        The rigid mode is the pure rotation ``e_0 / sqrt(I_total)`` and is M-orthogonal
        to every flexible mode, so only ``eta_1 = sqrt(I_total) angle`` is non-zero.
        """
        eta, eta_dot = np.zeros(self.n_modes), np.zeros(self.n_modes)
        scale = 1.0 / self.mode_shapes[0, 0]  # sqrt(I_total)
        eta[0] = scale * require_finite("angle", angle)
        eta_dot[0] = scale * require_finite("rate", rate)
        return eta, eta_dot


def build_modal_model(
    params: SpacecraftParams,
    n_elements: int = DEFAULT_N_ELEMENTS,
    n_modes: int = DEFAULT_N_MODES,
) -> ModalModel:
    """The modal model of ``params`` truncated to its first ``n_modes`` (rigid included).

    Raises:
        ParameterError: ``n_elements < 1`` or ``n_modes`` outside ``1 .. 1 + 2 n_elements``.
    """
    if not isinstance(params, SpacecraftParams):
        raise ParameterError(f"params must be SpacecraftParams, got {type(params).__name__}")
    require_int("n_elements", n_elements, minimum=1)
    require_int("n_modes", n_modes, minimum=1)
    available = 1 + 2 * n_elements
    if n_modes > available:
        raise ParameterError(
            f"n_modes must be <= {available} (1 + 2 n_elements with n_elements={n_elements}),"
            f" got {n_modes}"
        )
    M, K, V = assemble_matrices(HubBeamSystem.from_params(params), n_elements)
    omega, Phi = normal_modes(M, K, n_modes)
    return ModalModel(
        params=params,
        n_elements=n_elements,
        mass_matrix=_readonly(M),
        stiffness_matrix=_readonly(K),
        input_vector=_readonly(V),
        mode_shapes=_readonly(Phi),
        omega=_readonly(omega),
    )
