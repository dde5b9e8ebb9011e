"""spaceslew: near-minimum-time, closed-loop slewing of flexible spacecraft.

After Thompson, Junkins and Vadali, "Near-Minimum Time, Closed-Loop Slewing of Flexible
Spacecraft", J. Guidance, Control, and Dynamics 13(1), 1990.
"""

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
