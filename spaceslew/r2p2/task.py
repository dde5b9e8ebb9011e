"""dm_control tasks of the R2P2 two-body system: slew body B, synchronised or alone.

The environment is the MuJoCo model of :func:`spaceslew.models.two_body.r2p2_spec` (body A with its
wheel, the gimbal-flex joint, body B with flexible appendages). The task holds no
simulator state; every hook receives ``physics``.

Observations: rigid-body sensing only, as in the paper's two-body design (and the
architecture's hub-only rule): A's attitude and rate, B's (core) attitude and rate, the
joint's relative angle ``phi`` and lateral offset ``Y`` with their rates, B's target
angle and the time. Nothing from B's appendages.

Action: ``(U_A N*m, U_B N*m, F_y N)``, the order of
:class:`spaceslew.control.multibody.Actuators`, bounded by the physical limits of
:class:`~spaceslew.params.R2P2Params` (MuJoCo clamps each control to its ``ctrlrange``).

Hardware (:mod:`spaceslew.r2p2.hardware`): with an ``[actuator]`` that is not ideal the
action is the law's command and :meth:`R2P2Task.before_step` applies what the three
drives make of it (A's wheel bearing friction as a generalised force on
``wheel_a_spin``); with ``[sensors]`` that are not ideal ``theta_b`` and ``rate_b`` are
B's measured attitude and rate (the reward stays on the truth).

Reward (documented, dense, in [0, 1]): the product of three
``dm_control.utils.rewards.tolerance`` terms with the bounds and fall-off of
:mod:`spaceslew.sim.task`: B's attitude error, B's rate, and the quantity the scenario keeps
still (``phi`` synchronised, A's attitude change flexible-only), each 1 within 0.05 deg
(deg/s).

Tasks, in this module's :data:`SUITE` with the tag ``"r2p2"`` (aggregated by
:mod:`spaceslew.suite`):
``r2p2_synchronized`` (10 deg of the whole system) and ``r2p2_flexible_only`` (10 deg of
body B, A held). Both accept ``initial_offset`` (m, Y0) and the environment options of
:func:`make_r2p2_environment`.
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs

from spaceslew.control.multibody import SCENARIOS, Actuators
from spaceslew.errors import ParameterError, require_finite, require_positive
from spaceslew.models import two_body
from spaceslew.models.damping import stable_frequency
from spaceslew.models.physics import R2P2Physics
from spaceslew.models.timestep import DEFAULT_INTEGRATOR, substeps_for_period
from spaceslew.params import (
    DEFAULT_R2P2,
    IDEAL_HARDWARE,
    ActuatorParams,
    R2P2Params,
    SensorParams,
    StructureParams,
)
from spaceslew.r2p2.hardware import TwoBodyDrives, build_drives, wheel_a_inertia
from spaceslew.sim.results import SETTLE_ANGLE_TOL_DEG, SETTLE_RATE_TOL_DEG_S
from spaceslew.sim.sensors import SensorModel, sensor_model
from spaceslew.sim.task import REWARD_MARGIN_DEG, unpack_hardware

#: This domain's tasks (tag "r2p2"); :mod:`spaceslew.suite` aggregates every domain.
SUITE = containers.TaggedTasks()

#: Actuator names of the MuJoCo model, in the action's order (that of ``Actuators``).
ACTUATORS: tuple[str, ...] = Actuators._fields
#: The observation's keys: rigid-body sensing of both bodies and the joint only.
OBSERVATIONS = (
    "theta_a",  # rad
    "rate_a",  # rad/s
    "theta_b",  # rad
    "rate_b",  # rad/s
    "phi",  # rad, theta_b - theta_a
    "phi_rate",  # rad/s
    "lateral_y",  # m, Y
    "lateral_y_rate",  # m/s
    "target_angle",  # rad, B's target
    "time",  # s
)
#: deg, rest-to-rest slew of the registered tasks (the paper's Fig 8).
DEFAULT_SLEW_DEG = 10.0
#: s, default episode length and control period (1 kHz) of the registered tasks.
_DEFAULT_TIME_LIMIT_S = 15.0
_DEFAULT_CONTROL_DT_S = 1e-3


class R2P2Task(base.Task):
    """Turn body B to ``target_angle`` (rad) from rest, in one of the two scenarios.

    The episode starts at rest with A and B aligned (``theta_A = phi = 0``), the
    appendages undeformed and the joint offset ``Y = initial_offset`` (m).

    Args:
        scenario: ``"synchronized"`` or ``"flexible-only"`` (what the reward keeps still).
        target_angle: rad, B's target attitude.
        initial_offset: m, Y0.
        random: seed or ``np.random.RandomState`` (dm_control convention; unused: the
            start is deterministic).
        actuator: the drives of the three motors (:mod:`spaceslew.r2p2.hardware`);
            :func:`make_r2p2_environment` binds them to the control period. Default: ideal
            (no drive). A's wheel starts at ``initial_wheel_speed`` relative to A.
        sensors: what B's attitude and rate observations go through (None: the truth);
            the model holds the sensors' state, restarted every episode.
    """

    def __init__(
        self,
        scenario: str,
        target_angle: float,
        initial_offset: float = 0.0,
        random: Any = None,
        actuator: ActuatorParams = IDEAL_HARDWARE.actuator,
        sensors: SensorModel | None = None,
    ) -> None:
        if scenario not in SCENARIOS:
            raise ParameterError(
                f"unknown scenario {scenario!r}; available: {', '.join(SCENARIOS)}"
            )
        self._scenario = scenario
        self._target_angle = require_finite("target_angle", target_angle)
        self._initial_offset = require_finite("initial_offset", initial_offset)
        self._actuator = actuator
        self._drives: TwoBodyDrives | None = None
        self._sensors = sensors
        super().__init__(random=random)

    @property
    def actuator(self) -> ActuatorParams:
        """The motors' drives (the ``[actuator]`` table)."""
        return self._actuator

    def bind_drives(self, params: R2P2Params, control_dt: float) -> None:
        """Build the drives for ``params``' limits and the control period ``control_dt``
        (s) (:func:`spaceslew.r2p2.hardware.build_drives`; None if ideal)."""
        self._drives = build_drives(params, self._actuator, control_dt)

    @property
    def scenario(self) -> str:
        return self._scenario

    @property
    def target_angle(self) -> float:
        """rad, B's target attitude."""
        return self._target_angle

    @property
    def initial_offset(self) -> float:
        """m, the joint offset Y0 at the start of an episode."""
        return self._initial_offset

    def initialize_episode(self, physics: R2P2Physics) -> None:
        physics.data.qpos[:] = 0.0
        physics.data.qvel[:] = 0.0
        physics.named.data.qpos["gimbal_y"] = self._initial_offset
        if self._actuator.initial_wheel_speed:
            physics.named.data.qvel["wheel_a_spin"] = self._actuator.initial_wheel_speed
        if self._drives is not None:
            self._drives.reset()
        if self._sensors is not None:
            self._sensors.restart()
        super().initialize_episode(physics)

    def action_spec(self, physics: R2P2Physics) -> specs.BoundedArray:
        """(U_A, U_B, F_y), bounded by the model's control ranges (the physical limits)."""
        ranges = np.array([physics.named.model.actuator_ctrlrange[name] for name in ACTUATORS])
        return specs.BoundedArray(
            shape=(len(ACTUATORS),),
            dtype=np.float64,
            minimum=ranges[:, 0],
            maximum=ranges[:, 1],
            name="\t".join(ACTUATORS),
        )

    def before_step(self, action: np.ndarray, physics: R2P2Physics) -> None:
        if self._drives is None:
            physics.named.data.ctrl[list(ACTUATORS)] = np.asarray(action, dtype=float)
            return
        command = Actuators(*(float(v) for v in action))
        applied = self._drives.step(command, physics.wheel_a_speed())
        physics.named.data.ctrl[list(ACTUATORS)] = np.array(applied)
        if self._drives.has_friction:  # +f on A, -f on the wheel
            physics.named.data.qfrc_applied["wheel_a_spin"] = -self._drives.wheel_friction

    def applied(self, command: Actuators, physics: R2P2Physics) -> Actuators:
        """The actuators the next step applies for ``command``, the drives unchanged (the
        command itself with no drive; MuJoCo then clamps it at the motors' ranges)."""
        if self._drives is None:
            return command
        return self._drives.preview(command, physics.wheel_a_speed())

    def get_observation(self, physics: R2P2Physics) -> collections.OrderedDict:
        theta_b, rate_b = physics.theta_b(), physics.rate_b()
        if self._sensors is not None:
            step = round(physics.time() / self._sensors.control_dt)
            theta_b, rate_b = self._sensors.at_step(step, theta_b, rate_b)
        values = (
            physics.theta_a(),
            physics.rate_a(),
            theta_b,
            rate_b,
            physics.phi(),
            physics.phi_rate(),
            physics.lateral_y(),
            physics.lateral_y_rate(),
            self._target_angle,
            physics.time(),
        )
        obs = collections.OrderedDict()
        for key, value in zip(OBSERVATIONS, values, strict=True):
            obs[key] = np.array([float(value)])
        return obs

    def get_reward(self, physics: R2P2Physics) -> float:
        held = physics.phi() if self._scenario == SCENARIOS[0] else physics.theta_a()
        terms = (
            (physics.theta_b() - self._target_angle, SETTLE_ANGLE_TOL_DEG),
            (physics.rate_b(), SETTLE_RATE_TOL_DEG_S),
            (held, SETTLE_ANGLE_TOL_DEG),
        )
        reward = 1.0
        for value, tolerance in terms:
            reward *= rewards.tolerance(
                math.degrees(value), bounds=(-tolerance, tolerance), margin=REWARD_MARGIN_DEG
            )
        return float(reward)


