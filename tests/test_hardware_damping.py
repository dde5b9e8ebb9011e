"""Structural damping ([structure] damping_ratio) in the modal and MuJoCo plants.

Physics: a free mode-1 decay follows e^(-zeta omega t); the chain's modal tendons give
every flexible mode exactly its zeta_i, and modes 1-3 decay at it on the single and the
batch MuJoCo plants; the damped RK4 timestep keeps every damped eigenvalue inside the
region; the ideal structure is bypassed (bit-identical results).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.errors import ParameterError, TimestepError
from spaceslew.models import mjcf
from spaceslew.models.damping import (
    chain_damping_ratios,
    damped_eigenvalues,
    damping_matrix,
    stable_frequency,
)
from spaceslew.models.linearize import (
    antisymmetric_modes,
    highest_frequency,
    mass_matrix,
    mode_qpos,
)
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.models.timestep import TIMESTEP_SAFETY
from spaceslew.params import DEFAULT_SPACECRAFT, Hardware, StructureParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.reference.rk4 import RK4_LEFT_HALF_DISC, RK4_STABILITY_LIMIT, rk4_ray_limit
from spaceslew.reference.rotating import RotatingModalPlant, build_rotating_model
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.batch_mujoco import BatchMujocoPlant
from spaceslew.sim.plants import ModalReferencePlant
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run

ZETA = 0.005
DAMPED = StructureParams(damping_ratio=(ZETA,))
LIST = (0.005, 0.01, 0.02)  # zeta of modes 1, 2, 3 and after
DECAY_S = 10.0  # s, the free decays of modes 1-3
IDEAL = StructureParams()  # explicitly passed: must be bypassed exactly
SAMPLE_S = 1e-3


def _rk4(z: np.ndarray) -> np.ndarray:
    return np.asarray(1.0 + z + z**2 / 2.0 + z**3 / 6.0 + z**4 / 24.0)


def decay_rate(t: np.ndarray, x: np.ndarray) -> float:
    """1/s, the log-linear decay rate of the peaks of |x| (parabolically interpolated)."""
    y = np.abs(x)
    i = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] > y[2:])) + 1
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2)
    times, peaks = t[i] + shift * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * shift
    return float(-np.polyfit(times, np.log(peaks), 1)[0])


# ------------------------------------------------------------------ the modal plants


@pytest.mark.parametrize("method", ["zoh", "rk4"])
def test_modal_mode1_free_decay_follows_exp_zeta_omega_t(method: str) -> None:
    model = build_modal_model(DEFAULT_SPACECRAFT)
    plant = ModalPlant(model, SAMPLE_S, method, DAMPED)
    plant._zu[1] = 1e-2  # noqa: SLF001 (eta_1 alone: a free decay of mode 1)
    n = 10_000  # 10 s, 10 periods
    tip, energy = np.empty(n), np.empty(n)
    for k in range(n):
        tip[k], energy[k] = plant.tip_deflection, plant.elastic_energy
        plant.step(0.0)
    expected = ZETA * float(model.omega[1])
    assert decay_rate(np.arange(n) * SAMPLE_S, tip) == pytest.approx(expected, rel=0.02)
    assert decay_rate(np.arange(n) * SAMPLE_S, tip) == pytest.approx(expected, rel=1e-6)
    assert np.all(np.diff(energy) <= 0.0)  # dE/dt = -2 zeta omega eta_dot^2
    assert energy[-1] / energy[0] == pytest.approx(math.exp(-2 * expected * (n - 1) * 1e-3), 0.02)


def test_rotating_plant_damped_keeps_momentum_and_decays_like_the_linear_one() -> None:
    rotating = build_rotating_model(DEFAULT_SPACECRAFT)
    dt = 1e-3  # omega_max dt = 0.33
    plant = RotatingModalPlant(rotating, dt, DAMPED)
    eta = np.zeros(rotating.n_modes)
    eta[1] = 1e-2
    plant.set_state(eta, np.zeros_like(eta))
    momentum = plant.angular_momentum
    tip = np.empty(10_000)  # 10 s
    for k in range(tip.size):
        tip[k] = plant.tip_deflection
        plant.step(0.0)
    assert plant.angular_momentum == pytest.approx(momentum, abs=1e-15)  # H_dot = u = 0
    rate = decay_rate(np.arange(tip.size) * dt, tip)
    assert rate == pytest.approx(ZETA * float(rotating.base.omega[1]), rel=0.02)


def test_damped_rk4_step_is_refused_where_it_is_unstable() -> None:
    model = build_modal_model(DEFAULT_SPACECRAFT)
    dt = 2.7 / float(model.omega[-1])  # inside the undamped limit 2 sqrt(2) ...
    ModalPlant(model, dt, "rk4")
    with pytest.raises(TimestepError, match="unstable for the damped modes"):
        ModalPlant(model, dt, "rk4", StructureParams(damping_ratio=(0.5,)))  # ... not damped


def test_rk4_left_half_disc_lies_in_the_stability_region() -> None:
    angle = np.linspace(math.pi / 2, math.pi, 721)[:, None]
    radius = np.linspace(0.0, 1.0, 2001)[None, :]
    inside = np.abs(_rk4(RK4_LEFT_HALF_DISC * radius * np.exp(1j * angle)))
    assert np.all(inside <= 1.0 + 1e-12)
    beyond = np.abs(_rk4(1.001 * 2.61559 * np.exp(1j * angle)))
    assert np.any(beyond > 1.0)  # and it is the largest (to 0.1 %)


def test_batch_modal_plant_steps_like_the_single_run_plant_when_damped() -> None:
    plant = ModalReferencePlant(DEFAULT_SPACECRAFT, Target(), -0.2, 0.0, 1e-3, structure=DAMPED)
    crafts = [DEFAULT_SPACECRAFT, DEFAULT_SPACECRAFT]
    batch = BatchModalPlant(crafts, np.full(2, -0.2), np.zeros(2), 1e-3, structure=[DAMPED, IDEAL])
    plant.reset()
    for k in range(500):
        single = plant.step(0.5 * math.sin(k * 1e-2))
        angle, _ = batch.step(np.full(2, 0.5 * math.sin(k * 1e-2)))
    assert angle[0] == pytest.approx(single.angle, rel=1e-12)
    assert angle[1] != angle[0]  # the undamped run differs
    with pytest.raises(ParameterError, match="one entry per run"):
        BatchModalPlant(crafts, np.zeros(2), np.zeros(2), 1e-3, structure=[DAMPED])


# ------------------------------------------------------------------ the MuJoCo chain


def test_mujoco_integrators_treat_joint_damping_as_the_timestep_rule_assumes() -> None:
    """RK4: explicit (its polynomial of the damped system); Euler: implicit damping."""
    stiffness, inertia, damper, h = 100.0, 2.0, 4.0, 0.05
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body()
    body.add_joint(type=mjcf.HINGE, axis=[0, 0, 1], stiffness=[stiffness, 0, 0])
    body.joints[0].damping = [damper, 0.0, 0.0]
    mjcf.set_inertial(body, 1.0, [0.0, 0.0, 0.0], [1.0, 1.0, inertia])
    A = np.array([[0.0, 1.0], [-stiffness / inertia, -damper / inertia]]) * h
    rk4 = np.eye(2) + A + A @ A / 2 + A @ A @ A / 6 + A @ A @ A @ A / 24
    a = 1.0 / (1.0 + h * damper / inertia)  # (M + h C) qacc = f, then q += h v
    w2h = h * stiffness / inertia
    euler = np.array([[1.0 - h * w2h * a, h * a], [-w2h * a, a]])
    for integrator, expected in (("RK4", rk4), ("Euler", euler), ("implicitfast", euler)):
        spec.option.timestep, spec.option.integrator = h, mjcf.INTEGRATORS[integrator]
        model = spec.compile()
        data = mujoco.MjData(model)
        step = np.zeros((2, 2))
        for column, state in enumerate(np.eye(2)):
            data.qpos[0], data.qvel[0], data.time = *state, 0.0
            mujoco.mj_forward(model, data)
            mujoco.mj_step(model, data)
            step[:, column] = data.qpos[0], data.qvel[0]
        np.testing.assert_allclose(step, expected, atol=1e-14)


def test_mujoco_integrators_treat_tendon_damping_as_the_timestep_rule_assumes() -> None:
    """A fixed tendon's damping is explicit in RK4 and in Euler (implicit in joint
    damping only): RK4's polynomial of the damped system, and semi-implicit Euler."""
    stiffness, inertia, damper, coef, h = 100.0, 2.0, 1.0, 2.0, 0.05
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body()
    body.add_joint(name="j", type=mjcf.HINGE, axis=[0, 0, 1], stiffness=[stiffness, 0, 0])
    tendon = spec.add_tendon(name="t")
    tendon.damping = [damper, 0.0, 0.0]
    tendon.wrap_joint("j", coef)
    mjcf.set_inertial(body, 1.0, [0.0, 0.0, 0.0], [1.0, 1.0, inertia])
    c = damper * coef**2  # C = J^T d J
    A = np.array([[0.0, 1.0], [-stiffness / inertia, -c / inertia]]) * h
    rk4 = np.eye(2) + A + A @ A / 2 + A @ A @ A / 6 + A @ A @ A @ A / 24
    w2h, ch = h * stiffness / inertia, h * c / inertia  # v += h a(x, v), then x += h v
    euler = np.array([[1.0 - h * w2h, h * (1.0 - ch)], [-w2h, 1.0 - ch]])
    for integrator, expected in (("RK4", rk4), ("Euler", euler)):
        spec.option.timestep, spec.option.integrator = h, mjcf.INTEGRATORS[integrator]
        model = spec.compile()
        data = mujoco.MjData(model)
        step = np.zeros((2, 2))
        for column, state in enumerate(np.eye(2)):
            data.qpos[0], data.qvel[0], data.time = *state, 0.0
            mujoco.mj_forward(model, data)
            mujoco.mj_step(model, data)
            step[:, column] = data.qpos[0], data.qvel[0]
        np.testing.assert_allclose(step, expected, atol=1e-14)


