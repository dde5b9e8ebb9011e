"""Smooth slews of the two-body system: actuator limits (eqs 50-56), lateral damping (57).

Body A (wheel torque ``U_A``) and body B (joint torque ``U_B``, lateral joint force
``F_y``) are slewed by one smooth profile: the single-body law of ``control.smooth`` runs
on B's rigid-body measurement with an equivalent inertia and the saturating actuator's
limit, and the three actuators follow its output in the constant ratios that keep the
scenario's premises (the paper: "the control histories of the three actuators differ only
in magnitude"). All accelerations come from the rigid map of eq (49)
(:mod:`spaceslew.reference.two_body`), so the limits hold exactly with or without a carriage.

Scenarios
---------
``"synchronized"``: the whole system turns as one, ``phi_ddot = 0`` and ``Y_ddot = 0``;
``U_A`` saturates at ``max_torque_a``. ``"flexible-only"``: B turns, A's attitude is held,
``theta_A_ddot = 0`` and ``Y_ddot = 0``; ``U_B`` saturates at ``max_torque_b``.
A scenario whose other two actuators would need more than their physical limits is refused.

Sensing: A's and B's rigid-body angle and rate and the joint's ``phi``, ``Y``, ``Y_dot``
(:class:`TwoBodyMeasurement`); never flexible-mode states.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.control.base import Measurement, Target
from spaceslew.control.smooth import SmoothSlew
from spaceslew.errors import ParameterError, require_finite, require_positive
from spaceslew.params import R2P2Params
from spaceslew.reference.two_body import LATERAL, PHI, THETA_A, full_acceleration_map

SCENARIOS = ("synchronized", "flexible-only")
#: First root of cos(x) cosh(x) = -1: beta_1 L of a clamped-free Euler-Bernoulli beam.
CANTILEVER_BETA1_L = 1.8751040687119611
#: Default lateral cutoff omega_n as a fraction of B's clamped-appendage frequency.
CUTOFF_FRACTION = 0.1
#: The joint's lateral travel, as a fraction of the shorter arm min(R_A, R_B). The model
#: gives the slide no stop; the paper's Y is a small alignment offset, and beyond half an
#: arm B's centroid is no longer near the interface point the limits were derived for.
OFFSET_TRAVEL_FRACTION = 0.5
# Index of each actuator in the eq (49) input vector (F_y, U_A, U_B).
_F_Y, _U_A, _U_B = range(3)
_MAP_NAMES = ("F_y", "U_A", "U_B")


class Actuators(NamedTuple):
    """One value per actuator: ``U_A`` (N*m), ``U_B`` (N*m), ``F_y`` (N)."""

    U_A: float
    U_B: float
    F_y: float

    @classmethod
    def from_map_inputs(cls, inputs: ArrayLike) -> Actuators:
        """From the eq (49) ordering ``(F_y, U_A, U_B)``."""
        f_y, u_a, u_b = (float(v) for v in np.asarray(inputs, dtype=float))
        return cls(U_A=u_a, U_B=u_b, F_y=f_y)

    def map_inputs(self) -> NDArray[np.float64]:
        """In the eq (49) ordering ``(F_y, U_A, U_B)``."""
        return np.array([self.F_y, self.U_A, self.U_B])


#: The derived limits of a scenario: the actuators' values when the saturating one is at
#: its positive limit (signed; the controller scales all three by one profile).
ActuatorLimits = Actuators


def physical_limits(params: R2P2Params) -> Actuators:
    """The actuators' physical saturation levels (N*m, N*m, N) from ``params``."""
    return Actuators(params.max_torque_a, params.max_torque_b, params.max_force_y)


def _premise_inputs(
    params: R2P2Params,
    driver: int,
    rows: tuple[int, int],
    carriage_mass: float,
) -> NDArray[np.float64]:
    """Inputs with ``u[driver]`` at its limit and zero accelerations of ``rows``."""
    full = full_acceleration_map(params, carriage_mass)
    others = [i for i in range(3) if i != driver]
    u = np.zeros(3)
    u[driver] = physical_limits(params).map_inputs()[driver]
    premise = full[list(rows)]
    u[others] = np.linalg.solve(premise[:, others], -premise[:, driver] * u[driver])
    return u


