"""A saved slew as a rerun recording (``.rrd``), written without a viewer.

``write_replay(result, "replay.rrd")`` reads a :class:`~spaceslew.results.SlewResult`
(it never re-runs the simulation) and writes, on one timeline ``time`` (s):

* ``/world``: the spacecraft seen along the slew axis. One entity per MuJoCo body
  (``/world/hub``, ``/world/wheel``, ``/world/app{k}_root``, ``/world/app{k}_seg{j}``)
  with its geoms as static shapes and its pose as a ``Transform3D`` at every 3D frame;
  ``/world/wheel/spin_marker`` (a bar on the wheel, turning with it),
  ``/world/hub/pointer`` (the hub's attitude) and ``/world/target`` (an arrow at
  ``target_angle``).

  - MuJoCo results: the stored ``qpos`` rows, posed by ``mj_kinematics`` on the model
    rebuilt from the metadata (spacecraft parameters and segment count).
  - Modal results: the same model's bodies, posed from the modal deflection
    ``w(x) = modal_displacement_field(eta, x)``: each rigid piece of the
    rigid-finite-element chain takes the angle of its chord of ``w`` (an O(h^2)
    approximation of the beam shape). The modal model has no wheel, so the wheel (and its
    marker) is drawn fixed to the hub: its spin angle is not known.

  ``exaggeration`` multiplies the elastic deflection only (the appendage joint angles
  for MuJoCo, ``w`` for modal); the hub and the target keep their true angles.
* ``/plots``: error (deg), error and hub rate (deg/s), torque (N*m) with the ``+/-u0``
  limits, ``log10`` of the elastic energy (rerun has no log axis: the entity is named
  ``log10_elastic_energy_J``; energies below :data:`ENERGY_FLOOR_J` are clipped to it),
  tip deflection (mm); every control sample.
* ``/phase``: the phase plane (e in deg on x, e_dot in deg/s on y): the whole
  trajectory, the current state, and the switching curve ``s = 0`` of the run's law.

A blueprint lays these out (3D and phase plane on the left, the time series on the
right). Everything is logged in bulk with ``send_columns``. The file is written to a
temporary name beside ``path`` and renamed when complete.

No network. Writing a file with the rerun SDK opens no socket (checked with
``strace -f -e trace=connect``). The only telemetry the SDK itself can start is its
OpenTelemetry tracing (``TELEMETRY_ENABLED``, off unless set to true); it is forced off
here before rerun is imported. The rerun *viewer/CLI* (``rerun rrd verify``...) sends
usage analytics unless ``CI`` is set or ``rerun analytics disable`` was run:
:func:`rerun_cli_env` gives an environment for calling it without that.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from spaceslew import plots
from spaceslew.atomic import staged_file
from spaceslew.errors import ParameterError, require_positive
from spaceslew.params import SpacecraftParams
from spaceslew.results import SlewResult

os.environ["TELEMETRY_ENABLED"] = "false"  # rerun's OpenTelemetry tracing: never on

#: Rate of the 3D frames, Hz (the time series keep every control sample). 100 Hz shows
#: the appendage modes of the default spacecraft (first ~1 Hz) without aliasing and
#: keeps the write of a 20 s run well under a second.
FRAME_RATE_HZ = 100.0
#: J, floor of the log10 energy series (log10 of 0 J is -inf).
ENERGY_FLOOR_J = 1e-16
APPLICATION_ID = "spaceslew"
#: File name of a run's replay, beside its result.npz.
REPLAY_FILE = "replay.rrd"
TIMELINE = "time"
#: Environment variable that turns the rerun CLI's usage analytics off (rerun 0.41,
#: re_analytics: the pipeline is not started when ``CI`` is set).
ANALYTICS_OFF_ENV = {"CI": "1"}

_COLOURS = {
    "hub": (140, 153, 178),
    "wheel": (77, 77, 90),
    "marker": (230, 60, 50),
    "appendage": (217, 191, 51),
    "target": (40, 170, 80),
    "pointer": (60, 110, 220),
    "trajectory": (31, 119, 180),
    "state": (230, 60, 50),
    "switching": (214, 39, 40),
    "axes": (150, 150, 150),
    "limit": (120, 120, 120),
}


def _rerun() -> Any:
    import rerun

    return rerun


# --- poses -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Poses:
    """World poses of the model's bodies at the 3D frames.

    Attributes:
        model: the MuJoCo model the bodies belong to.
        bodies: body ids (those with geoms), in logging order.
        times: s, (n_frames,).
        xpos: m, (n_frames, n_bodies, 3).
        xquat: (n_frames, n_bodies, 4), MuJoCo order (w, x, y, z).
    """

    model: Any
    bodies: list[int]
    times: np.ndarray
    xpos: np.ndarray
    xquat: np.ndarray


def frame_indices(t: np.ndarray, rate_hz: float = FRAME_RATE_HZ) -> np.ndarray:
    """Indices of the samples shown in 3D: about ``rate_hz`` per second, last included."""
    require_positive("rate_hz", rate_hz)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    stride = max(1, round(1.0 / (rate_hz * dt)))
    return np.union1d(np.arange(0, len(t), stride), [len(t) - 1])


def _spacecraft_of(result: SlewResult) -> SpacecraftParams:
    table = result.metadata.get("spacecraft")
    if not isinstance(table, dict):
        raise ParameterError("result metadata has no 'spacecraft' parameter table")
    return SpacecraftParams.from_dict(table)


def _n_segments_of(result: SlewResult) -> int:
    from spaceslew.mjcf import DEFAULT_N_SEGMENTS

    n = result.metadata.get("n_segments")
    return DEFAULT_N_SEGMENTS if n is None else int(n)


def _joint_address(model: Any, name: str) -> int:
    import mujoco

    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if joint < 0:
        raise ParameterError(f"model has no joint {name!r}")
    return int(model.jnt_qposadr[joint])


def _elastic_addresses(model: Any) -> np.ndarray:
    """qpos addresses of the appendage joints (every joint but the hub and the wheel)."""
    rigid = {_joint_address(model, "hub_hinge"), _joint_address(model, "wheel_spin")}
    return np.array([int(a) for a in model.jnt_qposadr if int(a) not in rigid], dtype=int)


def body_poses(
    result: SlewResult, exaggeration: float = 1.0, rate_hz: float = FRAME_RATE_HZ
) -> Poses:
    """World poses of every body with geoms, at the 3D frames of ``result``."""
    from spaceslew.mjcf import spacecraft_model

    require_positive("exaggeration", exaggeration, allow_zero=True)
    params = _spacecraft_of(result)
    model = spacecraft_model(params, _n_segments_of(result))
    frames = frame_indices(result.t, rate_hz)
    if result.coordinate_name == "qpos":
        qpos = _mujoco_qpos(result, model, frames, exaggeration)
    else:
        qpos = modal_qpos(result, model, params, frames, exaggeration)
    return _kinematics(model, qpos, result.t[frames])


def _mujoco_qpos(
    result: SlewResult, model: Any, frames: np.ndarray, exaggeration: float
) -> np.ndarray:
    qpos = np.array(result.coordinates[frames], dtype=float)
    if qpos.shape[1] != model.nq:
        raise ParameterError(
            f"stored qpos has {qpos.shape[1]} coordinates, the model rebuilt from the "
            f"metadata has nq = {model.nq}"
        )
    elastic = _elastic_addresses(model)
    qpos[:, elastic] *= exaggeration
    return qpos


def modal_qpos(
    result: SlewResult,
    model: Any,
    params: SpacecraftParams,
    frames: np.ndarray,
    exaggeration: float,
) -> np.ndarray:
    """qpos of the MuJoCo model that draws a modal result's deflected shape.

    Piece ``i`` of the chain spans ``[b_i, b_i+1]`` (m from the root,
    :func:`spaceslew.mjcf.element_layout`, length ``h_i``). It is turned by
    ``phi_i = arcsin(X (w(b_i+1) - w(b_i)) / h_i)`` (``X`` the exaggeration), so that its
    lateral extent is exactly the modal model's (linear) lateral displacement across it;
    ``phi_0 = 0`` (the welded root half), and joint ``j`` (between pieces ``j`` and
    ``j+1``) gets ``phi_j+1 - phi_j``. The drawn tip is then at ``X (w(L) - w(h/2))``
    laterally: off by the root half's ``w(h/2) = O(h^2)``. Every appendage bends alike
    (antisymmetric modes).
    """
    from spaceslew.mjcf import element_layout
    from spaceslew.modal import DEFAULT_N_ELEMENTS, build_modal_model

    eta = np.asarray(result.coordinates[frames], dtype=float)
    n_elements = int(result.metadata.get("n_elements") or DEFAULT_N_ELEMENTS)
    modal = build_modal_model(params, n_elements=n_elements, n_modes=eta.shape[1])
    pieces = element_layout(params.appendage_length, _n_segments_of(result))
    bounds = np.array([p.start for p in pieces] + [pieces[-1].end])
    w = exaggeration * modal.modal_displacement_field(eta, params.hub_radius + bounds)
    chord = np.arcsin(np.clip(np.diff(w, axis=1) / np.diff(bounds), -1.0, 1.0))
    chord[:, 0] = 0.0
    joints = np.diff(chord, axis=1)  # (n_frames, n_segments)
    qpos = np.zeros((len(frames), model.nq))
    qpos[:, _joint_address(model, "hub_hinge")] = result.hub_angle[frames]
    for k in range(params.n_appendages):
        for j in range(joints.shape[1]):
            qpos[:, _joint_address(model, f"app{k}_j{j}")] = joints[:, j]
    return qpos


def _kinematics(model: Any, qpos: np.ndarray, times: np.ndarray) -> Poses:
    import mujoco

    data = mujoco.MjData(model)
    bodies = sorted({int(b) for b in model.geom_bodyid if b > 0})
    xpos = np.empty((len(qpos), len(bodies), 3))
    xquat = np.empty((len(qpos), len(bodies), 4))
    for frame, row in enumerate(qpos):
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        xpos[frame] = data.xpos[bodies]
        xquat[frame] = data.xquat[bodies]
    return Poses(model, bodies, np.asarray(times, dtype=float), xpos, xquat)


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) quaternions -> rerun (x, y, z, w)."""
    return np.roll(np.asarray(wxyz, dtype=float), -1, axis=-1)


