"""The two-body closed loop: ``run(R2P2Scenario)`` -> :class:`R2P2Result`.

At every control step k (``t_k = k * control_dt``) the :class:`TwoBodySlew` controller is
called with the rigid-body measurement of both bodies and the joint
(:class:`~spaceslew.control.multibody.TwoBodyMeasurement`), its command
``(U_A, U_B, F_y)`` is recorded and held over ``[t_k, t_k+1)`` (zero-order hold). Sample
0 is the initial state; the last sample's command is not simulated (as
:mod:`spaceslew.sim.simulate`).

Plants (``--plant``):

* ``"mujoco"``: the R2P2 MuJoCo model (flexible appendages on B) stepped through the
  dm_control environment of :mod:`spaceslew.r2p2.task`; the measurement is read from
  the environment's observation.
* ``"rigid"``: the nonlinear rigid two-body model of :mod:`spaceslew.reference.two_body`
  (B's appendages rigid, as the paper's eq 49), classical RK4 over each control period.
  Its elastic energy and tip deflection are 0 by construction; it is the reference the
  derived limits are exact on (``phi`` and ``Y`` stay at 0 synchronised).

The result is a :class:`~spaceslew.sim.results.SlewResult` (subclass :class:`R2P2Result`)
whose standard series describe body B: ``hub_angle = theta_B``, ``error = theta_B -
target``, ``torque = U_B``, ``elastic_energy`` (B's), ``tip_deflection`` (B's appendage 0),
plus the extra series of :data:`EXTRA_SERIES`. Its ``metadata["max_torque"]`` is the
derived limit of U_B and ``metadata["total_inertia"]`` the inertia that U_B then drives,
``I_eff |U_B0| / u0`` (rad/s^2 of B per N*m of U_B on the rigid model under the scenario's
ratios), so the single-body metrics (``t_rigid``, sign changes) and plots read the U_B
channel consistently.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from dm_control.rl.control import PhysicsError

from spaceslew.control.multibody import (
    SCENARIOS,
    Actuators,
    TwoBodyMeasurement,
    TwoBodySlew,
    physical_limits,
)
from spaceslew.control.rigid import rest_to_rest_time
from spaceslew.errors import ParameterError, SimulationError, require_finite, require_positive
from spaceslew.params import DEFAULT_R2P2, R2P2Params
from spaceslew.r2p2.task import R2P2Task, make_r2p2_environment
from spaceslew.reference.two_body import COORDINATES, RigidTwoBody, simulate
from spaceslew.sim.plants import PlantSample
from spaceslew.sim.results import (
    SERIES,
    SETTLE_ANGLE_TOL_DEG,
    SETTLE_RATE_TOL_DEG_S,
    SlewResult,
    compute_metrics,
    load_result,
)
from spaceslew.sim.scenario import DEFAULT_CONTROL_DT, DURATION_FACTOR, DURATION_MARGIN_S
from spaceslew.sim.simulate import closed_loop, control_steps, package_versions

PLANTS = ("mujoco", "rigid")
#: deg, default rest-to-rest slew of body B (the paper's Fig 8).
DEFAULT_ANGLE_DEG = 10.0
#: The smooth law's settings for R2P2 (T1 s; alpha, beta dimensionless; phi rad/s),
#: chosen by measurement: see :func:`default_settings`.
R2P2_SMOOTH_SETTINGS = MappingProxyType(
    {"T1": 0.35, "alpha": 0.97, "beta": 0.97, "phi": 0.0, "tanh_unit": "rad"}
)
#: MuJoCo joints of the rigid model's coordinates (spaceslew.reference.two_body.COORDINATES).
RIGID_JOINTS = ("a_x", "a_y", "a_theta", "gimbal_y", "gimbal_phi")
#: Series beyond :data:`spaceslew.sim.results.SERIES`: rad, rad/s, rad, m, N*m, N*m, N.
EXTRA_SERIES = ("theta_a", "rate_a", "phi", "lateral_y", "U_A", "U_B", "F_y")
#: The actuators' series names, in the order of ``Actuators``.
_COMMAND_SERIES = Actuators._fields


@dataclass(frozen=True)
class R2P2Scenario:
    """One closed-loop slew of the two-body system.

    Attributes:
        params: the system (plant and design).
        scenario: ``"synchronized"`` or ``"flexible-only"``.
        plant: ``"mujoco"`` or ``"rigid"``.
        angle: rad, B's rest-to-rest slew (target attitude; B starts at 0).
        offset: m, initial joint offset Y0.
        settings: keyword arguments of the smooth law (:data:`R2P2_SMOOTH_SETTINGS`).
        omega_n: rad/s, cutoff of the lateral damping, eq (57) (None: the default of
            :func:`spaceslew.control.multibody.default_cutoff`).
        n_segments: MuJoCo segments per appendage (None: the model default).
        duration: s (None: ``DURATION_FACTOR t_rigid + DURATION_MARGIN_S``).
        control_dt: s, control period.
    """

    params: R2P2Params = DEFAULT_R2P2
    scenario: str = SCENARIOS[0]
    plant: str = "mujoco"
    angle: float = math.radians(DEFAULT_ANGLE_DEG)
    offset: float = 0.0
    settings: Mapping[str, Any] = field(default_factory=lambda: dict(R2P2_SMOOTH_SETTINGS))
    omega_n: float | None = None
    n_segments: int | None = None
    duration: float | None = None
    control_dt: float = DEFAULT_CONTROL_DT

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ParameterError(f"plant must be one of {list(PLANTS)}, got {self.plant!r}")
        if self.scenario not in SCENARIOS:
            raise ParameterError(
                f"unknown scenario {self.scenario!r}; available: {', '.join(SCENARIOS)}"
            )
        require_finite("angle", self.angle)
        require_finite("offset", self.offset)
        require_positive("control_dt", self.control_dt)
        if self.duration is not None:
            require_positive("duration", self.duration)
        object.__setattr__(self, "settings", dict(self.settings))  # own copy; picklable

    def controller(self) -> TwoBodySlew:
        """The scenario's controller (refuses limits beyond the physical ones)."""
        return TwoBodySlew(self.params, self.scenario, smooth=self.settings, omega_n=self.omega_n)

    def with_(self, **changes: Any) -> R2P2Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)