def _checked(params: R2P2Params, scenario: str, limits: Actuators) -> Actuators:
    """``limits`` if every actuator stays within its physical limit, else ParameterError."""
    physical = physical_limits(params)
    ratio = max(abs(v) / p for v, p in zip(limits, physical, strict=True))
    if ratio > 1.0 + 1e-12:
        driver = "max_torque_a" if scenario == SCENARIOS[0] else "max_torque_b"
        demands = ", ".join(
            f"{name} = {abs(v):.6g} (limit {p:.6g})"
            for name, v, p in zip(Actuators._fields, limits, physical, strict=True)
        )
        raise ParameterError(
            f"{scenario} slew of these R2P2Params needs {demands}; it fits only if "
            f"{driver} <= {getattr(params, driver) / ratio:.6g} or the others are raised"
        )
    return limits


def synchronized_limits(params: R2P2Params, carriage_mass: float = 0.0) -> ActuatorLimits:
    """Limits of the synchronised slew (eqs 51-54): U_A saturated, phi_ddot = Y_ddot = 0.

    Derivation (no carriage; with one the same two premises are solved on the exact map).
    ``phi_ddot = 0`` means ``theta_A_ddot = theta_B_ddot``, i.e. with eq (50)
    ``U_A,net / I_A = U_B,net / I_B`` (eq 51). ``Y_ddot = 0`` means
    ``y_B_ddot - y_A_ddot = F_y (m_A + m_B)/(m_A m_B) = (R_A + R_B) theta_ddot``, which is
    eq (52), ``F_y = (R_A+R_B) m_A m_B U_A,net / (I_A (m_A+m_B))``. Then
    ``U_A = U_A,net + U_B + R_A F_y`` with ``U_B = (I_B/I_A) U_A,net + R_B F_y`` (eq 54) gives
    ``U_A = U_A,net I_sys / I_A``, ``I_sys = I_A + I_B + (R_A+R_B)^2 m_A m_B/(m_A+m_B)``
    (the whole system's inertia about its centre of mass), so

    .. math::
        U_{A,net0} = \\frac{U_{A0} I_A (m_A+m_B)}{(I_A+I_B)(m_A+m_B) + (R_A+R_B)^2 m_A m_B},

    which agrees with the printed eq (53), denominator included.

    Raises:
        ParameterError: if U_B0 > max_torque_b or F_y0 > max_force_y (with the numbers).
    """
    u = _premise_inputs(params, _U_A, (PHI, LATERAL), carriage_mass)
    return _checked(params, SCENARIOS[0], Actuators.from_map_inputs(u))


def flexible_only_limits(params: R2P2Params, carriage_mass: float = 0.0) -> ActuatorLimits:
    """Limits of the flexible-body-only slew (eqs 55-56): U_B saturated, A held.

    ``theta_A_ddot = 0`` is ``U_A,net = 0``, i.e. eq (56) ``U_A = U_B + R_A F_y``.
    ``Y_ddot = 0`` with ``theta_A_ddot = 0`` reads
    ``F_y (1/m_A + 1/m_B) = R_B theta_B_ddot = R_B (U_B - R_B F_y) / I_B``, which is eq (55),
    ``F_y = R_B m_A m_B U_B / (I_B m_B + I_B m_A + R_B^2 m_A m_B)`` (agrees with the print).
    B then turns about the interface point with inertia ``I_B + R_B^2 m_A m_B/(m_A+m_B)``.

    Raises:
        ParameterError: if U_A0 > max_torque_a or F_y0 > max_force_y (with the numbers).
    """
    u = _premise_inputs(params, _U_B, (THETA_A, LATERAL), carriage_mass)
    return _checked(params, SCENARIOS[1], Actuators.from_map_inputs(u))


