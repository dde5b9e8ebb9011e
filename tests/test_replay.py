"""Replays: the .rrd is valid for rerun, holds the 3D entities and the series at the
stored times, reproduces the stored deflection, and is written atomically, fast and
without network access."""

from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import sys
import time
from collections import defaultdict

import numpy as np
import pytest

from spaceslew.cli import replay as cli_replay
from spaceslew.errors import ParameterError
from spaceslew.models.mjcf import DEFAULT_N_SEGMENTS, element_layout, spacecraft_model
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.results import SlewResult, save_result
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.viz.recording import REPLAY_FILE, frame_indices, rerun_cli, rerun_cli_env
from spaceslew.viz.replay import write_replay
from spaceslew.viz.spacecraft_replay import body_poses

#: Short runs: 1.2 s of a 15 deg slew at a 2 ms control period, 4 segments.
N_SEGMENTS = 4
DURATION_S = 1.2
CONTROL_DT_S = 2e-3


def _run(plant: str, law: str) -> SlewResult:
    scenario = rest_to_rest(
        15.0,
        plant=plant,
        law=law,
        settings={} if law == "bang-bang" else {"T1": 0.35, "alpha": 0.93, "beta": 0.97},
        n_segments=N_SEGMENTS,
        duration=DURATION_S,
        control_dt=CONTROL_DT_S,
    )
    return run(scenario)


@pytest.fixture(scope="module")
def mujoco_result() -> SlewResult:
    return _run("mujoco", "smooth")


@pytest.fixture(scope="module")
def modal_result() -> SlewResult:
    return _run("modal", "bang-bang")


@pytest.fixture(scope="module", params=["mujoco", "modal"])
def replay(request, mujoco_result, modal_result, tmp_path_factory):
    result = mujoco_result if request.param == "mujoco" else modal_result
    path = write_replay(result, tmp_path_factory.mktemp(request.param) / REPLAY_FILE)
    return result, path


def _read(path) -> dict[str, dict[str, np.ndarray]]:
    """Entity path -> {column name: values} of the recording (rows of all chunks)."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    columns: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name == "rerun.controls.RowId":
                continue
            column = batch.column(name)
            if pa.types.is_duration(column.type):
                column = column.cast(pa.int64())  # ns
            columns[chunk.entity_path][name].extend(column.to_pylist())
    return {entity: {k: np.array(v) for k, v in cols.items()} for entity, cols in columns.items()}


def _yaw(quaternions_xyzw: np.ndarray) -> np.ndarray:
    q = np.asarray(quaternions_xyzw, dtype=float).reshape(-1, 4)
    return 2.0 * np.arctan2(q[:, 2], q[:, 3])


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def test_rrd_passes_rerun_verify(replay):
    cli = rerun_cli()
    if cli is None:
        pytest.skip("no rerun CLI beside the Python executable nor on PATH (rerun-sdk)")
    _, path = replay
    done = subprocess.run(
        [str(cli), "rrd", "verify", str(path)],
        env=rerun_cli_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_read_back_3d_entities_at_the_frame_times(replay):
    result, path = replay
    data = _read(path)
    frames = frame_indices(result.t)
    times_ns = np.round(result.t[frames] * 1e9)
    bodies = ["hub", "wheel", "app0_root", *(f"app{k}_seg{N_SEGMENTS - 1}" for k in range(4))]
    for body in bodies:
        entity = data[f"/world/{body}"]
        assert np.array_equal(entity["time"], times_ns), body
        assert entity["Transform3D:translation"].shape[0] == len(frames), body
    hub_yaw = _yaw(data["/world/hub"]["Transform3D:quaternion"])
    assert np.allclose(_wrap(hub_yaw - result.hub_angle[frames]), 0.0, atol=1e-6)
    target_yaw = _yaw(data["/world/target"]["Transform3D:quaternion"])
    assert np.allclose(_wrap(target_yaw - result.target_angle[frames]), 0.0, atol=1e-6)
    for static in ("/world/hub/pointer", "/world/wheel/spin_marker", "/phase/trajectory"):
        assert static in data


def test_read_back_scalar_series_at_every_sample(replay):
    result, path = replay
    data = _read(path)
    times_ns = np.round(result.t * 1e9)
    expected = {
        "/plots/error/e_deg": np.degrees(result.error),
        "/plots/rate/e_dot_deg_s": np.degrees(result.error_rate),
        "/plots/torque/u_Nm": result.torque,
        "/plots/tip/tip_deflection_mm": 1e3 * result.tip_deflection,
    }
    for entity, values in expected.items():
        assert np.array_equal(data[entity]["time"], times_ns), entity
        assert np.allclose(data[entity]["Scalars:scalars"].ravel(), values, rtol=0, atol=1e-12)
    energy = data["/plots/energy/log10_elastic_energy_J"]["Scalars:scalars"].ravel()
    positive = result.elastic_energy > 1e-16
    assert np.allclose(10.0 ** energy[positive], result.elastic_energy[positive], rtol=1e-9)
    u0 = result.metadata["max_torque"]
    assert np.all(data["/plots/torque/plus_u0_Nm"]["Scalars:scalars"] == u0)
    assert np.all(data["/plots/torque/minus_u0_Nm"]["Scalars:scalars"] == -u0)


def _tip_lateral(result: SlewResult, exaggeration: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Appendage 0's tip offset (m) from its undeformed line, in the hub frame, computed
    from the replay's body poses; and the frame indices."""
    poses = body_poses(result, exaggeration)
    names = [poses.model.body(b).name for b in poses.bodies]
    n_segments = sum(name.startswith("app0_seg") for name in names)
    hub, last = names.index("hub"), names.index(f"app0_seg{n_segments - 1}")
    tip_piece = element_layout(DEFAULT_SPACECRAFT.appendage_length, n_segments)[-1].length
    lateral = []
    for frame in range(len(poses.times)):
        hub_rot = _rotation(poses.xquat[frame, hub])
        tip = poses.xpos[frame, last] + _rotation(poses.xquat[frame, last]) @ [tip_piece, 0, 0]
        lateral.append((hub_rot.T @ (tip - poses.xpos[frame, hub]))[1])
    return np.array(lateral), frame_indices(result.t)


