"""The wheel bearing's friction (Coulomb and viscous) on every plant.

Physics: the friction opposes the wheel's spin relative to the hub, is linear within the
speed one period of it stops (no chatter at zero speed), and acts between the wheel and
the hub: on each plant, single and batched, the wheel's angular momentum ``J_w (theta_dot
+ psi_dot)`` changes by exactly ``-sum (u_k + f_k) dt``, closing against the friction
impulse to 1e-9; MuJoCo and the modal reference agree within ``validate``'s limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, ActuatorParams, Hardware, wheel_spin_inertia
from spaceslew.sim.actuator import build_drive, friction_torque
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.batch_mujoco import BatchMujocoPlant
from spaceslew.sim.plants import ModalReferencePlant, MujocoPlant
from spaceslew.sim.simulate import run
from spaceslew.studies.validate import Thresholds, compare_runs, validation_cases

DT = 1e-3  # s
CRAFT = DEFAULT_SPACECRAFT
#: A small wheel's bearing: 5 mN*m dry, 1e-4 N*m*s/rad viscous (0.06 N*m at 600 rad/s).
FRICTION = ActuatorParams(
    coulomb_friction=5e-3, viscous_friction=1e-4, initial_wheel_speed=40.0, wheel_inertia=0.05
)
J_W = wheel_spin_inertia(CRAFT, FRICTION)


def _coefficients():
    return build_drive(FRICTION, CRAFT.max_torque, DT, J_W).coefficients


def test_friction_opposes_the_spin_and_is_linear_at_zero_speed() -> None:
    c = _coefficients()
    stop = FRICTION.coulomb_friction * DT / J_W  # rad/s, omega_c
    speeds = np.array([-50.0, -stop, -stop / 2, 0.0, stop / 4, stop, 3.0])
    f = friction_torque(c, speeds)
    coulomb = FRICTION.coulomb_friction * np.clip(speeds / stop, -1.0, 1.0)
    np.testing.assert_allclose(f, FRICTION.viscous_friction * speeds + coulomb, rtol=1e-15)
    assert f[3] == 0.0 and np.all(np.sign(f) == np.sign(speeds))
    # a slow wheel (on a fixed hub) is stopped by one period of friction, to the viscous
    # term's c_v dt / J_w of its speed, not reversed at full Coulomb torque (no chatter)
    slow = speeds[4]
    left = slow - f[4] * DT / J_W
    assert abs(left) == pytest.approx(FRICTION.viscous_friction * DT / J_W * slow, rel=1e-9)


def _balance(step, hub_rate, wheel_speed, commands) -> tuple[float, float]:
    """(|dH_w + sum (u + f) dt| / sum |f| dt, sum |f| dt) over ``commands``."""
    c = _coefficients()
    h0 = J_W * (hub_rate() + wheel_speed())
    impulse, friction = 0.0, 0.0
    drive = build_drive(FRICTION, CRAFT.max_torque, DT, J_W)
    for command in commands:
        u = drive.step(command, wheel_speed())  # the same drive, fed the plant's wheel
        f = friction_torque(c, wheel_speed())
        step(command)
        impulse += (u + f) * DT
        friction += abs(f) * DT
    change = J_W * (hub_rate() + wheel_speed()) - h0
    return abs(change + impulse) / friction, friction


COMMANDS = 3.0 * np.sin(np.arange(1500) * 0.01)  # N*m: the wheel passes zero speed


@pytest.mark.parametrize("kind", ["mujoco", "modal"])
def test_wheel_momentum_balance_closes_against_the_friction_impulse(kind: str) -> None:
    args = (CRAFT, Target(), -0.1, 0.0, DT)
    if kind == "mujoco":
        plant = MujocoPlant(*args, n_segments=3, actuator=FRICTION)
        wheel_speed = plant.physics.wheel_speed
    else:
        plant = ModalReferencePlant(*args, actuator=FRICTION)
        wheel_speed = plant.wheel_speed
    state = {"rate": plant.reset().rate}

    def step(command: float) -> None:
        state["rate"] = plant.step(command).rate

    error, friction = _balance(step, lambda: state["rate"], wheel_speed, COMMANDS)
    assert friction > 1e-3 and error < 1e-9, (error, friction)


@pytest.mark.parametrize("kind", ["mujoco", "modal"])
def test_batch_wheel_momentum_balance_closes_against_the_friction_impulse(kind: str) -> None:
    crafts, e0, zero = [CRAFT] * 2, np.array([-0.1, 0.2]), np.zeros(2)
    if kind == "mujoco":
        plant = BatchMujocoPlant(crafts, e0, zero, DT, 3, threads=1, actuator=FRICTION)
    else:
        plant = BatchModalPlant(crafts, e0, zero, DT, actuator=FRICTION)
    plant.reset()
    for run_index in range(2):

        def step(command: float) -> None:
            plant.step(np.full(2, command))

        error, friction = _balance(
            step, lambda i=run_index: plant.hub_state()[1][i],
            lambda i=run_index: plant.wheel_speed()[i], COMMANDS[:500],
        )  # fmt: skip
        assert friction > 1e-4 and error < 1e-9, (kind, run_index, error)
        plant.reset()


def test_too_much_viscous_friction_for_the_period_is_refused() -> None:
    sticky = ActuatorParams(viscous_friction=30.0, wheel_inertia=0.05)  # c dt / J = 0.6
    with pytest.raises(ParameterError, match="c_v dt / J_w = 0.6 must be < 0.5"):
        build_drive(sticky, CRAFT.max_torque, DT, 0.05)


def test_a_campaign_disperses_the_friction_and_refuses_an_unstable_corner() -> None:
    from spaceslew.studies.campaign_spec import spec_from_document

    document = {
        "campaign": {"samples": 4, "seed": 1, "plant": "modal"},
        "actuator": {"coulomb_friction": 5e-3, "viscous_friction": 1e-4, "wheel_inertia": 0.05},
        "dispersions": {
            "actuator.coulomb_friction": {"kind": "uniform", "relative": 0.5},
            "actuator.viscous_friction": {"kind": "uniform", "relative": 0.5},
        },
    }
    spec = spec_from_document(document)
    drawn = [spec.hardware_of(i, spec.draw(i)).actuator.coulomb_friction for i in range(4)]
    assert all(2.5e-3 <= f <= 7.5e-3 for f in drawn) and len(set(drawn)) == 4
    sticky = {**document["actuator"], "viscous_friction": 20.0}  # corners up to 30: c dt/J 0.6
    with pytest.raises(ParameterError, match="c_v dt / J_w"):
        spec_from_document({**document, "actuator": sticky})


def test_both_plants_agree_with_friction_within_validates_limits() -> None:
    hardware = Hardware(actuator=FRICTION)
    base = validation_cases()["fig4"].with_(hardware=hardware, n_segments=14)
    mujoco, reference = run(base.with_(plant="mujoco")), run(base.with_(plant="modal-rotating"))
    checks = compare_runs("fig4", mujoco, reference, Thresholds())
    assert all(check.passed for check in checks), checks
    assert not math.isclose(mujoco.wheel_speed[-1], 40.0)
