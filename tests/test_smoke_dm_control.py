"""The pinned mujoco / dm-control pair works: a dm_control Physics from the checked-in
model loads, resets and steps, and the named accessors read it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from dm_control import mujoco as dm_mujoco

from spaceslew.models.physics import SpacecraftPhysics

MODEL = Path(__file__).resolve().parent.parent / "models" / "spacecraft.xml"


def test_dm_control_physics_steps_the_checked_in_model() -> None:
    physics = dm_mujoco.Physics.from_xml_path(str(MODEL))
    physics.legacy_step = True  # set by dm_control's Environment; needed standalone
    with physics.reset_context():
        physics.named.data.qvel["hub_hinge"] = 0.1
    physics.set_control([1.0])
    physics.step(10)
    assert physics.time() > 0.0
    assert physics.named.data.sensordata["hub_gyro"][2] > 0.1
    assert np.all(physics.data.warning.number == 0)


def test_spacecraft_physics_from_the_checked_in_model() -> None:
    physics = SpacecraftPhysics.from_xml_path(str(MODEL))
    physics.set_control([2.0])
    physics.step(20)
    assert physics.hub_rate() > 0.0 and physics.wheel_speed() < 0.0
    assert physics.tip_deflections().shape == (4,)
