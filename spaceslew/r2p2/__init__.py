"""The R2P2 two-body system on the shared simulation stack: its dm_control task, scenario,
plants (MuJoCo, rigid), result and run.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "R2P2Task": "spaceslew.r2p2.task",
    "make_r2p2_environment": "spaceslew.r2p2.task",
    "R2P2Scenario": "spaceslew.r2p2.scenario",
    "MujocoTwoBodyPlant": "spaceslew.r2p2.plants",
    "RigidTwoBodyPlant": "spaceslew.r2p2.plants",
    "R2P2Result": "spaceslew.r2p2.results",
    "load_r2p2_result": "spaceslew.r2p2.results",
    "run": "spaceslew.r2p2.simulate",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
