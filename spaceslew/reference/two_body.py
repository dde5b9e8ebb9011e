"""Planar rigid dynamics of the R2P2 two-body system (paper, Fig 7 and eq 49).

Body A (rigid, reaction wheel torque ``U_A``) and body B (its appendages taken rigid)
are joined at the interface point by the gimbal-flex joint: a slide along A's y axis
(lateral offset ``Y``, force motor ``F_y``) followed by a hinge about z (relative angle
``phi``, torque motor ``U_B``). An optional carriage (mass ``m_c``, inertia ``I_c``) sits
between the slide and the hinge, at the interface point, and rotates with A; the MuJoCo
model may need one. Flexibility is ignored here, as in eq (49).

Derivation
----------
1. Generalised coordinates ``q = (x_A, y_A, theta_A, Y, phi)`` (m, m, rad, m, rad), the
   joints of the MuJoCo model: A's centroid, A's attitude, the slide and the hinge;
   ``theta_B = theta_A + phi``. With ``e1(t) = (cos t, sin t)``, ``e2(t) = (-sin t, cos t)``:
   interface ``r_P = r_A + R_A e1(theta_A) + Y e2(theta_A)``, B's centroid
   ``r_B = r_P + R_B e1(theta_B)``.
2. Velocities are linear in ``q_dot``: ``v_i = J_i(q) q_dot`` with
   ``J_P = [I2, R_A e2 - Y e1, e2, 0]`` and
   ``J_B = [I2, R_A e2 - Y e1 + R_B e2(theta_B), e2, R_B e2(theta_B)]``; angular rates
   ``theta_A_dot = w_A q_dot``, ``theta_B_dot = w_B q_dot`` with constant rows
   ``w_A = (0, 0, 1, 0, 0)`` and ``w_B = (0, 0, 1, 0, 1)``.
3. Kinetic energy ``T = q_dot^T M(q) q_dot / 2`` with
   ``M = m_A J_A^T J_A + m_c J_P^T J_P + m_B J_B^T J_B + (I_A + I_c) w_A^T w_A
   + I_B w_B^T w_B``. Lagrange's (d'Alembert's) equations:
   ``M(q) q_ddot + c(q, q_dot) = B u``, where ``c = m_c J_P^T a_P + m_B J_B^T a_B`` and
   ``a_i = J_i_dot q_dot`` are the accelerations at ``q_ddot = 0``:
   ``a_P = -(R_A w^2 + 2 Y_dot w) e1 - Y w^2 e2`` (``w = theta_A_dot``),
   ``a_B = a_P - R_B theta_B_dot^2 e1(theta_B)``.
4. Inputs ``u = (F_y, U_A, U_B)`` (N, N*m, N*m) by virtual work. The wheel torque acts on
   A: ``U_A delta theta_A``. The slide motor pushes the carriage by ``+F_y e2`` and A by
   ``-F_y e2`` at the same point; their relative displacement is ``delta Y e2``, so the
   work is ``F_y delta Y``. The hinge motor turns B by ``+U_B`` and the carriage (hence
   A) by ``-U_B``: work ``U_B delta phi``. So ``B`` is constant and selects
   ``(Y, theta_A, phi)``; this holds exactly, not only linearised.
5. Linearised about rest (``q = 0``, ``q_dot = 0``): ``c = 0`` and ``M = M(0)``, so
   ``q_ddot = M(0)^{-1} B u``. Rows ``theta_A + phi``, ``phi``, ``Y`` give the map of
   eq (49), ``(theta_B_ddot, phi_ddot, Y_ddot) = G (F_y, U_A, U_B)``.
6. Closed form without carriage (Newton-Euler check of step 5). The joint's lateral force
   on B is ``F_y``; along the line of centres the constraint force is of second order.
   Hence ``m_A y_A_ddot = -F_y``, ``m_B y_B_ddot = F_y``,
   ``I_A theta_A_ddot = U_A - U_B - R_A F_y = U_A,net`` and
   ``I_B theta_B_ddot = U_B - R_B F_y = U_B,net`` (eq 50: the reaction ``-F_y`` on A acts
   at ``+R_A`` along A's x, ``+F_y`` on B at ``-R_B`` along B's x), with the kinematics
   ``Y = y_B - y_A - R_A theta_A - R_B theta_B``. Therefore

   .. math::

       G = \\begin{bmatrix}
           -R_B/I_B & 0 & 1/I_B \\\\
           R_A/I_A - R_B/I_B & -1/I_A & 1/I_A + 1/I_B \\\\
           1/m_A + 1/m_B + R_A^2/I_A + R_B^2/I_B & -R_A/I_A & R_A/I_A - R_B/I_B
       \\end{bmatrix}.

Comparison with the printed eq (49)
-----------------------------------
The third row (``Y_ddot``) agrees entry by entry. The first two rows are printed with the
opposite sign of every entry: ``(R_B/I_B, 0, -1/I_B)`` and
``(R_B/I_B - R_A/I_A, 1/I_A, -(1/I_A + 1/I_B))``. The printed rows would make a positive
net torque on B (eq 50) decelerate theta, contradicting eq (50) and the paper's own
eq (51) derivation; the derived signs are used (the printed ones match a clockwise-positive
theta and phi). The printed left-hand side also lost one dot per entry (OCR).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.errors import ParameterError, SimulationError, require_positive
from spaceslew.params import R2P2Params

#: Generalised coordinates, in the order of every vector and matrix here.
COORDINATES = ("x_a", "y_a", "theta_a", "y", "phi")
X_A, Y_A, THETA_A, LATERAL, PHI = range(5)
#: Inputs (N, N*m, N*m), in the order of eq (49).
INPUTS = ("F_y", "U_A", "U_B")

Vector = NDArray[np.float64]
#: A closed-loop policy: (t s, q, q_dot) -> inputs (F_y, U_A, U_B).
Policy = Callable[[float, Vector, Vector], ArrayLike]


def _e1(angle: float) -> Vector:
    return np.array([np.cos(angle), np.sin(angle)])


def _e2(angle: float) -> Vector:
    return np.array([-np.sin(angle), np.cos(angle)])


@dataclass(frozen=True)
class RigidTwoBody:
    """The planar rigid two-body model of the module docstring (SI units).

    Attributes:
        mass_a, inertia_a, arm_a: kg, kg*m^2, m (R_A): body A.
        mass_b, inertia_b, arm_b: kg, kg*m^2, m (R_B): body B, appendages rigid.
        carriage_mass: kg, point of the joint between slide and hinge (at the interface).
        carriage_inertia: kg*m^2, the carriage about the interface (it turns with A).
    """

    mass_a: float
    inertia_a: float
    arm_a: float
    mass_b: float
    inertia_b: float
    arm_b: float
    carriage_mass: float = 0.0
    carriage_inertia: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass_a", "inertia_a", "arm_a", "mass_b", "inertia_b", "arm_b"):
            require_positive(name, getattr(self, name))
        for name in ("carriage_mass", "carriage_inertia"):
            require_positive(name, getattr(self, name), allow_zero=True)

    @classmethod
    def from_params(
        cls, params: R2P2Params, carriage_mass: float = 0.0, carriage_inertia: float = 0.0
    ) -> RigidTwoBody:
        """The rigid model of ``params`` (B's mass and inertia with rigid appendages)."""
        return cls(
            params.mass_a,
            params.inertia_a,
            params.arm_a,
            params.mass_b,
            params.inertia_b,
            params.arm_b,
            carriage_mass,
            carriage_inertia,
        )

    def jacobians(self, q: ArrayLike) -> tuple[Vector, Vector, Vector]:
        """(2x5) velocity Jacobians of A's centroid, the interface and B's centroid."""
        _, _, theta_a, y, phi = np.asarray(q, dtype=float)
        e1, e2, e2b = _e1(theta_a), _e2(theta_a), _e2(theta_a + phi)
        j_a = np.zeros((2, 5))
        j_a[:, X_A], j_a[:, Y_A] = (1.0, 0.0), (0.0, 1.0)
        j_p = j_a.copy()
        j_p[:, THETA_A] = self.arm_a * e2 - y * e1
        j_p[:, LATERAL] = e2
        j_b = j_p.copy()
        j_b[:, THETA_A] += self.arm_b * e2b
        j_b[:, PHI] = self.arm_b * e2b
        return j_a, j_p, j_b

    def mass_matrix(self, q: ArrayLike | None = None) -> Vector:
        """(5x5) kg / kg*m / kg*m^2, M(q) of step 3 (at rest when ``q`` is None)."""
        j_a, j_p, j_b = self.jacobians(np.zeros(5) if q is None else q)
        w_a = np.zeros(5)
        w_a[THETA_A] = 1.0
        w_b = w_a.copy()
        w_b[PHI] = 1.0
        return (
            self.mass_a * j_a.T @ j_a
            + self.carriage_mass * j_p.T @ j_p
            + self.mass_b * j_b.T @ j_b
            + (self.inertia_a + self.carriage_inertia) * np.outer(w_a, w_a)
            + self.inertia_b * np.outer(w_b, w_b)
        )

    def bias(self, q: ArrayLike, q_dot: ArrayLike) -> Vector:
        """c(q, q_dot) of step 3: the velocity-product generalised forces."""
        q, q_dot = np.asarray(q, dtype=float), np.asarray(q_dot, dtype=float)
        _, j_p, j_b = self.jacobians(q)
        theta_a, y, phi = q[THETA_A], q[LATERAL], q[PHI]
        rate_a, y_rate = q_dot[THETA_A], q_dot[LATERAL]
        rate_b = rate_a + q_dot[PHI]
        a_p = -(self.arm_a * rate_a**2 + 2.0 * y_rate * rate_a) * _e1(theta_a)
        a_p = a_p - y * rate_a**2 * _e2(theta_a)
        a_b = a_p - self.arm_b * rate_b**2 * _e1(theta_a + phi)
        return self.carriage_mass * j_p.T @ a_p + self.mass_b * j_b.T @ a_b

    def accelerations(self, q: ArrayLike, q_dot: ArrayLike, inputs: ArrayLike) -> Vector:
        """q_ddot of the nonlinear model, ``M(q)^{-1} (B u - c(q, q_dot))``."""
        forces = rigid_input_matrix() @ _inputs(inputs) - self.bias(q, q_dot)
        return np.linalg.solve(self.mass_matrix(q), forces)

    def linear_map(self) -> Vector:
        """(5x3) q_ddot per input at rest, ``M(0)^{-1} B`` (step 5)."""
        return np.linalg.solve(self.mass_matrix(), rigid_input_matrix())

    def kinetic_energy(self, q: ArrayLike, q_dot: ArrayLike) -> float:
        """J, ``q_dot^T M(q) q_dot / 2``."""
        q_dot = np.asarray(q_dot, dtype=float)
        return float(0.5 * q_dot @ self.mass_matrix(q) @ q_dot)

    def momentum(self, q: ArrayLike, q_dot: ArrayLike) -> tuple[Vector, float]:
        """(kg*m/s, kg*m^2/s) linear momentum and angular momentum about the origin."""
        q, q_dot = np.asarray(q, dtype=float), np.asarray(q_dot, dtype=float)
        j_a, j_p, j_b = self.jacobians(q)
        x_a = q[[X_A, Y_A]]
        x_p = x_a + self.arm_a * _e1(q[THETA_A]) + q[LATERAL] * _e2(q[THETA_A])
        x_b = x_p + self.arm_b * _e1(q[THETA_A] + q[PHI])
        linear = np.zeros(2)
        angular = (self.inertia_a + self.carriage_inertia) * q_dot[THETA_A]
        angular += self.inertia_b * (q_dot[THETA_A] + q_dot[PHI])
        for mass, x, jac in (
            (self.mass_a, x_a, j_a),
            (self.carriage_mass, x_p, j_p),
            (self.mass_b, x_b, j_b),
        ):
            v = jac @ q_dot
            linear += mass * v
            angular += mass * (x[0] * v[1] - x[1] * v[0])
        return linear, float(angular)


def _inputs(inputs: ArrayLike) -> Vector:
    u = np.asarray(inputs, dtype=float)
    if u.shape != (3,):
        raise ParameterError(f"inputs must be (F_y, U_A, U_B), shape (3,), got {u.shape}")
    return u


def rigid_input_matrix() -> Vector:
    """(5x3) B of step 4: generalised forces of (F_y, U_A, U_B) on ``COORDINATES``."""
    b = np.zeros((5, 3))
    b[LATERAL, 0] = b[THETA_A, 1] = b[PHI, 2] = 1.0
    return b


def rigid_mass_matrix(
    params: R2P2Params, carriage_mass: float = 0.0, carriage_inertia: float = 0.0
) -> Vector:
    """(5x5) M(0) of step 3 in ``COORDINATES`` (kg, kg*m, kg*m^2 entries)."""
    return RigidTwoBody.from_params(params, carriage_mass, carriage_inertia).mass_matrix()


def full_acceleration_map(
    params: R2P2Params, carriage_mass: float = 0.0, carriage_inertia: float = 0.0
) -> Vector:
    """(5x3) ``M(0)^{-1} B``: every coordinate's acceleration per unit input."""
    return RigidTwoBody.from_params(params, carriage_mass, carriage_inertia).linear_map()


def rigid_acceleration_map(
    params: R2P2Params, carriage_mass: float = 0.0, carriage_inertia: float = 0.0
) -> Vector:
    """(3x3) G of eq (49): (F_y, U_A, U_B) -> (theta_B_ddot, phi_ddot, Y_ddot).

    Units: rad/s^2 per N, per N*m, per N*m (rows 1-2); m/s^2 per N, per N*m (row 3).
    Exact for any carriage; without one it equals the closed form of step 6.
    """
    full = full_acceleration_map(params, carriage_mass, carriage_inertia)
    return np.vstack([full[THETA_A] + full[PHI], full[PHI], full[LATERAL]])


def theta_a_acceleration(
    params: R2P2Params,
    inputs: ArrayLike,
    carriage_mass: float = 0.0,
    carriage_inertia: float = 0.0,
) -> float:
    """rad/s^2, A's angular acceleration at rest under ``inputs`` = (F_y, U_A, U_B).

    Without carriage this is ``U_A,net / I_A = (U_A - U_B - R_A F_y) / I_A`` (eq 50).
    """
    full = full_acceleration_map(params, carriage_mass, carriage_inertia)
    return float(full[THETA_A] @ _inputs(inputs))


def _rk4(model: RigidTwoBody, state: Vector, u: Vector, dt: float) -> Vector:
    def rate(x: Vector) -> Vector:
        return np.concatenate([x[5:], model.accelerations(x[:5], x[5:], u)])

    k1 = rate(state)
    k2 = rate(state + 0.5 * dt * k1)
    k3 = rate(state + 0.5 * dt * k2)
    k4 = rate(state + dt * k3)
    return state + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _exact_linear(model: RigidTwoBody, state: Vector, u: Vector, dt: float) -> Vector:
    a = model.linear_map() @ u  # constant over the step: the linear model is q_ddot = G u
    q, q_dot = state[:5], state[5:]
    return np.concatenate([q + q_dot * dt + 0.5 * a * dt**2, q_dot + a * dt])


def simulate(
    model: RigidTwoBody,
    policy: Policy,
    q0: ArrayLike,
    q_dot0: ArrayLike,
    duration: float,
    dt: float,
    *,
    linear: bool = False,
) -> tuple[Vector, Vector, Vector]:
    """Integrate the closed loop with the inputs held over each step (zero-order hold).

    The linear model is stepped exactly (constant acceleration per step); the nonlinear
    one by classical RK4 (error O(dt^4)).

    Returns:
        (t, states, inputs): t (n+1,) s; states (n+1, 10) = (q, q_dot); inputs (n+1, 3)
        = (F_y, U_A, U_B), row k applied over [t_k, t_k+1) (the last one is not applied).
    """
    require_positive("dt", dt)
    n_steps = round(require_positive("duration", duration) / dt)
    step = _exact_linear if linear else _rk4
    states = np.empty((n_steps + 1, 10))
    inputs = np.empty((n_steps + 1, 3))
    states[0] = np.concatenate([np.asarray(q0, float), np.asarray(q_dot0, float)])
    for k in range(n_steps + 1):
        inputs[k] = _inputs(policy(k * dt, states[k, :5], states[k, 5:]))
        if k < n_steps:
            states[k + 1] = step(model, states[k], inputs[k], dt)
    if not np.all(np.isfinite(states)):
        raise SimulationError(f"the rigid two-body simulation diverged (dt = {dt} s)")
    return np.arange(n_steps + 1) * dt, states, inputs