def default_settings() -> dict[str, Any]:
    """The smooth-law settings used for R2P2 unless given (:data:`R2P2_SMOOTH_SETTINGS`).

    Fig 3's T1 = 0.35 s, beta = 0.97 and phi = 0 with ``tanh_unit="rad"``, and
    ``alpha = 0.97`` instead of 0.93. Measured on 10 deg slews (the issue-8 report):

    * ``alpha = 0.93``: ``1 - alpha = 0.07`` rad is not small against the 0.17 rad
      slew, so the torque leaves saturation long before the switch; the state reaches
      the switching line too fast, overshoots 2.8 % and creeps back along the line,
      whose slope near the origin has the time constant ``|e_switch| / (1 - beta)`` =
      2.9 s: settled only at 8.0 s (3.4 t_rigid), synchronised.
    * ``alpha >= 0.98`` (and ``tanh_unit="deg"``): the profile is at its limit for
      long stretches, and :class:`TwoBodySlew` adds the lateral damping of eq (57) on
      top, then clips each actuator at its physical limit. The saturating actuator's
      derived limit *is* its physical limit (U_A synchronised, U_B flexible-only), so
      any damping increment is cut from that actuator alone: the constant ratios break
      and the body no loop watches drifts (flexible-only, alpha = 0.99: A turned
      0.49 deg on MuJoCo, 5 % of the slew; alpha = 0.98: 0.008 deg but U_B pinned at
      its limit). ``tanh_unit="deg"`` with Fig 3's values is also unstable at 1 kHz
      (``max_stable_step`` = 0.1 ms).
    * ``alpha = 0.97``: the profile peaks at 0.995 of the limit, leaving room for the
      damping; on MuJoCo (N = 10, 1 kHz) the commands stay within their derived limits,
      the synchronised slew settles at 1.4 t_rigid with 0.6 % overshoot and ~1e-10 J of
      residual elastic energy, and A stays within 0.001 deg flexible-only.

    beta = 0.98-0.99 settles the synchronised slew sooner (2.6 s) but leaves ~1e-5 J
    of vibration at the settling time and slows the flexible-only one (the line's slope
    near the origin flattens as beta -> 1); beta = 0.95 overshoots 2.7 %.
    """
    return dict(R2P2_SMOOTH_SETTINGS)