@pytest.mark.parametrize("ratios", [(ZETA,), LIST])
def test_every_chain_mode_has_the_files_zeta_from_its_tendon(ratios: tuple) -> None:
    n, params = 6, DEFAULT_SPACECRAFT
    structure = StructureParams(damping_ratio=ratios)
    model = mjcf.spacecraft_model(params, n, structure=structure)
    measured = chain_damping_ratios(model, params.n_appendages, n, n)
    np.testing.assert_allclose(measured, [structure.ratio(i) for i in range(1, n + 1)], 1e-9)
    ideal = mjcf.spacecraft_model(params, n)
    assert not np.any(model.dof_damping) and model.ntendon == n and ideal.ntendon == 0
    np.testing.assert_array_equal(model.jnt_stiffness, ideal.jnt_stiffness)  # calibration
    assert np.all(model.tendon_damping > 0.0)  # no negative damper
    omega, shapes = antisymmetric_modes(ideal, params.n_appendages, n)
    modal = shapes.T @ damping_matrix(model) @ shapes  # rigid mode first
    target = np.diag([0.0, *(2.0 * structure.ratio(i) * omega[i] for i in range(1, n + 1))])
    np.testing.assert_allclose(modal, target, atol=1e-9 * float(np.max(target)))
    loads = mass_matrix(ideal) @ shapes[:, 1:]  # the hub row the tendons leave out
    assert np.max(np.abs(loads[int(ideal.joint("hub_hinge").dofadr[0])])) < 1e-12 * np.max(
        np.abs(loads)
    )


