"""Replays: a saved run as a rerun recording (``.rrd``), the scene picked by its system.

An explicit table of scenes, one per system (``result.metadata["system"]``):

* ``"spacecraft"`` (default): :func:`spaceslew.viz.spacecraft_replay.write_spacecraft_replay`;
* ``"r2p2"``: :func:`spaceslew.viz.two_body_replay.write_r2p2_replay`.

Both write through the one recording writer of :mod:`spaceslew.viz.recording` (atomic,
no network) and never re-run the simulation.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from spaceslew.errors import ParameterError
from spaceslew.sim.results import SlewResult
from spaceslew.viz.recording import FRAME_RATE_HZ, REPLAY_FILE, default_replay_path
from spaceslew.viz.spacecraft_replay import write_spacecraft_replay
from spaceslew.viz.two_body_replay import write_r2p2_replay

__all__ = ["REPLAY_FILE", "SCENES", "default_replay_path", "write_replay"]

#: (result, path, exaggeration, frames per simulated second) -> the path written.
SceneWriter = Callable[[SlewResult, "str | Path", float, float], Path]

#: System name -> the writer of its scene.
SCENES: dict[str, SceneWriter] = {
    "spacecraft": write_spacecraft_replay,
    "r2p2": write_r2p2_replay,
}


def write_replay(
    result: SlewResult,
    path: str | Path,
    exaggeration: float = 1.0,
    rate_hz: float = FRAME_RATE_HZ,
) -> Path:
    """Write ``result`` as a rerun recording at ``path`` with its system's scene.

    Args:
        result: a saved or fresh slew result.
        path: the ``.rrd`` file to write (its directory is created if needed).
        exaggeration: factor on the elastic deflection in 3D (>= 0; 0 draws it rigid).
        rate_hz: 3D frames per second of simulated time.

    Returns:
        The path written.
    """
    system = result.metadata.get("system", "spacecraft")
    if system not in SCENES:
        raise ParameterError(f"no replay scene for system {system!r}; scenes: {sorted(SCENES)}")
    return SCENES[system](result, path, exaggeration, rate_hz)