# --- plants -------------------------------------------------------------------------------


class TwoBodyPlant(Protocol):
    """A simulated two-body system driven by (U_A, U_B, F_y), one control period at a time."""

    name: str
    control_dt: float  # s
    timestep: float  # s, the integrator's own step
    n_segments: int | None
    coordinate_joints: tuple[str, ...]  # MuJoCo joint of each stored coordinate

    def reset(self) -> TwoBodyMeasurement: ...
    def step(self, command: Actuators) -> TwoBodyMeasurement: ...
    def time(self) -> float: ...
    def sample(self) -> PlantSample: ...


def _checked(measurement: TwoBodyMeasurement, time_s: float) -> TwoBodyMeasurement:
    values = np.array([getattr(measurement, name) for name in measurement.__dataclass_fields__])
    if not np.all(np.isfinite(values)):
        raise SimulationError(
            f"non-finite two-body state at t = {time_s:.6g} s: {measurement} "
            "(the simulation diverged)"
        )
    return measurement


class TipGauge:
    """B's appendage-0 tip deflection (m): the tip's offset in B's core frame from the
    undeformed appendage line, positive in the direction of positive rotation.

    R2P2Physics has no such accessor; it is computed here from named data
    (``site_xpos["app0_tip"]``, ``xpos`` / ``xmat`` of ``body_b``), the undeformed
    direction taken from the model at rest.
    """

    def __init__(self, physics: Any) -> None:
        import mujoco

        model = physics.model.ptr
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        self._site = model.site("app0_tip").id
        self._body = model.body("body_b").id
        rot = data.xmat[self._body].reshape(3, 3)
        radial = (data.site_xpos[self._site] - data.xpos[self._body]) @ rot
        radial /= np.linalg.norm(radial[:2])
        self._lateral = np.array([-radial[1], radial[0], 0.0])

    def __call__(self, physics: Any) -> float:
        data = physics.data.ptr
        rot = data.xmat[self._body].reshape(3, 3)
        rel = (data.site_xpos[self._site] - data.xpos[self._body]) @ rot
        return float(rel @ self._lateral)


class MujocoTwoBodyPlant:
    """The R2P2 MuJoCo model, stepped through the dm_control environment."""

    name = "mujoco"

    def __init__(
        self,
        params: R2P2Params,
        scenario: str,
        target_angle: float,
        offset: float,
        control_dt: float,
        n_segments: int | None = None,
    ) -> None:
        task = R2P2Task(scenario, target_angle, offset)
        self.env = make_r2p2_environment(
            task, params, n_segments, time_limit=math.inf, control_timestep=control_dt
        )
        self.physics = self.env.physics
        model = self.physics.model
        self.control_dt = control_dt
        self.timestep = float(self.physics.timestep())
        names = [model.id2name(j, "joint") for j in range(model.njnt)]
        self.n_segments = sum(name.startswith("app0_j") for name in names)
        self.coordinate_joints = tuple(names)  # every joint is a 1-dof hinge or slide
        self._tip = TipGauge(self.physics)

    @staticmethod
    def _measure(observation: Mapping[str, np.ndarray], time_s: float) -> TwoBodyMeasurement:
        def value(key: str) -> float:
            return float(observation[key][0])

        measurement = TwoBodyMeasurement(
            theta_a=value("theta_a"),
            rate_a=value("rate_a"),
            theta_b=value("theta_b"),
            rate_b=value("rate_b"),
            phi=value("phi"),
            y=value("lateral_y"),
            y_rate=value("lateral_y_rate"),
        )
        return _checked(measurement, time_s)

    def reset(self) -> TwoBodyMeasurement:
        return self._measure(self.env.reset().observation, self.time())

    def step(self, command: Actuators) -> TwoBodyMeasurement:
        try:
            timestep = self.env.step(np.array(command, dtype=float))
        except PhysicsError as exc:
            raise SimulationError(
                f"MuJoCo reported an invalid state at t = {self.time():.6g} s: {exc}"
            ) from None
        return self._measure(timestep.observation, self.time())

    def time(self) -> float:
        return float(self.physics.time())

    def sample(self) -> PlantSample:
        return PlantSample(
            self.physics.elastic_energy(),
            self._tip(self.physics),
            self.physics.generalised_coordinates(),
        )