def test_an_undamped_mode_in_the_list_stays_undamped() -> None:
    """zeta = (0.005, 0): a singular appendage block; the damped mode's own tendon."""
    n = 6
    model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, n, structure=StructureParams((0.005, 0.0)))
    ratios = chain_damping_ratios(model, DEFAULT_SPACECRAFT.n_appendages, n, n)
    assert model.ntendon == 1 and ratios[0] == pytest.approx(0.005, rel=1e-9)
    np.testing.assert_allclose(ratios[1:], 0.0, atol=1e-12)


def test_lightly_damped_chain_keeps_the_undamped_rk4_timestep_and_is_stable() -> None:
    n = 14
    for ratios, same in (((ZETA,), True), (LIST, True), ((0.6,), False)):
        structure = StructureParams(damping_ratio=ratios)
        model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, n, structure=structure)
        omega_max = highest_frequency(model)
        assert (stable_frequency(model, "RK4") == omega_max) is same, ratios
        dt = model.opt.timestep / TIMESTEP_SAFETY  # the stability limit itself
        assert np.max(np.abs(_rk4(damped_eigenvalues(model) * dt))) <= 1.0 + 1e-12
        assert np.max(np.abs(_rk4(damped_eigenvalues(model) * dt * 1.01))) > 1.0 or same


