"""``validate`` under noisy sensors: the plants fly the same seeded noise, K seeds of it.

A noisy sensor makes every run one draw of a random process. Both plants of a seed fly
the *same* noise sequence (:mod:`spaceslew.sim.sensors`: the noise depends on the seed
alone, not on the plant), so the difference between the plants at one seed is the
model's, seen through that noise; the spread across seeds is the noise's own effect.

The criterion, over ``K`` seeds ``s, s + 1, ..., s + K - 1`` (``s`` the file's seed):

- **hub angle, settle time**: the worst seed's difference against the usual limit;
- **elastic energy**, sample by sample where the reference holds more than the energy
  floor: ``|E_mujoco - E_ref| <= max(energy_rel E_ref, SPREAD_FRACTION sigma_E(t))``,
  ``sigma_E(t)`` the standard deviation across seeds of the energy at that sample
  (pooled over both plants, ``2 (K - 1)`` degrees of freedom). Where the energy is set by
  the manoeuvre (``sigma_E`` small) this is the 5 % rule; where the noise sets it (a
  nearly quiescent structure kept ringing by the noise), the plants must differ by less
  than half of what two seeds of the same plant differ by. The check reports the worst
  ``|E_mujoco - E_ref| / bound`` (pass: <= 1).

It fails when the plants truly differ: a model error shows in every seed and, where the
noise sets the energy, is compared with the noise's spread, not with itself.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from spaceslew.params import Hardware
from spaceslew.sim.results import SlewResult
from spaceslew.studies.defaults import VALIDATE_NOISE_SEEDS

__all__ = [
    "NOISE_SEEDS",
    "SPREAD_FRACTION",
    "energy_bound_ratio",
    "is_noisy",
    "seeded_hardware",
]

#: Seeds flown by ``validate`` when the sensors are noisy (K).
NOISE_SEEDS = VALIDATE_NOISE_SEEDS
#: The plants' energy difference where the noise sets the energy, as a fraction of the
#: energy's standard deviation across seeds.
SPREAD_FRACTION = 0.5


def is_noisy(hardware: Hardware) -> bool:
    """True when the sensors draw noise (their seed changes the run)."""
    sensors = hardware.sensors
    terms = ("attitude_noise", "gyro_angle_random_walk", "gyro_bias_instability")
    return any(getattr(sensors, name) for name in terms)


def seeded_hardware(hardware: Hardware, count: int) -> list[Hardware]:
    """``hardware`` with the sensors' seed ``s, s + 1, ..., s + count - 1``."""
    seed = hardware.sensors.seed
    return [
        dataclasses.replace(hardware, sensors=dataclasses.replace(hardware.sensors, seed=seed + k))
        for k in range(count)
    ]


def energy_spread(runs: Sequence[Sequence[SlewResult]]) -> np.ndarray:
    """J, per sample: the standard deviation across seeds of the elastic energy, pooled
    over the plants (``runs[p][k]``: plant ``p``, seed ``k``)."""
    energies = np.array([[r.elastic_energy for r in plant] for plant in runs])
    variance = np.var(energies, axis=1, ddof=1)  # (plants, samples)
    return np.asarray(np.sqrt(np.mean(variance, axis=0)))


def energy_bound_ratio(
    mujoco: Sequence[SlewResult],
    reference: Sequence[SlewResult],
    energy_rel: float,
    floor_j: float,
) -> float:
    """The worst ``|E_mujoco - E_ref| / max(energy_rel E_ref, SPREAD_FRACTION sigma_E)``
    over seeds and the samples where ``E_ref > floor_j`` (module docstring; 0 if none)."""
    sigma = energy_spread([mujoco, reference])
    worst = 0.0
    for m, r in zip(mujoco, reference, strict=True):
        energy = r.elastic_energy
        compared = energy > floor_j
        if compared.any():
            bound = np.maximum(energy_rel * energy, SPREAD_FRACTION * sigma)[compared]
            gap = np.abs(m.elastic_energy - energy)[compared]
            worst = max(worst, float(np.max(gap / bound)))
    return worst