class RigidTwoBodyPlant:
    """The nonlinear rigid two-body model (no flexibility), RK4 over each control period."""

    name = "rigid"
    n_segments: int | None = None  # the rigid model has no segments
    coordinate_joints: tuple[str, ...] = RIGID_JOINTS

    def __init__(self, params: R2P2Params, offset: float, control_dt: float) -> None:
        self.model = RigidTwoBody.from_params(params)
        self.control_dt = self.timestep = control_dt
        self._q0 = np.zeros(len(COORDINATES))
        self._q0[COORDINATES.index("y")] = offset
        self._state = np.concatenate([self._q0, np.zeros(len(COORDINATES))])
        self._time = 0.0

    def _measure(self) -> TwoBodyMeasurement:
        n = len(COORDINATES)
        measurement = TwoBodyMeasurement.from_state(self._state[:n], self._state[n:])
        return _checked(measurement, self._time)

    def reset(self) -> TwoBodyMeasurement:
        self._state = np.concatenate([self._q0, np.zeros(len(COORDINATES))])
        self._time = 0.0
        return self._measure()

    def step(self, command: Actuators) -> TwoBodyMeasurement:
        inputs = command.map_inputs()
        n, dt = len(COORDINATES), self.control_dt
        _, states, _ = simulate(
            self.model, lambda t, q, q_dot: inputs, self._state[:n], self._state[n:], dt, dt
        )
        self._state = states[-1]
        self._time += dt
        return self._measure()

    def time(self) -> float:
        return self._time

    def sample(self) -> PlantSample:
        return PlantSample(0.0, 0.0, self._state[: len(COORDINATES)].copy())


def build_plant(scenario: R2P2Scenario) -> TwoBodyPlant:
    """The scenario's plant, at rest with B at 0 and the joint at ``offset``."""
    if scenario.plant == "mujoco":
        return MujocoTwoBodyPlant(
            scenario.params,
            scenario.scenario,
            scenario.angle,
            scenario.offset,
            scenario.control_dt,
            scenario.n_segments,
        )
    return RigidTwoBodyPlant(scenario.params, scenario.offset, scenario.control_dt)


# --- the loop -------------------------------------------------------------------------------


