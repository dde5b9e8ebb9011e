"""The finite-element modal model: element exactness, convergence, agreement with the
frequency equation, analytic limits, and the modal-coordinate read-outs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.reference.frequency_equation import (
    antisymmetric_frequencies_hz,
    cantilever_roots,
    pinned_free_roots,
)
from spaceslew.reference.modal import (
    DEFAULT_N_ELEMENTS,
    DEFAULT_N_MODES,
    HubBeamSystem,
    ModalModel,
    _element_moment,
    assemble_matrices,
    build_modal_model,
    normal_modes,
)

TIP_MASS = SpacecraftParams(tip_mass=0.5)
SPACECRAFT = [DEFAULT_SPACECRAFT, TIP_MASS]
IDS = ["default", "tip_mass_0.5"]


@pytest.fixture(scope="module", params=SPACECRAFT, ids=IDS)
def model(request: pytest.FixtureRequest) -> ModalModel:
    return build_modal_model(request.param)


def _fem_roots(system: HubBeamSystem, n_elements: int, n_roots: int) -> np.ndarray:
    """beta L = L (rho omega^2 / EI)^(1/4) of the FEM's first flexible modes."""
    omega, _ = normal_modes(*assemble_matrices(system, n_elements)[:2])
    ratio = system.linear_density / system.flexural_rigidity
    return system.appendage_length * (ratio * omega[1 : n_roots + 1] ** 2) ** 0.25


def _random_state(model: ModalModel, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=model.n_modes), rng.normal(size=model.n_modes)


# ------------------------------------------------------------------ matrices


@pytest.mark.parametrize("params", SPACECRAFT, ids=IDS)
@pytest.mark.parametrize("power", [2, 3])
def test_matrices_are_exact_for_clamped_cubics(params: SpacecraftParams, power: int) -> None:
    """Hermite elements reproduce w = s^p (p = 2, 3; clamped: w(0) = w'(0) = 0) exactly,
    so M and K return the exact energy integrals of that deflection."""
    n_el = 7
    M, K, _ = assemble_matrices(HubBeamSystem.from_params(params), n_el)
    n, rho, r, L, m_t, EI = (
        params.n_appendages,
        params.linear_density,
        params.hub_radius,
        params.appendage_length,
        params.tip_mass,
        params.flexural_rigidity,
    )
    p = power
    s = np.arange(1, n_el + 1) * L / n_el
    q = np.zeros(1 + 2 * n_el)
    q[1::2], q[2::2] = s**p, p * s ** (p - 1)
    kinetic = n * (rho * L ** (2 * p + 1) / (2 * p + 1) + m_t * L ** (2 * p))
    coupling = n * (
        rho * (r * L ** (p + 1) / (p + 1) + L ** (p + 2) / (p + 2)) + m_t * (r + L) * L**p
    )
    strain = n * EI * (p * (p - 1)) ** 2 * L ** (2 * p - 3) / (2 * p - 3)
    assert q[1:] @ M[1:, 1:] @ q[1:] == pytest.approx(kinetic, rel=1e-13)
    assert M[0, 1:] @ q[1:] == pytest.approx(coupling, rel=1e-13)
    assert q @ K @ q == pytest.approx(strain, rel=1e-12)  # cancellation in K ~ 1/h^3
    assert M[0, 0] == pytest.approx(params.total_inertia, rel=1e-15)
    assert np.all(K[0] == 0.0) and np.all(K[:, 0] == 0.0)


def test_stiffness_gives_the_exact_cantilever_tip_deflection() -> None:
    """A tip load P on each appendage bends it by P L^3 / (3 EI), exact for cubics."""
    params = DEFAULT_SPACECRAFT
    _, K, _ = assemble_matrices(HubBeamSystem.from_params(params), 5)
    load = np.zeros(K.shape[0] - 1)
    load[-2] = params.n_appendages * 1.0  # 1 N on each of the n appendages
    w = np.linalg.solve(K[1:, 1:], load)
    expected = params.appendage_length**3 / (3.0 * params.flexural_rigidity)
    assert w[-2] == pytest.approx(expected, rel=1e-13)


# ------------------------------------------------------------------ modes


