"""dm_control task: slew the flexible spacecraft to a (possibly moving) target.

The task holds no simulator state; every hook receives ``physics``. Its observations
are the hub-only sensors (hub angle, hub rate, wheel speed), the target's state and the
time: nothing from the appendages, so a policy (here: the paper's feedback laws) sees
exactly what the spacecraft's attitude sensors would.

Reward (documented, dense, in [0, 1]): the product of two
``dm_control.utils.rewards.tolerance`` terms, one on the attitude error |e| (1 within
0.05 deg, Gaussian fall-off to 0.1 at 5 deg outside) and one on the error rate |e_dot|
(1 within 0.05 deg/s, fall-off to 0.1 at 5 deg/s outside), i.e. 1 exactly when the
settling criterion of :mod:`spaceslew.sim.results` holds.

With non-ideal sensors (a :class:`~spaceslew.sim.sensors.SensorModel`), ``hub_angle`` and
``hub_rate`` are the measured ones (sampled, delayed, noisy: :mod:`spaceslew.sim.sensors`);
the reward stays on the true state.

Tasks, in this module's :data:`SUITE` (built by name with :func:`spaceslew.suite.load`):
``rest_to_rest`` (15 deg, fixed target), ``motion_to_rest`` (e0 = -15 deg, e_dot0 = 2
deg/s, fixed target), ``accelerating_target`` (the paper's Fig 6 case).
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers

from spaceslew.control.base import DEFAULT_CONTROL_DT, Target
from spaceslew.errors import ParameterError, require_finite, require_positive
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.params import (
    DEFAULT_SPACECRAFT,
    IDEAL_HARDWARE,
    ActuatorParams,
    SpacecraftParams,
    StructureParams,
    wheel_spin_inertia,
)
from spaceslew.sim.actuator import build_drive
from spaceslew.sim.hardware import HardwareWrapper
from spaceslew.sim.results import SETTLE_ANGLE_TOL_DEG, SETTLE_RATE_TOL_DEG_S
from spaceslew.sim.sensors import SensorModel, sensor_model

#: This domain's tasks (tag "paper"); :mod:`spaceslew.suite` aggregates every domain.
SUITE = containers.TaggedTasks()

#: s, default episode length of the registered tasks.
_DEFAULT_TIME_LIMIT_S = 20.0
#: s, default control period (1 kHz).
_DEFAULT_CONTROL_DT_S = DEFAULT_CONTROL_DT
#: reward fall-off: the tolerance term is 0.1 at this distance outside the bounds.
REWARD_MARGIN_DEG = 5.0


class SlewTask(base.Task):
    """Drive the hub's attitude error ``e = theta - theta_target`` and its rate to zero.

    Args:
        target: the target's motion (fixed, constant rate, constant acceleration).
        initial_error: rad, e0 at t = 0.
        initial_error_rate: rad/s, e_dot0 at t = 0. The appendages start quiescent
            (undeformed, moving rigidly with the hub), the wheel at the actuator's
            ``initial_wheel_speed`` relative to it.
        initial_error_jitter: rad, half-width of a uniform random perturbation of e0
            drawn from the task's ``random`` at every episode (0: deterministic).
        random: seed or ``np.random.RandomState`` (dm_control convention).
        actuator: the reaction wheel and its drive (:mod:`spaceslew.sim.actuator`): the
            action is the torque command, and :meth:`before_step` applies what the drive
            makes of it. :func:`make_environment` binds the drive to the control period;
            the drive's state (held command, motor torque) is the one state the task
            keeps, reset at every episode. Default: the ideal actuator (no drive).
        sensors: what the hub observations go through (None: the true state). The
            model holds the sensors' state (noise, delay line), restarted every episode.
    """

    def __init__(
        self,
        target: Target,
        initial_error: float,
        initial_error_rate: float = 0.0,
        initial_error_jitter: float = 0.0,
        random: Any = None,
        actuator: ActuatorParams = IDEAL_HARDWARE.actuator,
        sensors: SensorModel | None = None,
    ) -> None:
        self._target = target
        self._actuator = actuator
        self._sensors = sensors
        self._hardware = HardwareWrapper(None, sensors)  # the drive: bound with the physics
        self._initial_error = require_finite("initial_error", initial_error)
        self._initial_error_rate = require_finite("initial_error_rate", initial_error_rate)
        self._jitter = require_positive(
            "initial_error_jitter", initial_error_jitter, allow_zero=True
        )
        super().__init__(random=random)

    @property
    def target(self) -> Target:
        return self._target

    @property
    def actuator(self) -> ActuatorParams:
        """The reaction wheel and its drive."""
        return self._actuator

    def bind_drive(
        self, max_torque: float, control_dt: float, wheel_inertia: float | None = None
    ) -> None:
        """Build the drive for torque limit ``max_torque`` (N*m), control period
        ``control_dt`` (s) and the wheel's spin inertia ``wheel_inertia`` (kg*m^2, needed
        with friction) (:func:`spaceslew.sim.actuator.build_drive`; None if ideal), in the
        task's :class:`~spaceslew.sim.hardware.HardwareWrapper` (MuJoCo has its own wheel)."""
        drive = build_drive(self._actuator, max_torque, control_dt, wheel_inertia)
        self._hardware = HardwareWrapper(drive, self._sensors)

    def initialize_episode(self, physics: SpacecraftPhysics) -> None:
        jitter = self.random.uniform(-self._jitter, self._jitter) if self._jitter else 0.0
        angle, rate, _ = self._target.state(0.0)
        physics.set_rigid_state(
            angle + self._initial_error + jitter,
            rate + self._initial_error_rate,
            self._actuator.initial_wheel_speed,
        )
        self._hardware.reset(rate + self._initial_error_rate)
        if self._sensors is not None:
            self._sensors.restart()
        super().initialize_episode(physics)

    def before_step(self, action: np.ndarray, physics: SpacecraftPhysics) -> None:
        hardware = self._hardware
        if hardware.drive is None:
            physics.set_control(action)
            return
        physics.set_control(hardware.motor(float(action[0]), physics.wheel_speed()))
        if hardware.has_friction:
            physics.set_wheel_friction(float(hardware.friction))

    def applied_torque(self, command: float, physics: SpacecraftPhysics) -> float:
        """N*m, the torque the next step applies for ``command`` (N*m), the state unchanged
        (the command itself with no drive; MuJoCo then clamps it at the motor's range)."""
        if self._hardware.drive is None:
            return command
        return float(self._hardware.preview(command, physics.wheel_speed()))

    def get_observation(self, physics: SpacecraftPhysics) -> collections.OrderedDict:
        target_angle, target_rate, target_accel = self._target.state(physics.time())
        obs = collections.OrderedDict()
        angle, rate = physics.hub_angle(), physics.hub_rate()
        if self._sensors is not None:
            step = round(physics.time() / self._sensors.control_dt)
            angle, rate = self._sensors.at_step(step, angle, rate)
        obs["hub_angle"] = np.array([angle])
        obs["hub_rate"] = np.array([rate])
        obs["wheel_speed"] = np.array([physics.wheel_speed()])
        obs["target_angle"] = np.array([target_angle])
        obs["target_rate"] = np.array([target_rate])
        obs["target_acceleration"] = np.array([target_accel])
        obs["time"] = np.array([physics.time()])
        return obs

    def get_reward(self, physics: SpacecraftPhysics) -> float:
        target_angle, target_rate, _ = self._target.state(physics.time())
        error_deg = math.degrees(physics.hub_angle() - target_angle)
        rate_deg = math.degrees(physics.hub_rate() - target_rate)
        on_target = tolerance(error_deg, SETTLE_ANGLE_TOL_DEG, REWARD_MARGIN_DEG)
        still = tolerance(rate_deg, SETTLE_RATE_TOL_DEG_S, REWARD_MARGIN_DEG)
        return on_target * still


