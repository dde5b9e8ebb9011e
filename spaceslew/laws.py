"""Registry of control laws by name: ``build_controller(law, design, settings)``.

Every law is designed on a spacecraft's rigid-body data only (total inertia I and torque
limit u0), plus its own settings. Other modules (baselines) register further laws with
:func:`register`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from spaceslew.control.base import Controller
from spaceslew.control.rigid import BangBang
from spaceslew.control.smooth import SmoothSlew
from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams
from spaceslew.scenario import DEFAULT_CONTROL_DT

#: (design spacecraft, law settings, control period s) -> controller.
Builder = Callable[[SpacecraftParams, Mapping[str, Any], float], Controller]
_LAWS: dict[str, tuple[Builder, frozenset[str]]] = {}


def register(name: str, builder: Builder, settings: frozenset[str] | set[str]) -> None:
    """Make ``name`` available to :func:`build_controller` with the given setting keys."""
    _LAWS[name] = (builder, frozenset(settings))


def law_names() -> list[str]:
    return sorted(_LAWS)


def takes_smooth_settings(law: str) -> bool:
    """Whether ``law`` is the smooth law or a variant of it (it takes its settings)."""
    return law in _LAWS and SMOOTH_SETTINGS <= _LAWS[law][1]


def build_controller(
    law: str,
    design: SpacecraftParams,
    settings: Mapping[str, Any] | None = None,
    control_dt: float = DEFAULT_CONTROL_DT,
) -> Controller:
    """The controller ``law`` designed on ``design`` with ``settings``, for a loop
    sampled every ``control_dt`` s (zero-order hold).

    Raises:
        ParameterError: unknown law, or a setting the law does not take.
    """
    if law not in _LAWS:
        raise ParameterError(f"unknown law {law!r}; available laws: {law_names()}")
    builder, known = _LAWS[law]
    settings = dict(settings or {})
    unknown = sorted(set(settings) - known)
    if unknown:
        raise ParameterError(
            f"law {law!r} takes no setting(s) {unknown}; its settings: {sorted(known)}"
        )
    return builder(design, settings, control_dt)


def _bang_bang(
    design: SpacecraftParams, settings: Mapping[str, Any], control_dt: float
) -> Controller:
    # The sampled-data form: the torque held over each step is the step-average of the
    # continuous law (7)-(8), so the sampled loop switches once and does not chatter.
    return BangBang(design.total_inertia, design.max_torque, control_step=control_dt)


def _smooth(
    design: SpacecraftParams, settings: Mapping[str, Any], control_dt: float
) -> Controller:
    return SmoothSlew(design.total_inertia, design.max_torque, **settings)


SMOOTH_SETTINGS = frozenset({"T1", "alpha", "beta", "phi", "tanh_unit", "feedforward"})
register("bang-bang", _bang_bang, set())
register("smooth", _smooth, SMOOTH_SETTINGS)
from spaceslew import baseline_laws  # noqa: E402, F401  (registers the baseline laws)