def r2p2_physics(
    params: R2P2Params = DEFAULT_R2P2,
    control_dt: float = _DEFAULT_CONTROL_DT_S,
    n_segments: int | None = None,
    integrator: str = DEFAULT_INTEGRATOR,
    wheel_inertia: float | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> R2P2Physics:
    """The R2P2 physics whose timestep divides ``control_dt`` (s) into whole steps.

    The timestep is the largest one at or below the model's default (from its highest
    natural frequency, with dampers its damped eigenvalues: :mod:`spaceslew.models.timestep`,
    :func:`~spaceslew.models.damping.stable_frequency`) that does so. ``n_segments``
    defaults to :data:`spaceslew.models.two_body.R2P2_DEFAULT_N_SEGMENTS`;
    ``wheel_inertia`` (kg*m^2) and ``structure`` are those of
    :func:`~spaceslew.models.two_body.r2p2_spec`.
    """
    require_positive("control_dt", control_dt)
    n = two_body.R2P2_DEFAULT_N_SEGMENTS if n_segments is None else n_segments
    parts = {"integrator": integrator, "wheel_inertia": wheel_inertia, "structure": structure}
    omega_max = stable_frequency(two_body.r2p2_model(params, n, **parts), integrator)
    steps = substeps_for_period(omega_max, integrator, control_dt)
    model = two_body.r2p2_model(params, n, control_dt / steps, **parts)
    return R2P2Physics.from_mj_model(model)


def make_r2p2_environment(
    task: R2P2Task,
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int | None = None,
    time_limit: float = _DEFAULT_TIME_LIMIT_S,
    control_dt: float = _DEFAULT_CONTROL_DT_S,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> control.Environment:
    """A dm_control Environment of ``task`` on the R2P2 MuJoCo model (see :func:`r2p2_physics`).

    A's wheel has the task's actuator's spin inertia, B's appendages ``structure``'s
    damping; the task's drives are bound to ``params`` and ``control_dt``.

    Raises:
        ParameterError: bad ``params``, ``n_segments`` or ``time_limit`` (before any step).
    """
    if not time_limit > 0:  # math.inf allowed: the caller ends the run
        raise ParameterError(f"time_limit must be > 0 s, got {time_limit!r}")
    actuator = task.actuator
    wheel = wheel_a_inertia(params, actuator) if actuator.wheel_inertia else None
    physics = r2p2_physics(
        params, control_dt, n_segments, wheel_inertia=wheel, structure=structure
    )
    task.bind_drives(params, control_dt)
    return control.Environment(physics, task, time_limit=time_limit, control_timestep=control_dt)


def _load_r2p2(scenario: str, **kwargs: Any) -> control.Environment:
    unpack_hardware(kwargs)
    sensors: SensorParams = kwargs.pop("sensors", IDEAL_HARDWARE.sensors)
    task = R2P2Task(
        scenario,
        kwargs.pop("target_angle", math.radians(DEFAULT_SLEW_DEG)),
        kwargs.pop("initial_offset", 0.0),
        random=kwargs.pop("random", None),
        actuator=kwargs.pop("actuator", IDEAL_HARDWARE.actuator),
        sensors=sensor_model(sensors, kwargs.get("control_dt", _DEFAULT_CONTROL_DT_S)),
    )
    return make_r2p2_environment(task, **kwargs)


@SUITE.add("r2p2")
def r2p2_synchronized(**kwargs: Any) -> control.Environment:
    """10 deg rest-to-rest of the whole two-body system, phi and Y kept still (Fig 8)."""
    return _load_r2p2(SCENARIOS[0], **kwargs)


@SUITE.add("r2p2")
def r2p2_flexible_only(**kwargs: Any) -> control.Environment:
    """10 deg rest-to-rest of body B alone, A's attitude held (eqs 55-56)."""
    return _load_r2p2(SCENARIOS[1], **kwargs)
