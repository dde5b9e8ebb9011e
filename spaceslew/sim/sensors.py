"""The attitude sensor and rate gyro the laws read: sampling, delay, noise, quantisation.

What a law sees at control step ``k`` (``t_k = k dt``) is each sensor's newest sample
that has reached it. Each sensor has its own sample period (``attitude_sample_period``,
``gyro_sample_period``; ``sample_period`` for both when they are 0), a whole multiple of
the control period ``dt`` (0: every control step), and its own delay in its own samples
(``attitude_delay_samples``, ``gyro_delay_samples``; ``delay_samples`` for both when -1).
The attitude is sampled at ``t_j = j T_a`` and sample ``j`` is used from ``t_j + d_a T_a``
on (held until the next one arrives); the gyro likewise with ``T_g``, ``d_g``:

* attitude ``a_j = Q(theta(t_j) + sigma_a w_j)``, the true hub angle plus white noise,
  rounded to the nearest multiple of ``attitude_quantum`` ``q``
  (``Q(x) = q floor(x / q + 1/2)``; ``q = 0``: no rounding);
* gyro ``g_j = (1 + k) (theta(t_j) - theta(t_{j-1})) / T_g + b + beta_j + (N / sqrt(T_g))
  v_j``: the mean true rate over the sample interval (what an integrating gyro reports;
  exact for any motion, from the true angles at the interval's ends) times one plus the
  scale-factor error ``k = gyro_scale_factor_error``, plus the rate error of
  :mod:`spaceslew.sim.sensor_noise` (bias, bias instability, angle random walk, drawn at
  ``T_g``).

Before ``t = 0`` the hub is taken to have coasted rigidly at its initial rate ``omega_0``:
the samples ``j = -d .. 0`` of each sensor see ``theta_0 + omega_0 t_j`` and the mean rate
``omega_0``, so at every step the law sees exactly the sample ``d`` periods old.

The attitude noise and the rate error are independent streams of the seed
(:class:`~spaceslew.sim.sensor_noise.NoiseStream`), each taken at its own sensor's
samples: with equal periods and delays the measurements are bit for bit those of one
shared sampling. Two forms share the noise, the rules and the arithmetic of a sample
(:func:`attitude_value`, :func:`gyro_value`): :class:`SensorModel`, one run in Python
floats (it runs every control step: about 0.2 us on a step without a sample, 1 us with
one), and :class:`BatchSensorModel`, ``nsim`` runs each with its own parameters and seed,
as numpy arrays; run ``i`` of a batch gives bit for bit the single run's measurements
(tested). A plant whose :class:`~spaceslew.params.hardware.SensorParams` are ideal builds
neither: the law then reads the true state, unchanged.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from spaceslew.errors import SimulationError
from spaceslew.params.hardware import IDEAL_HARDWARE, SensorParams, per_run, period_steps
from spaceslew.sim.sensor_noise import NoiseStream, bias_instability

__all__ = [
    "IDEAL_SENSORS",
    "NOISE_BLOCK",
    "BatchSensorModel",
    "SensorModel",
    "attitude_value",
    "batch_sensor_model",
    "channel_steps",
    "gyro_value",
    "sensor_model",
    "sample_period",
    "sample_steps",
]

#: The paper's sensors, ``IDEAL_HARDWARE.sensors``: the true state at every control step
#: (bypassed: no model is built).
IDEAL_SENSORS = IDEAL_HARDWARE.sensors
#: Noise samples drawn at a time per run (a block of (attitude, rate) is 64 KiB).
NOISE_BLOCK = 4096


def sample_steps(params: SensorParams, control_dt: float) -> int:
    """Control periods per sample: ``sample_period / control_dt`` (1 for 0).

    Raises:
        ParameterError: a sample period that is not a whole multiple of ``control_dt``.
    """
    return period_steps("sample_period", params.sample_period, control_dt)


def channel_steps(params: SensorParams, control_dt: float) -> tuple[int, int]:
    """Control periods per sample of the (attitude sensor, gyro) (1 for 0).

    Raises:
        ParameterError: a sample period that is not a whole multiple of ``control_dt``.
    """
    attitude = params.period_key("attitude_sample_period")
    gyro = params.period_key("gyro_sample_period")
    return (
        period_steps(attitude, params.attitude_period_s, control_dt),
        period_steps(gyro, params.gyro_period_s, control_dt),
    )


def sample_period(params: SensorParams, control_dt: float) -> float:
    """s, ``T_s``: ``params.sample_period``, or ``control_dt`` for 0 (checked, with each
    sensor's own period and the bias instability's correlation time against the gyro's)."""
    sample_steps(params, control_dt)
    _, gyro = channel_steps(params, control_dt)
    bias_instability(params, gyro * control_dt if params.gyro_period_s else control_dt)
    return params.sample_period or control_dt


def _periods(params: SensorParams, control_dt: float) -> tuple[float, float]:
    """s, the (attitude, gyro) sample periods (``control_dt`` for 0), checked."""
    sample_period(params, control_dt)
    return params.attitude_period_s or control_dt, params.gyro_period_s or control_dt


def attitude_value(angle: Any, noise: Any, quantum: Any, floor: Callable[[Any], Any]) -> Any:
    """rad, an attitude sample ``Q(angle + noise)``; floats with ``math.floor`` or arrays
    with ``np.floor`` (``quantum`` 0: no rounding; a non-finite angle is passed on)."""
    x = angle + noise
    if isinstance(x, np.ndarray):
        rounded = quantum > 0.0
        step = np.where(rounded, quantum, 1.0)
        return np.where(rounded, floor(x / step + 0.5) * step, x)
    if quantum and math.isfinite(x):
        return floor(x / quantum + 0.5) * quantum
    return x


def gyro_value(mean_rate: Any, scale_error: Any, rate_error: Any) -> Any:
    """rad/s, a gyro sample ``(1 + k) mean_rate + rate_error`` (``k = 0``: exactly the
    mean rate plus the error)."""
    return (1.0 + scale_error) * mean_rate + rate_error


class _Line:
    """One sensor's sample-and-hold and delay line, in Python floats."""

    def __init__(self, steps: int, delay: int, take: Callable[[int], np.ndarray]) -> None:
        self.steps, self.delay, self._take = steps, delay, take
        self._noise: list[float] = []
        self._next, self._since = 0, 0

    def fill(self, samples: list[float]) -> None:
        """The delay line holds the ``delay + 1`` samples before and at t = 0."""
        self._queue = deque(samples)
        self.held = self._queue.popleft()

    def noise(self) -> float:
        """The next sample's noise."""
        if self._next == len(self._noise):
            self._noise, self._next = self._take(NOISE_BLOCK).tolist(), 0
        self._next += 1
        return self._noise[self._next - 1]

    def due(self) -> bool:
        """One control period on: True when a sample is taken now."""
        self._since += 1
        if self._since < self.steps:
            return False
        self._since = 0
        return True

    def push(self, value: float) -> None:
        self._queue.append(value)
        self.held = self._queue.popleft()


class SensorModel:
    """One run's sensors (module docstring), in Python floats.

    Args:
        params: the sensors (ideal ones work too, but a plant does not build them).
        control_dt: s, the control period.

    Call :meth:`reset` with the true state at t = 0, then :meth:`step` once per control
    step; each returns what the law sees, (angle rad, rate rad/s).
    """

    def __init__(self, params: SensorParams, control_dt: float) -> None:
        self.params = params
        self.control_dt = control_dt
        self.period_steps = sample_steps(params, control_dt)
        self.sample_period_s = sample_period(params, control_dt)
        self._periods = _periods(params, control_dt)
        self._channel_steps = channel_steps(params, control_dt)
        self._step: int | None = None  # control step of the held value (None: not reset)
        self._restart = True

    def reset(self, angle: float, rate: float) -> tuple[float, float]:
        """t = 0 at the true (angle rad, rate rad/s): the noise restarts from the seed."""
        p, (t_a, t_g) = self.params, self._periods
        self._noise = NoiseStream(p, t_g)
        self._attitude = _Line(self._channel_steps[0], p.attitude_delay, self._noise.take_attitude)
        self._gyro = _Line(self._channel_steps[1], p.gyro_delay, self._noise.take_rate)
        q, k = p.attitude_quantum, p.gyro_scale_factor_error
        coast = [  # the rigid coast before t = 0
            attitude_value(angle + rate * (j * t_a), self._attitude.noise(), q, math.floor)
            for j in range(-p.attitude_delay, 1)
        ]
        rates = [gyro_value(rate, k, self._gyro.noise()) for _ in range(-p.gyro_delay, 1)]
        self._attitude.fill(coast)
        self._gyro.fill(rates)
        self._last_angle = angle
        self._step, self._restart = 0, False
        return self._attitude.held, self._gyro.held

    def step(self, angle: float, rate: float = math.nan) -> tuple[float, float]:
        """One control period on, at the true angle (rad; ``rate`` is not needed: the
        gyro integrates the angle)."""
        self._step += 1  # type: ignore[operator]
        p = self.params
        if self._attitude.due():
            noise = self._attitude.noise()
            self._attitude.push(attitude_value(angle, noise, p.attitude_quantum, math.floor))
        if self._gyro.due():
            mean_rate = (angle - self._last_angle) / self._periods[1]
            self._last_angle = angle
            self._gyro.push(gyro_value(mean_rate, p.gyro_scale_factor_error, self._gyro.noise()))
        return self._attitude.held, self._gyro.held

    def restart(self) -> None:
        """Let the next :meth:`at_step` reset the sensors (a new episode began)."""
        self._restart = True

    def at_step(self, k: int, angle: float, rate: float) -> tuple[float, float]:
        """What the law sees at control step ``k``, asked any number of times per step
        (the dm_control task's ``get_observation``): reset after :meth:`restart`, the held
        value again at the same step, one :meth:`step` at the next.

        Raises:
            SimulationError: a step that skips control steps (the sensors would miss samples).
        """
        if self._restart or self._step is None:
            return self.reset(angle, rate)
        if k == self._step:
            return self._attitude.held, self._gyro.held
        if k != self._step + 1:
            raise SimulationError(f"sensors at control step {self._step} were asked for step {k}")
        return self.step(angle, rate)


class _BatchLine:
    """``nsim`` runs' sample-and-hold and delay line of one sensor, as arrays."""

    def __init__(self, steps: np.ndarray, delay: np.ndarray, takes: list[Any]) -> None:
        self.steps, self.delay, self._takes = steps, delay, takes
        self.slots = int(delay.max(initial=0)) + 1
        n = steps.size
        self._noise = np.empty((n, NOISE_BLOCK))
        self._base = np.full(n, -NOISE_BLOCK, dtype=np.int64)  # noise index of column 0
        for i in range(n):
            self._refill(i)
        self._count = np.zeros(n, dtype=np.int64)  # noise samples used
        self._since = np.zeros(n, dtype=np.int64)
        self._j = np.zeros(n, dtype=np.int64)
        self._history = np.empty((n, self.slots))

    def noise(self, rows: np.ndarray) -> np.ndarray:
        """The next sample's noise of ``rows``."""
        column = self._count[rows] - self._base[rows]
        for i in rows[column >= NOISE_BLOCK]:
            self._refill(int(i))
        column = self._count[rows] - self._base[rows]
        self._count[rows] += 1
        return self._noise[rows, column]

    def _refill(self, i: int) -> None:
        self._base[i] += NOISE_BLOCK
        self._noise[i] = self._takes[i](NOISE_BLOCK)

    def store(self, rows: np.ndarray, j: Any, values: np.ndarray) -> None:
        self._history[rows, np.asarray(j) % self.slots] = values

    def hold_rest(self) -> None:
        """The value each run sees at t = 0 (its sample ``-delay``)."""
        self.held = self._history[np.arange(self.steps.size), -self.delay % self.slots]

    def due(self) -> np.ndarray:
        """One control period on: the runs that take a sample now."""
        self._since += 1
        rows = np.flatnonzero(self._since >= self.steps)
        self._since[rows] = 0
        return rows

    def push(self, rows: np.ndarray, values: np.ndarray) -> None:
        j = self._j[rows] + 1
        self._j[rows] = j
        self.store(rows, j, values)
        self.held[rows] = self._history[rows, (j - self.delay[rows]) % self.slots]


class BatchSensorModel:
    """``nsim`` runs' sensors, each with its own parameters and seed, as (nsim,) arrays.

    Args:
        params: each run's sensors (a run with ideal ones reads its true state).
        control_dt: s, the common control period.
    """

    def __init__(self, params: Sequence[SensorParams], control_dt: float) -> None:
        self.params = list(params)
        self.nsim = len(self.params)
        self.control_dt = control_dt
        periods = np.array([_periods(p, control_dt) for p in self.params]).reshape(-1, 2)
        self._period_a, self._period_g = periods[:, 0], periods[:, 1]
        steps = np.array([channel_steps(p, control_dt) for p in self.params]).reshape(-1, 2)
        self._steps_a, self._steps_g = steps[:, 0], steps[:, 1]
        self._delay_a = np.array([p.attitude_delay for p in self.params], dtype=np.int64)
        self._delay_g = np.array([p.gyro_delay for p in self.params], dtype=np.int64)
        self._quantum = np.array([p.attitude_quantum for p in self.params])
        self._scale = np.array([p.gyro_scale_factor_error for p in self.params])
        self._ideal = np.array([p.is_ideal for p in self.params])

    def reset(self, angle: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """t = 0 at each run's true (angle rad, rate rad/s); the noise restarts."""
        noise = [NoiseStream(p, t) for p, t in zip(self.params, self._period_g, strict=True)]
        self._attitude = _BatchLine(self._steps_a, self._delay_a, [s.take_attitude for s in noise])
        self._gyro = _BatchLine(self._steps_g, self._delay_g, [s.take_rate for s in noise])
        for lag in range(self._attitude.slots - 1, -1, -1):  # the rigid coast before t = 0
            rows = np.flatnonzero(self._delay_a >= lag)
            coast = angle[rows] + rate[rows] * (-lag * self._period_a[rows])
            values = attitude_value(
                coast, self._attitude.noise(rows), self._quantum[rows], np.floor
            )
            self._attitude.store(rows, -lag, values)
        for lag in range(self._gyro.slots - 1, -1, -1):
            rows = np.flatnonzero(self._delay_g >= lag)
            values = gyro_value(rate[rows], self._scale[rows], self._gyro.noise(rows))
            self._gyro.store(rows, -lag, values)
        self._attitude.hold_rest()
        self._gyro.hold_rest()
        self._last_angle = np.array(angle, dtype=float)
        return self._output(angle, rate)

    def step(self, angle: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control period on, at each run's true angle and rate (rad, rad/s)."""
        rows = self._attitude.due()
        if rows.size:
            noise = self._attitude.noise(rows)
            values = attitude_value(angle[rows], noise, self._quantum[rows], np.floor)
            self._attitude.push(rows, values)
        rows = self._gyro.due()
        if rows.size:
            mean_rate = (angle[rows] - self._last_angle[rows]) / self._period_g[rows]
            self._last_angle[rows] = angle[rows]
            values = gyro_value(mean_rate, self._scale[rows], self._gyro.noise(rows))
            self._gyro.push(rows, values)
        return self._output(angle, rate)

    def _output(self, angle: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        held_angle, held_rate = self._attitude.held, self._gyro.held
        return np.where(self._ideal, angle, held_angle), np.where(self._ideal, rate, held_rate)


def sensor_model(sensors: SensorParams, control_dt: float) -> SensorModel | None:
    """The model of ``sensors`` at ``control_dt`` s, or None when they are ideal (bypassed)."""
    return None if sensors.is_ideal else SensorModel(sensors, control_dt)


def batch_sensor_model(
    sensors: SensorParams | Sequence[SensorParams], nsim: int, control_dt: float
) -> BatchSensorModel | None:
    """The batch model of ``sensors`` (one set for every run, or one per run) at
    ``control_dt`` s, or None when every run's are ideal (bypassed)."""
    runs = per_run(sensors, nsim)
    if all(p.is_ideal for p in runs):
        return None
    return BatchSensorModel(runs, control_dt)