def scenario_limits(
    params: R2P2Params, scenario: str, carriage_mass: float = 0.0
) -> ActuatorLimits:
    """The limits of ``scenario`` (one of ``SCENARIOS``)."""
    if scenario == SCENARIOS[0]:
        return synchronized_limits(params, carriage_mass)
    if scenario == SCENARIOS[1]:
        return flexible_only_limits(params, carriage_mass)
    raise ParameterError(f"unknown scenario {scenario!r}; available: {', '.join(SCENARIOS)}")


def _driver(scenario: str) -> int:
    return _U_A if scenario == SCENARIOS[0] else _U_B


def profile_inertia(params: R2P2Params, scenario: str, carriage_mass: float = 0.0) -> float:
    """kg*m^2, the inertia I_eff with ``I_eff theta_B_ddot = u`` under the scenario's ratios.

    ``u`` is the saturating actuator's value (U_A synchronised, U_B flexible-only), so a
    single-body law designed for (I_eff, its limit) makes B follow its rigid profile:
    synchronised, ``I_eff = I_sys`` (eq 53); flexible-only ``I_B + R_B^2 m_A m_B/(m_A+m_B)``.
    """
    limits = scenario_limits(params, scenario, carriage_mass)
    full = full_acceleration_map(params, carriage_mass)
    theta_b_ddot = (full[THETA_A] + full[PHI]) @ limits.map_inputs()
    return float(limits.map_inputs()[_driver(scenario)] / theta_b_ddot)


def clamped_appendage_frequency(params: R2P2Params) -> float:
    """rad/s, first bending frequency of one of B's appendages clamped at its root.

    ``omega = (beta_1 L)^2 sqrt(EI / (rho L^4))``. Fixing the root is a constraint, so by
    Rayleigh's interlacing this is a lower bound on B's first flexible frequency.
    """
    length = params.appendage_length_b
    stiffness = params.flexural_rigidity_b / (params.linear_density_b * length**4)
    return CANTILEVER_BETA1_L**2 * math.sqrt(stiffness)


def default_cutoff(params: R2P2Params) -> float:
    """rad/s, default omega_n of eq (57): CUTOFF_FRACTION of the clamped frequency.

    A decade below B's lowest flexible frequency the lateral loop, which sees only the
    rigid joint coordinate Y, neither excites nor destabilises the appendage modes; for
    the default R2P2Params it is 2.21 rad/s (settling of Y0 to 1 % in about 3 s).
    """
    return CUTOFF_FRACTION * clamped_appendage_frequency(params)


def check_lateral_loop(
    params: R2P2Params, omega_n: float, offset: float, carriage_mass: float = 0.0
) -> None:
    """Refuse a lateral loop (57) and initial offset ``Y0`` the actuators cannot honour.

    Rules: ``omega_n`` (rad/s) below B's clamped-appendage frequency (the loop sees only
    Y: at the first flexible mode it would drive it); ``|Y0|`` (m) within the joint's
    travel ``OFFSET_TRAVEL_FRACTION min(R_A, R_B)``; and the damping's demand at the start,
    ``omega_n^2 |Y0|`` (when the rise multiplier still holds the profile near zero), within
    each actuator's physical limit.

    Raises:
        ParameterError: naming the value and the limit it breaks.
    """
    ceiling = clamped_appendage_frequency(params)
    if not omega_n < ceiling:
        raise ParameterError(
            f"omega_n = {omega_n:.6g} rad/s must be below B's clamped-appendage frequency "
            f"{ceiling:.6g} rad/s (the lateral loop would excite the appendages; "
            f"default: {CUTOFF_FRACTION} of it)"
        )
    travel = OFFSET_TRAVEL_FRACTION * min(params.arm_a, params.arm_b)
    if abs(offset) > travel:
        raise ParameterError(
            f"offset Y0 = {offset:.6g} m is beyond the joint's travel +-{travel:.6g} m "
            f"({OFFSET_TRAVEL_FRACTION} x the shorter arm)"
        )
    per_unit = np.abs(lateral_damping_inputs(params, 1.0, carriage_mass).map_inputs())
    demand = per_unit * omega_n**2 * abs(offset)
    bound = physical_limits(params).map_inputs()
    worst = int(np.argmax(demand / bound))
    if demand[worst] > bound[worst]:
        raise ParameterError(
            f"offset Y0 = {offset:.6g} m with omega_n = {omega_n:.6g} rad/s needs "
            f"{_MAP_NAMES[worst]} = {demand[worst]:.6g} at the start (omega_n^2 Y0 of damping), "
            f"above its physical limit {bound[worst]:.6g}; reduce Y0 or omega_n"
        )


