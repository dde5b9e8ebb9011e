"""Per-hinge spring stiffnesses (issue 17): frequencies, participation, fallback, provenance."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from spaceslew.errors import ParameterError
from spaceslew.models import hinge_fit, mjcf
from spaceslew.models.linearize import actuator_matrix, antisymmetric_basis, antisymmetric_modes
from spaceslew.models.linearize import mass_matrix as full_mass_matrix
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.reference.frequency_equation import antisymmetric_frequencies_hz
from spaceslew.reference.modal import build_modal_model

TIP_MASS = dataclasses.replace(DEFAULT_SPACECRAFT, tip_mass=0.5)
SPACECRAFTS = {"default": DEFAULT_SPACECRAFT, "tip_mass": TIP_MASS}
N = 10
MODES = 3


def _raw_chain(params: SpacecraftParams, n: int) -> mujoco.MjModel:
    """The compiled k = EI/h chain the calibrations start from."""
    return mjcf.spacecraft_model(params, n, calibration="none")


def _measured_errors(params: SpacecraftParams, model: mujoco.MjModel) -> tuple:
    """Relative errors of modes 1-3 of a compiled N-segment model, measured without
    hinge_fit: frequencies against the frequency equation, |V'| (hub_hinge entry of the
    M-normalised mode) against the modal model's modal_input."""
    omega, shapes = antisymmetric_modes(model, params.n_appendages, N)
    hub = model.jnt_dofadr[model.joint("hub_hinge").id]
    exact_hz = antisymmetric_frequencies_hz(params, MODES)
    modal_v = build_modal_model(params, n_modes=1 + MODES).modal_input[1:]
    frequency = omega[1 : 1 + MODES] / (2 * math.pi * exact_hz) - 1.0
    participation = np.abs(shapes[hub, 1 : 1 + MODES]) / np.abs(modal_v) - 1.0
    return frequency, participation


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_per_hinge_model_matches_three_modes_and_participation(name: str) -> None:
    """Issue 17's criterion: at N = 10 the compiled per-hinge model has modes 1-3 within
    0.01 % of the frequency equation and |V'| within 1 % of the modal model; the single
    factor misses both (so the checks can fail)."""
    params = SPACECRAFTS[name]
    frequency, participation = _measured_errors(
        params, mjcf.spacecraft_model(params, N, calibration="per-hinge")
    )
    assert np.all(np.abs(frequency) < 1e-4), frequency
    assert np.all(np.abs(participation) < 0.01), participation
    single_f, single_v = _measured_errors(
        params, mjcf.spacecraft_model(params, N, calibration="single-factor")
    )
    assert np.max(np.abs(single_f[1:])) > 1e-3 and np.max(np.abs(single_v)) > 0.01
    record = mjcf.spring_calibration(params, N)
    assert record.method == "per-hinge" and not record.fell_back, record.reason
    assert max(map(abs, record.frequency_error)) < hinge_fit.FREQUENCY_TOLERANCE


def test_fit_is_deterministic() -> None:
    first = hinge_fit.per_hinge_calibration(_raw_chain(TIP_MASS, N), TIP_MASS, N)
    second = hinge_fit.per_hinge_calibration(_raw_chain(TIP_MASS, N), TIP_MASS, N)
    assert first == second


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_stiffnesses_positive_and_smooth(name: str) -> None:
    stiffness = mjcf.hinge_stiffness(SPACECRAFTS[name], N)
    assert stiffness.shape == (N,) and np.all(np.isfinite(stiffness)) and np.all(stiffness > 0)
    assert np.max(np.abs(np.diff(np.log(stiffness)))) < 0.05  # < 5 % between neighbours


def _single_factor_stiffness(params: SpacecraftParams, n: int) -> float:
    beam = mjcf.spacecraft_beam(params)
    return mjcf.stiffness_calibration(params, n) * mjcf.spring_stiffness(beam, n)


@pytest.mark.parametrize(
    ("n", "kwargs", "reason"),
    [
        (4, {"n_modes": 5}, "need a chain of more than 5 springs"),
        (N, {"max_iterations": 0}, "not converged"),
        (4, {}, "V' error"),  # 4 segments: frequencies exact, |V'| off by > 1 %
    ],
)
def test_fallback_is_reported(n: int, kwargs: dict, reason: str) -> None:
    params = DEFAULT_SPACECRAFT
    record = hinge_fit.per_hinge_calibration(_raw_chain(params, n), params, n, **kwargs)
    assert record.method == "single-factor" and record.fell_back
    assert reason in record.reason
    assert record.stiffness == pytest.approx([_single_factor_stiffness(params, n)] * n, rel=1e-15)
    assert abs(record.frequency_error[0]) < 1e-10  # the single factor's mode 1 is exact


def test_the_model_says_when_it_fell_back() -> None:
    provenance = mjcf.calibration_of(mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 4))
    assert provenance is not None
    assert (provenance["requested"], provenance["method"]) == ("per-hinge", "single-factor")
    assert "V' error" in provenance["reason"] and provenance["n_segments"] == 4


def test_one_coefficient_is_the_single_factor() -> None:
    """One Legendre coefficient fitted to mode 1 from EI/h gives a uniform profile equal
    to c_N * EI/h (c_N computed independently from the compiled model's mode 1)."""
    params = DEFAULT_SPACECRAFT
    problem = hinge_fit.chain_problem(_raw_chain(params, N), params, N, 1)
    a, _, converged = hinge_fit.fit_coefficients(problem, np.zeros(1))
    assert converged
    expected = _single_factor_stiffness(params, N)
    assert hinge_fit.profile(problem, a) / expected - 1.0 == pytest.approx(np.zeros(N), abs=1e-12)


