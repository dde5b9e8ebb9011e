"""A rigid body ``I theta_ddot = u`` stepped exactly under a zero-order hold, for tests.

The controllers' own model: with the torque held over each control step the update is
exact (no integration error), so what a test measures is the control law alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spaceslew.control.base import Controller, Measurement, Target

#: Settling tolerances of the "manoeuvre time": the same as the closed loop's settle_time.
ANGLE_TOL = math.radians(0.05)  # rad
RATE_TOL = math.radians(0.05)  # rad/s


@dataclass
class Run:
    """Sampled closed-loop history: sample k is at ``t[k]``; ``torque[k]`` is held after it."""

    t: np.ndarray
    angle: np.ndarray
    rate: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    torque: np.ndarray


def zoh_step(angle: float, rate: float, torque: float, inertia: float, dt: float):
    """The exact state after ``dt`` s of constant ``torque`` (N*m) on inertia I (kg*m^2)."""
    accel = torque / inertia
    return angle + rate * dt + 0.5 * accel * dt * dt, rate + accel * dt


def simulate(
    controller: Controller,
    target: Target,
    angle0: float,
    rate0: float,
    inertia: float,
    dt: float,
    duration: float,
) -> Run:
    """Plan at t = 0 from (angle0, rate0) and run the sampled loop for ``duration`` s."""
    n = round(duration / dt)
    rows = np.empty((n + 1, 6))
    angle, rate = angle0, rate0
    controller.plan(0.0, Measurement(angle, rate), target)
    for k in range(n + 1):
        t = k * dt
        torque = controller(t, Measurement(angle, rate))
        target_angle, target_rate, _ = target.state(t)
        rows[k] = (t, angle, rate, angle - target_angle, rate - target_rate, torque)
        angle, rate = zoh_step(angle, rate, torque, inertia, dt)
    return Run(*rows.T)


def manoeuvre_time(run: Run, angle_tol: float = ANGLE_TOL, rate_tol: float = RATE_TOL):
    """s, the first sample time after which |e| <= angle_tol and |e_dot| <= rate_tol hold
    to the end of the run; None if the last sample is outside."""
    outside = (np.abs(run.error) > angle_tol) | (np.abs(run.error_rate) > rate_tol)
    if outside[-1]:
        return None
    last_outside = np.flatnonzero(outside)
    return float(run.t[last_outside[-1] + 1]) if last_outside.size else float(run.t[0])


def sign_changes(torque: np.ndarray, threshold: float = 0.0) -> int:
    """Number of sign changes of the torque samples with |torque| > threshold."""
    signs = np.sign(torque[np.abs(torque) > threshold])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))