#: Gaussian fall-off of :func:`tolerance`: exp(-(d/margin)^2 * ln 10) is 0.1 at d = margin.
_LN_VALUE_AT_MARGIN = math.log(0.1)


def tolerance(x: float, bound: float, margin: float) -> float:
    """1 for |x| <= bound, else a Gaussian of the distance d = |x| - bound that is 0.1 at
    d = margin: the value of ``dm_control.utils.rewards.tolerance(x, (-bound, bound),
    margin, sigmoid="gaussian")``, in scalar float arithmetic (it runs every step)."""
    distance = abs(x) - bound
    if distance <= 0.0:
        return 1.0
    return math.exp(_LN_VALUE_AT_MARGIN * (distance / margin) ** 2)


def make_environment(
    task: SlewTask,
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int | None = None,
    time_limit: float = _DEFAULT_TIME_LIMIT_S,
    control_dt: float = _DEFAULT_CONTROL_DT_S,
    calibration: str | None = None,
    structure: StructureParams = IDEAL_HARDWARE.structure,
) -> control.Environment:
    """A dm_control Environment of ``task`` on the spacecraft's MuJoCo model.

    The physics timestep is the largest stable one that divides ``control_dt`` (s)
    into an integer number of physics steps (see :mod:`spaceslew.models.timestep`).
    ``calibration`` names the springs (:data:`spaceslew.models.mjcf.CALIBRATIONS`; None:
    the default); ``structure`` the modal damping tendons (:mod:`spaceslew.models.damping`).
    The wheel's spin inertia is the task's actuator's
    (:func:`spaceslew.params.wheel_spin_inertia`), and the task's drive is bound to
    ``params.max_torque`` and ``control_dt``.
    """
    require_positive("control_dt", control_dt)
    if not time_limit > 0:  # math.inf allowed: the caller ends the run
        raise ParameterError(f"time_limit must be > 0 s, got {time_limit!r}")
    physics = SpacecraftPhysics.for_control_period(
        params,
        control_dt,
        n_segments,
        calibration=calibration,
        wheel_inertia=wheel_spin_inertia(params, task.actuator),
        structure=structure,
    )
    task.bind_drive(params.max_torque, control_dt, wheel_spin_inertia(params, task.actuator))
    return control.Environment(physics, task, time_limit=time_limit, control_timestep=control_dt)


