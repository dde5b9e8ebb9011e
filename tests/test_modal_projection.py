"""Modal coordinates of the plants' states: exact for rigid motion, O(h^2) for a bent
chain, energy agreement with MuJoCo, and the closed loop handing them to the LQR only."""

import math
from dataclasses import replace

import numpy as np
import pytest

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.errors import ParameterError
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.models.projection import MujocoModalProjection
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.projection import modal_to_basis
from spaceslew.sim.plants import ModalReferencePlant, MujocoPlant
from spaceslew.sim.simulate import slew

BASIS = build_modal_model(DEFAULT_SPACECRAFT)
SQRT_I = math.sqrt(DEFAULT_SPACECRAFT.total_inertia)


@pytest.mark.parametrize("plant_class", [MujocoPlant, ModalReferencePlant])
def test_a_rigid_rotation_is_the_rigid_mode_alone(plant_class):
    kwargs = {"n_segments": 5} if plant_class is MujocoPlant else {}
    plant = plant_class(DEFAULT_SPACECRAFT, Target(), -0.3, 0.05, 1e-3, **kwargs)
    plant.reset()
    eta, eta_dot = plant.modal_state(BASIS)
    assert eta[0] == pytest.approx(SQRT_I * -0.3, rel=1e-12)
    assert eta_dot[0] == pytest.approx(SQRT_I * 0.05, rel=1e-12)
    assert np.max(np.abs(eta[1:])) < 1e-12 * SQRT_I
    assert np.max(np.abs(eta_dot[1:])) < 1e-12 * SQRT_I


def _chain_bent_into_mode(n_segments, mode, amplitude):
    """qpos of the MuJoCo chain along mode ``mode`` of BASIS: the hub angle of the mode,
    each segment at the mode's slope at its centre (all appendages alike)."""
    physics = SpacecraftPhysics.from_params(DEFAULT_SPACECRAFT, n_segments)
    model = physics.model.ptr
    p = DEFAULT_SPACECRAFT
    h = p.appendage_length / n_segments
    centres = [(j + 1) * h for j in range(n_segments - 1)] + [p.appendage_length - h / 4]
    x = p.hub_radius + np.array(centres)
    low, high = x - 1e-7, np.minimum(x + 1e-7, p.hub_radius + p.appendage_length)
    eta = np.zeros(BASIS.n_modes)
    eta[mode] = amplitude
    rise = BASIS.modal_displacement_field(eta, high) - BASIS.modal_displacement_field(eta, low)
    slopes = rise / (high - low)
    hinges = np.diff(np.concatenate([[0.0], slopes]))
    qpos = np.zeros(model.nq)
    qpos[model.joint("hub_hinge").qposadr[0]] = BASIS.mode_shapes[0, mode] * amplitude
    for k in range(p.n_appendages):
        for j, angle in enumerate(hinges):
            qpos[model.joint(f"app{k}_j{j}").qposadr[0]] = angle
    return model, qpos


@pytest.mark.parametrize("mode", [1, 2])
def test_a_chain_bent_into_a_mode_projects_back_onto_it_with_second_order_error(mode):
    amplitude = 1e-3  # kg^0.5 m: small angles, the projection is linear
    errors = []
    for n in (10, 20):
        model, qpos = _chain_bent_into_mode(n, mode, amplitude)
        eta, _ = MujocoModalProjection(model, BASIS)(qpos, qpos)
        expected = np.zeros(BASIS.n_modes)
        expected[mode] = amplitude
        errors.append(np.max(np.abs(eta - expected)) / amplitude)
    assert errors[1] < (2e-3 if mode == 1 else 1e-2)
    assert 3.5 < errors[0] / errors[1] < 4.5  # O(h^2): halving h divides it by 4


def test_projected_modal_energy_agrees_with_mujocos_elastic_energy_during_a_slew():
    from spaceslew.control.registry import build_controller

    target = Target()
    plant = MujocoPlant(DEFAULT_SPACECRAFT, target, -math.radians(15), 0.0, 1e-3)
    slew(plant, build_controller("bang-bang", DEFAULT_SPACECRAFT), target, 1.0)
    eta, eta_dot = plant.modal_state(BASIS)
    modal = float(BASIS.elastic_energy(eta, eta_dot))
    assert modal == pytest.approx(plant.physics.elastic_energy(), rel=5e-3)  # 2.2e-3 measured


def test_a_dispersed_modal_plant_is_projected_on_the_design_modes():
    plant_params = replace(DEFAULT_SPACECRAFT, flexural_rigidity=24.0, hub_inertia=9.0)
    own = build_modal_model(plant_params)
    eta = np.array([0.3, 2e-3, -1e-3, 5e-4, 0.0, 1e-4, 0.0])
    eta_dot = 0.5 * eta
    same, _ = modal_to_basis(own, build_modal_model(plant_params), eta, eta_dot)
    np.testing.assert_allclose(same, eta, atol=1e-12)
    nominal, _ = modal_to_basis(own, BASIS, eta, eta_dot)
    q = own.generalised(eta)  # the physical state the two bases describe
    assert BASIS.hub_angle(nominal) == pytest.approx(q[0], rel=1e-3)
    longer = build_modal_model(replace(DEFAULT_SPACECRAFT, appendage_length=2.5))
    with pytest.raises(ParameterError, match="appendage_length"):
        modal_to_basis(longer, BASIS, eta, eta_dot)


class _Probe:
    """Records what the closed loop hands to a controller; zero torque."""

    name = "probe"

    def __init__(self, needs_modal_state):
        self.needs_modal_state = needs_modal_state
        self.seen = []

    def plan(self, t0, measurement, target):
        self.seen.append(measurement)

    def __call__(self, t, measurement):
        self.seen.append(measurement)
        return 1.0

    def settings(self):
        return {}


@pytest.mark.parametrize("needs", [True, False])
def test_only_a_controller_that_asks_gets_the_modal_state(needs):
    plant = ModalReferencePlant(DEFAULT_SPACECRAFT, Target(), -0.2, 0.0, 1e-3)
    probe = _Probe(needs)
    slew(plant, probe, Target(), 0.05, BASIS)
    last = probe.seen[-1]
    assert isinstance(last, ModalMeasurement) is needs
    assert type(last) is (ModalMeasurement if needs else Measurement)
    if needs:
        np.testing.assert_allclose(last.eta, plant.modal_state()[0], rtol=0, atol=1e-12)
        assert BASIS.hub_angle(np.array(last.eta)) == pytest.approx(last.angle, rel=1e-12)
