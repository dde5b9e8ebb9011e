"""The checked-in models/*.xml are the builders' output and compile to the same model."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from spaceslew.models import canonical as canonical_models
from spaceslew.models.canonical import MODEL_TEXT_RTOL, same_model_text

MODELS = Path(__file__).resolve().parent.parent / "models"
#: Arrays of the custom text fields (the spring fit's provenance, JSON): their lengths
#: follow the digits printed, which test_checked_in_file_is_the_builders_output compares.
TEXT_ARRAYS = frozenset({"text_size", "text_adr", "text_data", "_sizes", "names", "name_textadr"})


@pytest.fixture(scope="module")
def canonical() -> dict[str, str]:
    return canonical_models.canonical_xml()


def _arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every array of a compiled model (masses, inertias, stiffnesses, actuators, ...)."""
    out = {}
    for name in dir(model):
        value = getattr(model, name, None)
        if isinstance(value, np.ndarray):
            out[name] = value
    return out


@pytest.mark.parametrize("name", canonical_models.CANONICAL_FILES)
def test_checked_in_file_is_the_builders_output(name: str, canonical: dict[str, str]) -> None:
    text = (MODELS / name).read_text(encoding="utf-8")
    assert same_model_text(text, canonical[name]), (
        f"models/{name} is stale: run scripts/generate_models.py"
    )


def test_model_text_comparison_tells_a_changed_number_from_round_off() -> None:
    text = '<joint name="j0" stiffness="1.2345678901234" /><option timestep="0.001" />'
    assert same_model_text(text, text.replace("1.2345678901234", "1.2345678901301"))  # 5e-12
    assert not same_model_text(text, text.replace("1.2345678901234", "1.2345679"))  # 1e-8
    assert not same_model_text(text, text.replace('"j0"', '"j1"'))
    assert not same_model_text(text, text.replace("0.001", "0.002"))


@pytest.mark.parametrize("name", canonical_models.CANONICAL_FILES)
def test_xml_round_trip_compiles_to_the_spec_model(name: str) -> None:
    """Loaded with plain MjModel.from_xml_path, the file gives the same arrays (body
    masses, inertias, joint stiffnesses, actuator gear and ranges, ...) and options, to
    MODEL_TEXT_RTOL (the spring fit's last digits follow the BLAS build)."""
    spec = canonical_models.canonical_specs()[name]
    built, loaded = spec.compile(), mujoco.MjModel.from_xml_path(str(MODELS / name))
    expected, got = _arrays(built), _arrays(loaded)
    assert expected.keys() == got.keys()
    physical = [k for k in expected if k not in TEXT_ARRAYS]  # the provenance text: above
    differ = [
        k for k in physical if not np.allclose(expected[k], got[k], rtol=MODEL_TEXT_RTOL, atol=0)
    ]
    assert not differ, differ
    assert math.isclose(loaded.opt.timestep, built.opt.timestep, rel_tol=MODEL_TEXT_RTOL)
    for field in ("integrator", "enableflags", "disableflags"):
        assert getattr(loaded.opt, field) == getattr(built.opt, field), field
    assert loaded.body_mass.sum() > 0 and np.all(loaded.jnt_stiffness >= 0)


def test_plain_writer_would_lose_precision() -> None:
    """Why full_precision_xml exists: MjSpec.to_xml alone changes the stiffnesses and the
    timestep (6 significant digits), and drops an inertial whose ipos is unset."""
    spec = canonical_models.canonical_specs()["spacecraft.xml"]
    plain = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert not np.array_equal(plain.jnt_stiffness, spec.compile().jnt_stiffness)
    bare = mujoco.MjSpec()
    body = bare.worldbody.add_body(name="b", mass=2.0, inertia=[1.0, 1.0, 1.0])
    body.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE)
    assert "<inertial" not in bare.to_xml()
    body.ipos = [0.0, 0.0, 0.0]
    assert "<inertial" in bare.to_xml()
