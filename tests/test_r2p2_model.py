"""The MuJoCo R2P2 model: structure, rigid linearisation against the derived equations
of motion (eq 49), conservation, random-control stepping, bad input."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from spaceslew.errors import ParameterError, TimestepError
from spaceslew.models import two_body
from spaceslew.models.linearize import actuator_matrix, highest_frequency, mass_matrix
from spaceslew.models.physics import R2P2Physics, rigid_inertia_z, subtree_ids
from spaceslew.models.timestep import max_accepted_timestep
from spaceslew.params import DEFAULT_R2P2, DEFAULT_SPACECRAFT, R2P2Params
from spaceslew.reference import two_body as r2p2_dynamics
from spaceslew.reference.two_body import INPUTS as R2P2_INPUTS

N = 4  # segments per appendage in the fast tests


def _dof(model: mujoco.MjModel, joint: str) -> int:
    return int(model.jnt_dofadr[model.joint(joint).id])


def r2p2_rigid_acceleration_map(model: mujoco.MjModel) -> np.ndarray:
    """The MuJoCo R2P2's map ``(F_y, U_A, U_B) -> (theta_B_dd, phi_dd, Y_dd)`` at rest.

    Body B is made rigid by freezing its appendage joints (their rows and columns are
    dropped from ``M``: zero appendage acceleration), so the rigid DOFs obey
    ``M_rr q_dd_r = B_r u``. Then ``theta_B = theta_A + phi``.
    """
    flexible = {
        int(model.jnt_dofadr[j])
        for j in range(model.njnt)
        if model.joint(j).name.startswith("app")
    }
    rigid = [d for d in range(model.nv) if d not in flexible]
    mass = mass_matrix(model)[np.ix_(rigid, rigid)]
    columns = [model.actuator(name).id for name in R2P2_INPUTS]
    forcing = actuator_matrix(model)[np.ix_(rigid, columns)]
    qacc = np.linalg.solve(mass, forcing)
    row = {d: i for i, d in enumerate(rigid)}
    theta_a, phi, lateral = (row[_dof(model, n)] for n in ("a_theta", "gimbal_phi", "gimbal_y"))
    return np.vstack([qacc[theta_a] + qacc[phi], qacc[phi], qacc[lateral]])


#: A second, deliberately lopsided system (long arms, light A) for the map test.
LOPSIDED = dataclasses.replace(
    DEFAULT_R2P2, mass_a=50.0, inertia_a=8.0, arm_a=2.5, arm_b=1.7, core_mass_b=70.0
)


def _carriage(model: mujoco.MjModel) -> tuple[float, float]:
    body = model.body("gimbal")
    return float(body.mass[0]), float(body.inertia[2])


@pytest.mark.parametrize("params", [DEFAULT_R2P2, LOPSIDED], ids=["default", "lopsided"])
def test_rigid_linearisation_matches_derived_equations(params: R2P2Params) -> None:
    """MuJoCo's M(q0)^-1 B (appendage joints frozen) equals r2p2_dynamics' map to 1e-6
    relative, entry by entry (zero entries: absolute to 1e-6 of the largest)."""
    model = two_body.r2p2_model(params, N)
    mass, inertia = _carriage(model)
    expected = r2p2_dynamics.rigid_acceleration_map(params, mass, inertia)
    measured = r2p2_rigid_acceleration_map(model)
    scale = np.abs(expected).max()
    assert np.all(np.abs(measured - expected) <= 1e-6 * np.maximum(np.abs(expected), scale * 1e-6))
    # The carriage is negligible: the map without it is within 1e-6 of the largest entry.
    assert np.abs(measured - r2p2_dynamics.rigid_acceleration_map(params)).max() < 1e-6 * scale


def test_mass_properties_and_actuators() -> None:
    params = DEFAULT_R2P2
    model = two_body.r2p2_model(params, N)
    body_a, wheel = model.body("body_a").id, model.body("wheel_a").id
    assert model.body_mass[[body_a, wheel]].sum() == pytest.approx(params.mass_a, rel=1e-15)
    assert model.body_inertia[body_a][2] == params.inertia_a
    b = subtree_ids(model, model.body("body_b").id)
    assert model.body_mass[b].sum() == pytest.approx(params.mass_b, rel=1e-14)
    centroid = np.array([params.arm_a + params.arm_b, 0.0, 0.0])
    assert rigid_inertia_z(model, b, centroid) == pytest.approx(params.inertia_b, rel=1e-13)
    limits = {"U_A": params.max_torque_a, "U_B": params.max_torque_b, "F_y": params.max_force_y}
    for name, limit in limits.items():
        assert list(model.actuator(name).ctrlrange) == [-limit, limit]
        assert model.actuator_ctrllimited[model.actuator(name).id]
    B = actuator_matrix(model)
    dof = {n: model.joint(n).dofadr[0] for n in ("wheel_a_spin", "gimbal_y", "gimbal_phi")}
    assert B[dof["wheel_a_spin"], model.actuator("U_A").id] == -1.0  # wheel gets -U_A
    assert B[dof["gimbal_y"], model.actuator("F_y").id] == 1.0
    assert B[dof["gimbal_phi"], model.actuator("U_B").id] == 1.0
    assert np.count_nonzero(B) == 3
    stiffness = params.flexural_rigidity_b * N / params.appendage_length_b
    springs = model.jnt_stiffness[model.jnt_stiffness > 0]
    assert len(springs) == 2 * N and np.all(springs == pytest.approx(stiffness, rel=1e-15))


def test_geometry_appendages_along_b_y() -> None:
    params = DEFAULT_R2P2
    model = two_body.r2p2_model(params, N)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    centroid = np.array([params.arm_a + params.arm_b, 0.0, 0.0])
    assert data.xpos[model.body("body_b").id] == pytest.approx(centroid)
    anchor = data.xanchor[model.joint("gimbal_phi").id]
    assert anchor == pytest.approx([params.arm_a, 0.0, 0.0])
    reach = params.core_radius_b + params.appendage_length_b
    for k, sign in enumerate((1.0, -1.0)):
        tip = data.site_xpos[model.site(f"app{k}_tip").id]
        assert tip == pytest.approx(centroid + [0.0, sign * reach, 0.0], abs=1e-14)


def test_physics_accessors() -> None:
    physics = R2P2Physics.from_params(DEFAULT_R2P2, N)
    rng = np.random.default_rng(1)
    with physics.reset_context():
        physics.data.qpos[:] = 0.1 * rng.standard_normal(physics.model.nq)
        physics.data.qvel[:] = rng.standard_normal(physics.model.nv)
    q, v = physics.data.qpos, physics.data.qvel
    named = physics.named.data
    assert physics.theta_a() == q[2] and physics.rate_a() == v[2]
    assert (
        physics.phi() == named.qpos["gimbal_phi"] and physics.lateral_y() == named.qpos["gimbal_y"]
    )
    assert physics.phi_rate() == named.qvel["gimbal_phi"]
    assert physics.lateral_y_rate() == named.qvel["gimbal_y"]
    assert physics.rate_b() == pytest.approx(v[2] + named.qvel["gimbal_phi"], rel=1e-13)
    w, x, y, z = named.sensordata["b_quat"]
    assert 2.0 * np.arctan2(z, w) == pytest.approx(physics.theta_b(), abs=1e-12)
    assert physics.wheel_a_speed() == named.qvel["wheel_a_spin"]
    assert physics.total_energy() == pytest.approx(float(np.sum(physics.data.energy)), rel=1e-12)
    dense = np.zeros((physics.model.nv,) * 2)
    mujoco.mj_fullM(physics.model.ptr, physics.data.ptr, dense)
    p = dense @ v  # generalised momenta: P_x, P_y, H about A's centroid, ...
    assert physics.total_linear_momentum() == pytest.approx(p[:2], rel=1e-12)
    about_origin = p[2] + q[0] * p[1] - q[1] * p[0]
    assert physics.total_angular_momentum() == pytest.approx(about_origin, rel=1e-12)
    assert physics.inertia_b == pytest.approx(DEFAULT_R2P2.inertia_b, rel=1e-13)


def test_elastic_energy_zero_for_rigid_motion_of_b() -> None:
    physics = R2P2Physics.from_params(DEFAULT_R2P2, N)
    with physics.reset_context():
        physics.named.data.qvel["a_x"] = 0.3
        physics.named.data.qvel["a_theta"] = 0.2
        physics.named.data.qvel["gimbal_phi"] = -0.5
        physics.named.data.qvel["gimbal_y"] = 0.1
    kinetic = physics.total_energy()
    assert kinetic > 1.0 and abs(physics.elastic_energy()) < 1e-12 * kinetic
    with physics.reset_context():
        physics.named.data.qpos["app0_j0"] = 0.01
    assert physics.elastic_energy() == pytest.approx(physics.strain_energy(), rel=1e-12)


def test_free_motion_conserves_momentum_and_energy() -> None:
    """Both bodies tumbling and drifting, no input, 1 s: linear and angular momentum to
    1e-9, energy to 1e-8 relative, while the rotation bends B's appendages."""
    physics = R2P2Physics.from_params(DEFAULT_R2P2, N)
    rates = {"a_x": 0.3, "a_y": -0.2, "a_theta": 0.2, "gimbal_phi": -0.4, "gimbal_y": 0.1}
    with physics.reset_context():
        for joint, rate in rates.items():
            physics.named.data.qvel[joint] = rate
        physics.named.data.qvel["wheel_a_spin"] = 5.0
    p0, h0, e0 = (
        physics.total_linear_momentum(),
        physics.total_angular_momentum(),
        physics.total_energy(),
    )
    physics.step(round(1.0 / physics.timestep()))
    assert physics.total_linear_momentum() == pytest.approx(p0, abs=1e-9)
    assert physics.total_angular_momentum() == pytest.approx(h0, abs=1e-9)
    assert physics.total_energy() == pytest.approx(e0, rel=1e-8)
    assert physics.elastic_energy() > 1e-6 * e0  # the appendages did bend


