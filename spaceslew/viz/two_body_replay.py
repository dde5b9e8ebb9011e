"""A saved two-body (R2P2) slew as a rerun recording (``.rrd``), written without a viewer.

``write_scene(SCENE, result, "replay.rrd")`` reads a result of
:func:`spaceslew.r2p2.simulate.run` (it never re-runs the simulation) and writes, on the
timeline ``time`` (s), through the shared writer of :mod:`spaceslew.viz.recording`
(frame selection, kinematics, geom shapes, the staged file, no telemetry):

* ``/world``: both bodies seen along the slew axis, one entity per MuJoCo body of
  :func:`spaceslew.models.two_body.r2p2_model` (``body_a``, ``wheel_a``, ``gimbal``, ``body_b``,
  ``app{k}_*``) posed from the stored coordinates by ``mj_kinematics`` on the model rebuilt
  from the metadata (R2P2 parameters, segment count). A rigid-plant result stores only
  ``(x_A, y_A, theta_A, Y, phi)``; the other joints (wheel, appendages) are drawn at 0.
  The joint: ``/world/gimbal/joint`` (the hinge, a point) and ``/world/body_a/slide``
  (the slide's track along A's y); ``/world/body_a/pointer`` and
  ``/world/body_b/pointer`` (each body's attitude) and ``/world/target`` (B's target,
  drawn from B's initial centroid). ``exaggeration`` multiplies the appendage joint
  angles only.
* ``/plots``: B's error (deg); rates of A and B (deg/s); the three commands U_A, U_B
  (N*m) and F_y (N) with their derived limits; the joint's phi (deg) and Y (mm); A's
  attitude (deg); ``log10`` of B's elastic energy; B's tip deflection (mm).
* ``/phase``: B's phase plane (e deg, e_dot deg/s) with the switching line of its law.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spaceslew.errors import ParameterError, require_positive
from spaceslew.params import R2P2Params
from spaceslew.r2p2.plants import RIGID_JOINTS
from spaceslew.r2p2.results import as_r2p2_result, body_b_run
from spaceslew.sim.results import SlewResult
from spaceslew.viz.recording import (
    COLOURS,
    ENERGY_FLOOR_J,
    FRAME_RATE_HZ,
    TIMELINE,
    Poses,
    Scene,
    frame_indices,
    joint_address,
    kinematics,
    log_bodies,
    log_phase,
    panel_views,
    two_column_blueprint,
    yaw_xyzw,
)

#: Commands and their derived-limit keys, with units, in the order of ``Actuators``.
_COMMANDS = (("U_A", "N·m"), ("U_B", "N·m"), ("F_y", "N"))


def _params_of(result: SlewResult) -> R2P2Params:
    table = result.metadata.get("r2p2")
    if not isinstance(table, dict):
        raise ParameterError("result metadata has no 'r2p2' parameter table")
    return R2P2Params.from_dict(table)


def _model_of(result: SlewResult) -> Any:
    from spaceslew.models.two_body import R2P2_DEFAULT_N_SEGMENTS, r2p2_model

    n = result.metadata.get("n_segments")
    return r2p2_model(_params_of(result), R2P2_DEFAULT_N_SEGMENTS if n is None else int(n))


def _qpos(result: SlewResult, model: Any, frames: np.ndarray, exaggeration: float) -> np.ndarray:
    """Full qpos rows of ``model`` from the stored coordinates (named by joint)."""
    joints = list(result.metadata.get("coordinate_joints") or RIGID_JOINTS)
    stored = np.asarray(result.coordinates[frames], dtype=float)
    if stored.shape[1] != len(joints):
        raise ParameterError(
            f"stored coordinates have {stored.shape[1]} columns, metadata names "
            f"{len(joints)} joints"
        )
    qpos = np.zeros((len(frames), model.nq))
    for column, name in enumerate(joints):
        scale = exaggeration if name.startswith("app") else 1.0
        qpos[:, joint_address(model, name)] = scale * stored[:, column]
    return qpos


def body_poses(
    result: SlewResult, exaggeration: float = 1.0, rate_hz: float = FRAME_RATE_HZ
) -> Poses:
    """World poses of every body with geoms of the R2P2 model, at the 3D frames."""
    require_positive("exaggeration", exaggeration, allow_zero=True)
    model = _model_of(result)
    frames = frame_indices(result.t, rate_hz)
    return kinematics(model, _qpos(result, model, frames, exaggeration), result.t[frames])


def _log_world(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    log_bodies(rec, rr, poses)
    _log_joint_and_pointers(rec, rr, result, poses)


def _log_joint_and_pointers(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    params = _params_of(result)
    reach = 1.2 * (params.core_radius_b + params.appendage_length_b)
    rec.log(
        "/world/gimbal/joint",
        rr.Points3D([[0.0, 0.0, 0.08]], radii=0.06, colors=COLOURS["marker"]),
        static=True,
    )
    rec.log(
        "/world/body_a/slide",
        rr.LineStrips3D(
            [[[params.arm_a, -0.3, 0.07], [params.arm_a, 0.3, 0.07]]],
            colors=COLOURS["axes"],
        ),
        static=True,
    )
    for body, colour in (("body_a", "hub"), ("body_b", "pointer")):
        rec.log(
            f"/world/{body}/pointer",
            rr.Arrows3D(
                vectors=[[0.6 * reach, 0.0, 0.0]],
                origins=[[0.0, 0.0, 0.09]],
                colors=COLOURS[colour],
            ),
            static=True,
        )
    start = [params.arm_a + params.arm_b, 0.0, 0.1]
    rec.log(
        "/world/target",
        rr.Arrows3D(
            vectors=[[0.6 * reach, 0.0, 0.0]],
            origins=[start],
            colors=COLOURS["target"],
        ),
        static=True,
    )
    frames = np.searchsorted(result.t, poses.times)
    rec.send_columns(
        "/world/target",
        indexes=[rr.TimeColumn(TIMELINE, duration=poses.times)],
        columns=rr.Transform3D.columns(quaternion=yaw_xyzw(result.target_angle[frames])),
    )


def _series(result: SlewResult) -> dict[str, tuple[np.ndarray, str]]:
    """Entity path -> (values, legend name) of the time series."""
    s = result.series
    energy = np.maximum(s["elastic_energy"], ENERGY_FLOOR_J)
    series = {
        "/plots/error/e_deg": (np.degrees(s["error"]), "B error e (deg)"),
        "/plots/rate/b_rate_deg_s": (np.degrees(s["hub_rate"]), "B rate (deg/s)"),
        "/plots/rate/a_rate_deg_s": (np.degrees(s["rate_a"]), "A rate (deg/s)"),
        "/plots/joint/phi_deg": (np.degrees(s["phi"]), "φ (deg)"),
        "/plots/joint/y_mm": (1e3 * s["lateral_y"], "Y (mm)"),
        "/plots/theta_a/theta_a_deg": (np.degrees(s["theta_a"]), "θ_A (deg)"),
        "/plots/energy/log10_elastic_energy_J": (np.log10(energy), "log10 B elastic energy"),
        "/plots/tip/tip_deflection_mm": (1e3 * s["tip_deflection"], "B tip deflection (mm)"),
    }
    for name, unit in _COMMANDS:
        series[f"/plots/{name}/{name}"] = (s[name], f"{name} ({unit})")
    return series


def _log_series(rec: Any, rr: Any, result: SlewResult) -> None:
    time = rr.TimeColumn(TIMELINE, duration=result.t)
    for path, (values, name) in _series(result).items():
        rec.log(path, rr.SeriesLines(names=name), static=True)
        rec.send_columns(path, indexes=[time], columns=rr.Scalars.columns(scalars=values))
    ends = rr.TimeColumn(TIMELINE, duration=[result.t[0], result.t[-1]])
    limits = result.metadata["limits"]
    for name, unit in _COMMANDS:
        bound = abs(float(limits[name]))
        for sign, label in ((1.0, "plus"), (-1.0, "minus")):
            path = f"/plots/{name}/{label}_limit"
            legend = f"{'+' if sign > 0 else '−'}derived limit ({unit})"
            rec.log(path, rr.SeriesLines(names=legend, colors=COLOURS["limit"]), static=True)
            rec.send_columns(
                path, indexes=[ends], columns=rr.Scalars.columns(scalars=[sign * bound] * 2)
            )


def blueprint(result: SlewResult, exaggeration: float = 1.0) -> Any:
    """The layout: 3D (top view) and B's phase plane left, the time series right."""
    params = _params_of(result)
    span_xy = params.arm_a + params.arm_b + params.core_radius_b + params.appendage_length_b
    centre_x = 0.5 * (params.arm_a + params.arm_b)
    bending = "true bending" if exaggeration == 1.0 else f"bending exaggerated ×{exaggeration:g}"
    name = f"A and B ({bending}); arrows: A grey, B blue, B target green; red dot: joint"
    world = (name, [centre_x, 0.0, 1.8 * span_xy], [centre_x, 0.0, 0.0])
    specs = [
        ("/plots/error", "B error e (deg)"),
        ("/plots/rate", "rates (deg/s)"),
        ("/plots/U_A", "U_A (N·m)"),
        ("/plots/U_B", "U_B (N·m)"),
        ("/plots/F_y", "F_y (N)"),
        ("/plots/joint", "joint: φ (deg), Y (mm)"),
        ("/plots/theta_a", "A attitude θ_A (deg)"),
        ("/plots/energy", "log10 elastic energy (log10 J)"),
        ("/plots/tip", "tip deflection (mm)"),
    ]
    limits = result.metadata["limits"]
    bounds = {f"/plots/{n}": [abs(float(limits[n])), -abs(float(limits[n]))] for n, _ in _COMMANDS}
    views = panel_views(specs, _series(result), bounds)
    return two_column_blueprint(result, world, "B phase plane: e (deg) → , ė (deg/s) ↑", views)


def _log(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    _log_world(rec, rr, result, poses)
    _log_series(rec, rr, result)
    log_phase(rec, rr, body_b_run(result), poses)


def _recording_name(result: SlewResult, exaggeration: float) -> str:
    meta = result.metadata
    return f"R2P2 {meta.get('scenario')} on {meta.get('plant')}"


#: The two-body system's scene.
SCENE = Scene(
    prepare=as_r2p2_result,
    poses=body_poses,
    log=_log,
    blueprint=blueprint,
    name=_recording_name,
)