def test_modes_are_mass_normalised_and_diagonalise_the_stiffness(model: ModalModel) -> None:
    Phi, M, K = model.mode_shapes, model.mass_matrix, model.stiffness_matrix
    np.testing.assert_allclose(Phi.T @ M @ Phi, np.eye(model.n_modes), atol=1e-12)
    # The eigensolver's K-orthogonality is limited by eps * sqrt(cond K) ~ 1e-16 * 1e5.
    scale = model.omega[-1] ** 2
    np.testing.assert_allclose(Phi.T @ K @ Phi, np.diag(model.omega**2), atol=1e-11 * scale)
    assert np.all(np.diff(model.omega) > 0)


def test_rigid_mode_is_the_exact_pure_rotation(model: ModalModel) -> None:
    inertia = model.params.total_inertia
    assert model.omega[0] == 0.0
    assert model.mode_shapes[0, 0] == 1.0 / math.sqrt(inertia)
    assert np.all(model.mode_shapes[1:, 0] == 0.0)
    assert model.modal_input[0] == 1.0 / math.sqrt(inertia)
    # Every flexible mode carries zero angular momentum: Phi_i^T M e_0 = 0.
    content = model.mode_shapes.T @ model.mass_matrix[:, 0]
    assert np.all(np.abs(content[1:]) <= 1e-13 * content[0])


def test_flexible_mode_signs_are_fixed_by_a_positive_tip(model: ModalModel) -> None:
    assert np.all(model.mode_shapes[-2, 1:] > 0.0)


@pytest.mark.parametrize("params", SPACECRAFT, ids=IDS)
def test_frequencies_converge_at_fourth_order(params: SpacecraftParams) -> None:
    """Hermite cubic elements: frequency error ~ h^4 (observed order > 3.5)."""
    exact = antisymmetric_frequencies_hz(params, 3)
    errors = {}
    for n_el in (4, 8):
        fem = build_modal_model(params, n_elements=n_el, n_modes=4).frequencies_hz[1:]
        errors[n_el] = fem / exact - 1.0
    assert np.all(errors[4] > 0) and np.all(errors[8] > 0)  # Rayleigh-Ritz: from above
    order = np.log2(errors[4] / errors[8])
    assert order[0] > 3.5, order


def test_fem_agrees_with_the_frequency_equation(model: ModalModel) -> None:
    """First six flexible modes within 1e-6 relative at the default mesh."""
    exact = antisymmetric_frequencies_hz(model.params, 6)
    assert model.n_elements == DEFAULT_N_ELEMENTS and model.n_modes == DEFAULT_N_MODES
    np.testing.assert_allclose(model.frequencies_hz[1:7], exact, rtol=1e-6, atol=0)


def test_fem_very_large_hub_gives_the_cantilever() -> None:
    system = HubBeamSystem.from_params(SpacecraftParams(hub_inertia=1e12))
    np.testing.assert_allclose(
        _fem_roots(system, DEFAULT_N_ELEMENTS, 6), cantilever_roots(6), rtol=1e-6
    )


def test_fem_zero_hub_zero_radius_gives_tan_equals_tanh() -> None:
    base = HubBeamSystem.from_params(DEFAULT_SPACECRAFT)
    system = HubBeamSystem(**{**base.__dict__, "hub_inertia": 0.0, "hub_radius": 0.0})
    np.testing.assert_allclose(
        _fem_roots(system, DEFAULT_N_ELEMENTS, 6), pinned_free_roots(6), rtol=1e-6
    )


@pytest.mark.parametrize("n_modes", [1, 3, 9])
def test_truncation_keeps_the_leading_modes(n_modes: int) -> None:
    """Any truncation, down to the rigid mode alone and up to every mode, returns the
    same leading modes (computed as an eigen-subset)."""
    full = build_modal_model(DEFAULT_SPACECRAFT, n_elements=4, n_modes=9)
    part = build_modal_model(DEFAULT_SPACECRAFT, n_elements=4, n_modes=n_modes)
    np.testing.assert_allclose(part.omega, full.omega[:n_modes], rtol=1e-12)
    np.testing.assert_allclose(part.mode_shapes, full.mode_shapes[:, :n_modes], atol=1e-10)


