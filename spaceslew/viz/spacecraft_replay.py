"""The spacecraft scene of a replay: a saved single-body slew as a rerun recording.

``write_scene(SCENE, result, "replay.rrd")`` reads a
:class:`~spaceslew.sim.results.SlewResult` (it never re-runs the simulation) and writes,
on one timeline ``time`` (s):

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
  tip deflection (mm); every control sample. With sensors or a drive that are not ideal,
  also the error the law saw beside the true one and the torque command
  beside the applied torque.
* ``/phase``: the phase plane (e in deg on x, e_dot in deg/s on y): the whole
  trajectory, the current state, the switching curve ``s = 0`` of the run's law, and the
  axes' end values as labelled ticks.

A blueprint lays these out (3D and phase plane on the left, the time series in two
columns on the right, each legend in headroom above its curves; the 3D view's name says
what its marks are and how much the bending is exaggerated). Everything is logged in
bulk with ``send_columns`` through the shared writer of
:mod:`spaceslew.viz.recording`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spaceslew.errors import ParameterError, require_positive
from spaceslew.params import SpacecraftParams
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

__all__ = ["SCENE", "blueprint", "body_poses", "modal_qpos"]


def _spacecraft_of(result: SlewResult) -> SpacecraftParams:
    table = result.metadata.get("spacecraft")
    if not isinstance(table, dict):
        raise ParameterError("result metadata has no 'spacecraft' parameter table")
    return SpacecraftParams.from_dict(table)


def _n_segments_of(result: SlewResult) -> int:
    from spaceslew.models.mjcf import DEFAULT_N_SEGMENTS

    n = result.metadata.get("n_segments")
    return DEFAULT_N_SEGMENTS if n is None else int(n)


def _elastic_addresses(model: Any) -> np.ndarray:
    """qpos addresses of the appendage joints (every joint but the hub and the wheel)."""
    rigid = {joint_address(model, "hub_hinge"), joint_address(model, "wheel_spin")}
    return np.array([int(a) for a in model.jnt_qposadr if int(a) not in rigid], dtype=int)


def body_poses(
    result: SlewResult, exaggeration: float = 1.0, rate_hz: float = FRAME_RATE_HZ
) -> Poses:
    """World poses of every body with geoms, at the 3D frames of ``result``."""
    from spaceslew.models.mjcf import spacecraft_model

    require_positive("exaggeration", exaggeration, allow_zero=True)
    params = _spacecraft_of(result)
    model = spacecraft_model(params, _n_segments_of(result))
    frames = frame_indices(result.t, rate_hz)
    if result.coordinate_name == "qpos":
        qpos = _mujoco_qpos(result, model, frames, exaggeration)
    else:
        qpos = modal_qpos(result, model, params, frames, exaggeration)
    return kinematics(model, qpos, result.t[frames])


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
    :func:`spaceslew.models.mjcf.element_layout`, length ``h_i``). It is turned by
    ``phi_i = arcsin(X (w(b_i+1) - w(b_i)) / h_i)`` (``X`` the exaggeration), so that its
    lateral extent is exactly the modal model's (linear) lateral displacement across it;
    ``phi_0 = 0`` (the welded root half), and joint ``j`` (between pieces ``j`` and
    ``j+1``) gets ``phi_j+1 - phi_j``. The drawn tip is then at ``X (w(L) - w(h/2))``
    laterally: off by the root half's ``w(h/2) = O(h^2)``. Every appendage bends alike
    (antisymmetric modes).
    """
    from spaceslew.models.mjcf import element_layout
    from spaceslew.reference.modal import DEFAULT_N_ELEMENTS, build_modal_model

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
    qpos[:, joint_address(model, "hub_hinge")] = result.hub_angle[frames]
    for k in range(params.n_appendages):
        for j in range(joints.shape[1]):
            qpos[:, joint_address(model, f"app{k}_j{j}")] = joints[:, j]
    return qpos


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
            colors=COLOURS["marker"],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        "/world/hub/pointer",
        rr.Arrows3D(
            vectors=[[reach, 0.0, 0.0]],
            origins=[[0.0, 0.0, 0.05]],
            colors=COLOURS["pointer"],
        ),
        static=True,
    )
    rec.log(
        "/world/target",
        rr.Arrows3D(
            vectors=[[reach, 0.0, 0.0]],
            origins=[[0.0, 0.0, 0.06]],
            colors=COLOURS["target"],
        ),
        static=True,
    )
    frames = np.searchsorted(result.t, poses.times)
    rec.send_columns(
        "/world/target",
        indexes=[time],
        columns=rr.Transform3D.columns(quaternion=yaw_xyzw(result.target_angle[frames])),
    )


