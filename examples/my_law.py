"""A user's own law: a saturated PD on the hub's attitude error (numpy only).

Fly it with ``spaceslew compare --plant modal --law examples/my_law.py:PD`` (or
``slew``, ``campaign``, ``robustness``); docs/evaluate.md walks through it.
"""

import numpy as np


class PD:
    """u = -I (wn^2 e + 2 zeta wn e_dot), clipped to +-u0 (N*m); hub only."""

    name = "pd"
    needs_modal_state = False  # it reads only the hub's angle and rate

    def __init__(self, inertia, max_torque, bandwidth=1.5, damping_ratio=0.9):
        self.inertia, self.max_torque = inertia, max_torque  # kg*m^2, N*m
        self.bandwidth, self.damping_ratio = bandwidth, damping_ratio  # rad/s, 1

    def plan(self, t0, measurement, target):
        self.target = target  # a Target: .state(t) -> (angle rad, rate rad/s, accel)

    def __call__(self, t, measurement):
        angle, rate, _ = self.target.state(t)
        e, e_dot = measurement.angle - angle, measurement.rate - rate  # rad, rad/s
        wn, zeta = self.bandwidth, self.damping_ratio
        u = -self.inertia * (wn**2 * e + 2.0 * zeta * wn * e_dot)
        return float(np.clip(u, -self.max_torque, self.max_torque))

    def settings(self):
        return {"bandwidth": self.bandwidth, "damping_ratio": self.damping_ratio}
