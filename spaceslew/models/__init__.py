"""MuJoCo models: MJCF building (rigid-finite-element beams, the spacecraft, the R2P2
two-body system), the canonical XML files, linearisation, the timestep rule, modal
projection of the chain, and the dm_control Physics classes.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "DEFAULT_N_SEGMENTS": "spaceslew.models.segments",
    "MAX_N_SEGMENTS": "spaceslew.models.segments",
    "spacecraft_spec": "spaceslew.models.mjcf",
    "spacecraft_model": "spaceslew.models.mjcf",
    "mujoco_frequencies_hz": "spaceslew.models.mjcf",
    "R2P2_DEFAULT_N_SEGMENTS": "spaceslew.models.segments",
    "r2p2_spec": "spaceslew.models.two_body",
    "r2p2_model": "spaceslew.models.two_body",
    "canonical_xml": "spaceslew.models.canonical",
    "antisymmetric_modes": "spaceslew.models.linearize",
    "natural_frequencies": "spaceslew.models.linearize",
    "resolve_timestep": "spaceslew.models.timestep",
    "SpacecraftPhysics": "spaceslew.models.physics",
    "R2P2Physics": "spaceslew.models.physics",
    "MujocoModalProjection": "spaceslew.models.projection",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
