"""The closed-form frequency equation: literature roots, analytic limits, physics."""

from __future__ import annotations

import numpy as np
import pytest

from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.reference.frequency_equation import (
    antisymmetric_frequencies_hz,
    antisymmetric_roots,
    cantilever_roots,
    frequency_function,
    pinned_free_roots,
)
from spaceslew.reference.modal import HubBeamSystem

# Published beta*L of the uniform beam (Blevins, Formulas for Natural Frequency and Mode
# Shape, table 8-1): clamped-free and pinned-free.
CLAMPED_FREE = [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839]
PINNED_FREE = [3.92660231, 7.06858275, 10.21017612, 13.35176878]


def _system(**changes: float) -> HubBeamSystem:
    base = HubBeamSystem.from_params(DEFAULT_SPACECRAFT)
    values = {**base.__dict__, **changes}
    return HubBeamSystem(**values)


def test_cantilever_roots_match_the_literature() -> None:
    np.testing.assert_allclose(cantilever_roots(5), CLAMPED_FREE, rtol=1e-8)


def test_pinned_free_roots_match_the_literature() -> None:
    roots = pinned_free_roots(4)
    np.testing.assert_allclose(roots, PINNED_FREE, rtol=1e-8)
    np.testing.assert_allclose(np.tan(roots), np.tanh(roots), rtol=1e-9)


@pytest.mark.parametrize("hub_radius", [0.0, 0.5])
def test_very_large_hub_gives_the_cantilever(hub_radius: float) -> None:
    system = _system(hub_inertia=1e12, hub_radius=hub_radius)
    np.testing.assert_allclose(antisymmetric_roots(system, 6), cantilever_roots(6), rtol=1e-6)


def test_zero_hub_zero_radius_gives_tan_equals_tanh() -> None:
    system = _system(hub_inertia=0.0, hub_radius=0.0)
    np.testing.assert_allclose(antisymmetric_roots(system, 6), pinned_free_roots(6), rtol=1e-12)


@pytest.mark.parametrize("tip_mass", [0.0, 0.5])
def test_small_lambda_limit_is_the_rigid_inertia(tip_mass: float) -> None:
    """Step 7: F = 2 lam^3 I_total / (rho L^3) + O(lam^7), G = F / cosh."""
    params = SpacecraftParams(tip_mass=tip_mass)
    lam = 1e-2
    scale = params.linear_density * params.appendage_length**3
    expected = 2.0 * lam**3 * params.total_inertia / scale / np.cosh(lam)
    assert frequency_function(params, lam) == pytest.approx(expected, rel=1e-6)


def test_frequencies_fall_with_hub_inertia_and_interlace_with_the_cantilever() -> None:
    """More inertia lowers every frequency; freeing the hub (one fewer constraint than
    the cantilever) puts flexible root k between cantilever roots k and k+1."""
    clamped = cantilever_roots(6)
    previous = None
    for hub_inertia in [0.0, 1.0, 10.0, 100.0, 1e4]:
        roots = antisymmetric_roots(_system(hub_inertia=hub_inertia), 5)
        assert np.all(roots > clamped[:5]) and np.all(roots < clamped[1:6])
        if previous is not None:
            assert np.all(roots < previous)
        previous = roots


def test_tip_mass_lowers_the_frequencies() -> None:
    bare = antisymmetric_frequencies_hz(DEFAULT_SPACECRAFT, 6)
    loaded = antisymmetric_frequencies_hz(SpacecraftParams(tip_mass=0.5), 6)
    assert np.all(loaded < bare)


def test_default_spacecraft_first_mode_is_about_one_hertz() -> None:
    """The issue documents the default spacecraft's first antisymmetric mode as ~1.0 Hz."""
    assert antisymmetric_frequencies_hz(DEFAULT_SPACECRAFT, 1)[0] == pytest.approx(1.0, rel=1e-2)


def test_frequency_scales_with_sqrt_rigidity_over_density() -> None:
    """lam depends only on J, a, e and n, so 4x the rigidity doubles every frequency."""
    base = antisymmetric_frequencies_hz(DEFAULT_SPACECRAFT, 4)
    stiff = SpacecraftParams(flexural_rigidity=4.0 * DEFAULT_SPACECRAFT.flexural_rigidity)
    np.testing.assert_allclose(antisymmetric_frequencies_hz(stiff, 4), 2.0 * base, rtol=1e-12)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ParameterError, match="n_roots"):
        antisymmetric_roots(DEFAULT_SPACECRAFT, 0)
    with pytest.raises(ParameterError, match="hub_radius"):
        _system(hub_radius=-0.1)
    with pytest.raises(ParameterError, match="n"):
        cantilever_roots(0)