def test_rk4_ray_limit_is_the_region_boundary_along_each_ray() -> None:
    zeta = np.linspace(0.0, 1.0, 101)
    limit = rk4_ray_limit(zeta)
    assert limit[0] == RK4_STABILITY_LIMIT and limit[-1] == pytest.approx(2.785293, abs=1e-6)
    direction = -zeta + 1j * np.sqrt(1.0 - zeta**2)
    radius = np.linspace(0.0, 1.0, 1001)[:, None]
    assert np.all(np.abs(_rk4(radius * limit * direction)) <= 1.0 + 1e-12)
    assert np.all(np.abs(_rk4(1.0001 * limit * direction)) > 1.0)
    assert np.all(limit >= RK4_LEFT_HALF_DISC)


def _modal_decay_ratios(
    read_qpos: Callable[[], np.ndarray], advance: Callable[[], None], model: mujoco.MjModel
) -> np.ndarray:
    """1, zeta of modes 1-3 from the peaks of their modal coordinates eta_i = phi_i^T M q
    over a free decay (one sample a control period, SAMPLE_S)."""
    n_app, n = DEFAULT_SPACECRAFT.n_appendages, (model.njnt - 2) // DEFAULT_SPACECRAFT.n_appendages
    omega, shapes = antisymmetric_modes(model, n_app, n)
    projector = (mass_matrix(model) @ shapes[:, 1:4]).T
    samples = round(DECAY_S / SAMPLE_S)
    eta = np.empty((samples, 3))
    for k in range(samples):
        eta[k] = projector @ read_qpos()
        advance()
    t = np.arange(samples) * SAMPLE_S
    return np.array([decay_rate(t, eta[:, i]) / omega[1 + i] for i in range(3)])


def _three_modes(model: mujoco.MjModel, n: int) -> np.ndarray:
    """rad, qpos of modes 1, 2, 3 together, 1 mm, 0.3 mm and 0.1 mm at the tip."""
    n_app = DEFAULT_SPACECRAFT.n_appendages
    tips = (1e-3, 3e-4, 1e-4)
    return sum(mode_qpos(model, n_app, n, i + 1, tips[i]) for i in range(3))