def test_analytic_jacobians_match_finite_differences() -> None:
    problem = hinge_fit.chain_problem(_raw_chain(TIP_MASS, 6), TIP_MASS, 6, MODES)
    stiffness = np.linspace(1.1, 0.8, 6) * problem.base_stiffness
    lam, shapes = hinge_fit.chain_modes(problem, stiffness)
    d_lam = hinge_fit.frequency_jacobian(problem, shapes)
    d_hub = hinge_fit.participation_jacobian(problem, lam, shapes)
    hub = int(np.argmax(problem.basis[:, 0]))
    for j in range(6):
        step = 1e-4 * stiffness[j]
        up, down = stiffness.copy(), stiffness.copy()
        up[j] += step
        down[j] -= step
        (lam_up, shapes_up), (lam_down, shapes_down) = (
            hinge_fit.chain_modes(problem, up),
            hinge_fit.chain_modes(problem, down),
        )
        fd_lam = (lam_up - lam_down)[1 : 1 + MODES] / (2 * step)
        fd_hub = (shapes_up[hub] - shapes_down[hub])[1 : 1 + MODES] / (2 * step)
        assert d_lam[:, j] == pytest.approx(fd_lam, rel=1e-6)
        assert d_hub[:, j] == pytest.approx(fd_hub, rel=1e-5, abs=1e-12)


def test_chain_participation_is_comparable_to_modal_input() -> None:
    """Reduced to the antisymmetric basis, the hub torque's input is e_0 (the wheel motor
    acts with gear -1 on a column holding -1 on the wheel) and column 0's mass is I_total:
    the same V = e_theta and M_tt as the modal model."""
    model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 4)
    basis = antisymmetric_basis(model, DEFAULT_SPACECRAFT.n_appendages, 4)
    reduced_input = basis.T @ actuator_matrix(model)[:, 0]
    assert reduced_input == pytest.approx(np.eye(5)[0], abs=1e-12)
    column_mass = basis[:, 0] @ full_mass_matrix(model) @ basis[:, 0]
    assert column_mass == pytest.approx(DEFAULT_SPACECRAFT.total_inertia, rel=1e-12)


def test_calibrations_and_bad_input() -> None:
    """Calibration "none" gives EI/h, "single-factor" c_N EI/h; a bad name or a
    stiffness list of the wrong length is refused with the rule."""
    n = 4
    beam = mjcf.spacecraft_beam(DEFAULT_SPACECRAFT)
    single = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, n, calibration="single-factor")
    assert single.jnt_stiffness[single.joint("app0_j0").id] == pytest.approx(
        _single_factor_stiffness(DEFAULT_SPACECRAFT, n), rel=1e-15
    )
    raw = _raw_chain(DEFAULT_SPACECRAFT, n)
    assert raw.jnt_stiffness[raw.joint("app3_j3").id] == mjcf.spring_stiffness(beam, n)
    with pytest.raises(ParameterError, match="calibration must be one of"):
        mjcf.spacecraft_spec(DEFAULT_SPACECRAFT, n, calibration="per_hinge")
    with pytest.raises(ParameterError, match="one value per spring"):
        mjcf.spacecraft_chain_spec(DEFAULT_SPACECRAFT, n, None, "RK4", [1.0] * (n - 1))


def test_per_hinge_spec_carries_the_fitted_stiffnesses_and_provenance() -> None:
    model = mjcf.spacecraft_model(TIP_MASS, N, calibration="per-hinge")
    fitted = mjcf.hinge_stiffness(TIP_MASS, N)
    for k in range(TIP_MASS.n_appendages):
        ids = [model.joint(f"app{k}_j{j}").id for j in range(N)]
        assert np.array_equal(model.jnt_stiffness[ids], fitted)
    provenance = mjcf.calibration_of(model)
    expected = {**mjcf.spring_calibration(TIP_MASS, N).provenance(), "n_segments": N}
    assert provenance == expected and provenance["method"] == "per-hinge"


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_mode_one_participation_exact_where_the_others_allow(name: str) -> None:
    """From N = 14 (both spacecraft) the fit holds mode 1's |V'| (98.7 % of the hub's
    flexible compliance) exact with modes 2-3 within the tolerance; at N = 10 it cannot,
    and holds mode 3 on the bound instead, mode 1 then off by a few 0.1 %; the default N
    lies between, mode 1 within 0.1 %."""
    params = SPACECRAFTS[name]
    fine = mjcf.spring_calibration(params, 14)
    assert abs(fine.participation_error[0]) < 1e-9, fine.reason
    assert max(map(abs, fine.participation_error)) <= hinge_fit.PARTICIPATION_TOLERANCE
    coarse = mjcf.spring_calibration(params, N)
    assert coarse.participation_error[2] == pytest.approx(-hinge_fit.PARTICIPATION_BOUND)
    assert 1e-4 < abs(coarse.participation_error[0]) < hinge_fit.PARTICIPATION_BOUND
    default = mjcf.spring_calibration(params, mjcf.DEFAULT_N_SEGMENTS)
    assert abs(default.participation_error[0]) < 1e-3, default.reason


def test_stiffness_scales_with_flexural_rigidity() -> None:
    """The exact frequencies scale as sqrt(EI) and V' not at all, so the fitted springs are
    EI times a fixed profile: mapping a dispersed EI onto the joints is a multiplication."""
    params = DEFAULT_SPACECRAFT
    stiffer = dataclasses.replace(params, flexural_rigidity=1.2 * params.flexural_rigidity)
    ratio = mjcf.hinge_stiffness(stiffer, N) / mjcf.hinge_stiffness(params, N)
    assert ratio == pytest.approx(np.full(N, 1.2), rel=1e-8)
