"""The sensors' noise of one run, sample by sample: attitude noise and gyro rate error.

Every noise sequence is drawn from ``SensorParams.seed`` alone, one independent stream
per source (``numpy.random.SeedSequence(seed).spawn(3)``: attitude, white rate, bias
instability), so turning one source on or off leaves the others' realisations unchanged,
and a stream drawn in blocks equals the same stream drawn at once (tested). Sample ``i``
(from 0) of a run is:

* attitude noise ``sigma_a w_i`` (rad), ``sigma_a = attitude_noise``;
* gyro rate error ``b + beta_i + (N / sqrt(T_s)) v_i`` (rad/s): the constant bias
  ``b = gyro_bias``, the bias instability ``beta_i`` below, and the angle random walk
  ``N = gyro_angle_random_walk`` as white rate noise whose per-sample deviation
  ``N / sqrt(T_s)`` gives the angle a random walk of ``N sqrt(t)`` rad (IEEE Std 952-1997
  C.1: two-sided rate PSD ``N^2``; Allan deviation ``N / sqrt(tau)``, ``N`` at 1 s);

with ``w, v`` unit normal and ``T_s`` the sample period.

Bias instability
----------------
Flicker rate noise (two-sided PSD ``B^2 / (2 pi f)``, IEEE 952 C.4) has the flat Allan
floor ``0.664 B`` that defines ``B = gyro_bias_instability``. It is approximated by a sum
of first-order Gauss-Markov processes with correlation times ``T_m`` log-spaced by the
ratio ``r`` (at most :data:`MAX_CORRELATION_RATIO`, two a decade) from ``T_s`` up to
``T_c = gyro_bias_correlation_time``, each of the same variance

.. math:: s^2 = \\frac{B^2 \\ln r}{\\pi}

(each ``T_m`` then carries ``ln r`` of the logarithmic band, and ``sum_m 2 s^2 T_m / (1 +
(2 pi f T_m)^2) = B^2 / (2 pi f)`` between ``1/(2 pi T_c)`` and ``1/(2 pi T_s)``; J. A.
Barnes and S. Jarvis, NBS Tech. Note 604, 1971, and N. J. Kasdin, Proc. IEEE 83(5), 1995,
build flicker noise the same way). Its Allan deviation
(:meth:`BiasInstability.allan_variance`, the sum of
:func:`~spaceslew.reference.allan.gauss_markov_allan_variance`) is, for ``T_c >= 1000
T_s``, ``0.664 B`` within 2 % from ``20 T_s`` to ``0.1 T_c`` and within 5 % from ``8 T_s``
to ``0.4 T_c`` (a narrower span, ``T_c = 100 T_s``, gives a floor 4-6 % low); beyond
``T_c`` it falls as ``tau^-1/2``: ``T_c`` is where the bias stops wandering further. Each
process is discretised exactly, ``beta_{i+1} = phi beta_i + s sqrt(1 - phi^2) u_i``, ``phi =
exp(-T_s / T_m)``, and starts stationary (``beta_0`` of variance ``s^2``): a static run
shows the floor from its first sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.params.hardware import SensorParams
from spaceslew.reference.allan import gauss_markov_allan_variance

__all__ = [
    "MAX_CORRELATION_RATIO",
    "BiasInstability",
    "NoiseStream",
    "bias_instability",
    "gyro_allan_deviation",
]

#: 1, the largest ratio of successive correlation times of the bias instability's
#: Gauss-Markov sum (two a decade: the floor then ripples by under 0.5 %).
MAX_CORRELATION_RATIO = math.sqrt(10.0)


@dataclass(frozen=True)
class BiasInstability:
    """The Gauss-Markov sum of a bias instability (module docstring).

    Attributes:
        correlation_times_s: s, ``T_m``, from the sample period to ``T_c``.
        variance: (rad/s)^2, each process's variance ``s^2``.
        sample_period_s: s, the step of the exact discretisation.
    """

    correlation_times_s: np.ndarray
    variance: float
    sample_period_s: float

    def allan_variance(self, tau_s) -> np.ndarray:
        """(rad/s)^2 at the cluster times ``tau_s`` s: the sum of the processes' curves."""
        terms = (
            gauss_markov_allan_variance(self.variance, t, tau_s) for t in self.correlation_times_s
        )
        return sum(terms, np.zeros(np.shape(tau_s)))