def lateral_damping(y: float, y_rate: float, omega_n: float, zeta: float = 1.0) -> float:
    """m/s^2, eq (57): ``d = -2 zeta omega_n Y_dot - omega_n^2 Y`` (zeta = 1: critical)."""
    omega = require_positive("omega_n", omega_n)
    return -2.0 * require_positive("zeta", zeta) * omega * y_rate - omega**2 * y


def lateral_damping_inputs(
    params: R2P2Params, acceleration: float, carriage_mass: float = 0.0
) -> Actuators:
    """The actuator increments giving ``Y_ddot = acceleration`` and no angular acceleration.

    Solves ``G du = (0, 0, d)`` on the map of eq (49). Without carriage this is a pure
    relative translation: ``F_y = mu d``, ``U_B = R_B mu d``, ``U_A = (R_A + R_B) mu d``
    with ``mu = m_A m_B / (m_A + m_B)`` (B's torque about its centroid cancels, and U_A
    supplies the change of orbital angular momentum). The paper adds d to F_y alone
    (``dF_y = d / G_YF``, ``G_YF`` the map's Y-per-F_y entry); that also gives
    ``Y_ddot = d`` but turns both bodies, and since no loop acts on phi (synchronised) or
    theta_A (flexible-only) the turn stays: removing Y0 would leave
    ``phi = |R_A/I_A - R_B/I_B| Y0 / G_YF`` (0.30 deg for Y0 = 1 cm, default params) or
    ``theta_A = R_A Y0 / (I_A G_YF)`` (0.098 deg, 1 % of a 10 deg flexible-only slew).
    """
    full = full_acceleration_map(params, carriage_mass)
    rows = np.vstack([full[THETA_A], full[PHI], full[LATERAL]])
    inputs = np.linalg.solve(rows, np.array([0.0, 0.0, require_finite("d", acceleration)]))
    return Actuators.from_map_inputs(inputs)


@dataclass(frozen=True)
class TwoBodyMeasurement:
    """Rigid-body and joint measurements of the two-body system (rad, rad/s, m, m/s).

    Attributes:
        theta_a, rate_a: A's attitude and rate.
        theta_b, rate_b: B's (core) attitude and rate.
        phi: the joint's relative angle, theta_b - theta_a.
        y, y_rate: the joint's lateral offset Y and its rate.
    """

    theta_a: float
    rate_a: float
    theta_b: float
    rate_b: float
    phi: float
    y: float
    y_rate: float

    @classmethod
    def from_state(cls, q: ArrayLike, q_dot: ArrayLike) -> TwoBodyMeasurement:
        """From the coordinates of :mod:`spaceslew.reference.two_body` and their rates."""
        q, q_dot = np.asarray(q, dtype=float), np.asarray(q_dot, dtype=float)
        return cls(
            theta_a=float(q[THETA_A]),
            rate_a=float(q_dot[THETA_A]),
            theta_b=float(q[THETA_A] + q[PHI]),
            rate_b=float(q_dot[THETA_A] + q_dot[PHI]),
            phi=float(q[PHI]),
            y=float(q[LATERAL]),
            y_rate=float(q_dot[LATERAL]),
        )