def _yaw_xyzw(angle: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternions of rotations by ``angle`` rad about z."""
    half = 0.5 * np.asarray(angle, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


# --- logging -----------------------------------------------------------------------------


def _body_name(model: Any, body: int) -> str:
    import mujoco

    return str(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body))


def _geom_shapes(rec: Any, rr: Any, model: Any, body: int, path: str) -> None:
    """Log the geoms of ``body`` as static shapes in the body frame of entity ``path``."""
    import mujoco

    name = _body_name(model, body)
    colour = _COLOURS.get(name, _COLOURS["appendage"])
    for geom in np.flatnonzero(model.geom_bodyid == body):
        size, pos = model.geom_size[geom], model.geom_pos[geom]
        quat = _xyzw(model.geom_quat[geom])
        kind = model.geom_type[geom]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            shape = rr.Boxes3D(
                half_sizes=[size],
                centers=[pos],
                quaternions=[quat],
                colors=colour,
                fill_mode="solid",
            )
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            shape = rr.Cylinders3D(
                lengths=[2.0 * size[1]],
                radii=[size[0]],
                centers=[pos],
                quaternions=[quat],
                colors=colour,
                fill_mode="solid",
            )
        else:
            continue  # the spacecraft model has boxes and cylinders only
        rec.log(f"{path}/geom{geom}", shape, static=True)


def log_bodies(rec: Any, rr: Any, poses: Poses) -> Any:
    """Every posed body under ``/world/<body name>``: its geoms (static) and its pose at
    each 3D frame (one bulk ``send_columns``); returns the frames' time column."""
    model = poses.model
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    time = rr.TimeColumn(TIMELINE, duration=poses.times)
    for index, body in enumerate(poses.bodies):
        path = f"/world/{_body_name(model, body)}"
        _geom_shapes(rec, rr, model, body, path)
        rec.send_columns(
            path,
            indexes=[time],
            columns=rr.Transform3D.columns(
                translation=poses.xpos[:, index], quaternion=_xyzw(poses.xquat[:, index])
            ),
        )
    return time


def _log_world(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    time = log_bodies(rec, rr, poses)
    _log_markers(rec, rr, result, poses, time)


def _log_markers(rec: Any, rr: Any, result: SlewResult, poses: Poses, time: Any) -> None:
    """The wheel's spin bar, the hub's pointer and the target arrow."""
    import mujoco

    model = poses.model
    params = _spacecraft_of(result)
    reach = 1.15 * (params.hub_radius + params.appendage_length)
    wheel_geom = int(
        np.flatnonzero(
            model.geom_bodyid == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "wheel")
        )[0]
    )
    radius, half_height = model.geom_size[wheel_geom][:2]
    top = model.geom_pos[wheel_geom][2] + half_height
    rec.log(
        "/world/wheel/spin_marker",
        rr.Boxes3D(
            half_sizes=[[0.5 * radius, 0.12 * radius, 0.2 * half_height]],
            centers=[[0.5 * radius, 0.0, top]],
            colors=_COLOURS["marker"],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        "/world/hub/pointer",
        rr.Arrows3D(
            vectors=[[reach, 0.0, 0.0]],
            origins=[[0.0, 0.0, 0.05]],
            colors=_COLOURS["pointer"],
            labels="hub attitude",
        ),
        static=True,
    )
    rec.log(
        "/world/target",
        rr.Arrows3D(
            vectors=[[reach, 0.0, 0.0]],
            origins=[[0.0, 0.0, 0.06]],
            colors=_COLOURS["target"],
            labels="target",
        ),
        static=True,
    )
    frames = np.searchsorted(result.t, poses.times)
    rec.send_columns(
        "/world/target",
        indexes=[time],
        columns=rr.Transform3D.columns(quaternion=_yaw_xyzw(result.target_angle[frames])),
    )


def _series(result: SlewResult) -> dict[str, tuple[np.ndarray, str]]:
    """Entity path -> (values, legend name) of the time series."""
    energy = np.maximum(result.elastic_energy, ENERGY_FLOOR_J)
    return {
        "/plots/error/e_deg": (np.degrees(result.error), "error e (deg)"),
        "/plots/rate/e_dot_deg_s": (np.degrees(result.error_rate), "error rate ė (deg/s)"),
        "/plots/rate/hub_rate_deg_s": (np.degrees(result.hub_rate), "hub rate θ̇ (deg/s)"),
        "/plots/torque/u_Nm": (result.torque, "torque u (N·m)"),
        "/plots/energy/log10_elastic_energy_J": (
            np.log10(energy),
            "log10 elastic energy (log10 J)",
        ),
        "/plots/tip/tip_deflection_mm": (1e3 * result.tip_deflection, "tip deflection (mm)"),
    }


def _log_series(rec: Any, rr: Any, result: SlewResult) -> None:
    time = rr.TimeColumn(TIMELINE, duration=result.t)
    for path, (values, name) in _series(result).items():
        rec.log(path, rr.SeriesLines(names=name), static=True)
        rec.send_columns(path, indexes=[time], columns=rr.Scalars.columns(scalars=values))
    u0 = float(result.metadata["max_torque"])
    ends = rr.TimeColumn(TIMELINE, duration=[result.t[0], result.t[-1]])
    for sign, label in ((1.0, "plus"), (-1.0, "minus")):
        path = f"/plots/torque/{label}_u0_Nm"
        rec.log(
            path,
            rr.SeriesLines(names=f"{'+' if sign > 0 else '−'}u0 (N·m)", colors=_COLOURS["limit"]),
            static=True,
        )
        rec.send_columns(path, indexes=[ends], columns=rr.Scalars.columns(scalars=[sign * u0] * 2))


def _log_phase(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    e, rate = np.degrees(result.error), np.degrees(result.error_rate)
    plane = np.stack([e, rate, np.zeros_like(e)], axis=1)
    rec.log("/phase", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "/phase/trajectory",
        rr.LineStrips3D([plane], colors=_COLOURS["trajectory"], labels="e (deg), ė (deg/s)"),
        static=True,
    )
    e_lim, rate_lim = plots.phase_limits([result])
    axes = [
        [[e_lim[0], 0.0, 0.0], [e_lim[1], 0.0, 0.0]],
        [[0.0, rate_lim[0], 0.0], [0.0, rate_lim[1], 0.0]],
    ]
    rec.log(
        "/phase/axes",
        rr.LineStrips3D(axes, colors=_COLOURS["axes"], labels=["e (deg)", "ė (deg/s)"]),
        static=True,
    )
    switching = plots.result_switching_function(result)
    if switching is not None:
        lines = [
            np.column_stack([line, np.zeros(len(line))])
            for line in plots.switching_curve(switching, e_lim, rate_lim)
        ]
        if lines:
            rec.log(
                "/phase/switching_curve",
                rr.LineStrips3D(lines, colors=_COLOURS["switching"], labels="s = 0"),
                static=True,
            )
    frames = np.searchsorted(result.t, poses.times)
    rec.log(
        "/phase/state",
        rr.Points3D.from_fields(radii=0.01 * (e_lim[1] - e_lim[0]), colors=_COLOURS["state"]),
        static=True,
    )
    rec.send_columns(
        "/phase/state",
        indexes=[rr.TimeColumn(TIMELINE, duration=poses.times)],
        columns=rr.Points3D.columns(positions=plane[frames]),
    )


def blueprint(result: SlewResult) -> Any:
    """The layout: 3D (top view) and phase plane left, the time series right."""
    rr = _rerun()
    rrb = rr.blueprint
    params = _spacecraft_of(result)
    height = 3.0 * (params.hub_radius + params.appendage_length)
    e_lim, rate_lim = plots.phase_limits([result])
    centre = [0.5 * sum(e_lim), 0.5 * sum(rate_lim), 0.0]
    span = 1.6 * max(e_lim[1] - e_lim[0], rate_lim[1] - rate_lim[0])
    top_view = rrb.EyeControls3D(
        position=[0.0, 0.0, height], look_target=[0.0, 0.0, 0.0], eye_up=[0.0, 1.0, 0.0]
    )
    phase_view = rrb.EyeControls3D(
        position=[centre[0], centre[1], span], look_target=centre, eye_up=[0.0, 1.0, 0.0]
    )
    left = rrb.Vertical(
        rrb.Spatial3DView(
            origin="/world", name="spacecraft (slew axis towards you)", eye_controls=top_view
        ),
        rrb.Spatial3DView(
            origin="/phase", name="phase plane: e (deg) → , ė (deg/s) ↑", eye_controls=phase_view
        ),
        row_shares=[3, 2],
    )
    right = rrb.Vertical(
        rrb.TimeSeriesView(origin="/plots/error", name="error e (deg)"),
        rrb.TimeSeriesView(origin="/plots/rate", name="rates (deg/s)"),
        rrb.TimeSeriesView(origin="/plots/torque", name="torque u (N·m), ±u0"),
        rrb.TimeSeriesView(origin="/plots/energy", name="log10 elastic energy (log10 J)"),
        rrb.TimeSeriesView(origin="/plots/tip", name="tip deflection (mm)"),
    )
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[3, 2]), collapse_panels=True)


# --- the file ----------------------------------------------------------------------------


def write_replay(
    result: SlewResult,
    path: str | Path,
    exaggeration: float = 1.0,
    rate_hz: float = FRAME_RATE_HZ,
) -> Path:
    """Write ``result`` as a rerun recording at ``path`` (see the module docstring).

    Args:
        result: a saved or fresh slew result.
        path: the ``.rrd`` file to write (its directory is created if needed).
        exaggeration: factor on the elastic deflection in 3D (>= 0; 0 draws it rigid).
        rate_hz: 3D frames per second of simulated time.

    Returns:
        The path written.
    """
    require_positive("exaggeration", exaggeration, allow_zero=True)
    if result.metadata.get("system") == "r2p2":  # two-body results have their own scene
        from spaceslew.r2p2_replay import write_r2p2_replay

        return write_r2p2_replay(result, path, exaggeration, rate_hz)
    poses = body_poses(result, exaggeration, rate_hz)

    def log(rec: Any, rr: Any) -> None:
        _log_world(rec, rr, result, poses)
        _log_series(rec, rr, result)
        _log_phase(rec, rr, result, poses)

    return write_recording(path, _recording_name(result, exaggeration), blueprint(result), log)


def write_recording(
    path: str | Path, name: str, default_blueprint: Any, log: Callable[[Any, Any], None]
) -> Path:
    """Write one rerun recording to ``path`` atomically: ``log(rec, rr)`` logs its content."""
    path = Path(path)
    rr = _rerun()
    with staged_file(path) as temporary:
        rec = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
        try:
            rec.save(temporary, default_blueprint=default_blueprint)
            rec.send_recording_name(name)
            log(rec, rr)
            rec.flush()
        finally:
            rec.disconnect()
    return path


def _recording_name(result: SlewResult, exaggeration: float) -> str:
    meta = result.metadata
    name = f"{meta.get('law', 'slew')} on {meta.get('plant', '?')}"
    return name if exaggeration == 1.0 else f"{name} (deflection x{exaggeration:g})"


def default_replay_path(result_path: str | Path) -> Path:
    """``replay.rrd`` in a result directory, or beside a result ``.npz`` file."""
    path = Path(result_path)
    return (path if path.is_dir() else path.parent) / REPLAY_FILE


# --- the rerun CLI -------------------------------------------------------------------------


def rerun_cli() -> Path | None:
    """The ``rerun`` executable installed with rerun-sdk beside this Python, if any."""
    beside = Path(sys.executable).parent / "rerun"
    if beside.is_file() and os.access(beside, os.X_OK):
        return beside
    found = shutil.which("rerun")
    return Path(found) if found else None


def rerun_cli_env() -> dict[str, str]:
    """The environment for running the rerun CLI with its usage analytics off."""
    return {**os.environ, **ANALYTICS_OFF_ENV}
