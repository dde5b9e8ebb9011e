"""The fixed-final-time LQR problem with the hard terminal constraint x(t_f) = 0, and its solver.

The design model, the cost and the exact solver of the paper's terminally constrained LQR
baseline (:mod:`spaceslew.control.lqr`, the law that flies it and bisects its final time):
the inverse Riccati variable tabulated over the horizon, and the optimal plan from a
state.

Design model
------------
The rigid mode and the first flexible mode of the modal model (eqs 2-5, mass-normalised
modal coordinates ``eta`` in kg^0.5*m, ``eta_1 = sqrt(I) theta_rigid``), undamped, with
the hub torque ``u`` (N*m) and its rate as states and ``w = u_ddot`` (N*m/s^2) as control:

.. math::

    x = [\\eta_1, \\eta_2, \\dot\\eta_1, \\dot\\eta_2, u, \\dot u], \\qquad
    \\dot x = A x + B w, \\qquad
    \\ddot\\eta_1 = b_1 u, \\quad \\ddot\\eta_2 = -\\omega^2 \\eta_2 + b_2 u, \\quad
    \\dddot u = \\dot w,

``b = V'[:2] = Phi^T V``. The state is in ERROR coordinates: ``x`` minus a reference
``x_ref(t)`` that itself solves the model with ``w = 0`` and has the hub at the target,
``theta_ref = Phi[0, :2] eta_ref = theta_target(t)`` (for a target of constant
acceleration ``a``: ``u_ref = a / (Phi_01 b_1) = I a``, ``eta_2,ref = b_2 u_ref /
omega^2``, the static deflection; for a fixed target only ``eta_1,ref = theta_target /
Phi_01`` is non-zero). The target angle therefore enters ``eta_1``.

Problem and cost
----------------
Minimise ``J = int_t^{t_f} (x^T Q x + r w^2) dt`` subject to ``x(t_f) = 0``, with

.. math::

    x^T Q x = q_{rigid}\\, \\eta_1^2 + q_{elastic} (\\dot\\eta_2^2 + \\omega^2 \\eta_2^2),

the rigid-mode error and twice the first mode's elastic energy. Each term of the integrand
is dimensionless: ``q_rigid`` in 1/(kg*m^2), ``q_elastic`` in 1/J, ``r`` in
s^4/(N*m)^2. Defaults (:data:`DEFAULT_WEIGHTS`): all three 1. For the default spacecraft
and a 15 deg slew the ``r w^2`` term then dominates: state weights of 0 to 100 change the
bisected final time by less than 0.1 % (measured), so the design is, in effect, the
smoothest (least integral of u_ddot^2) rest-to-rest profile meeting the hard terminal
constraint, which is what the paper's setup is for. The state weights make the
steady-state regulator used after ``t_f`` exist (``(Q^1/2, A)`` detectable through
``eta_1`` and ``eta_2``) and let a user trade speed for excitation. Larger ``q_rigid``
(10^4 and up) moves torque to the start and LENGTHENS the bisected final time.

Solution: the inverse Riccati variable, by exact Hamiltonian steps
--------------------------------------------------------------------
With the costate ``lambda``, ``w = -B^T lambda / r`` and ``z = [x, lambda]`` obeys
``z' = H z``, ``H = [[A, -B B^T / r], [-Q, -A^T]]``. The optimal costate is linear in the
current state, ``x = W(tau) lambda`` (``tau = t_f - t``), where ``W = P^{-1}`` is the
inverse of the Riccati matrix; it obeys
``dW/dtau = -A W - W A^T + B B^T / r - W Q W`` with ``W(0) = 0`` (the hard constraint is
``P(t_f) = infinity``). Over a step ``h`` the exact transition ``Phi = expm(-H h)`` maps
``W`` by the linear-fractional map

.. math:: W(\\tau + h) = (\\Phi_{11} W(\\tau) + \\Phi_{12})(\\Phi_{21} W(\\tau) + \\Phi_{22})^{-1}.

Why this form. Bryson's method integrates the soft-constraint Riccati matrix S plus the
terminal sweeps F and G (``2n^2 + n`` ODEs, the paper's complaint) and inverts ``G``,
which tends to the zero matrix at ``t_f``; the one-shot transition-matrix form
``lambda = -Phi_12(t_f)^{-1} Phi_11(t_f) x`` needs ``expm(H t_f)``, whose condition grows
like ``exp(2 mu t_f)`` (``mu`` the largest real part of H's eigenvalues). The step map
only exponentiates over short steps, is exact (no integration error), starts from the
finite ``W(0) = 0`` and keeps ``W`` symmetric positive definite. Tabulated on a grid of
:data:`GRID_STEPS` steps over the horizon, and one extra exact step to any ``tau``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.control.base import Target
from spaceslew.control.tracking import target_torque
from spaceslew.errors import (
    ParameterError,
    require_finite,
    require_positive,
)

if TYPE_CHECKING:
    from spaceslew.params import SpacecraftParams
    from spaceslew.reference.modal import ModalModel

FloatArray = NDArray[np.float64]

N_STATES = 6
#: State names of the design model, in order.
STATE_NAMES = ("eta1", "eta2", "eta1_dot", "eta2_dot", "torque", "torque_rate")
#: Steps of the tabulated inverse-Riccati grid over the horizon.
GRID_STEPS = 1000
#: s, the last part of the horizon flown open loop (the re-planning gains grow like
#: tau^-k near t_f). 0.05 s is 50 control periods at the default 1 kHz and 5 % of the
#: first mode's period; the open-loop plan reaches x(t_f) = 0 to round-off either way.
DEFAULT_FEEDBACK_CUTOFF = 0.05
_TAYLOR_DEGREE = 18


@dataclass(frozen=True)
class LQRWeights:
    """Weights of ``int (q_rigid eta_1^2 + q_elastic (eta2_dot^2 + w^2 eta_2^2) + r u_ddot^2)``.

    Attributes:
        q_rigid: 1/(kg*m^2), on the rigid-mode error ``eta_1 = sqrt(I) e``.
        q_elastic: 1/J, on twice the first flexible mode's energy.
        r: s^4/(N*m)^2, on the control ``u_ddot``.
    """

    q_rigid: float = 1.0
    q_elastic: float = 1.0
    r: float = 1.0

    def __post_init__(self) -> None:
        require_positive("q_rigid", self.q_rigid, allow_zero=True)
        require_positive("q_elastic", self.q_elastic, allow_zero=True)
        require_positive("r", self.r)


DEFAULT_WEIGHTS = LQRWeights()


@dataclass(frozen=True)
class LQRDesign:
    """The design model: rigid mode and first flexible mode, torque and its rate as states.

    Attributes:
        inertia: kg*m^2, total rigid inertia I.
        max_torque: N*m, u0.
        omega: rad/s, the first flexible mode's natural frequency.
        inputs: ``(b_1, b_2) = V'[:2]``, 1/(kg^0.5*m): modal inputs of the hub torque.
        hub: ``(Phi_01, Phi_02)``, rad/(kg^0.5*m): hub angle per unit modal coordinate.
    """

    inertia: float
    max_torque: float
    omega: float
    inputs: tuple[float, float]
    hub: tuple[float, float]

    def __post_init__(self) -> None:
        require_positive("inertia", self.inertia)
        require_positive("max_torque", self.max_torque)
        require_positive("omega (first flexible mode, rad/s)", self.omega)
        for name in ("inputs", "hub"):
            pair = tuple(require_finite(name, v) for v in getattr(self, name))
            if len(pair) != 2 or pair[0] == 0.0:
                raise ParameterError(f"{name} must be two numbers, the first non-zero, got {pair}")
            object.__setattr__(self, name, pair)

    @classmethod
    def from_model(cls, model: ModalModel, max_torque: float | None = None) -> LQRDesign:
        """From a :class:`spaceslew.reference.modal.ModalModel` with at least two modes."""
        if model.n_modes < 2:
            raise ParameterError(f"the LQR design needs >= 2 modes, the model has {model.n_modes}")
        u0 = model.params.max_torque if max_torque is None else max_torque
        return cls(
            inertia=model.params.total_inertia,
            max_torque=u0,
            omega=float(model.omega[1]),
            inputs=(float(model.modal_input[0]), float(model.modal_input[1])),
            hub=(float(model.mode_shapes[0, 0]), float(model.mode_shapes[0, 1])),
        )

    @classmethod
    def from_params(cls, params: SpacecraftParams, n_elements: int | None = None) -> LQRDesign:
        """From a :class:`~spaceslew.params.SpacecraftParams` (builds its modal model)."""
        from spaceslew.reference.modal import DEFAULT_N_ELEMENTS, build_modal_model

        elements = DEFAULT_N_ELEMENTS if n_elements is None else n_elements
        return cls.from_model(build_modal_model(params, n_elements=elements, n_modes=2))

    def matrices(self) -> tuple[FloatArray, FloatArray]:
        """``(A, B)`` of the design model, shapes (6, 6) and (6, 1)."""
        A = np.zeros((N_STATES, N_STATES))
        A[0, 2] = A[1, 3] = A[4, 5] = 1.0
        A[2, 4], A[3, 4] = self.inputs
        A[3, 1] = -(self.omega**2)
        B = np.zeros((N_STATES, 1))
        B[5, 0] = 1.0
        return A, B

    def cost_matrix(self, weights: LQRWeights) -> FloatArray:
        """Q (6, 6) of the module docstring."""
        return np.diag(
            [weights.q_rigid, weights.q_elastic * self.omega**2, 0.0, weights.q_elastic, 0, 0]
        )

    def reference(self, target: Target, t: float) -> FloatArray:
        """``x_ref(t)``: the model's state with the hub on the target (module docstring)."""
        angle, rate, acceleration = target.state(t)
        target_torque(self.inertia, acceleration, self.max_torque)  # refuses unreachable
        (b1, b2), (h1, h2) = self.inputs, self.hub
        u_ref = acceleration / (h1 * b1)
        eta2 = b2 * u_ref / self.omega**2
        return stacked_state((angle - h2 * eta2) / h1, eta2, rate / h1, 0.0, u_ref, 0.0)

    def rigid_state(self, e: float, e_dot: float) -> FloatArray:
        """Error state of a rigid rotation error (rad, rad/s), quiescent mode, torque 0
        (of ``(nsim,)`` errors, ``(nsim, 6)``)."""
        return stacked_state(e / self.hub[0], 0.0, e_dot / self.hub[0], 0.0, 0.0, 0.0)

    def state_scales(self, angle: float, horizon: float) -> FloatArray:
        """Per-state scales of a manoeuvre of ``angle`` (rad) over ``horizon`` (s).

        ``eta``: ``sqrt(I) |angle|``; ``eta_dot``: that over the horizon; ``u``: u0;
        ``u_dot``: u0 over the horizon. Dividing by them gives a dimensionless state.
        """
        eta = math.sqrt(self.inertia) * abs(angle)
        u0 = self.max_torque
        return np.array([eta, eta, eta / horizon, eta / horizon, u0, u0 / horizon])


