"""R2P2 two-body closed loop: tasks, MuJoCo against the rigid model, offset decay, results,
CLI, replay and Fig 8 (small models and short runs; the long runs are measured in the README)."""

from __future__ import annotations

import json
import math
from collections import defaultdict

import numpy as np
import pytest

from spaceslew.cli import main
from spaceslew.control.base import Measurement, Target
from spaceslew.control.multibody import synchronized_limits
from spaceslew.control.smooth import SmoothSlew
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_R2P2, R2P2Params
from spaceslew.r2p2.results import EXTRA_SERIES, body_b_run, load_r2p2_result
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import rigid_time, run
from spaceslew.r2p2.task import ACTUATORS, OBSERVATIONS
from spaceslew.sim.results import SERIES, save_result
from spaceslew.suite import SUITE, load

N_SEGMENTS = 2  # the smallest chain: B keeps a flexible mode (first at ~22 rad/s)
CONTROL_DT = 2e-3  # s
SLEW = math.radians(10.0)
Y0 = 0.01  # m


def short(scenario: str, plant: str = "mujoco", **changes) -> R2P2Scenario:
    """A 10 deg slew run until 1 s after the rigid minimum time (unless changed)."""
    base = R2P2Scenario(
        scenario=scenario, plant=plant, n_segments=N_SEGMENTS, control_dt=CONTROL_DT
    )
    return base.with_(**{"duration": rigid_time(base) + 1.0, **changes})


@pytest.fixture(scope="module")
def synchronized():
    return {plant: run(short("synchronized", plant)) for plant in ("mujoco", "rigid")}


@pytest.fixture(scope="module")
def flexible_only():
    return run(short("flexible-only"))


# --- tasks ----------------------------------------------------------------------------------


def test_tasks_are_registered_under_their_tag():
    assert set(SUITE.tagged("r2p2")) == {"r2p2_synchronized", "r2p2_flexible_only"}


@pytest.mark.parametrize("name", ["r2p2_synchronized", "r2p2_flexible_only"])
def test_observation_is_rigid_body_sensing_only(name):
    env = load(name, n_segments=N_SEGMENTS)
    before = env.reset().observation
    assert tuple(before) == OBSERVATIONS
    physics = env.physics
    with physics.reset_context():
        physics.named.data.qpos["app0_j0"] = 0.05  # bend an appendage, nothing else
    after = env.task.get_observation(physics)
    for key in OBSERVATIONS:
        if key != "time":
            np.testing.assert_array_equal(before[key], after[key], err_msg=key)


def test_action_is_u_a_u_b_f_y_bounded_by_the_physical_limits():
    env = load("r2p2_synchronized", n_segments=N_SEGMENTS)
    env.reset()
    spec = env.action_spec()
    p = DEFAULT_R2P2
    np.testing.assert_array_equal(spec.maximum, [p.max_torque_a, p.max_torque_b, p.max_force_y])
    env.step(np.array([1.0, 2.0, 3.0]))
    for name, value in zip(ACTUATORS, (1.0, 2.0, 3.0), strict=True):
        assert env.physics.named.data.ctrl[name] == value


def test_episode_starts_at_rest_with_the_requested_offset():
    env = load("r2p2_flexible_only", n_segments=N_SEGMENTS, initial_offset=Y0)
    obs = env.reset().observation
    assert obs["lateral_y"][0] == Y0
    assert obs["target_angle"][0] == pytest.approx(SLEW)
    for key in ("theta_a", "rate_a", "theta_b", "rate_b", "phi", "phi_rate", "lateral_y_rate"):
        assert obs[key][0] == 0.0, key
    assert env.physics.elastic_energy() == pytest.approx(0.0, abs=1e-15)


# --- closed loop ------------------------------------------------------------------------------


def test_rigid_model_keeps_the_synchronized_premises_exactly(synchronized):
    result = synchronized["rigid"]
    metrics = result.metrics()
    assert metrics["max_abs_phi_deg"] < 1e-9 and metrics["max_abs_Y"] < 1e-12
    assert metrics["max_limit_fraction"] <= 1.0
    limits = synchronized_limits(DEFAULT_R2P2)
    ratios = np.column_stack(
        [result.series[n] / v for n, v in zip(ACTUATORS, limits, strict=True)]
    )
    np.testing.assert_allclose(ratios, ratios[:, :1] * np.ones(3), rtol=0, atol=1e-12)
    assert abs(metrics["final_error_deg"]) < 0.1