def _rotation(wxyz: np.ndarray) -> np.ndarray:
    import mujoco

    matrix = np.empty(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(wxyz, dtype=float))
    return matrix.reshape(3, 3)


def test_mujoco_replay_reproduces_the_stored_tip_deflection(mujoco_result):
    lateral, frames = _tip_lateral(mujoco_result)
    stored = mujoco_result.tip_deflection[frames]
    assert np.max(np.abs(stored)) > 1e-4  # the slew does bend the appendage
    assert np.allclose(lateral, stored, rtol=0, atol=1e-12)


def test_modal_replay_draws_the_modal_deflection(modal_result):
    """Each piece carries the modal lateral displacement across it exactly; only the
    welded root half [0, h/2] cannot bend, so the drawn tip is at w(L) - w(h/2), with
    w(h/2) = O(h^2) small at the default segment count."""
    lateral, frames = _tip_lateral(modal_result)
    assert modal_result.metadata["n_segments"] is None  # drawn with the model default
    modal = build_modal_model(DEFAULT_SPACECRAFT, n_modes=modal_result.coordinates.shape[1])
    half = element_layout(DEFAULT_SPACECRAFT.appendage_length, DEFAULT_N_SEGMENTS)[0].end
    root = modal.modal_displacement_field(
        modal_result.coordinates[frames], [DEFAULT_SPACECRAFT.hub_radius + half]
    )[:, 0]
    stored = modal_result.tip_deflection[frames]
    assert np.max(np.abs(stored)) > 1e-4
    assert np.allclose(lateral, stored - root, rtol=0, atol=1e-12)
    assert np.max(np.abs(root)) < 0.01 * np.max(np.abs(stored))


def test_exaggeration_scales_the_deflection_not_the_attitude(mujoco_result):
    """Joint angles are multiplied by X. With phi_i the angle of piece i (cumulative joint
    angle) and h_i its length, the tip offset is y(X) = sum h_i sin(X phi_i), so
    |y(X) - X y(1)| <= L (X^3 + X) phi_max^3 / 6 (from |sin x - x| <= |x|^3 / 6)."""
    factor = 10.0
    plain, _ = _tip_lateral(mujoco_result)
    exaggerated, _ = _tip_lateral(mujoco_result, factor)
    model = spacecraft_model(DEFAULT_SPACECRAFT, N_SEGMENTS)
    per_appendage = [
        [
            int(model.jnt_qposadr[j])
            for j in range(model.njnt)
            if model.joint(j).name.startswith(f"app{k}_")
        ]
        for k in range(DEFAULT_SPACECRAFT.n_appendages)
    ]
    phi_max = max(
        float(np.max(np.abs(np.cumsum(mujoco_result.coordinates[:, adr], axis=1))))
        for adr in per_appendage
    )
    bound = DEFAULT_SPACECRAFT.appendage_length * (factor**3 + factor) * phi_max**3 / 6.0
    assert np.max(np.abs(exaggerated - factor * plain)) <= bound
    assert bound < 0.05 * factor * np.max(np.abs(plain))  # the check is not vacuous
    poses, exaggerated_poses = body_poses(mujoco_result), body_poses(mujoco_result, factor)
    hub = [poses.model.body(b).name for b in poses.bodies].index("hub")
    assert np.array_equal(exaggerated_poses.xquat[:, hub], poses.xquat[:, hub])


