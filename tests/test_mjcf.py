"""The MuJoCo spacecraft model: layout, mass properties, frequencies, bad input."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
import scipy.linalg

from spaceslew.errors import ParameterError, TimestepError
from spaceslew.models import mjcf
from spaceslew.models.linearize import (
    antisymmetric_modes,
    highest_frequency,
    mass_matrix,
    stiffness_matrix,
)
from spaceslew.models.mjcf import mujoco_frequencies_hz
from spaceslew.models.physics import rigid_inertia_z
from spaceslew.models.timestep import (
    ACCEPT_FRACTION,
    STABILITY_LIMIT,
    TIMESTEP_SAFETY,
    stability_limit,
    substeps_for_period,
)
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.reference.modal import build_modal_model

TIP_MASS = dataclasses.replace(DEFAULT_SPACECRAFT, tip_mass=0.5)
SPACECRAFTS = {"default": DEFAULT_SPACECRAFT, "tip_mass": TIP_MASS}
N_FLEX = 3  # flexible modes checked against the modal reference


def _reference_hz(params: SpacecraftParams) -> np.ndarray:
    return build_modal_model(params, n_modes=1 + N_FLEX).frequencies_hz


def _errors(params: SpacecraftParams, n: int, calibration: str = "single-factor") -> np.ndarray:
    """Relative error of the first three flexible frequencies at N segments."""
    mujoco_hz = mujoco_frequencies_hz(params, n, n_modes=1 + N_FLEX, calibration=calibration)
    return mujoco_hz[1:] / _reference_hz(params)[1:] - 1.0


# ----------------------------------------------------------------------------- layout


@pytest.mark.parametrize("n", [1, 2, 7])
def test_layout_springs_at_element_centres(n: int) -> None:
    length = 2.0
    pieces = mjcf.element_layout(length, n)
    h = length / n
    assert len(pieces) == n + 1
    assert not pieces[0].jointed and all(p.jointed for p in pieces[1:])
    assert [p.start for p in pieces[1:]] == pytest.approx([(j + 0.5) * h for j in range(n)])
    assert pieces[0].length == pytest.approx(h / 2) and pieces[-1].length == pytest.approx(h / 2)
    assert all(a.end == b.start for a, b in zip(pieces, pieces[1:], strict=False))
    assert sum(p.length for p in pieces) == pytest.approx(length, rel=1e-15)


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_mass_properties_match_the_parameters(name: str) -> None:
    params, n = SPACECRAFTS[name], 7
    model = mjcf.spacecraft_model(params, n)
    hub, wheel = model.body("hub").id, model.body("wheel").id
    assert model.body_inertia[hub][2] == params.hub_inertia  # wheel spin not counted
    structure = np.array([b for b in range(1, model.nbody) if b != wheel])
    inertia = rigid_inertia_z(model, structure, np.zeros(3))
    assert inertia == pytest.approx(params.total_inertia, rel=1e-13)
    for k in range(params.n_appendages):
        ids = [model.body(f"app{k}_root").id] + [model.body(f"app{k}_seg{j}").id for j in range(n)]
        assert model.body_mass[ids].sum() == pytest.approx(params.appendage_mass, rel=1e-13)
    springs = [
        model.joint(f"app{k}_j{j}").id for k in range(params.n_appendages) for j in range(n)
    ]
    k_expected = params.flexural_rigidity * n / params.appendage_length
    assert mjcf.spring_stiffness(mjcf.spacecraft_beam(params), n) == k_expected
    per_hinge = np.tile(mjcf.hinge_stiffness(params, n), params.n_appendages)
    assert np.array_equal(model.jnt_stiffness[springs], per_hinge)  # default: per-hinge
    single = mjcf.spacecraft_model(params, n, calibration="single-factor")
    k_expected *= mjcf.stiffness_calibration(params, n)
    assert np.all(single.jnt_stiffness[springs] == pytest.approx(k_expected, rel=1e-15))
    assert single.jnt_stiffness.sum() == pytest.approx(k_expected * len(springs))


def test_options_actuator_sensors_and_names() -> None:
    params = DEFAULT_SPACECRAFT
    model = mjcf.spacecraft_model(params, 3)
    assert np.all(model.opt.gravity == 0.0)
    assert model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    motor = model.actuator("wheel_motor")
    assert motor.gear[0] == -1.0 and model.actuator_ctrllimited[motor.id]
    assert list(motor.ctrlrange) == [-params.max_torque, params.max_torque]
    assert model.joint(int(motor.trnid[0])).name == "wheel_spin"
    for sensor in ("hub_angle", "hub_gyro", "wheel_speed"):
        model.sensor(sensor)
    for site in ["hub_site"] + [f"app{k}_tip" for k in range(params.n_appendages)]:
        model.site(site)
    assert model.key("rest").qpos.tolist() == [0.0] * model.nq
    for kind, count in [
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
        (mujoco.mjtObj.mjOBJ_SITE, model.nsite),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
        (mujoco.mjtObj.mjOBJ_SENSOR, model.nsensor),
    ]:
        names = [mujoco.mj_id2name(model, kind, i) for i in range(count)]
        names = names[1:] if kind == mujoco.mjtObj.mjOBJ_BODY else names  # world
        assert all(names) and len(set(names)) == len(names), (kind, names)


def test_appendages_equally_spaced_from_the_rim() -> None:
    params = dataclasses.replace(DEFAULT_SPACECRAFT, n_appendages=3)
    model = mjcf.spacecraft_model(params, 4)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for k in range(3):
        angle = 2 * math.pi * k / 3
        unit = np.array([math.cos(angle), math.sin(angle), 0.0])
        root = data.xpos[model.body(f"app{k}_root").id]
        tip = data.site_xpos[model.site(f"app{k}_tip").id]
        assert root == pytest.approx(params.hub_radius * unit, abs=1e-15)
        assert tip == pytest.approx((params.hub_radius + params.appendage_length) * unit)


# ----------------------------------------------------------------------------- frequencies


@pytest.mark.parametrize("calibration", ["single-factor", "none"])
@pytest.mark.parametrize("name", SPACECRAFTS)
def test_uniform_springs_within_half_a_percent_at_n_20(name: str, calibration: str) -> None:
    """The calibrations of before issue 17 at their default N = 20 (models/README.md)."""
    errors = _errors(SPACECRAFTS[name], 20, calibration)
    assert np.all(np.abs(errors) < 5e-3), errors


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_default_model_within_the_frequency_budget(name: str) -> None:
    """The default model (per-hinge springs, default N) puts modes 1-3 on the modal FEM
    (itself within 1e-6 of the frequency equation) well inside the 0.1 % budget."""
    errors = _errors(SPACECRAFTS[name], mjcf.DEFAULT_N_SEGMENTS, mjcf.DEFAULT_CALIBRATION)
    assert np.all(np.abs(errors) < 1e-5), errors


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_frequency_error_is_second_order(name: str) -> None:
    """Uncalibrated (k = EI/h): all three modes; calibrated: modes 2 and 3 (mode 1 is
    put on the exact value), each error ratio N = 5 -> 10 -> 20 close to 4."""
    for calibration, modes in [("none", slice(0, 3)), ("single-factor", slice(1, 3))]:
        errors = np.array([_errors(SPACECRAFTS[name], n, calibration)[modes] for n in (5, 10, 20)])
        orders = np.log2(np.abs(errors[:-1] / errors[1:]))
        assert np.all(np.abs(orders - 2.0) < 0.15), (calibration, orders)


@pytest.mark.parametrize("name", SPACECRAFTS)
def test_calibration_fixes_mode_one_and_vanishes_as_n_squared(name: str) -> None:
    """The calibrated first frequency agrees with the (independent) modal FEM to 1e-8,
    the other two improve, and the factor is 1 - O(1/N^2)."""
    params = SPACECRAFTS[name]
    calibrated, raw = _errors(params, 10), _errors(params, 10, "none")
    assert abs(calibrated[0]) < 1e-8 and abs(raw[0]) > 1e-4
    assert np.all(np.abs(calibrated[1:]) < np.abs(raw[1:]))
    defects = [(1.0 - mjcf.stiffness_calibration(params, n)) * n**2 for n in (10, 20, 40)]
    assert defects[0] > 0 and defects == pytest.approx([defects[0]] * 3, rel=0.02)


def test_frequency_vector_shape_and_rigid_mode() -> None:
    hz = mujoco_frequencies_hz(DEFAULT_SPACECRAFT, 8)
    assert hz.shape == (7,) and hz[0] == 0.0 and np.all(np.diff(hz) > 0)
    with pytest.raises(ParameterError, match="n_segments >= 6"):
        mujoco_frequencies_hz(DEFAULT_SPACECRAFT, 5, n_modes=7)


def test_antisymmetric_family_is_part_of_the_full_spectrum() -> None:
    """The projected family's frequencies are eigenvalues of the whole model, and the
    modes left out do not move the hub (hub-fixed cantilever families)."""
    params, n = DEFAULT_SPACECRAFT, 6
    model = mjcf.spacecraft_model(params, n)
    mass, stiffness = mass_matrix(model), stiffness_matrix(model)
    lam, vectors = scipy.linalg.eigh(stiffness, mass)
    omega, _ = antisymmetric_modes(model, params.n_appendages, n)
    for w in omega[1:]:
        assert np.min(np.abs(lam - w**2)) < 1e-9 * w**2
    hub = model.joint("hub_hinge").dofadr[0]
    family = [np.argmin(np.abs(lam - w**2)) for w in omega[1:]]
    others = [i for i in range(model.nv) if i not in family and lam[i] > 1e-6]
    hub_motion = np.abs(vectors[hub, others]) / np.abs(vectors[:, others]).max(axis=0)
    assert np.all(hub_motion < 1e-9)


# ----------------------------------------------------------------------------- timestep


def test_default_timestep_from_the_highest_frequency() -> None:
    model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 10)
    omega_max = highest_frequency(model)
    limit = STABILITY_LIMIT["RK4"] / omega_max
    assert model.opt.timestep == pytest.approx(TIMESTEP_SAFETY * limit, rel=1e-12)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    euler = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 10, integrator="Euler")
    assert euler.opt.timestep == pytest.approx(TIMESTEP_SAFETY * 2.0 / omega_max, rel=1e-12)


def test_highest_frequency_grows_as_n_squared() -> None:
    """The stiffest mode of the chain scales as (EI/rho)^0.5 / h^2."""
    models = [mjcf.spacecraft_model(DEFAULT_SPACECRAFT, n, calibration="none") for n in (10, 20)]
    omegas = [highest_frequency(model) for model in models]
    assert omegas[1] / omegas[0] == pytest.approx(4.0, rel=0.02)


def test_user_timestep_validated_before_any_step() -> None:
    model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 10)
    limit = ACCEPT_FRACTION * stability_limit(highest_frequency(model), "RK4")
    accepted = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 10, timestep=0.99 * limit)
    assert accepted.opt.timestep == 0.99 * limit
    with pytest.raises(TimestepError, match=r"above the stable limit") as info:
        mjcf.spacecraft_spec(DEFAULT_SPACECRAFT, 10, timestep=1.01 * limit)
    assert f"{1.01 * limit:.6g}" in str(info.value) and f"{limit:.6g}" in str(info.value)
    for bad in (0.0, -1e-3, math.nan):
        with pytest.raises(TimestepError):
            mjcf.spacecraft_spec(DEFAULT_SPACECRAFT, 10, timestep=bad)


#: Relative distance from the RK4 limit of the two test timesteps. The limit's own
#: numerical uncertainty is far below it: omega_max from ``eigh`` carries ~nv eps ~ 5e-15
#: relative, and the 1e-8 rad excitation shifts the frequency by ~(1e-8)^2 (geometric
#: nonlinearity); 1000 steps at 1e-4 from the limit change the mode's amplitude by 2x.
_RK4_MARGIN = 1e-4
_RK4_STEPS = 1000


def _rk4_amplification(frequency_step: float) -> float:
    """``|R(i y)|`` of RK4 on an undamped mode, ``y = omega dt``."""
    z = 1j * frequency_step
    return abs(1.0 + z + z**2 / 2.0 + z**3 / 6.0 + z**4 / 24.0)


@pytest.mark.parametrize("side", [-1.0, 1.0], ids=["below", "above"])
def test_stability_limit_is_where_rk4_diverges(side: float) -> None:
    """The refusal is physical: the stiffest mode of the MuJoCo model, excited alone,
    decays just below the RK4 limit and grows just above it, by RK4's amplification
    factor ``|R(i omega dt)|^n``. To 1e-3: at the limit ``d ln|R| / d ln dt = 7.1`` per
    step, so a relative error of 1.4e-7 in the limit moves the ratio after 1000 steps by
    1e-3; the amplification measured in MuJoCo agrees with RK4's to ~1e-5."""
    model = mjcf.spacecraft_model(DEFAULT_SPACECRAFT, 5)
    mass, stiffness = mass_matrix(model), stiffness_matrix(model)
    omega_sq, modes = scipy.linalg.eigh(stiffness, mass, subset_by_index=[model.nv - 1] * 2)
    omega, mode = math.sqrt(omega_sq[0]), modes[:, 0]
    assert omega == pytest.approx(highest_frequency(model), rel=1e-12)
    fraction = 1.0 + side * _RK4_MARGIN
    model.opt.timestep = fraction * stability_limit(highest_frequency(model), "RK4")
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0 + 1e-8 * mode  # hinges only: qpos and qvel align

    def amplitude() -> float:
        return math.hypot(mode @ mass @ (data.qpos - model.qpos0), mode @ mass @ data.qvel / omega)

    start = amplitude()
    mujoco.mj_step(model, data, _RK4_STEPS)
    ratio = amplitude() / start
    assert (ratio > 1.0) == (side > 0.0)
    # The amplification expected if the limit is right: a wrong limit moves y off it.
    expected = _rk4_amplification(fraction * STABILITY_LIMIT["RK4"]) ** _RK4_STEPS
    assert ratio == pytest.approx(expected, rel=1e-3)