class TwoBodySlew:
    """One smooth profile for (U_A, U_B, F_y), plus the lateral damping of eq (57).

    ``u(t)`` is the output of :class:`SmoothSlew` for inertia :func:`profile_inertia` and
    the saturating actuator's limit, fed with B's angle and rate. The command is
    ``limits * u / u0`` (all three in the scenario's fixed ratios, so its premises hold)
    plus :func:`lateral_damping_inputs` of ``d(Y, Y_dot)``, saturated at the physical
    limits (the profile alone never reaches them: the derived limits lie within).
    As in the paper, only B's attitude and the joint's Y are fed back; A's attitude and
    phi are measured (for the record) but the ratios alone keep them still, exactly on
    the rigid linear model and, synchronised, on the rigid nonlinear one too.

    Args:
        params: the two-body system.
        scenario: ``"synchronized"`` or ``"flexible-only"``.
        smooth: keyword arguments of SmoothSlew (``T1``, ``alpha``, ``beta``, ``phi``,
            ``tanh_unit``); its defaults when None.
        omega_n: rad/s, the cutoff of eq (57); :func:`default_cutoff` when None.
        zeta: damping ratio of eq (57), 1 (critical) as in the paper.
        carriage_mass: kg, a carriage between slide and hinge in the plant model.
    """

    name = "two-body-smooth"

    def __init__(
        self,
        params: R2P2Params,
        scenario: str = "synchronized",
        *,
        smooth: Mapping[str, Any] | None = None,
        omega_n: float | None = None,
        zeta: float = 1.0,
        carriage_mass: float = 0.0,
    ) -> None:
        self.params = params
        self.scenario = scenario
        self.limits = scenario_limits(params, scenario, carriage_mass)
        self.inertia = profile_inertia(params, scenario, carriage_mass)
        self.omega_n = require_positive(
            "omega_n", default_cutoff(params) if omega_n is None else omega_n
        )
        self.zeta = require_positive("zeta", zeta)
        self.carriage_mass = carriage_mass
        self._u0 = float(self.limits.map_inputs()[_driver(scenario)])
        self._per_unit_damping = lateral_damping_inputs(params, 1.0, carriage_mass).map_inputs()
        self._law = SmoothSlew(self.inertia, self._u0, **dict(smooth or {}))

    @staticmethod
    def _body_b(measurement: TwoBodyMeasurement) -> Measurement:
        return Measurement(measurement.theta_b, measurement.rate_b)

    def plan(self, t0: float, measurement: TwoBodyMeasurement, target_angle: float) -> None:
        """Plan the slew of B's attitude to ``target_angle`` (rad, at rest) from ``t0``."""
        target = Target(angle=require_finite("target_angle", target_angle))
        self._law.plan(t0, self._body_b(measurement), target)

    def __call__(self, t: float, measurement: TwoBodyMeasurement) -> Actuators:
        """The command (U_A N*m, U_B N*m, F_y N) at time ``t`` s, within the physical
        limits (the clip acts only if the damping term pushes past them)."""
        bound = physical_limits(self.params).map_inputs()
        return Actuators.from_map_inputs(np.clip(self.law_command(t, measurement), -bound, bound))

    def law_command(self, t: float, measurement: TwoBodyMeasurement) -> np.ndarray:
        """(F_y, U_A, U_B) in eq (49)'s order: the smooth profile scaled by the derived
        limits plus the lateral damping (57), before any clipping."""
        u = self._law(t, self._body_b(measurement))
        d = lateral_damping(measurement.y, measurement.y_rate, self.omega_n, self.zeta)
        return self.limits.map_inputs() * (u / self._u0) + self._per_unit_damping * d

    def max_stable_step(self) -> float:
        """s, the smooth profile's :meth:`SmoothSlew.max_stable_step` (needs :meth:`plan`)."""
        return self._law.max_stable_step()

    def settings(self) -> dict[str, float | str | bool]:
        """Every setting, flat and JSON-serialisable; the smooth law's prefixed ``smooth_``."""
        law = {f"smooth_{key}": value for key, value in self._law.settings().items()}
        return {
            "law": self.name,
            "scenario": self.scenario,
            "limit_U_A": self.limits.U_A,
            "limit_U_B": self.limits.U_B,
            "limit_F_y": self.limits.F_y,
            "inertia": self.inertia,
            "max_torque": self._u0,
            "omega_n": self.omega_n,
            "zeta": self.zeta,
            "carriage_mass": self.carriage_mass,
        } | law
