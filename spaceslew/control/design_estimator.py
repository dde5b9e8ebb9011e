"""The hub estimator of a design spacecraft: its first modes carried, the rest truncated.

:func:`design_estimator` builds the :class:`~spaceslew.control.estimator.HubEstimator` a
law flies on the design spacecraft's modal model (undamped: the design knows no
damping) and the flown sensors' specification.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

from spaceslew.control.estimator import (
    DEFAULT_MODEL_ERROR,
    DEFAULT_N_FLEXIBLE,
    HubEstimator,
    channels_of,
)
from spaceslew.params import SpacecraftParams
from spaceslew.params.hardware import SensorParams
from spaceslew.reference.modal import DEFAULT_N_MODES, build_modal_model

__all__ = ["design_estimator"]


@functools.lru_cache(maxsize=8)
def _design_model(design: SpacecraftParams, n_modes: int) -> Any:
    """The design spacecraft's modal model (cached: every run of a batch builds its law)."""
    return build_modal_model(design, n_modes=n_modes)


def design_estimator(
    design: SpacecraftParams,
    sensors: SensorParams | Sequence[SensorParams],
    control_dt: float,
    n_flexible: int = DEFAULT_N_FLEXIBLE,
    model_error: float = DEFAULT_MODEL_ERROR,
) -> HubEstimator:
    """The estimator of the ``design`` spacecraft's first ``n_flexible`` modes (undamped:
    the design knows no damping), its further modes of the default modal model as the
    truncated ones, on ``sensors`` at ``control_dt`` s."""
    model = _design_model(design, max(DEFAULT_N_MODES, n_flexible + 2))
    keep = slice(0, n_flexible + 1)
    rest = slice(n_flexible + 1, None)
    return HubEstimator(
        model.omega[keep], model.modal_input[keep], 0.0, channels_of(sensors, control_dt),
        design.max_torque, truncated=(model.omega[rest], model.modal_input[rest]),
        model_error=model_error,
    )  # fmt: skip