def test_mujoco_synchronized_slew_follows_the_rigid_one(synchronized):
    """B's flexibility perturbs the rigid premises only slightly: phi below 0.02 deg and
    Y below 0.2 mm (0.0095 deg and 0.089 mm measured at N = 2), B within 0.03 deg of the
    rigid run, no actuator beyond its derived limit."""
    mujoco, rigid = synchronized["mujoco"], synchronized["rigid"]
    metrics = mujoco.metrics()
    assert metrics["max_abs_phi_deg"] < 0.02
    assert metrics["max_abs_Y"] < 2e-4
    assert metrics["max_limit_fraction"] <= 1.0
    assert np.degrees(np.max(np.abs(mujoco.hub_angle - rigid.hub_angle))) < 0.03
    assert metrics["max_elastic_energy"] > 1e-6  # B's appendages do bend


def test_mujoco_flexible_only_slew_holds_a_within_one_percent(flexible_only):
    metrics = flexible_only.metrics()
    assert metrics["max_abs_theta_A_deg"] < 0.01 * 10.0
    assert abs(metrics["final_error_deg"]) < 0.1
    assert metrics["max_limit_fraction"] <= 1.0


def test_mujoco_offset_decays_critically_without_overshoot():
    result = run(R2P2Scenario(angle=0.0, offset=Y0, n_segments=N_SEGMENTS, duration=3.0))
    t, y, omega = result.t, result.series["lateral_y"], result.metadata["omega_n"]
    expected = Y0 * (1.0 + omega * t) * np.exp(-omega * t)
    # the zero-order hold delays the loop by dt/2: error O(omega dt) Y0
    assert np.max(np.abs(y - expected)) < 2.0 * omega * result.metadata["control_dt"] * Y0
    assert np.all(np.diff(y) <= 0.0) and y.min() >= 0.0
    assert result.metrics()["max_abs_theta_A_deg"] < 1e-5


def test_a_scenario_beyond_the_physical_limits_is_refused():
    weak = R2P2Params(max_torque_a=10.0)  # holding A needs U_A = 18.4 N*m
    with pytest.raises(ParameterError, match="flexible-only"):
        run(short("flexible-only", params=weak))
    with pytest.raises(ParameterError, match="plant"):
        R2P2Scenario(plant="modal")


# --- result -----------------------------------------------------------------------------------


