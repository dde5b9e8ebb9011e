"""spaceslew: near-minimum-time, closed-loop slewing of flexible spacecraft.

After Byers, Vadali and Junkins, "Near-Minimum Time, Closed-Loop Slewing of Flexible
Spacecraft", J. Guidance, Control, and Dynamics 13(1), 1990.
"""

import os

# spaceslew never renders through dm_control (replays go to rerun): unless the user chose
# an OpenGL backend, tell dm_control not to probe for one (no GLFW/X11 noise headless).
os.environ.setdefault("MUJOCO_GL", "disable")

from spaceslew.errors import ParameterError, SimulationError, SpaceslewError
from spaceslew.params import DEFAULT_R2P2, DEFAULT_SPACECRAFT, R2P2Params, SpacecraftParams

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_R2P2",
    "DEFAULT_SPACECRAFT",
    "ParameterError",
    "R2P2Params",
    "SimulationError",
    "SpacecraftParams",
    "SpaceslewError",
    "__version__",
]