def unpack_hardware(kwargs: dict[str, Any]) -> None:
    """Replace a ``hardware=`` keyword (a Hardware) in ``kwargs`` by its three parts.

    Raises:
        ParameterError: ``hardware=`` given beside one of its parts.
    """
    hardware = kwargs.pop("hardware", None)
    if hardware is None:
        return
    for part in hardware.TABLES:
        if part in kwargs:
            raise ParameterError(f"give hardware= or {part}=, not both")
        kwargs[part] = getattr(hardware, part)


def _load_with(target: Target, e0: float, e_dot0: float, **kwargs: Any) -> control.Environment:
    random = kwargs.pop("random", None)
    jitter = kwargs.pop("initial_error_jitter", 0.0)
    unpack_hardware(kwargs)
    actuator = kwargs.pop("actuator", IDEAL_HARDWARE.actuator)
    sensors = kwargs.pop("sensors", IDEAL_HARDWARE.sensors)
    period = kwargs.get("control_dt", _DEFAULT_CONTROL_DT_S)
    task = SlewTask(
        target,
        e0,
        e_dot0,
        initial_error_jitter=jitter,
        random=random,
        actuator=actuator,
        sensors=sensor_model(sensors, period),
    )
    return make_environment(task, **kwargs)


@SUITE.add("paper")
def rest_to_rest(**kwargs: Any) -> control.Environment:
    """15 deg rest-to-rest slew to a fixed target (paper, Figs 3 and 4)."""
    return _load_with(Target(), -math.radians(15.0), 0.0, **kwargs)


@SUITE.add("paper")
def motion_to_rest(**kwargs: Any) -> control.Environment:
    """e0 = -15 deg with e_dot0 = 2 deg/s, fixed target (paper, eqs 23-33)."""
    return _load_with(Target(), -math.radians(15.0), math.radians(2.0), **kwargs)


@SUITE.add("paper")
def accelerating_target(**kwargs: Any) -> control.Environment:
    """The paper's Fig 6: e0 = -57.3 deg, e_dot0 = 2 deg/s, target accel 5 deg/s^2."""
    target = Target(acceleration=math.radians(5.0))
    return _load_with(target, -math.radians(57.3), math.radians(2.0), **kwargs)