def bias_instability(params: SensorParams, sample_period_s: float) -> BiasInstability | None:
    """The Gauss-Markov sum of ``params``' bias instability at ``sample_period_s`` s
    (None without one).

    Raises:
        ParameterError: a correlation time not longer than the sample period (such a
            bias is white noise: an angle random walk).
    """
    b, longest = params.gyro_bias_instability, params.gyro_bias_correlation_time
    if not b:
        return None
    if longest <= sample_period_s:
        raise ParameterError(
            f"gyro_bias_correlation_time = {longest!r} s must exceed the sample period "
            f"{sample_period_s!r} s for a bias instability"
        )
    span = math.log(longest / sample_period_s)
    count = 1 + math.ceil(span / math.log(MAX_CORRELATION_RATIO) - 1e-9)
    ratio_log = span / (count - 1)
    times = sample_period_s * np.exp(ratio_log * np.arange(count))
    return BiasInstability(times, b * b * ratio_log / math.pi, sample_period_s)


def gyro_allan_deviation(params: SensorParams, sample_period_s: float, tau_s) -> np.ndarray:
    """rad/s, the model's Allan deviation at ``tau_s`` s: ``sqrt(N^2 / tau + sum of the
    bias instability's Gauss-Markov curves)`` (the constant bias adds nothing)."""
    tau = np.asarray(tau_s, dtype=float)
    variance = params.gyro_angle_random_walk**2 / tau
    instability = bias_instability(params, sample_period_s)
    if instability is not None:
        variance = variance + instability.allan_variance(tau)
    return np.sqrt(variance)


class NoiseStream:
    """One run's noise, sample after sample, from ``params.seed`` (module docstring).

    Args:
        params: the sensors.
        sample_period_s: s, ``T_s``, the gyro's sample period (the rate error's step).
    """

    def __init__(self, params: SensorParams, sample_period_s: float) -> None:
        attitude, white, drift = np.random.SeedSequence(params.seed).spawn(3)
        self._attitude = np.random.default_rng(attitude)
        self._white = np.random.default_rng(white)
        self._drift = np.random.default_rng(drift)
        self._sigma_attitude = params.attitude_noise
        self._sigma_white = params.gyro_angle_random_walk / math.sqrt(sample_period_s)
        self._bias = params.gyro_bias
        self._instability = bias_instability(params, sample_period_s)
        if self._instability is not None:
            scale = math.sqrt(self._instability.variance)
            times = self._instability.correlation_times_s
            self._phi = np.exp(-sample_period_s / times)
            self._gain = scale * np.sqrt(1.0 - self._phi**2)
            self._state = scale * self._drift.standard_normal(len(times))  # beta_{-1}

    def take(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """The next ``count`` samples: (attitude noise rad, gyro rate error rad/s)."""
        return self.take_attitude(count), self.take_rate(count)

    def take_attitude(self, count: int) -> np.ndarray:
        """rad, the attitude noise of the next ``count`` attitude samples (its stream
        is its own: drawing it apart from the rate's changes no value)."""
        if self._sigma_attitude:
            return np.asarray(self._sigma_attitude * self._attitude.standard_normal(count))
        return np.zeros(count)

    def take_rate(self, count: int) -> np.ndarray:
        """rad/s, the gyro rate error of the next ``count`` gyro samples."""
        rate = np.full(count, self._bias)
        if self._instability is not None:
            rate = rate + self._drift_samples(count)
        if self._sigma_white:
            rate = rate + self._sigma_white * self._white.standard_normal(count)
        return rate

    def _drift_samples(self, count: int) -> np.ndarray:
        """rad/s, (count,): the bias instability, each process on from its last value."""
        from scipy.signal import lfilter

        drive = self._drift.standard_normal((count, len(self._phi)))
        total = np.zeros(count)
        for m, (phi, gain) in enumerate(zip(self._phi, self._gain, strict=True)):
            beta, _ = lfilter([gain], [1.0, -phi], drive[:, m], zi=[phi * self._state[m]])
            self._state[m] = beta[-1]
            total += beta
        return total
