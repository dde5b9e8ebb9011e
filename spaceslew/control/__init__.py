"""Control laws that see only the hub's rigid-body measurement (paper eqs 6-48).

``base`` (interface: Measurement, Target, Controller), ``rigid`` (minimum time, bang-bang),
``smooth`` (the tanh-smoothed law), ``tracking`` (moving and accelerating targets).
"""

from spaceslew.control.base import Controller, Measurement, Target
from spaceslew.control.rigid import BangBang, minimum_time, rest_to_rest_time
from spaceslew.control.smooth import SmoothSlew

__all__ = [
    "BangBang",
    "Controller",
    "Measurement",
    "SmoothSlew",
    "Target",
    "minimum_time",
    "rest_to_rest_time",
]