def test_state_space_is_eq_5(model: ModalModel) -> None:
    A, B = model.state_space()
    m = model.n_modes
    np.testing.assert_array_equal(A[:m, m:], np.eye(m))
    np.testing.assert_array_equal(A[m:, :m], -np.diag(model.omega**2))
    np.testing.assert_array_equal(B, np.concatenate([np.zeros(m), model.modal_input]))
    eigen = np.sort(np.linalg.eigvals(A).imag)
    np.testing.assert_allclose(eigen[m:], model.omega, atol=1e-9 * model.omega[-1])


# ------------------------------------------------------------------ read-outs


def test_energies_match_the_generalised_coordinates(model: ModalModel) -> None:
    eta, eta_dot = _random_state(model)
    q, q_dot = model.generalised(eta), model.generalised(eta_dot)
    M, K = model.mass_matrix, model.stiffness_matrix
    total = 0.5 * q_dot @ M @ q_dot + 0.5 * q @ K @ q
    # Same bound as Phi^T K Phi = Lambda above (~1e-11 omega_max^2): q^T K q of a state
    # with energy in the top modes is good to ~1e-11 relative.
    assert model.total_energy(eta, eta_dot) == pytest.approx(total, rel=1e-11)
    momentum = M[0] @ q_dot  # H = e_0^T M q_dot
    elastic = total - momentum**2 / (2.0 * model.params.total_inertia)
    assert model.elastic_energy(eta, eta_dot) == pytest.approx(elastic, rel=1e-10)


def test_readouts_are_vectorised_over_time(model: ModalModel) -> None:
    rng = np.random.default_rng(1)
    eta, eta_dot = rng.normal(size=(5, model.n_modes)), rng.normal(size=(5, model.n_modes))
    radii = np.array([model.params.hub_radius + 0.3])
    series = {
        "hub_angle": model.hub_angle(eta),
        "tip": model.tip_deflection(eta),
        "moment": model.root_bending_moment(eta),
        "energy": model.elastic_energy(eta, eta_dot),
        "field": model.modal_displacement_field(eta, radii)[:, 0],
    }
    for k in range(5):
        single = {
            "hub_angle": model.hub_angle(eta[k]),
            "tip": model.tip_deflection(eta[k]),
            "moment": model.root_bending_moment(eta[k]),
            "energy": model.elastic_energy(eta[k], eta_dot[k]),
            "field": model.modal_displacement_field(eta[k], radii)[0],
        }
        for name, value in single.items():
            assert series[name][k] == pytest.approx(value, rel=1e-14, abs=1e-300), name
    np.testing.assert_allclose(series["hub_angle"], model.generalised(eta)[:, 0], rtol=1e-14)


def test_displacement_field_interpolates_the_nodes(model: ModalModel) -> None:
    eta, _ = _random_state(model)
    q = model.generalised(eta)
    r, L = model.params.hub_radius, model.params.appendage_length
    nodes = r + np.arange(0, model.n_elements + 1) * model.element_length
    field = model.modal_displacement_field(eta, nodes)
    assert field[0] == 0.0  # clamped root
    np.testing.assert_allclose(field[1:], q[1::2], rtol=1e-12, atol=1e-15)
    assert model.modal_displacement_field(eta, [r + L])[0] == pytest.approx(
        model.tip_deflection(eta), rel=1e-12
    )


def test_displacement_field_converges_between_nodes() -> None:
    """Mode shapes at mid-element points of a coarse mesh approach a fine mesh's (h^4)."""
    params = DEFAULT_SPACECRAFT
    fine = build_modal_model(params, n_elements=64, n_modes=3)
    errors = []
    for n_el in (4, 8):
        coarse = build_modal_model(params, n_elements=n_el, n_modes=3)
        x = params.hub_radius + (np.arange(n_el) + 0.5) * coarse.element_length
        mode = np.array([0.0, 1.0, 0.0])
        diff = coarse.modal_displacement_field(mode, x) - fine.modal_displacement_field(mode, x)
        errors.append(np.abs(diff).max())
    assert math.log2(errors[0] / errors[1]) > 3.5