def stacked_state(*components: Any) -> FloatArray:
    """The state ``(6,)`` of six numbers, or ``(nsim, 6)`` where some are ``(nsim,)``."""
    arrays = [np.asarray(c, dtype=float) for c in components]
    if all(a.ndim == 0 for a in arrays):
        return np.array(arrays)
    return np.stack(np.broadcast_arrays(*arrays), -1)


def scaled_norm(x: ArrayLike, scales: ArrayLike) -> float:
    """Euclidean norm of the dimensionless state ``x / scales`` (see ``state_scales``)."""
    return float(np.linalg.norm(np.asarray(x, dtype=float) / np.asarray(scales, dtype=float)))


class TerminalLQR:
    """The fixed-final-state LQR of ``x' = A x + B w`` over a horizon (module docstring).

    Args:
        A, B: (n, n), (n, 1) model.
        Q: (n, n) state weight, symmetric positive semi-definite.
        r: control weight (> 0).
        horizon: s, ``t_f - t0`` (> 0).
        grid_steps: steps of the tabulated inverse-Riccati variable ``W(tau)``.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        Q: FloatArray,
        r: float,
        horizon: float,
        grid_steps: int = GRID_STEPS,
    ) -> None:
        self.A, self.B, self.Q = A, B, Q
        self.r = require_positive("r", r)
        self.horizon = require_positive("horizon", horizon)
        n = A.shape[0]
        self.H = np.block([[A, -B @ B.T / self.r], [-Q, -A.T]])
        self.step = self.horizon / grid_steps
        self._W = [np.zeros((n, n))]
        self._transitions: dict[int, FloatArray] = {}
        self._means: dict[int, FloatArray] = {}
        backward = expm(-self.H * self.step)
        for _ in range(grid_steps):
            self._W.append(self._mobius(backward, self._W[-1]))

    @property
    def grid_steps(self) -> int:
        return len(self._W) - 1

    def _mobius(self, Phi: FloatArray, W: FloatArray) -> FloatArray:
        """The step map of ``W`` (module docstring); ``Phi`` and ``W`` may be stacks
        ``(..., 2n, 2n)``, ``(..., n, n)``, each matrix mapped as it would be alone."""
        n = self.A.shape[0]
        upper = Phi[..., :n, :n] @ W + Phi[..., :n, n:]
        lower = Phi[..., n:, :n] @ W + Phi[..., n:, n:]
        W_next = _t(np.linalg.solve(_t(lower), _t(upper)))
        return 0.5 * (W_next + _t(W_next))

    @property
    def table(self) -> FloatArray:
        """``W`` on the grid, ``(grid_steps + 1, n, n)``: ``W(k * step)``."""
        return np.array(self._W)

    def inverse_riccati(self, tau: float) -> FloatArray:
        """``W(tau) = P(tau)^{-1}``, ``tau`` in ``[0, horizon]`` s (exact, one extra step)."""
        steps = tau / self.step
        k = round(steps) if abs(steps - round(steps)) < 1e-9 else math.floor(steps)
        k = min(max(k, 0), len(self._W) - 1)
        rest = tau - k * self.step
        if abs(rest) <= 1e-9 * self.step:
            return self._W[k]
        return self._mobius(expm(-self.H * rest), self._W[k])

    def costate(self, tau: float, x: FloatArray) -> FloatArray:
        """``lambda = W(tau)^{-1} x``: the costate of the optimal plan from ``x``."""
        return np.asarray(np.linalg.solve(self.inverse_riccati(tau), x), dtype=float)

    def control(self, costate: FloatArray) -> float:
        """``w = -B^T lambda / r``."""
        return float(-(self.B[:, 0] @ costate) / self.r)

    def transition(self, dt: float) -> FloatArray:
        """``expm(H dt)``: the exact map of ``[x, lambda]`` over ``dt`` s (cached by dt)."""
        key = round(dt * 1e12)
        if key not in self._transitions:
            self._transitions[key] = expm(self.H * dt)
        return self._transitions[key]

    def mean_map(self, hold: float) -> FloatArray:
        """``(1/h) int_0^h expm(H s) ds``: ``[x, lambda]`` to its mean over ``hold`` s."""
        key = round(hold * 1e12)
        if key not in self._means:
            m = self.H.shape[0]
            augmented = np.zeros((2 * m, 2 * m))
            augmented[:m, :m], augmented[:m, m:] = self.H * hold, np.eye(m) * hold
            self._means[key] = expm(augmented)[:m, m:] / hold
        return self._means[key]

    def steady_gain(self) -> FloatArray:
        """K (n,) of the infinite-horizon LQR of the same Q, r (``w = -K x``)."""
        import scipy.linalg  # deferred: keeps `spaceslew --help` fast

        P = scipy.linalg.solve_continuous_are(self.A, self.B, self.Q, np.array([[self.r]]))
        return (self.B.T @ P)[0] / self.r


def _t(M: FloatArray) -> FloatArray:
    """The transpose of a matrix, or of each matrix of a stack."""
    return M.swapaxes(-1, -2)


def expm(M: FloatArray) -> FloatArray:
    """Matrix exponential; a degree-:data:`_TAYLOR_DEGREE` Taylor polynomial if small.

    For ``||M||_1 <= 1/2`` the truncation error is below ``0.5^19 / 19! ~ 2e-23``
    relative, and the Horner sum of small products is several times faster than scipy's
    Pade for the 12 x 12 Hamiltonian steps taken at every control call; otherwise
    ``scipy.linalg.expm``. A stack ``(m, n, n)`` gives each matrix's exponential as it
    would be alone.
    """
    large = np.abs(M).sum(axis=-2).max(axis=-1) > 0.5
    if M.ndim == 2 and large:
        return _scipy_expm(M)
    identity = np.eye(M.shape[-1])
    result = identity
    for j in range(_TAYLOR_DEGREE, 0, -1):
        result = identity + (M @ result) / j
    if M.ndim > 2 and np.any(large):
        result[large] = [_scipy_expm(m) for m in M[large]]
    return result


def _scipy_expm(M: FloatArray) -> FloatArray:
    import scipy.linalg  # deferred: keeps `spaceslew --help` fast

    return scipy.linalg.expm(M)  # type: ignore[no-any-return]


@dataclass(frozen=True)
class OpenLoopLQR:
    """The optimal plan on the design model, sampled on the solver's grid.

    Attributes:
        t: s from the start, (n + 1,).
        state: error state, (n + 1, 6), columns :data:`STATE_NAMES`.
        control: N*m/s^2, ``u_ddot``, (n + 1,).
    """

    t: FloatArray
    state: FloatArray
    control: FloatArray

    @property
    def torque(self) -> FloatArray:
        """N*m."""
        return self.state[:, 4]

    @property
    def peak_torque(self) -> float:
        """N*m, ``max |u|`` over the samples."""
        return float(np.max(np.abs(self.torque)))

    @property
    def terminal_state(self) -> FloatArray:
        return self.state[-1]


def solver_for(
    design: LQRDesign, horizon: float, weights: LQRWeights = DEFAULT_WEIGHTS
) -> TerminalLQR:
    """The terminal-constraint LQR of ``design`` over ``horizon`` s."""
    A, B = design.matrices()
    return TerminalLQR(A, B, design.cost_matrix(weights), weights.r, horizon)


def open_loop(
    design: LQRDesign,
    x0: ArrayLike,
    horizon: float,
    weights: LQRWeights = DEFAULT_WEIGHTS,
    tail: float = DEFAULT_FEEDBACK_CUTOFF,
) -> OpenLoopLQR:
    """Evaluate the plan from ``x0`` exactly on the design model.

    Each grid step propagates ``[x, lambda]`` with ``expm(H h)``; while more than
    ``tail`` s remain, ``lambda`` is re-solved from the current ``x`` first (the re-planning
    feedback, exact on the design model, which stops round-off growing along H's
    unstable directions); over the tail the last plan is propagated as it stands.
    """
    solver = solver_for(design, horizon, weights)
    step = solver.transition(solver.step)
    n_steps = solver.grid_steps
    x = np.asarray(x0, dtype=float).copy()
    z = np.concatenate([x, solver.costate(horizon, x)])
    states, controls = [x], []
    for k in range(n_steps):
        tau = horizon - k * solver.step
        if tau > tail:
            z = np.concatenate([z[:N_STATES], solver.costate(tau, z[:N_STATES])])
        controls.append(solver.control(z[N_STATES:]))
        z = step @ z
        states.append(z[:N_STATES])
    controls.append(solver.control(z[N_STATES:]))
    t = solver.step * np.arange(n_steps + 1, dtype=float)
    return OpenLoopLQR(t, np.array(states), np.array(controls))
