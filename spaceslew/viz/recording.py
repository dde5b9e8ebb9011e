"""The rerun recording writer shared by every scene (spacecraft, two-body).

A scene logs its bodies, markers and series through the helpers here, on one timeline
``time`` (s): :class:`Poses` from stored generalised coordinates (``mj_kinematics``),
``log_bodies`` (geoms static, poses in bulk with ``send_columns``), ``log_phase`` (the
phase plane with the run's switching curve), and :func:`write_recording`, which writes
the file to a temporary name beside its path and renames it when complete.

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

from spaceslew.errors import ParameterError, require_positive
from spaceslew.io.atomic import staged_file
from spaceslew.sim.results import SlewResult
from spaceslew.viz import plots

os.environ["TELEMETRY_ENABLED"] = "false"  # rerun's OpenTelemetry tracing: never on

#: Rate of the 3D frames, Hz (the time series keep every control sample). 100 Hz shows
#: the appendage modes of the default spacecraft (first ~1 Hz) without aliasing and
#: keeps the write of a 20 s run well under a second.
FRAME_RATE_HZ = 100.0


#: J, floor of the log10 energy series (log10 of 0 J is -inf).
ENERGY_FLOOR_J = 1e-16


APPLICATION_ID = "spaceslew"


#: Largest factor on the elastic deflection in the 3D view: the default spacecraft's
#: peak tip deflection (~1 cm on a 2 m appendage) times 1000 is already five appendage
#: lengths, a picture of nothing.
MAX_EXAGGERATION = 1000.0
#: File name of a run's replay, beside its result.npz.
REPLAY_FILE = "replay.rrd"


TIMELINE = "time"


#: Environment variable that turns the rerun CLI's usage analytics off (rerun 0.41,
#: re_analytics: the pipeline is not started when ``CI`` is set).
ANALYTICS_OFF_ENV = {"CI": "1"}


COLOURS = {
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


def rerun_module() -> Any:
    import rerun

    return rerun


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


def joint_address(model: Any, name: str) -> int:
    import mujoco

    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if joint < 0:
        raise ParameterError(f"model has no joint {name!r}")
    return int(model.jnt_qposadr[joint])


def kinematics(model: Any, qpos: np.ndarray, times: np.ndarray) -> Poses:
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


def xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) quaternions -> rerun (x, y, z, w)."""
    return np.roll(np.asarray(wxyz, dtype=float), -1, axis=-1)


