"""SpacecraftPhysics: accessors against MuJoCo's own quantities, conservation laws,
momentum exchange, and every model variant stepping cleanly."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from spaceslew.models import mjcf
from spaceslew.models.linearize import antisymmetric_modes, mode_qpos
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams

TIP_MASS = dataclasses.replace(DEFAULT_SPACECRAFT, tip_mass=0.5)
TIP = 0.01  # m, first-mode initial tip deflection


def _physics(n: int = 6, params=DEFAULT_SPACECRAFT) -> SpacecraftPhysics:
    return SpacecraftPhysics.from_params(params, n)


def _full_mass(physics: SpacecraftPhysics) -> np.ndarray:
    dense = np.zeros((physics.model.nv, physics.model.nv))
    mujoco.mj_fullM(physics.model.ptr, physics.data.ptr, dense)
    return dense


def _random_state(physics: SpacecraftPhysics, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    with physics.reset_context():
        physics.data.qpos[:] = 0.05 * rng.standard_normal(physics.model.nq)
        physics.data.qvel[:] = rng.standard_normal(physics.model.nv)


def _first_mode(physics: SpacecraftPhysics, tip: float = TIP) -> None:
    model = physics.model.ptr
    with physics.reset_context():
        physics.data.qpos[:] = mode_qpos(model, 4, physics.n_segments, 1, tip)


def _wheel_dof(physics: SpacecraftPhysics) -> int:
    return int(physics.model.ptr.joint("wheel_spin").dofadr[0])


# ----------------------------------------------------------------------------- accessors


def test_accessors_agree_with_mujoco() -> None:
    physics = _physics()
    _random_state(physics)
    qvel, M = physics.data.qvel.copy(), _full_mass(physics)
    momentum = M @ qvel  # generalised momenta; the hub hinge's is H about the axis
    assert physics.total_angular_momentum() == pytest.approx(momentum[0], rel=1e-12)
    assert physics.total_energy() == pytest.approx(float(np.sum(physics.data.energy)), rel=1e-12)
    assert physics.strain_energy() == pytest.approx(float(physics.data.energy[0]), rel=1e-12)
    kinetic = physics.total_energy() - physics.strain_energy()
    assert kinetic == pytest.approx(0.5 * qvel @ M @ qvel, rel=1e-12)
    wheel = _wheel_dof(physics)
    structure = momentum[0] - momentum[wheel]  # minus the wheel's J (theta_dot + psi_dot)
    assert physics.structure().angular_momentum[2] == pytest.approx(structure, rel=1e-12)
    assert physics.hub_angle() == physics.data.qpos[0]
    assert physics.hub_rate() == pytest.approx(qvel[0], rel=1e-14)
    assert physics.wheel_speed() == qvel[wheel]


def test_accessors_return_copies() -> None:
    physics = _physics()
    _random_state(physics)
    before = physics.data.qpos.copy()
    q = physics.generalised_coordinates()
    q[:] = 123.0
    physics.tip_deflections()[:] = 5.0
    assert np.array_equal(physics.data.qpos, before)
    assert isinstance(physics.hub_angle(), float) and isinstance(physics.hub_rate(), float)


def test_rigid_state_has_no_elastic_energy_or_deflection() -> None:
    physics = _physics()
    physics.set_rigid_state(1.2, 0.3)
    assert physics.hub_angle() == 1.2 and physics.hub_rate() == pytest.approx(0.3, rel=1e-14)
    assert physics.wheel_speed() == 0.0
    assert np.all(np.abs(physics.tip_deflections()) < 1e-15)
    kinetic = 0.5 * physics.total_inertia * 0.3**2
    assert abs(physics.elastic_energy()) < 1e-13 * kinetic
    assert physics.total_inertia == pytest.approx(DEFAULT_SPACECRAFT.total_inertia, rel=1e-13)


def test_first_mode_deflection_tip_and_energy() -> None:
    """A small first-mode deflection: every tip moves alike by the scaled amount, and a
    slow rigid spin on top adds no elastic energy (to relative order (rate/omega_1)^2:
    the spin's kinetic energy changes with the bent shape's inertia, at second order in
    the deflection, like the strain energy)."""
    physics = _physics(10)
    _first_mode(physics, tip=1e-5)
    assert physics.tip_deflections() == pytest.approx([1e-5] * 4, rel=1e-6)
    strain = physics.strain_energy()
    assert physics.elastic_energy() == pytest.approx(strain, rel=1e-12)  # at rest
    with physics.reset_context():
        physics.data.qpos[:] = mode_qpos(physics.model.ptr, 4, 10, 1, 1e-5)
        physics.data.qvel[0] = 0.01  # rad/s, everything turning rigidly; omega_1 = 6.3 rad/s
    assert physics.elastic_energy() == pytest.approx(strain, rel=1e-4)


# ----------------------------------------------------------------------------- conservation


def test_free_vibration_conserves_energy_and_momentum() -> None:
    """Default model, first-mode deflection, no torque, 10 s: energy drift <= 1e-4
    relative, total angular momentum within 1e-9 kg m^2/s of its initial zero."""
    physics = _physics(mjcf.DEFAULT_N_SEGMENTS)
    _first_mode(physics)
    e0, stride = physics.total_energy(), 100
    assert physics.total_angular_momentum() == pytest.approx(0.0, abs=1e-15)
    drift = momentum = 0.0
    while physics.time() < 10.0:
        physics.step(stride)
        drift = max(drift, abs(physics.total_energy() / e0 - 1.0))
        momentum = max(momentum, abs(physics.total_angular_momentum()))
    assert drift <= 1e-4 and momentum <= 1e-9, (drift, momentum)
    # The vibration is really the first mode: the hub swings at its frequency.
    omega, _ = antisymmetric_modes(physics.model.ptr, 4, physics.n_segments)
    period = 2 * np.pi / omega[1]
    assert physics.elastic_energy() == pytest.approx(e0, rel=1e-6)
    assert physics.time() / period > 9.0


def test_spinning_free_vibration_conserves_momentum() -> None:
    physics = _physics(10, TIP_MASS)
    with physics.reset_context():
        physics.data.qpos[:] = mode_qpos(physics.model.ptr, 4, 10, 1, 0.05)
        physics.data.qvel[0] = 0.3  # rad/s
        physics.data.qvel[_wheel_dof(physics)] = -40.0  # rad/s, wheel spinning
    h0, e0 = physics.total_angular_momentum(), physics.total_energy()
    assert abs(h0) > 1.0
    for _ in range(20):
        physics.step(50)
        assert physics.total_angular_momentum() == pytest.approx(h0, abs=1e-9)
    assert physics.total_energy() == pytest.approx(e0, rel=1e-6)


def test_wheel_torque_exchanges_momentum() -> None:
    """Under wheel torque from rest the total angular momentum stays zero while the
    structure gains exactly u t and the wheel -u t (the torque is clamped to u0)."""
    physics = _physics(mjcf.DEFAULT_N_SEGMENTS)
    u0 = DEFAULT_SPACECRAFT.max_torque
    wheel_inertia = physics.model.ptr.body("wheel").inertia[2]
    physics.set_control([2.0 * u0])  # clamped to u0 by ctrlrange
    for _ in range(10):
        physics.step(100)
        t = physics.time()
        assert abs(physics.structure().angular_momentum[2]) > 1e-3
        assert physics.structure().angular_momentum[2] == pytest.approx(u0 * t, rel=1e-9)
        wheel_momentum = wheel_inertia * (physics.hub_rate() + physics.wheel_speed())
        assert wheel_momentum == pytest.approx(-u0 * t, rel=1e-9)


def test_initial_acceleration_is_torque_over_total_inertia() -> None:
    """At t = 0 from rest: the rate of change of the structure's angular momentum is the
    hub torque u, so its rigid-body angular acceleration is u / I_total exactly; with the
    appendages held rigid the hub's own acceleration is u / I_total. The flexible hub's
    instantaneous acceleration is u / I_eff, I_hub < I_eff < I_total (the appendages'
    inertia is felt through the springs only as they deflect)."""
    u = 3.0
    params = DEFAULT_SPACECRAFT
    physics = _physics(mjcf.DEFAULT_N_SEGMENTS)
    physics.set_control([u])
    physics.forward()
    model, data = physics.model.ptr, physics.data.ptr
    rate_of_momentum = np.zeros(model.nv)
    mujoco.mj_mulM(model, data, rate_of_momentum, data.qacc)
    structure_rate = rate_of_momentum[0] - rate_of_momentum[_wheel_dof(physics)]
    assert structure_rate / physics.total_inertia == pytest.approx(
        u / params.total_inertia, rel=1e-12
    )
    rigid = [0, _wheel_dof(physics)]
    M = _full_mass(physics)[np.ix_(rigid, rigid)]
    hub_acc = np.linalg.solve(M, data.qfrc_actuator[rigid])[0]
    assert hub_acc == pytest.approx(u / params.total_inertia, rel=1e-12)
    effective = u / data.qacc[0]
    assert params.hub_inertia < effective < params.total_inertia


# ----------------------------------------------------------------------------- construction


def test_for_control_period_divides_the_period() -> None:
    physics = SpacecraftPhysics.for_control_period(DEFAULT_SPACECRAFT, 1e-3, 20)
    default = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 20).opt.timestep
    steps = 1e-3 / physics.timestep()
    assert steps == pytest.approx(round(steps), abs=1e-9) and physics.timestep() <= default
    assert physics.n_segments == 20


@pytest.mark.parametrize("params", [DEFAULT_SPACECRAFT, TIP_MASS], ids=["default", "tip_mass"])
@pytest.mark.parametrize("n", [2, 5, 10, 20, 40])
def test_every_variant_steps_2s_under_random_control(params, n: int) -> None:
    """Bounded random torque held over 10 ms periods for 2 s: no MuJoCo warning (the
    dm_control step raises on any), finite state, the hub really moved."""
    physics = SpacecraftPhysics.from_params(params, n)
    rng = np.random.default_rng(n)
    steps = max(1, round(0.01 / physics.timestep()))
    while physics.time() < 2.0:
        physics.set_control([rng.uniform(-1.0, 1.0) * params.max_torque])
        physics.step(steps)
    assert np.all(physics.data.warning.number == 0)
    assert np.all(np.isfinite(physics.data.qpos)) and np.all(np.isfinite(physics.data.qvel))
    assert abs(physics.structure().angular_momentum[2]) > 1e-3


@pytest.mark.parametrize("tip_mass", [0.0, 0.5])
def test_fast_elastic_energy_equals_the_body_by_body_sum(tip_mass: float) -> None:
    """The per-step path (MuJoCo energies and generalised momenta) and the body sums are
    two computations of one definition: they agree through a bang-bang slew."""
    physics = SpacecraftPhysics.for_control_period(SpacecraftParams(tip_mass=tip_mass), 1e-3, 10)
    with physics.reset_context():
        physics.set_rigid_state(-0.3, 0.0)
    peak = 0.0
    for k in range(2000):
        physics.set_control([5.0 if k < 1000 else -5.0])
        physics.step(round(1e-3 / physics.timestep()))
        fast, summed = physics.elastic_energy(), physics.elastic_energy_from_bodies()
        peak = max(peak, summed)
        assert fast == pytest.approx(summed, rel=1e-8, abs=1e-12 * peak)
    assert peak > 1e-3  # the slew did bend the appendages
