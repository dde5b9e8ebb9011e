"""SpacecraftParams / R2P2Params: derived inertia, validation, TOML round trip."""

import math
from dataclasses import fields

import pytest

from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_R2P2, DEFAULT_SPACECRAFT, R2P2Params, SpacecraftParams


def test_default_total_inertia_is_hub_plus_rigid_rods():
    # I = I_hub + n * rho * ((r + L)^3 - r^3) / 3 = 10 + 4 * (2.5^3 - 0.5^3) / 3
    assert DEFAULT_SPACECRAFT.total_inertia == pytest.approx(30.666666666666668, rel=1e-15)


def test_tip_mass_adds_point_inertia_at_the_tip():
    with_tip = SpacecraftParams(tip_mass=0.5)
    added = with_tip.total_inertia - DEFAULT_SPACECRAFT.total_inertia
    assert added == pytest.approx(4 * 0.5 * 2.5**2, rel=1e-14)


def test_inertia_of_rods_matches_quadrature():
    p = SpacecraftParams(hub_radius=0.3, appendage_length=1.7, linear_density=2.3)
    n = 20000
    dx = p.appendage_length / n
    numeric = sum(p.linear_density * (p.hub_radius + (i + 0.5) * dx) ** 2 * dx for i in range(n))
    assert p.appendage_inertia == pytest.approx(numeric, rel=1e-8)


@pytest.mark.parametrize("cls", [SpacecraftParams, R2P2Params])
def test_toml_round_trip_is_exact(tmp_path, cls):
    original = cls()
    path = tmp_path / "p.toml"
    original.save_toml(path)
    assert cls.from_toml(path) == original


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("hub_inertia", 0.0, "must be > 0"),
        ("hub_radius", -1.0, "must be > 0"),
        ("flexural_rigidity", math.nan, "must be finite"),
        ("max_torque", math.inf, "must be finite"),
        ("linear_density", "1.0", "must be a real number"),
        ("tip_mass", -0.1, "must be >= 0"),
        ("n_appendages", 2.0, "must be an integer"),
        ("n_appendages", 0, "must be >= 1"),
        ("appendage_length", True, "must be a real number"),
    ],
)
def test_bad_values_name_field_value_and_rule(field, value, fragment):
    with pytest.raises(ParameterError) as info:
        SpacecraftParams(**{field: value})
    message = str(info.value)
    assert field in message and fragment in message and repr(value) in message


def test_zero_tip_mass_is_allowed():
    assert SpacecraftParams(tip_mass=0).tip_mass == 0.0


def test_unknown_toml_key_is_refused(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[spacecraft]\nhub_inertia = 10.0\nhub_mass = 3.0\n")
    with pytest.raises(ParameterError, match="unknown key.*hub_mass"):
        SpacecraftParams.from_toml(path)


def test_missing_file_and_missing_table_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        SpacecraftParams.from_toml(tmp_path / "nope.toml")
    path = tmp_path / "p.toml"
    path.write_text("[other]\nx = 1\n")
    with pytest.raises(ParameterError, match=r"no \[spacecraft\] table"):
        SpacecraftParams.from_toml(path)
    path.write_text("[spacecraft\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        SpacecraftParams.from_toml(path)


def test_partial_table_takes_defaults_for_the_rest(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[spacecraft]\ntip_mass = 0.25\n")
    loaded = SpacecraftParams.from_toml(path)
    assert loaded.tip_mass == 0.25
    assert loaded.hub_inertia == DEFAULT_SPACECRAFT.hub_inertia


def test_r2p2_body_b_mass_and_inertia():
    p = DEFAULT_R2P2
    rods = p.n_appendages_b * p.linear_density_b * p.appendage_length_b
    assert p.mass_b == pytest.approx(p.core_mass_b + rods)
    tip = p.core_radius_b + p.appendage_length_b
    beam = p.linear_density_b * (tip**3 - p.core_radius_b**3) / 3
    assert p.inertia_b == pytest.approx(p.core_inertia_b + p.n_appendages_b * beam)
    assert {f.name for f in fields(R2P2Params)} >= {"arm_a", "arm_b", "max_force_y"}