def _series(result: SlewResult) -> dict[str, tuple[np.ndarray, str]]:
    """Entity path -> (values, legend name) of the time series; with sensors or a drive
    that are not ideal, also what the law saw and what it commanded."""
    energy = np.maximum(result.elastic_energy, ENERGY_FLOOR_J)
    return _flown(result) | {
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


def _flown(result: SlewResult) -> dict[str, tuple[np.ndarray, str]]:
    """The measured error and rate, the law's estimate of them and the torque command,
    where they differ from the truth, the measurement and the applied torque (none with
    the ideal hardware)."""
    series = result.series
    flown = {}
    target = series["target_angle"]
    if not np.array_equal(series["measured_angle"], series["hub_angle"]):
        measured = np.degrees(series["measured_angle"] - target)
        flown["/plots/error/measured_e_deg"] = (measured, "error the law saw (deg)")
        flown["/plots/rate/measured_rate_deg_s"] = (
            np.degrees(series["measured_rate"]),
            "gyro rate the law saw (deg/s)",
        )
    if not np.array_equal(series["estimated_angle"], series["measured_angle"]):
        estimated = np.degrees(series["estimated_angle"] - target)
        flown["/plots/error/estimated_e_deg"] = (estimated, "error the law estimated (deg)")
        flown["/plots/rate/estimated_rate_deg_s"] = (
            np.degrees(series["estimated_rate"]),
            "hub rate the law estimated (deg/s)",
        )
    if not np.array_equal(series["torque_command"], series["torque"]):
        flown["/plots/torque/command_Nm"] = (series["torque_command"], "torque command (N·m)")
    return flown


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
            rr.SeriesLines(names=f"{'+' if sign > 0 else '−'}u0 (N·m)", colors=COLOURS["limit"]),
            static=True,
        )
        rec.send_columns(path, indexes=[ends], columns=rr.Scalars.columns(scalars=[sign * u0] * 2))


def blueprint(result: SlewResult, exaggeration: float = 1.0) -> Any:
    """The layout: 3D (top view) and phase plane left, the time series right; the 3D view's
    name says what its marks are and how much the bending is exaggerated."""
    params = _spacecraft_of(result)
    height = 1.8 * (params.hub_radius + params.appendage_length)
    bending = "true bending" if exaggeration == 1.0 else f"bending exaggerated ×{exaggeration:g}"
    name = f"{bending}; hub arrow blue, target green, red: wheel"
    world = (name, [0.0, 0.0, height], [0.0, 0.0, 0.0])
    specs = [
        ("/plots/error", "error e (deg)"),
        ("/plots/rate", "rates (deg/s)"),
        ("/plots/torque", "torque u (N·m), ±u0"),
        ("/plots/energy", "log10 elastic energy (log10 J)"),
        ("/plots/tip", "tip deflection (mm)"),
    ]
    u0 = float(result.metadata["max_torque"])
    views = panel_views(specs, _series(result), {"/plots/torque": [u0, -u0]})
    return two_column_blueprint(result, world, "phase plane: e (deg) → , ė (deg/s) ↑", views)


def _log(rec: Any, rr: Any, result: SlewResult, poses: Poses) -> None:
    _log_world(rec, rr, result, poses)
    _log_series(rec, rr, result)
    log_phase(rec, rr, result, poses)


def _recording_name(result: SlewResult, exaggeration: float) -> str:
    meta = result.metadata
    name = f"{meta.get('law', 'slew')} on {meta.get('plant', '?')}"
    return name if exaggeration == 1.0 else f"{name} (deflection x{exaggeration:g})"


#: The single-body spacecraft's scene.
SCENE = Scene(
    prepare=lambda result: result,
    poses=body_poses,
    log=_log,
    blueprint=blueprint,
    name=_recording_name,
)
