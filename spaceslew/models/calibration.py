"""The calibration front end of the spacecraft's springs: which stiffness each spring gets.

The springs are corrected against the exact continuum frequencies of
:mod:`spaceslew.reference.frequency_equation` by :mod:`spaceslew.models.hinge_fit`
(``calibration=``): ``"per-hinge"`` (default) fits one stiffness per spring so that modes
1-3 are exact with the hub participation factors within 1 % of the modal model's, falling
back to the single factor if the fit fails; ``"single-factor"`` scales every spring by one
``c_N`` that makes mode 1 exact; ``"none"`` keeps ``EI/h``. The model carries what was
used as a custom text ``calibration`` (JSON, :func:`calibration_of`). The modal damping
tendons of a structure (:func:`modal_damping`) are fitted on the calibrated chain.
"""

from __future__ import annotations

import functools
import json

import mujoco
import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.models import damping, hinge_fit
from spaceslew.models.mjcf_blocks import check_params, checked_segments
from spaceslew.models.segments import DEFAULT_N_SEGMENTS
from spaceslew.models.spacecraft_mjcf import spacecraft_chain_spec
from spaceslew.models.timestep import DEFAULT_INTEGRATOR
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams, StructureParams

__all__ = [
    "CALIBRATIONS",
    "DEFAULT_CALIBRATION",
    "calibration_of",
    "check_calibration",
    "hinge_stiffness",
    "modal_damping",
    "spring_calibration",
    "stiffness_calibration",
]

#: The spring calibrations (:mod:`spaceslew.models.hinge_fit`) and the default one.
CALIBRATIONS = hinge_fit.CALIBRATIONS
DEFAULT_CALIBRATION = "per-hinge"


@functools.lru_cache(maxsize=128)
def spring_calibration(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    calibration: str = DEFAULT_CALIBRATION,
) -> hinge_fit.SpringCalibration:
    """The springs of the spacecraft's chain and their provenance (module docstring):
    ``calibration`` (one of :data:`CALIBRATIONS`) of the compiled ``EI/h`` chain.
    Deterministic; cached on the (frozen) arguments.

    Raises:
        ParameterError: bad ``params``, ``n_segments`` or ``calibration``.
    """
    check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    check_calibration(calibration)
    model = spacecraft_chain_spec(params, n_segments, None, DEFAULT_INTEGRATOR, None).compile()
    return hinge_fit.calibrate(model, params, n_segments, calibration)


def hinge_stiffness(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int = DEFAULT_N_SEGMENTS,
    calibration: str = DEFAULT_CALIBRATION,
) -> np.ndarray:
    """N*m/rad, the stiffness of each of the ``n_segments`` springs of every appendage,
    root first, as the spacecraft model uses them (:func:`spring_calibration`)."""
    return np.array(spring_calibration(params, n_segments, calibration).stiffness)


@functools.lru_cache(maxsize=128)
def modal_damping(
    params: SpacecraftParams,
    n_segments: int,
    calibration: str,
    structure: StructureParams,
) -> tuple[damping.DampingTendon, ...]:
    """The fixed tendons that give every flexible antisymmetric mode of the calibrated
    chain its ``zeta_i`` of ``structure`` (:mod:`spaceslew.models.damping`). Cached on the
    (frozen) arguments."""
    springs = spring_calibration(params, n_segments, calibration).stiffness
    model = spacecraft_chain_spec(params, n_segments, None, DEFAULT_INTEGRATOR, springs).compile()
    return damping.damping_tendons(model, params.n_appendages, n_segments, structure)


def stiffness_calibration(params: SpacecraftParams, n_segments: int) -> float:
    """The factor ``c_N = (f_1^RFE / f_1)^2`` on every ``EI/h`` spring that makes the
    first antisymmetric frequency exact (the ``"single-factor"`` calibration)."""
    check_params(params, SpacecraftParams)
    checked_segments(n_segments)
    model = spacecraft_chain_spec(params, n_segments, None, DEFAULT_INTEGRATOR, None).compile()
    return hinge_fit.single_factor(model, params, n_segments)


def check_calibration(calibration: object) -> str:
    """``calibration`` if it is one of :data:`CALIBRATIONS`, else ParameterError."""
    if calibration not in CALIBRATIONS:
        raise ParameterError(f"calibration must be one of {CALIBRATIONS}, got {calibration!r}")
    return str(calibration)


def calibration_of(model: mujoco.MjModel) -> dict | None:
    """The calibration provenance a spacecraft model carries (its custom text
    ``calibration``, :meth:`SpringCalibration.provenance` plus ``n_segments``), or None
    for a model without one."""
    for i in range(model.ntext):
        if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TEXT, i) == "calibration":
            start = int(model.text_adr[i])
            data = bytes(model.text_data[start : start + int(model.text_size[i]) - 1])
            return dict(json.loads(data.decode("utf-8")))
    return None