@pytest.mark.parametrize("params", SPACECRAFT, ids=IDS)
def test_root_bending_moment_matches_modal_equilibrium(params: SpacecraftParams) -> None:
    """In mode i the root moment must balance the inertial load: EI y''(0) =
    omega^2 [rho int s y ds + m_t L y(L)] (y physical, s from the root). The
    shape-function curvature converges to it as h^2."""

    def mismatch(n_el: int) -> np.ndarray:
        model = build_modal_model(params, n_elements=n_el, n_modes=4)
        r, L, h = params.hub_radius, params.appendage_length, model.element_length
        moment = np.zeros(2 * n_el + 2)
        for e in range(n_el):
            moment[2 * e : 2 * e + 4] += _element_moment(h, e * h)  # int s N ds
        Phi = model.mode_shapes[:, 1:]
        first_moment = Phi[0] * (r * L**2 / 2 + L**3 / 3) + moment[2:] @ Phi[1:]
        tip = (r + L) * Phi[0] + Phi[-2]
        balance = model.omega[1:] ** 2 * (
            params.linear_density * first_moment + params.tip_mass * L * tip
        )
        return model.root_bending_moment(np.eye(4)[1:]) / balance - 1.0

    coarse, fine = mismatch(40), mismatch(80)
    assert np.all(np.abs(fine) < 1e-4)
    assert np.all(np.log2(np.abs(coarse / fine)) > 1.8)


def test_initial_state_is_a_quiescent_rigid_rotation(model: ModalModel) -> None:
    eta, eta_dot = model.initial_state(0.3, -0.02)
    assert model.hub_angle(eta) == pytest.approx(0.3, rel=1e-15)
    assert model.hub_rate(eta_dot) == pytest.approx(-0.02, rel=1e-15)
    assert model.elastic_energy(eta, eta_dot) == 0.0
    assert model.tip_deflection(eta) == 0.0
    # Same as the M-orthogonal projection of the rigid rotation q = [0.3, 0, ...].
    q = np.zeros(model.mass_matrix.shape[0])
    q[0] = 0.3
    np.testing.assert_allclose(model.modal_coordinates(q), eta, atol=1e-14)
    rate = 0.5 * model.params.total_inertia * 0.02**2
    assert model.total_energy(eta, eta_dot) == pytest.approx(rate, rel=1e-14)


def test_model_arrays_are_read_only(model: ModalModel) -> None:
    with pytest.raises(ValueError):
        model.mode_shapes[0, 0] = 1.0


# ------------------------------------------------------------------ errors


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n_modes": 0}, "n_modes"),
        ({"n_elements": 0}, "n_elements"),
        ({"n_elements": 2, "n_modes": 6}, "n_modes"),
        ({"n_modes": 2.0}, "n_modes"),
    ],
)
def test_bad_sizes_are_refused(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ParameterError, match=field):
        build_modal_model(DEFAULT_SPACECRAFT, **kwargs)  # type: ignore[arg-type]


def test_bad_inputs_are_refused(model: ModalModel) -> None:
    with pytest.raises(ParameterError, match="SpacecraftParams"):
        build_modal_model({"hub_inertia": 10.0})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="radii"):
        model.modal_displacement_field(np.zeros(model.n_modes), [0.0])
    with pytest.raises(ParameterError, match="angle"):
        model.initial_state(float("nan"), 0.0)
    with pytest.raises(ParameterError, match="hub_inertia"):
        HubBeamSystem(-1.0, 0.5, 4, 2.0, 1.0, 20.0)


def test_tracking_an_accelerating_target_leaves_the_static_bending_energy():
    """Fig 6's plateau: once the slew tracks a target accelerating at a, the hub torque is
    I a for good and the appendages stay bent under it, E = 1/2 sum (V'_i I a / omega_i)^2
    (the paper: "potential strain energy ... to sustain tracking"). The modal plant's
    energy at the end of the 40 s Fig 6 run is that static value."""
    from spaceslew.sim.scenario import fig6_tracking
    from spaceslew.sim.simulate import run

    result = run(fig6_tracking(plant="modal"))
    params = result.metadata["total_inertia"], result.metadata["target"]["acceleration"]
    static = build_modal_model(DEFAULT_SPACECRAFT).static_elastic_energy(math.prod(params))
    assert result.series["elastic_energy"][-1] == pytest.approx(static, rel=1e-3)
    assert result.series["torque"][-1] == pytest.approx(math.prod(params), rel=1e-3)