def yaw_xyzw(angle: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternions of rotations by ``angle`` rad about z."""
    half = 0.5 * np.asarray(angle, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


def _body_name(model: Any, body: int) -> str:
    import mujoco

    return str(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body))


def _geom_shapes(rec: Any, rr: Any, model: Any, body: int, path: str) -> None:
    """Log the geoms of ``body`` as static shapes in the body frame of entity ``path``."""
    import mujoco

    name = _body_name(model, body)
    colour = COLOURS.get(name, COLOURS["appendage"])
    for geom in np.flatnonzero(model.geom_bodyid == body):
        size, pos = model.geom_size[geom], model.geom_pos[geom]
        quat = xyzw(model.geom_quat[geom])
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
                translation=poses.xpos[:, index], quaternion=xyzw(poses.xquat[:, index])
            ),
        )
    return time


def _log_phase_ticks(
    rec: Any, rr: Any, e_lim: tuple[float, float], rate_lim: tuple[float, float]
) -> None:
    """The phase plane's scale: each axis's end values as labelled ticks (a 3D view has no
    axes of its own), the axis names beyond the positive ends."""
    ticks = [[e, 0.0, 0.0] for e in e_lim] + [[0.0, r, 0.0] for r in rate_lim]
    labels = [f"{e:+.3g}°" for e in e_lim] + [f"{r:+.3g}°/s" for r in rate_lim]
    radius = 0.006 * max(e_lim[1] - e_lim[0], rate_lim[1] - rate_lim[0])
    rec.log(
        "/phase/ticks",
        rr.Points3D(ticks, radii=radius, colors=COLOURS["axes"], labels=labels),
        static=True,
    )


def log_phase(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    e, rate = np.degrees(result.error), np.degrees(result.error_rate)
    plane = np.stack([e, rate, np.zeros_like(e)], axis=1)
    rec.log("/phase", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        "/phase/trajectory", rr.LineStrips3D([plane], colors=COLOURS["trajectory"]), static=True
    )
    e_lim, rate_lim = plots.phase_limits([result])
    axes = [
        [[e_lim[0], 0.0, 0.0], [e_lim[1], 0.0, 0.0]],
        [[0.0, rate_lim[0], 0.0], [0.0, rate_lim[1], 0.0]],
    ]
    rec.log("/phase/axes", rr.LineStrips3D(axes, colors=COLOURS["axes"]), static=True)
    _log_phase_ticks(rec, rr, e_lim, rate_lim)
    switching = plots.result_switching_function(result)
    if switching is not None:
        lines = [
            np.column_stack([line, np.zeros(len(line))])
            for line in plots.switching_curve(switching, e_lim, rate_lim)
        ]
        if lines:
            rec.log(
                "/phase/switching_curve",
                rr.LineStrips3D(lines, colors=COLOURS["switching"], labels="s = 0"),
                static=True,
            )
    frames = np.searchsorted(result.t, poses.times)
    rec.log(
        "/phase/state",
        rr.Points3D.from_fields(radii=0.01 * (e_lim[1] - e_lim[0]), colors=COLOURS["state"]),
        static=True,
    )
    rec.send_columns(
        "/phase/state",
        indexes=[rr.TimeColumn(TIMELINE, duration=poses.times)],
        columns=rr.Points3D.columns(positions=plane[frames]),
    )


def write_recording(
    path: str | Path, name: str, default_blueprint: Any, log: Callable[[Any, Any], None]
) -> Path:
    """Write one rerun recording to ``path`` atomically: ``log(rec, rr)`` logs its content."""
    path = Path(path)
    rr = rerun_module()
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


def default_replay_path(result_path: str | Path) -> Path:
    """``replay.rrd`` in a result directory, or beside a result ``.npz`` file."""
    path = Path(result_path)
    return (path if path.is_dir() else path.parent) / REPLAY_FILE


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


# --- scenes ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Scene:
    """How one system's result is drawn: what it shows and how it lays it out.

    Attributes:
        prepare: the result as the scene reads it (checks it is of the scene's system).
        poses: ``(result, exaggeration, frames per simulated second) -> Poses``.
        log: ``(rec, rr, result, poses)``: everything the recording holds.
        blueprint: ``(result, exaggeration) ->`` the viewer layout.
        name: ``(result, exaggeration) ->`` the recording's name.
    """

    prepare: Callable[[SlewResult], SlewResult]
    poses: Callable[[SlewResult, float, float], Poses]
    log: Callable[[Any, Any, SlewResult, Poses], None]
    blueprint: Callable[[SlewResult, float], Any]
    name: Callable[[SlewResult, float], str]


def write_scene(
    scene: Scene,
    result: SlewResult,
    path: str | Path,
    exaggeration: float = 1.0,
    rate_hz: float = FRAME_RATE_HZ,
) -> Path:
    """Write ``result`` as a rerun recording of ``scene`` at ``path``.

    Args:
        scene: the system's scene.
        result: a saved or fresh result of that system.
        path: the ``.rrd`` file to write (its directory is created if needed).
        exaggeration: factor on the elastic deflection in 3D (>= 0; 0 draws it rigid).
        rate_hz: 3D frames per second of simulated time.

    Returns:
        The path written.
    """
    if require_positive("exaggeration", exaggeration, allow_zero=True) > MAX_EXAGGERATION:
        raise ParameterError(
            f"exaggeration must be within [0, {MAX_EXAGGERATION:g}], got {exaggeration!r}"
        )
    result = scene.prepare(result)
    poses = scene.poses(result, exaggeration, rate_hz)

    def log(rec: Any, rr: Any) -> None:
        scene.log(rec, rr, result, poses)

    return write_recording(
        path, scene.name(result, exaggeration), scene.blueprint(result, exaggeration), log
    )


#: Fraction of a time series panel's data range added above it, where the legend sits
#: (top left), so that no legend covers a curve.
LEGEND_HEADROOM = 0.8


def series_range(values: Any, entries: int) -> tuple[float, float]:
    """The y range of a time series panel holding ``values`` (every curve's, flattened):
    the data's range, widened above it by :data:`LEGEND_HEADROOM` per legend entry (an
    ``entries``-line legend at the top left then stays clear of the curves)."""
    low, high = float(np.nanmin(values)), float(np.nanmax(values))
    span = high - low or max(abs(high), 1.0)
    return low - 0.05 * span, high + span * LEGEND_HEADROOM * max(1, entries) / 2.0


def panel_views(
    specs: list[tuple[str, str]],
    series: dict[str, tuple[Any, str]],
    limits: dict[str, list[float]] | None = None,
) -> list[tuple[str, str, tuple[float, float]]]:
    """(origin, name, y range) of each time series panel of ``specs`` (origin, name):
    its range from the curves logged under it (``series``: path -> (values, legend)) and
    its horizontal limit lines (``limits``: origin -> values, each drawn as a +/- pair)."""
    limits = limits or {}
    views = []
    for origin, name in specs:
        curves = [
            np.asarray(v, dtype=float)
            for p, (v, _) in series.items()
            if p.startswith(origin + "/")
        ]
        lines = [np.asarray(limits.get(origin, []), dtype=float)]
        entries = len(curves) + lines[0].size
        views.append((origin, name, series_range(np.concatenate(curves + lines), entries)))
    return views


def two_column_blueprint(
    result: SlewResult,
    world: tuple[str, list[float], list[float]],
    phase_name: str,
    views: list[tuple[str, str, tuple[float, float]]],
) -> Any:
    """The layout of every scene: 3D top view and phase plane left, the time series in
    two columns on the right.

    ``world``: (view name, eye position m, look target m) of the top view; ``views``:
    (entity origin, view name, y range) of each time series, top to bottom, its legend at
    the top left, in the headroom of the range (:func:`series_range`).
    """
    rrb = rerun_module().blueprint
    name, eye, look = world
    e_lim, rate_lim = plots.phase_limits([result])
    centre = [0.5 * sum(e_lim), 0.5 * sum(rate_lim), 0.0]
    span = 1.05 * max(e_lim[1] - e_lim[0], rate_lim[1] - rate_lim[0])
    up = [0.0, 1.0, 0.0]
    top_view = rrb.EyeControls3D(position=eye, look_target=look, eye_up=up)
    phase_view = rrb.EyeControls3D(
        position=[centre[0], centre[1], span], look_target=centre, eye_up=up
    )
    left = rrb.Vertical(
        rrb.Spatial3DView(origin="/world", name=name, eye_controls=top_view),
        rrb.Spatial3DView(origin="/phase", name=phase_name, eye_controls=phase_view),
        row_shares=[1, 1],
    )
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)
    panels = [
        rrb.TimeSeriesView(origin=o, name=n, plot_legend=legend, axis_y=rrb.ScalarAxis(range=r))
        for o, n, r in views
    ]
    half = (len(panels) + 1) // 2  # two columns of series: taller panels, more y ticks
    columns = [rrb.Vertical(*panels[:half]), rrb.Vertical(*panels[half:])]
    layout = rrb.Horizontal(left, *columns, column_shares=[1.2, 1, 1])
    return rrb.Blueprint(layout, collapse_panels=True)