def test_substeps_divide_the_control_period() -> None:
    omega_max = 4000.0  # rad/s, about the default spacecraft's at N = 20
    steps = substeps_for_period(omega_max, "RK4", 1e-3)
    assert steps > 1
    assert 1e-3 / steps <= TIMESTEP_SAFETY * STABILITY_LIMIT["RK4"] / omega_max
    assert 1e-3 / (steps - 1) > TIMESTEP_SAFETY * STABILITY_LIMIT["RK4"] / omega_max


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("n", [0, -3, 2.5, True, "4"])
def test_bad_segment_count(n: object) -> None:
    with pytest.raises(ParameterError, match="n_segments"):
        mjcf.spacecraft_spec(DEFAULT_SPACECRAFT, n)  # type: ignore[arg-type]


def test_bad_parameters_and_integrator() -> None:
    with pytest.raises(ParameterError, match="SpacecraftParams"):
        mjcf.spacecraft_spec({"hub_inertia": 10.0})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="integrator"):
        mjcf.spacecraft_spec(DEFAULT_SPACECRAFT, 4, integrator="verlet")
    for field, value in [("flexural_rigidity", -20.0), ("hub_radius", 0.0), ("tip_mass", -1.0)]:
        with pytest.raises(ParameterError, match=field):
            dataclasses.replace(DEFAULT_SPACECRAFT, **{field: value})