def slew(
    plant: TwoBodyPlant, controller: TwoBodySlew, target_angle: float, duration: float
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Run the closed loop for ``duration`` s; return the series and the coordinates."""
    n_steps = control_steps(duration, plant.control_dt)
    series = {name: np.empty(n_steps + 1) for name in (*SERIES, *EXTRA_SERIES)}

    def begin(t0: float, measurement: TwoBodyMeasurement) -> None:
        controller.plan(t0, measurement, target_angle)

    def decide(t: float, measurement: TwoBodyMeasurement) -> Actuators:
        command = controller(t, measurement)
        if not all(math.isfinite(v) for v in command):
            raise SimulationError(f"controller {controller.name!r} gave {command} at t = {t} s")
        return command

    def record(
        k: int, t: float, m: TwoBodyMeasurement, command: Actuators, sample: PlantSample
    ) -> None:
        _record(series, k, t, m, command, target_angle, sample)

    return series, closed_loop(plant, n_steps, begin, decide, record)


def _record(
    series: dict[str, np.ndarray],
    k: int,
    t: float,
    m: TwoBodyMeasurement,
    command: Actuators,
    target_angle: float,
    sample: PlantSample,
) -> None:
    values = {
        "t": t,
        "hub_angle": m.theta_b,
        "hub_rate": m.rate_b,
        "error": m.theta_b - target_angle,
        "error_rate": m.rate_b,
        "target_angle": target_angle,
        "torque": command.U_B,
        "elastic_energy": sample.elastic_energy,
        "tip_deflection": sample.tip_deflection,
        "theta_a": m.theta_a,
        "rate_a": m.rate_a,
        "phi": m.phi,
        "lateral_y": m.y,
        **dict(zip(_COMMAND_SERIES, command, strict=True)),
    }
    for name, value in values.items():
        series[name][k] = value


def rigid_time(scenario: R2P2Scenario, controller: TwoBodySlew | None = None) -> float:
    """s, eq (10) ``2 sqrt(I_eff |angle| / u0)`` with the scenario's equivalent inertia and
    saturating limit: the rigid minimum time under the scenario's ratios."""
    controller = controller or scenario.controller()
    u0 = float(controller.settings()["max_torque"])
    return rest_to_rest_time(scenario.angle, controller.inertia, u0)


def default_duration(scenario: R2P2Scenario, controller: TwoBodySlew | None = None) -> float:
    """s, ``DURATION_FACTOR t_rigid + DURATION_MARGIN_S`` (:func:`rigid_time`)."""
    return DURATION_FACTOR * rigid_time(scenario, controller) + DURATION_MARGIN_S


def run(scenario: R2P2Scenario) -> R2P2Result:
    """Run one two-body scenario end to end and return its result."""
    controller = scenario.controller()
    plant = build_plant(scenario)
    duration = scenario.duration or default_duration(scenario, controller)
    series, coordinates = slew(plant, controller, scenario.angle, duration)
    return R2P2Result(
        series, "qpos", coordinates, _metadata(scenario, plant, controller, duration)
    )


def _metadata(
    scenario: R2P2Scenario, plant: TwoBodyPlant, controller: TwoBodySlew, duration: float
) -> dict[str, Any]:
    limits = controller.limits
    u_b_share = abs(limits.U_B) / float(controller.settings()["max_torque"])
    return {
        "system": "r2p2",
        "plant": plant.name,
        "law": controller.name,
        "scenario": scenario.scenario,
        "controller_settings": controller.settings(),
        "r2p2": scenario.params.to_dict(),
        "n_segments": plant.n_segments,
        "timestep": plant.timestep,
        "control_dt": plant.control_dt,
        "duration": duration,
        "target": {"angle": scenario.angle, "rate": 0.0, "acceleration": 0.0},
        "initial": {"error": -scenario.angle, "error_rate": 0.0, "offset": scenario.offset},
        "limits": limits._asdict(),
        "physical_limits": physical_limits(scenario.params)._asdict(),
        "omega_n": controller.omega_n,
        "max_torque": abs(limits.U_B),
        "total_inertia": controller.inertia * u_b_share,
        "coordinate_joints": list(plant.coordinate_joints),
        "versions": package_versions(),
    }


# --- the result -----------------------------------------------------------------------------


class R2P2Result(SlewResult):
    """A two-body :class:`SlewResult` whose metrics add :func:`r2p2_metrics`.

    ``summary.json`` (written by :func:`spaceslew.sim.results.save_result`) then holds them too.
    """

    def metrics(
        self,
        angle_tol_deg: float = SETTLE_ANGLE_TOL_DEG,
        rate_tol_deg_s: float = SETTLE_RATE_TOL_DEG_S,
    ) -> dict[str, float | int | None]:
        return compute_metrics(self, angle_tol_deg, rate_tol_deg_s) | r2p2_metrics(self)


def as_r2p2_result(result: SlewResult) -> R2P2Result:
    """The same result as an :class:`R2P2Result` (ParameterError if it is not a two-body run)."""
    missing = [name for name in EXTRA_SERIES if name not in result.series]
    if result.metadata.get("system") != "r2p2" or missing:
        raise ParameterError(
            f"not an R2P2 result (metadata system {result.metadata.get('system')!r}, "
            f"missing series {missing})"
        )
    return R2P2Result(result.series, result.coordinate_name, result.coordinates, result.metadata)


def load_r2p2_result(path: str | Path) -> R2P2Result:
    """Read a saved two-body result (its directory or ``result.npz``)."""
    return as_r2p2_result(load_result(path))


def r2p2_metrics(result: SlewResult) -> dict[str, float]:
    """The two-body metrics (issue 8), SI units unless the name says ``_deg``.

    ``max_abs_theta_A_deg`` is A's largest attitude change from its start; ``peak_*`` the
    largest |command| of each actuator; ``limit_*`` the scenario's derived limits
    (magnitudes), which the profile never exceeds (the lateral damping of eq 57 may add
    to them while an offset decays; the physical limits bound everything);
    ``max_limit_fraction`` the largest ``peak / limit`` of the three.
    """
    s, limits = result.series, result.metadata["limits"]
    peaks = {name: float(np.max(np.abs(s[name]))) for name in _COMMAND_SERIES}
    bounds = {name: abs(float(limits[name])) for name in _COMMAND_SERIES}
    metrics = {
        "max_abs_phi_deg": float(np.degrees(np.max(np.abs(s["phi"])))),
        "max_abs_Y": float(np.max(np.abs(s["lateral_y"]))),
        "max_abs_theta_A_deg": float(np.degrees(np.max(np.abs(s["theta_a"] - s["theta_a"][0])))),
    }
    metrics |= {f"peak_{name}": value for name, value in peaks.items()}
    metrics |= {f"limit_{name}": value for name, value in bounds.items()}
    metrics["max_limit_fraction"] = max(peaks[n] / bounds[n] for n in _COMMAND_SERIES)
    return metrics


@dataclass(frozen=True)
class BodyBRun:
    """Body B's channel of a two-body result, seen as a single-body smooth-law run.

    The plots and the replay's phase plane read ``t``, ``error``, ``error_rate``,
    ``torque`` (U_B), ``elastic_energy`` and ``metadata``; with ``metadata["law"] =
    "smooth"`` and the controller's smooth-law settings at the equivalent inertia and U_B
    limit of the result's metadata (same ``I / u0`` ratio as the controller's own law,
    hence the same planned switching line), :func:`spaceslew.viz.plots.result_switching_function`
    rebuilds the switching line B was steered along.
    """

    t: np.ndarray
    hub_angle: np.ndarray
    hub_rate: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    torque: np.ndarray
    elastic_energy: np.ndarray
    tip_deflection: np.ndarray
    metadata: dict[str, Any]


def body_b_run(result: SlewResult) -> BodyBRun:
    """:class:`BodyBRun` of a two-body result."""
    meta = as_r2p2_result(result).metadata
    prefix = "smooth_"
    settings = {
        key[len(prefix) :]: value
        for key, value in meta["controller_settings"].items()
        if key.startswith(prefix) and key[len(prefix) :] not in ("law", "inertia", "max_torque")
    }
    settings |= {"inertia": meta["total_inertia"], "max_torque": meta["max_torque"]}
    view = {**meta, "law": "smooth", "controller_settings": settings}
    arrays = {name: result.series[name] for name in SERIES if name != "target_angle"}
    return BodyBRun(metadata=view, **arrays)
