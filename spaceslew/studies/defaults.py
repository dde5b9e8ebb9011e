"""Defaults of the studies that the command line states in its ``--help``.

Constants only, importing nothing: ``spaceslew tune --help`` and ``spaceslew robustness
--help`` read them without loading SciPy or the simulator. The studies take them from
here (:mod:`spaceslew.studies.tune`, :mod:`spaceslew.studies.robustness`).
"""

from __future__ import annotations

__all__ = [
    "LIMITS_MAX_ERROR_PCT",
    "LIMITS_STEP_PCT",
    "ROBUSTNESS_LAWS",
    "ROBUSTNESS_SAMPLES",
    "TUNE_BOUND_FACTOR",
    "TUNE_MAX_EVALS",
    "TUNE_SAMPLES",
    "TUNE_STARTS",
    "VALIDATE_NOISE_SEEDS",
]

#: Default energy bound as a fraction of bang-bang's residual elastic energy (the
#: project's goal, :data:`spaceslew.studies.compare.GOAL_ENERGY_RATIO`).
TUNE_BOUND_FACTOR = 1e-3
#: Defaults of the tuner's search: Sobol points (a power of 2), Nelder-Mead starts and
#: evaluations per start. About 3 minutes on 2 cores for the default spacecraft.
TUNE_SAMPLES = 128
TUNE_STARTS = 2
TUNE_MAX_EVALS = 60

#: Laws the robustness study flies by default (labels of
#: :func:`spaceslew.studies.compare.default_entries`) and its Monte Carlo sample count.
ROBUSTNESS_LAWS = ("smooth-tuned", "zvd", "lqr-modal", "adaptive-time-optimal")
ROBUSTNESS_SAMPLES = 32

#: %, the limits study's sensitivity sweep: first-mode frequency errors from -MAX to +MAX
#: in steps of STEP (:mod:`spaceslew.studies.limits`).
LIMITS_MAX_ERROR_PCT = 30.0
LIMITS_STEP_PCT = 2.5

#: The sensor-tolerance study (``spaceslew tolerance``): factors on the reference
#: sensors' noise (0: noiseless sensors at the reference sample period), delays in
#: reference sample periods, and noise realisations per factor.
TOLERANCE_NOISE_SCALES = (0.0, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
TOLERANCE_DELAYS = (0, 1, 2, 3, 5, 8, 13, 20)
TOLERANCE_SEEDS = 3

#: Seeds of the sensor noise ``validate`` flies on both plants when the sensors are noisy
#: (:mod:`spaceslew.studies.validate_noise`; four seeds give the energy's spread across
#: seeds 2 (4 - 1) = 6 degrees of freedom, pooled over the plants).
VALIDATE_NOISE_SEEDS = 4