@pytest.mark.parametrize("ratios", [(ZETA,), LIST])
def test_free_decay_of_modes_1_2_3_has_their_zeta_on_the_single_and_batch_plants(
    ratios: tuple,
) -> None:
    n, params = 14, DEFAULT_SPACECRAFT
    structure = StructureParams(damping_ratio=ratios)
    expected = [structure.ratio(i) for i in (1, 2, 3)]
    physics = SpacecraftPhysics.for_control_period(params, SAMPLE_S, n, structure=structure)
    model = physics.model.ptr
    physics.data.qpos[:] = _three_modes(model, n)
    physics.forward()
    steps = round(SAMPLE_S / physics.timestep())

    def advance_single() -> None:
        for _ in range(steps):
            physics.step()

    single = _modal_decay_ratios(lambda: physics.data.qpos.copy(), advance_single, model)
    np.testing.assert_allclose(single, expected, rtol=0.02)
    crafts, zero = [params, params], np.zeros(2)
    batch = BatchMujocoPlant(crafts, zero, zero, SAMPLE_S, n, threads=1, structure=structure)
    batch.batch.bind("qpos")[:] = _three_modes(model, n)
    batch.batch.forward()
    torque = np.zeros(2)
    pair = _modal_decay_ratios(lambda: batch.coordinates()[1], lambda: batch.step(torque), model)
    np.testing.assert_array_equal(pair, single)  # one model, one integrator: the same run


def test_mujoco_mode1_free_decay_follows_exp_zeta_omega_t() -> None:
    n, params = 4, DEFAULT_SPACECRAFT
    physics = SpacecraftPhysics.for_control_period(params, SAMPLE_S, n, structure=DAMPED)
    model = physics.model.ptr
    physics.data.qpos[:] = mode_qpos(model, params.n_appendages, n, 1, 1e-3)
    physics.forward()
    steps, samples = round(SAMPLE_S / physics.timestep()), 20_000  # 20 s
    tip, energy = np.empty(samples), np.empty(samples)
    for k in range(samples):
        tip[k], energy[k] = physics.tip_deflections()[0], physics.elastic_energy()
        for _ in range(steps):
            physics.step()
    omega_1 = float(antisymmetric_modes(model, params.n_appendages, n)[0][1])
    rate = decay_rate(np.arange(samples) * SAMPLE_S, tip)
    assert rate == pytest.approx(ZETA * omega_1, rel=0.02)
    assert rate == pytest.approx(ZETA * omega_1, rel=1e-5)
    assert np.all(np.diff(energy) <= 1e-12 * energy[0])  # one energy definition; decays


# ------------------------------------------------------------------ ideal: bypassed


def test_ideal_structure_is_bit_identical_on_every_single_run_plant() -> None:
    explicit = Hardware(structure=IDEAL)
    for plant, segments in (("modal", None), ("modal-rotating", None), ("mujoco", 4)):
        base = rest_to_rest(15.0, duration=0.3).with_(plant=plant, n_segments=segments)
        default, passed = run(base), run(base.with_(hardware=explicit))
        for name in ("hub_angle", "hub_rate", "elastic_energy", "tip_deflection"):
            assert np.array_equal(getattr(default, name), getattr(passed, name)), (plant, name)
        assert np.array_equal(default.coordinates, passed.coordinates)


def test_ideal_structure_is_bit_identical_on_the_batch_plants_and_the_model() -> None:
    crafts, e0, rate0 = [DEFAULT_SPACECRAFT] * 2, np.array([-0.2, 0.1]), np.zeros(2)
    for make in (
        lambda **kw: BatchModalPlant(crafts, e0, rate0, 1e-3, **kw),
        lambda **kw: BatchMujocoPlant(crafts, e0, rate0, 1e-3, 4, threads=1, **kw),
    ):
        default, passed = make(), make(structure=IDEAL)
        for k in range(100):
            torque = np.full(2, math.cos(k * 0.05))
            assert all(
                np.array_equal(a, b)
                for a, b in zip(default.step(torque), passed.step(torque), strict=True)
            )
        assert np.array_equal(default.coordinates(), passed.coordinates())
    assert (
        mjcf.spacecraft_spec(structure=IDEAL).to_xml() == mjcf.spacecraft_spec().to_xml()
    )  # the canonical models do not change
