"""Input shapers: zero vibration where designed (analytic and on the modal plant),
ZVD's flatness, EI's defining conditions, convolution, the shaped controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from spaceslew.control.base import Measurement, Target
from spaceslew.control.shapers import (
    IDENTITY,
    KINDS,
    Shaper,
    design_shaper,
    ei,
    first_mode_shaper,
    multi_mode_shaper,
    sensitivity,
    zv_family,
)
from spaceslew.control.shaping import ShapedBangBang, ShapedCommand
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant

OMEGA = 2 * math.pi  # rad/s, a 1 Hz design mode for the analytic tests
DAMPINGS = (0.0, 0.05, 0.2)
E0 = -math.radians(15.0)  # rad, 15 deg rest-to-rest
DT = 1e-3  # s, control period of the simulations


@pytest.fixture(scope="module")
def model():
    return build_modal_model(DEFAULT_SPACECRAFT)


def fly_open_loop(model, shaper: Shaper, duration: float = 4.0) -> tuple[ModalPlant, list]:
    """Shaped bang-bang on the 7-mode modal plant, exact zero-order hold at DT."""
    params = model.params
    controller = ShapedBangBang(params.total_inertia, params.max_torque, shaper)
    plant = ModalPlant(model, DT)
    plant.reset(E0, 0.0)
    controller.plan(0.0, Measurement(plant.hub_angle, plant.hub_rate), Target())
    torques = []
    for _ in range(round(duration / DT)):
        torques.append(controller(plant.time, Measurement(plant.hub_angle, plant.hub_rate)))
        plant.step(torques[-1])
    assert controller.manoeuvre_time < duration
    return plant, torques


@pytest.fixture(scope="module")
def unshaped(model):
    plant, _ = fly_open_loop(model, IDENTITY)
    return model.modal_energies(plant.eta, plant.eta_dot)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("zeta", DAMPINGS)
def test_amplitudes_are_positive_and_sum_to_one(kind, zeta):
    shaper = design_shaper(kind, OMEGA, zeta)
    assert min(shaper.amplitudes) > 0.0
    assert math.fsum(shaper.amplitudes) == pytest.approx(1.0, abs=1e-14)
    assert shaper.times[0] == 0.0 and np.all(np.diff(shaper.times) > 0)


@pytest.mark.parametrize("kind", ["zv", "zvd"])
@pytest.mark.parametrize("zeta", DAMPINGS)
def test_zero_residual_vibration_at_the_design_frequency(kind, zeta):
    shaper = design_shaper(kind, OMEGA, zeta)
    assert shaper.residual_vibration([OMEGA])[0] < 1e-14
    assert shaper.residual_vibration([1.2 * OMEGA])[0] > 1e-3  # ...and only there


def test_residual_vibration_matches_an_exact_damped_oscillator():
    """V of the formula = ringing amplitude after the impulses / that of one unit impulse
    at the last impulse time t_N (the standard normalisation), from the oscillator's
    impulse response x(t) = e^{-zeta w t} sin(w_d t) / w_d."""
    zeta, omega = 0.1, 1.3 * OMEGA
    shaper = zv_family(OMEGA, zeta, order=1)
    w_d = omega * math.sqrt(1 - zeta**2)
    t = shaper.duration + np.linspace(0.0, 2 * math.pi / w_d, 2001)

    def response(times, amplitudes):
        lag = t[:, None] - np.asarray(times)[None, :]
        return (np.exp(-zeta * omega * lag) * np.sin(w_d * lag) / w_d) @ np.asarray(amplitudes)

    def envelope(x):  # the amplitude of a e^{-zeta w t} sin(w_d t + phi) signal
        undamped = x * np.exp(zeta * omega * t)
        return math.hypot(
            *np.linalg.lstsq(
                np.column_stack([np.sin(w_d * t), np.cos(w_d * t)]), undamped, rcond=None
            )[0]
        )

    shaped = envelope(response(shaper.times, shaper.amplitudes))
    ratio = shaped / envelope(response([shaper.duration], [1.0]))
    assert ratio == pytest.approx(shaper.residual_vibration([omega])[0], rel=1e-10)


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_zvd_sensitivity_is_flat_at_the_design_point(zeta):
    """Finite differences: ZVD's slope vanishes (as h), ZV's does not (a |.| kink)."""

    def slope(kind, h):
        curve = sensitivity(kind, OMEGA, [OMEGA, OMEGA * (1 + h)], zeta)
        return (curve[1] - curve[0]) / (h * OMEGA)

    assert slope("zvd", 1e-4) < 1e-3 * slope("zv", 1e-4)
    assert slope("zvd", 1e-3) / slope("zvd", 1e-4) == pytest.approx(10.0, rel=0.05)
    assert slope("zv", 1e-3) / slope("zv", 1e-4) == pytest.approx(1.0, rel=0.01)


def test_undamped_ei_is_the_closed_form():
    V = 0.05
    shaper = ei(OMEGA, 0.0, V)
    assert shaper.times == pytest.approx((0.0, 0.5, 1.0), abs=1e-12)  # T = 1 s
    assert shaper.amplitudes == pytest.approx(((1 + V) / 4, (1 - V) / 2, (1 + V) / 4), abs=1e-13)


@pytest.mark.parametrize("zeta", DAMPINGS)
def test_ei_conditions(zeta):
    """V at the design frequency, a local maximum there, zero once below and once above."""
    V = 0.05
    shaper = ei(OMEGA, zeta, V)

    def vib(omega):
        return float(shaper.residual_vibration([omega])[0])

    assert vib(OMEGA) == pytest.approx(V, abs=1e-12)
    h = 1e-5 * OMEGA
    assert abs(vib(OMEGA + h) - vib(OMEGA - h)) / (2 * h) < 1e-6
    assert vib(OMEGA + 100 * h) < V and vib(OMEGA - 100 * h) < V
    for bracket in ((0.6 * OMEGA, OMEGA), (OMEGA, 1.4 * OMEGA)):
        low = scipy.optimize.minimize_scalar(
            vib, bounds=bracket, method="bounded", options={"xatol": 1e-10}
        )
        assert low.fun < 1e-6


@pytest.mark.parametrize("zeta", DAMPINGS)
def test_zv_convolved_with_itself_is_zvd(zeta):
    twice = zv_family(OMEGA, zeta, 1).convolve(zv_family(OMEGA, zeta, 1))
    zvd = zv_family(OMEGA, zeta, 2)
    assert twice.times == pytest.approx(zvd.times, abs=1e-14)
    assert twice.amplitudes == pytest.approx(zvd.amplitudes, abs=1e-14)


def test_multi_mode_shaper_cancels_every_design_mode(model):
    shaper = first_mode_shaper(model, "zvd", n_modes=2)
    assert shaper.design_omegas == pytest.approx(tuple(model.omega[1:3]))
    assert np.all(shaper.residual_vibration(model.omega[1:3]) < 1e-13)
    assert math.fsum(shaper.amplitudes) == pytest.approx(1.0, abs=1e-14)
    single = [design_shaper("zvd", w) for w in model.omega[1:3]]
    product = single[0].residual_vibration(model.omega) * single[1].residual_vibration(model.omega)
    assert shaper.residual_vibration(model.omega) == pytest.approx(product, abs=1e-14)
    assert multi_mode_shaper("zvd", list(model.omega[1:3])) == shaper


@pytest.mark.parametrize("kind", KINDS)
def test_shaped_bang_bang_on_the_modal_plant(model, unshaped, kind):
    """After the slew each mode k keeps V(omega_k)^2 of the unshaped bang-bang's energy
    (linearity; the hold-mean sampling errs by O((omega dt)^2) in amplitude ratio), so the
    first mode is cancelled to discretisation zero by ZV and ZVD; |u| <= u0 throughout;
    the rigid mode ends at rest on the target."""
    shaper = first_mode_shaper(model, kind)
    plant, torques = fly_open_loop(model, shaper)
    energies = model.modal_energies(plant.eta, plant.eta_dot)
    assert max(map(abs, torques)) <= model.params.max_torque
    for k in (1, 2):  # the first two flexible modes
        ratio, V = energies[k] / unshaped[k], shaper.residual_vibration([model.omega[k]])[0]
        sampling = (model.omega[k] * DT) ** 2
        assert abs(ratio - V**2) <= 2 * V * sampling + sampling**2
    if kind in ("zv", "zvd"):
        assert energies[1] / unshaped[1] < (model.omega[1] * DT) ** 4
    rigid_angle = plant.eta[0] * model.mode_shapes[0, 0]
    assert abs(rigid_angle) < 1e-6 and energies[0] < 1e-20


def test_shaped_command_is_the_convolution_of_the_command_history():
    """A unit step command, shaped: at t, sum_i A_i * mean of step(. - t_i) over [t, t+h]."""

    class Step:
        name, needs_modal_state = "step", True

        def plan(self, t0, measurement, target):
            pass

        def __call__(self, t, measurement):
            return 1.0

        def settings(self):
            return {"law": self.name}

    shaper = zv_family(OMEGA, 0.1, 2)
    shaped = ShapedCommand(Step(), shaper)
    assert shaped.name == "step+zvd" and shaped.needs_modal_state
    shaped.plan(0.0, Measurement(0.0, 0.0), Target())
    h = 0.01
    for k in range(200):
        t = k * h
        expected = sum(
            a * (min(max((t + h - ti) / h, 0.0), 1.0) if k else float(ti <= 0.0))
            for ti, a in zip(shaper.times, shaper.amplitudes, strict=True)
        )
        assert shaped(t, Measurement(0.0, 0.0)) == pytest.approx(expected, abs=1e-12)
    assert shaped.settings()["inner_law"] == "step"


@pytest.mark.parametrize(
    ("call", "value"),
    [
        (lambda: design_shaper("zv", 0.0), "0.0"),
        (lambda: design_shaper("zvd", -3.0), "-3.0"),
        (lambda: design_shaper("ei", OMEGA, 1.0), "1.0"),
        (lambda: design_shaper("zv", OMEGA, -0.1), "-0.1"),
        (lambda: design_shaper("zvdd", OMEGA), "zvdd"),
        (lambda: ei(OMEGA, 0.0, tolerance=0.0), "0.0"),
        (lambda: ei(OMEGA, 0.8), "zeta = 0.8"),  # no positive three-impulse EI this damped
        (lambda: Shaper((0.0, 1.0), (0.5, 0.6), "bad"), "0.6"),
    ],
)
def test_bad_input_is_refused_with_the_value(call, value):
    with pytest.raises(ParameterError, match=value.replace(".", r"\.")):
        call()
