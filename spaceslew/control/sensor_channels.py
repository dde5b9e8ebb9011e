"""What the hub estimator knows of the sensors: one function reads the sensor spec.

:func:`channels_of` reduces :class:`~spaceslew.params.hardware.SensorParams` (one run's,
or one per run) to the estimator's per-channel figures (:class:`Channels`): sample period
and delay in control periods, each channel's 1-sigma noise per sample, and the gyro's bias
process. It is re-exported by :mod:`spaceslew.control.estimator`. The sensors it models
are those of :mod:`spaceslew.sim.sensors` (attitude noise and quantum; a gyro reporting
its sample interval's mean rate plus bias, bias instability and angle random walk).

Noise (each term a 1-sigma; ``T_s`` the gyro's sample period, the
control period ``dt`` for ideal sensors):

* Gyro white noise, per sample: ``sigma_w = N / sqrt(T_s)`` (ARW ``N``).
* Bias instability ``B`` (flicker, two-sided PSD ``B^2 / (2 pi f)``): its variance in the
  band ``1/(2 pi T_c) .. 1/(2 pi T_s)`` is ``int 2 B^2/(2 pi f) df = (B^2/pi) ln(T_c/T_s)``.
  The part of the decade above ``1/(2 pi 10 T_s)``, ``(B^2/pi) ln 10``, decorrelates within
  a few samples and is added to the gyro's white variance; the rest, ``sigma_bi^2 =
  (B^2/pi) ln(T_c / (10 T_s))``, is the bias state's Gauss-Markov process of correlation
  time ``T_c`` (density ``q_beta = 2 sigma_bi^2 / T_c``). The constant bias ``b`` is
  unknown to the law: the bias prior has ``sigma_b^2 = b^2 + sigma_bi^2``.
* Attitude: ``R_a = sigma_a^2 + q^2 / 12`` (white noise, and the quantum ``q`` as uniform
  rounding noise).

Each sensor has its own sample period and its delay in its own samples
(``attitude_period_s``, ``gyro_period_s``, ``attitude_delay``, ``gyro_delay``). The gyro's
scale-factor error is not modelled: the filter takes the gyro's scale as exact (a 1e-4
error on a 10 deg/s slew is a 1e-3 deg/s rate error, below one sample's white noise).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.params.hardware import SensorParams, period_steps

__all__ = ["Channel", "Channels", "channels_of", "uniform_schedule"]

#: Sample periods within which the fastest part of the bias instability decorrelates
#: (module docstring): that part is white gyro noise.
_FAST_BIAS_SPAN = 10.0


@dataclass(frozen=True)
class Channel:
    """One sensor channel as the filter models it, per run (``(B,)`` arrays, B = 1 or nsim).

    Attributes:
        period_steps: control periods per sample.
        delay_steps: control periods from a sample's instant to its first use.
        sigma: rad or rad/s, the sensor's own 1-sigma noise per sample.
    """

    period_steps: np.ndarray
    delay_steps: np.ndarray
    sigma: np.ndarray


@dataclass(frozen=True)
class Channels:
    """What the filter knows of the sensors (:func:`channels_of`), per run (``(B,)``).

    Attributes:
        attitude, gyro: the two channels.
        integrating: the gyro reports its interval's mean rate (a sensor model is flown),
            else the instantaneous rate (ideal sensors, bypassed).
        gyro_period: s, the gyro's sample period ``T_s``.
        bias_sigma: rad/s, the bias prior's 1-sigma (constant bias and slow instability).
        drift_sigma: rad/s, the slow bias instability's stationary 1-sigma.
        bias_time: s, its correlation time (``inf`` without instability).
        control_dt: s, the control period.
    """

    attitude: Channel
    gyro: Channel
    integrating: np.ndarray
    gyro_period: np.ndarray
    bias_sigma: np.ndarray
    drift_sigma: np.ndarray
    bias_time: np.ndarray
    control_dt: float

    @property
    def rest_rate_sigma(self) -> np.ndarray:
        """rad/s, (B,): the 1-sigma of one gyro sample of a spacecraft at rest (white
        noise, fast instability and the unknown bias)."""
        return np.sqrt(self.gyro.sigma**2 + self.bias_sigma**2)


def _run_channels(sensors: SensorParams, control_dt: float) -> tuple[float, ...]:
    """One run's (attitude steps, attitude delay steps, gyro steps, gyro delay steps,
    sigma_a, sigma_g, integrating, T_s, sigma_b, sigma_bi, T_c) (module docstring; each
    sensor's delay is a whole number of its own samples)."""
    attitude_steps = period_steps(
        sensors.period_key("attitude_sample_period"), sensors.attitude_period_s, control_dt
    )
    steps = period_steps(
        sensors.period_key("gyro_sample_period"), sensors.gyro_period_s, control_dt
    )
    period = steps * control_dt
    b, t_c = sensors.gyro_bias_instability, sensors.gyro_bias_correlation_time
    fast = slow = 0.0
    if b:
        if t_c <= _FAST_BIAS_SPAN * period:
            raise ParameterError(
                f"gyro_bias_correlation_time = {t_c!r} s must exceed {_FAST_BIAS_SPAN:g} "
                f"sample periods ({_FAST_BIAS_SPAN * period!r} s) for the estimator"
            )
        fast = b * b * math.log(_FAST_BIAS_SPAN) / math.pi
        slow = b * b * math.log(t_c / (_FAST_BIAS_SPAN * period)) / math.pi
    sigma_a = math.sqrt(sensors.attitude_noise**2 + sensors.attitude_quantum**2 / 12.0)
    sigma_g = math.sqrt(sensors.gyro_angle_random_walk**2 / period + fast)
    return (
        attitude_steps,
        sensors.attitude_delay * attitude_steps,
        steps,
        sensors.gyro_delay * steps,
        sigma_a,
        sigma_g,
        not sensors.is_ideal,
        period,
        math.sqrt(sensors.gyro_bias**2 + slow),
        math.sqrt(slow),
        t_c if b else math.inf,
    )


def channels_of(sensors: SensorParams | Sequence[SensorParams], control_dt: float) -> Channels:
    """The channels of ``sensors`` (one run's, or one per run) at ``control_dt`` s: the one
    place that reads :class:`~spaceslew.params.hardware.SensorParams` for the filter.

    Raises:
        ParameterError: a sample period not a whole multiple of ``control_dt``, or a
            bias correlation time too short (module docstring).
    """
    runs = [sensors] if isinstance(sensors, SensorParams) else list(sensors)
    if not runs or not all(isinstance(s, SensorParams) for s in runs):
        raise ParameterError(
            f"channels_of needs SensorParams (or a non-empty list), got {sensors!r}"
        )
    if not (math.isfinite(control_dt) and control_dt > 0.0):
        raise ParameterError(f"control_dt must be > 0 s, got {control_dt!r}")
    specs = [_run_channels(s, control_dt) for s in runs]
    if all(spec == specs[0] for spec in specs):
        specs = specs[:1]  # the runs differ in their seeds only: one channel set for all
    cols = [np.array(c) for c in zip(*specs, strict=True)]
    steps = [cols[i].astype(np.int64) for i in range(4)]
    return Channels(
        attitude=Channel(steps[0], steps[1], cols[4]),
        gyro=Channel(steps[2], steps[3], cols[5]),
        integrating=cols[6].astype(bool),
        gyro_period=cols[7],
        bias_sigma=cols[8],
        drift_sigma=cols[9],
        bias_time=cols[10],
        control_dt=float(control_dt),
    )


def uniform_schedule(channels: Channels) -> tuple[int, int, int, int, int] | None:
    """``(n_a, D_a, n_g, D_g, L)`` in control periods (each channel's sample period and
    delay, and the longest delay) when every run samples alike, else None."""
    ch = channels
    longest = np.maximum(ch.attitude.delay_steps, ch.gyro.delay_steps)
    values = []
    for v in (ch.attitude.period_steps, ch.attitude.delay_steps, ch.gyro.period_steps,
              ch.gyro.delay_steps, longest):  # fmt: skip
        if np.any(v != v.flat[0]):
            return None
        values.append(int(v.flat[0]))
    return tuple(values)  # type: ignore[return-value]