def test_default_model_steps_2s_under_random_control() -> None:
    physics = R2P2Physics.from_params()
    limits = physics.model.actuator_ctrlrange[:, 1]
    rng = np.random.default_rng(3)
    steps = max(1, round(0.01 / physics.timestep()))
    while physics.time() < 2.0:
        physics.set_control(rng.uniform(-1.0, 1.0, size=physics.model.nu) * limits)
        physics.step(steps)
    assert np.all(physics.data.warning.number == 0)
    assert np.all(np.isfinite(physics.data.qpos))
    assert physics.total_linear_momentum() == pytest.approx([0.0, 0.0], abs=1e-9)


def test_bad_input() -> None:
    with pytest.raises(ParameterError, match="n_appendages_b"):
        two_body.r2p2_spec(dataclasses.replace(DEFAULT_R2P2, n_appendages_b=1), N)
    with pytest.raises(ParameterError, match="R2P2Params"):
        two_body.r2p2_spec(DEFAULT_SPACECRAFT, N)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="n_segments"):
        two_body.r2p2_spec(DEFAULT_R2P2, 0)
    omega_max = highest_frequency(two_body.r2p2_model(DEFAULT_R2P2, N))
    with pytest.raises(TimestepError, match="above the stable limit"):
        two_body.r2p2_spec(DEFAULT_R2P2, N, timestep=1.1 * max_accepted_timestep(omega_max, "RK4"))
    with pytest.raises(ParameterError, match="mass_a"):
        dataclasses.replace(DEFAULT_R2P2, mass_a=0.0)
