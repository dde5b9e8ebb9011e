"""The checked-in models/*.xml are the builders' output and compile to the same model."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from spaceslew.models import canonical as canonical_models

MODELS = Path(__file__).resolve().parent.parent / "models"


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
    assert text == canonical[name], f"models/{name} is stale: run scripts/generate_models.py"


@pytest.mark.parametrize("name", canonical_models.CANONICAL_FILES)
def test_xml_round_trip_compiles_to_the_spec_model(name: str) -> None:
    """Loaded with plain MjModel.from_xml_path, the file gives bit-identical arrays (body
    masses, inertias, joint stiffnesses, actuator gear and ranges, ...) and options."""
    spec = canonical_models.canonical_specs()[name]
    built, loaded = spec.compile(), mujoco.MjModel.from_xml_path(str(MODELS / name))
    expected, got = _arrays(built), _arrays(loaded)
    assert expected.keys() == got.keys()
    differ = [k for k in expected if not np.array_equal(expected[k], got[k])]
    assert not differ, differ
    for field in ("timestep", "integrator", "enableflags", "disableflags"):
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