def test_negative_exaggeration_is_refused(mujoco_result, tmp_path):
    with pytest.raises(ParameterError, match="exaggeration"):
        write_replay(mujoco_result, tmp_path / "x.rrd", exaggeration=-1.0)


def test_interrupted_write_leaves_nothing(mujoco_result, tmp_path, monkeypatch):
    import spaceslew.viz.spacecraft_replay as replay_module

    def fail(*args, **kwargs):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(replay_module, "_log_series", fail)
    with pytest.raises(RuntimeError, match="interrupted"):
        write_replay(mujoco_result, tmp_path / REPLAY_FILE)
    assert list(tmp_path.iterdir()) == []


def _long_result(template: SlewResult, duration_s: float = 20.0, dt: float = 1e-3) -> SlewResult:
    """A 20 s, 1 kHz result on the default model (values recycled: only sizes matter)."""
    n = round(duration_s / dt) + 1
    series = {name: np.resize(values, n) for name, values in template.series.items()}
    series["t"] = np.arange(n) * dt
    nq = spacecraft_model(DEFAULT_SPACECRAFT, DEFAULT_N_SEGMENTS).nq
    coordinates = np.zeros((n, nq))
    coordinates[:, 0] = series["hub_angle"]
    metadata = {**template.metadata, "n_segments": DEFAULT_N_SEGMENTS, "control_dt": dt}
    return SlewResult(series, "qpos", coordinates, metadata)


def test_a_20_s_run_at_1_khz_writes_in_under_a_second(mujoco_result, tmp_path):
    long_run = _long_result(mujoco_result)
    write_replay(long_run, tmp_path / "warm.rrd")  # imports and first-use costs
    start = time.perf_counter()
    write_replay(long_run, tmp_path / REPLAY_FILE)
    assert time.perf_counter() - start < 1.0


@pytest.mark.skipif(shutil.which("strace") is None, reason="strace is not installed")
def test_writing_a_replay_opens_no_network_connection(mujoco_result, tmp_path):
    save_result(mujoco_result, tmp_path / "run")
    script = (
        "from spaceslew.sim.results import load_result; "
        "from spaceslew.viz.replay import write_replay;"
        f"write_replay(load_result({str(tmp_path / 'run')!r}), {str(tmp_path / 'x.rrd')!r})"
    )
    log = tmp_path / "strace.log"
    done = subprocess.run(
        [
            "strace",
            "-f",
            "-qq",
            "-e",
            "trace=connect",
            "-o",
            str(log),
            sys.executable,
            "-c",
            script,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if done.returncode != 0 and not (tmp_path / "x.rrd").exists():
        pytest.skip(f"strace cannot trace here: {done.stderr.strip()[:200]}")
    calls = [line for line in log.read_text().splitlines() if "AF_INET" in line]
    assert calls == []
    assert (tmp_path / "x.rrd").stat().st_size > 0


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="spaceslew")
    cli_replay.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_writes_replay_beside_the_result(mujoco_result, tmp_path, capsys):
    save_result(mujoco_result, tmp_path / "run")
    assert _cli(["replay", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / REPLAY_FILE).stat().st_size > 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "run" / REPLAY_FILE)
    npz = tmp_path / "run" / "result.npz"
    out = tmp_path / "elsewhere" / "big.rrd"
    assert _cli(["replay", str(npz), "-o", str(out), "--exaggeration", "20"]) == 0
    assert out.stat().st_size > 0


def test_cli_refuses_a_missing_result(tmp_path):
    from spaceslew.cli import SUBCOMMANDS, main

    with pytest.raises(ParameterError, match="no saved result"):
        _cli(["replay", str(tmp_path / "nothing")])
    if "replay" in SUBCOMMANDS:
        assert main(["replay", str(tmp_path / "nothing")]) == 2