def test_result_carries_body_b_and_the_extra_series_and_round_trips(synchronized, tmp_path):
    result = synchronized["mujoco"]
    s = result.series
    assert set(s) == {*SERIES, *EXTRA_SERIES}
    np.testing.assert_allclose(s["hub_angle"], s["theta_a"] + s["phi"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(s["torque"], s["U_B"])
    np.testing.assert_allclose(s["error"], s["hub_angle"] - SLEW, rtol=0, atol=1e-15)
    save_result(result, tmp_path)
    again = load_r2p2_result(tmp_path)
    assert again.metrics() == result.metrics()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["limit_U_A"] == DEFAULT_R2P2.max_torque_a
    assert summary["peak_U_A"] <= summary["limit_U_A"]


def test_t_rigid_is_eq_10_of_the_equivalent_system(synchronized):
    p, limits = DEFAULT_R2P2, synchronized_limits(DEFAULT_R2P2)
    mu = p.mass_a * p.mass_b / (p.mass_a + p.mass_b)
    i_sys = p.inertia_a + p.inertia_b + mu * (p.arm_a + p.arm_b) ** 2
    expected = 2.0 * math.sqrt(i_sys * SLEW / limits.U_A)
    assert synchronized["rigid"].metrics()["t_rigid"] == pytest.approx(expected, rel=1e-12)


def test_body_b_view_rebuilds_the_planned_switching_line(synchronized):
    from spaceslew.viz.plots import result_switching_function

    result = synchronized["rigid"]
    settings = {k[7:]: v for k, v in result.metadata["controller_settings"].items()}
    law = SmoothSlew(
        settings["inertia"],
        settings["max_torque"],
        **{k: settings[k] for k in ("T1", "alpha", "beta", "phi", "tanh_unit")},
    )
    law.plan(0.0, Measurement(0.0, 0.0), Target(angle=SLEW))
    switching = result_switching_function(body_b_run(result))
    fast = np.array([-1.0])  # rad/s: on the line's vertical part, s = e - |e_line|
    assert switching(np.zeros(1), fast)[0] == pytest.approx(-abs(law.line_angle), rel=1e-9)


# --- CLI, replay, figures ------------------------------------------------------------------


def test_cli_prints_the_r2p2_metrics(capsys):
    argv = ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--duration", "1"]
    assert main([*argv, "--control-dt", "0.005", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    for key in ("settle_time", "max_abs_phi_deg", "max_abs_Y", "peak_U_A", "limit_F_y"):
        assert key in summary
    assert main(["r2p2", "--scenario", "synchronized", "--rerun"]) == 2
    assert "--out" in capsys.readouterr().err


def _read(path) -> dict[str, dict[str, np.ndarray]]:
    import pyarrow as pa
    from rerun.chunk import RrdReader

    columns: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            column = batch.column(name)
            if pa.types.is_duration(column.type):
                column = column.cast(pa.int64())
            columns[chunk.entity_path][name].extend(column.to_pylist())
    return {e: {k: np.array(v) for k, v in c.items()} for e, c in columns.items()}


def _yaw(quaternions_xyzw: np.ndarray) -> np.ndarray:
    q = np.asarray(quaternions_xyzw, dtype=float).reshape(-1, 4)
    return 2.0 * np.arctan2(q[:, 2], q[:, 3])


@pytest.mark.parametrize("plant", ["mujoco", "rigid"])
def test_replay_poses_both_bodies_and_the_joint(plant, tmp_path):
    from spaceslew.viz.recording import frame_indices, write_scene
    from spaceslew.viz.two_body_replay import SCENE

    result = run(short("synchronized", plant, offset=Y0, duration=1.0))
    data = _read(write_scene(SCENE, result, tmp_path / "replay.rrd"))
    frames = frame_indices(result.t)
    for body, angle in (("body_a", "theta_a"), ("body_b", "hub_angle")):
        yaw = _yaw(data[f"/world/{body}"]["Transform3D:quaternion"])
        np.testing.assert_allclose(yaw, result.series[angle][frames], rtol=0, atol=1e-6)
    a = data["/world/body_a"]["Transform3D:translation"].reshape(-1, 3)
    joint = data["/world/gimbal"]["Transform3D:translation"].reshape(-1, 3)
    theta = result.series["theta_a"][frames]
    lateral = -np.sin(theta) * (joint - a)[:, 0] + np.cos(theta) * (joint - a)[:, 1]
    # rerun stores translations as float32: ~1e-7 m at metre-sized positions
    np.testing.assert_allclose(lateral, result.series["lateral_y"][frames], rtol=0, atol=1e-6)
    assert "/plots/U_A/U_A" in data and "/world/gimbal/joint" in data


def test_replay_refuses_a_single_body_result(tmp_path):
    from spaceslew.sim.results import SlewResult
    from spaceslew.viz.recording import write_scene
    from spaceslew.viz.two_body_replay import SCENE

    n = 3
    series = {name: np.zeros(n) for name in SERIES}
    plain = SlewResult(series, "qpos", np.zeros((n, 2)), {"plant": "mujoco"})
    with pytest.raises(ParameterError, match="not an R2P2 result"):
        write_scene(SCENE, plain, tmp_path / "x.rrd")


def test_fig8_and_its_companion_are_drawn_with_labelled_axes(tmp_path):
    from spaceslew.viz import two_body_figures
    from spaceslew.viz.figures import FigureCatalogue, FigureOptions, make_figures

    catalogue = FigureCatalogue.of(two_body_figures.FIGURES)
    options = FigureOptions(plant="modal", quick=True, replays=False)
    report = make_figures(tmp_path, options, progress=False, catalogue=catalogue)
    assert [p.name for p in report.pngs] == ["fig8.png", "fig8_flexible_only.png"]
    assert [r.result.metadata["plant"] for r in report.runs] == ["rigid", "rigid"]
    for record in report.runs:
        fig = two_body_figures.plot_r2p2(load_r2p2_result(record.directory), "t")
        assert len(fig.axes) == 6
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label and label.endswith(")"), label
