"""Replays: a saved run as a rerun recording (``.rrd``), the scene picked by its system.

An explicit table of scenes, one per system (``result.metadata["system"]``):

* ``"spacecraft"`` (default): :data:`spaceslew.viz.spacecraft_replay.SCENE`;
* ``"r2p2"``: :data:`spaceslew.viz.two_body_replay.SCENE`.

Both write through the one recording writer of :mod:`spaceslew.viz.recording` (atomic,
no network) and never re-run the simulation.
"""

from __future__ import annotations

from pathlib import Path

from spaceslew.errors import ParameterError
from spaceslew.sim.results import SlewResult
from spaceslew.viz import spacecraft_replay, two_body_replay
from spaceslew.viz.recording import (
    FRAME_RATE_HZ,
    REPLAY_FILE,
    Scene,
    default_replay_path,
    write_scene,
)

__all__ = ["REPLAY_FILE", "SCENES", "default_replay_path", "write_replay"]

#: System name (``result.metadata["system"]``) -> its scene.
SCENES: dict[str, Scene] = {
    "spacecraft": spacecraft_replay.SCENE,
    "r2p2": two_body_replay.SCENE,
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
    return write_scene(SCENES[system], result, path, exaggeration, rate_hz)
