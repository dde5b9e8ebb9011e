"""Every control law by name, in one explicit table: ``build_controller(law, design, ...)``.

Each law is designed on the design spacecraft (its total inertia I and torque limit u0,
and for the baselines its modal model), plus its own settings:

=================  ==========================================================  =========
name               what it is                                                  sensing
=================  ==========================================================  =========
``bang-bang``      rigid-body minimum-time law (7)-(10), sampled-data form     hub only
``smooth``         the paper's tanh law (11)-(22), (28)-(47)                   hub only
``lqr-modal``      terminally constrained LQR on the first flexible mode       modal
``zv`` ``zvd``     rigid bang-bang convolved with an input shaper, open loop   none
``ei``
``smooth-zv`` ...  the smooth law's command passed through that shaper         hub only
``time-optimal``   time-optimal rest-to-rest bang-bang of the first ``n_modes``  none
                   flexible modes (:mod:`~spaceslew.control.time_optimal`),
                   open loop; ``n_modes = 0``: the rigid bang-bang profile
``robust-time-``   the same with zero slope at each mode (frequency errors)     none
``optimal``
``tracked-time-``  robust time-optimal feedforward + PD on the design model's    hub only
``optimal``        predicted hub motion (:mod:`~spaceslew.control.tracked`)
``adaptive-time-`` identifies the spacecraft over the first bang, re-plans the  hub only
``optimal``        minimum-time profile from the predicted state, tracks it
                   (:mod:`~spaceslew.control.adaptive`)
=================  ==========================================================  =========

A user's own law, ``module:Class`` or ``path/to/file.py:Class``, is not in the table:
:func:`law_entry` builds its entry from the class (:mod:`~spaceslew.control.user_law`).

Every fact about a law is in its entry (:class:`Law`): how it is built, its settings and
their defaults (read from the signature that takes them), how it batches, whether it is
closed loop, rest-to-rest, or reads modal coordinates. Adding a law is its module and one
entry here; the studies, plots and contract tests read the rest from the entry.

Batches (:func:`spaceslew.control.batch.build_batch_controller`). Each law says how it
runs a batch of ``nsim`` runs (``Law.batch``): ``"arrays"``, the same object evaluates
``(nsim,)`` arrays of measurements, targets, design values (I, u0) and numeric
settings; ``"shared-design"``, the same, built once per distinct design spacecraft (the
shapers, the time-optimal profiles and the LQR are designed on its modal model; each
run's profile or horizon is planned from its own start, and stepped with the others as
arrays); ``"looped"``, one scalar controller per run behind the batch interface (a
user's law, which has no array form).

The shapers are designed on the design spacecraft's modal model (undamped): settings
``n_modes`` (flexible modes cancelled, convolved; default 1, the first), ``zeta`` (design
damping ratio, default 0) and, for EI, ``tolerance`` (vibration tolerance V). The LQR
(:class:`~spaceslew.control.lqr.TerminalLQRModal`) is the one law that reads privileged
modal coordinates; it says so with ``needs_modal_state``. The time-optimal laws take
``n_modes`` (default 1; >= 0, robust >= 1), designed on the design spacecraft's modal
model; ``tracked-time-optimal`` takes the settings of
:class:`~spaceslew.control.tracked.TrackedTimeOptimal` (defaults there).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from spaceslew.control.adaptive import ADAPTIVE_SETTINGS, AdaptiveTimeOptimal
from spaceslew.control.base import DEFAULT_CONTROL_DT, Controller, keyword_defaults
from spaceslew.control.design_estimator import design_estimator
from spaceslew.control.lqr import LQR_DEFAULTS, TerminalLQRModal
from spaceslew.control.rigid import BangBang
from spaceslew.control.shapers import KINDS, Shaper, first_mode_shaper
from spaceslew.control.shaping import ShapedBangBang, ShapedCommand
from spaceslew.control.smooth import SmoothSlew
from spaceslew.control.time_optimal import TimeOptimalBangBang
from spaceslew.control.tracked import TrackedTimeOptimal
from spaceslew.control.user_law import is_user_law, user_law_parts
from spaceslew.errors import ParameterError, require_int
from spaceslew.params import SensorParams, SpacecraftParams
from spaceslew.reference.modal import build_modal_model

#: The paper's sensors: the true hub state at every control step.
IDEAL_SENSORS = SensorParams()

__all__ = [
    "BATCH_KINDS",
    "LAWS",
    "SMOOTH_SETTINGS",
    "TIME_OPTIMAL_SETTINGS",
    "TRACKED_SETTINGS",
    "Builder",
    "Law",
    "build_controller",
    "cancelled_modes",
    "design_shaper_for",
    "law_entry",
    "law_names",
    "shaper_keys",
    "takes_smooth_settings",
]

#: (design spacecraft, law settings, control period s, the flown sensors) -> controller.
Builder = Callable[[SpacecraftParams, Mapping[str, Any], float, Any], Controller]

#: The smooth law's settings and their defaults: :class:`~spaceslew.control.smooth.
#: SmoothSlew`'s keywords.
SMOOTH_DEFAULTS = keyword_defaults(SmoothSlew, "inertia", "max_torque")
SMOOTH_SETTINGS = frozenset(SMOOTH_DEFAULTS)


#: How a law runs a batch (module docstring).
BATCH_KINDS = ("arrays", "shared-design", "looped")


@dataclass(frozen=True)
class Law:
    """A registered law: how to build it, which settings it takes, how it batches, and
    what it is. Every study, plot and test that needs one of these facts reads it here.

    Attributes:
        builder: (design, settings, control_dt s, sensors) -> controller.
        settings: the setting keys it takes (read from the signature that takes them:
            ``defaults``).
        batch: how it runs a batch (:data:`BATCH_KINDS`, module docstring).
        rest_to_rest: it plans a rest-to-rest slew: the run must start at rest, to a
            fixed target.
        closed_loop: it reads the sensors after ``plan`` (False: an open-loop profile).
        needs_modal_state: it reads privileged modal coordinates (its name ends in
            ``-modal``).
    """

    builder: Builder
    settings: frozenset[str]
    batch: str = "looped"
    rest_to_rest: bool = False
    closed_loop: bool = True
    needs_modal_state: bool = False
    #: The settings' defaults, from the signature that takes them (a registered law has
    #: one for every setting; a user law's are its constructor's).
    defaults: Mapping[str, Any] = field(default_factory=dict)
    #: The settings a ``"shared-design"`` batch takes as ``(nsim,)`` arrays; runs that
    #: differ in another setting, or in design, are batched apart.
    per_run_settings: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        if self.batch not in BATCH_KINDS:
            raise ParameterError(f"Law.batch must be one of {BATCH_KINDS}, got {self.batch!r}")


def _law(builder: Builder, defaults: Mapping[str, Any], batch: str, **facts: Any) -> Law:
    """The entry of a law whose settings are the keys of ``defaults``."""
    return Law(
        builder, frozenset(defaults), batch, defaults=MappingProxyType(dict(defaults)), **facts
    )


def shaper_defaults(kind: str) -> dict[str, Any]:
    """The settings of a ``kind`` shaper and their defaults: :func:`~spaceslew.control.
    shapers.first_mode_shaper`'s keywords (``tolerance`` only for EI)."""
    return keyword_defaults(
        first_mode_shaper, "model", "kind", *([] if kind == "ei" else ["tolerance"])
    )


def shaper_keys(kind: str) -> frozenset[str]:
    """The settings of a ``kind`` shaper (``tolerance`` only for EI)."""
    return frozenset(shaper_defaults(kind))


def design_shaper_for(kind: str, design: SpacecraftParams, settings: Mapping[str, Any]) -> Shaper:
    """The ``kind`` shaper of the design spacecraft's first flexible mode(s)."""
    defaults = shaper_defaults(kind)
    options = {key: value for key, value in settings.items() if key in defaults}
    n_modes = require_int("n_modes", options.pop("n_modes", defaults["n_modes"]), minimum=1)
    model = build_modal_model(design, n_modes=max(2, 1 + n_modes))
    return first_mode_shaper(model, kind, n_modes=n_modes, **options)


def _bang_bang(
    design: SpacecraftParams,
    settings: Mapping[str, Any],
    control_dt: float,
    sensors: Any = IDEAL_SENSORS,
) -> Controller:
    # The sampled-data form: the torque held over each step is the step-average of the
    # continuous law (7)-(8), so the sampled loop switches once.
    return BangBang(design.total_inertia, design.max_torque, control_dt=control_dt)


def _smooth(
    design: SpacecraftParams,
    settings: Mapping[str, Any],
    control_dt: float,
    sensors: Any = IDEAL_SENSORS,
) -> Controller:
    return SmoothSlew(design.total_inertia, design.max_torque, **settings)


def _lqr(
    design: SpacecraftParams,
    settings: Mapping[str, Any],
    control_dt: float,
    sensors: Any = IDEAL_SENSORS,
) -> Controller:
    return TerminalLQRModal.from_params(design, **settings)  # type: ignore[return-value]


def _shaped_bang_bang(kind: str) -> Builder:
    def build(
        design: SpacecraftParams,
        settings: Mapping[str, Any],
        control_dt: float,
        sensors: Any = IDEAL_SENSORS,
    ) -> Controller:
        shaper = design_shaper_for(kind, design, settings)
        return ShapedBangBang(design.total_inertia, design.max_torque, shaper)

    return build


def _shaped_smooth(kind: str) -> Builder:
    def build(
        design: SpacecraftParams,
        settings: Mapping[str, Any],
        control_dt: float,
        sensors: Any = IDEAL_SENSORS,
    ) -> Controller:
        smooth = {key: value for key, value in settings.items() if key in SMOOTH_SETTINGS}
        law = SmoothSlew(design.total_inertia, design.max_torque, **smooth)
        return ShapedCommand(law, design_shaper_for(kind, design, settings))  # type: ignore[return-value]

    return build


def cancelled_modes(design: SpacecraftParams, robust: bool, n_modes: int = 1) -> Any:
    """rad/s, the first ``n_modes`` flexible modes of the design spacecraft (>= 0, robust
    >= 1): the modes a time-optimal profile cancels."""
    n_modes = require_int("n_modes", n_modes, minimum=int(robust))
    return build_modal_model(design, n_modes=max(2, 1 + n_modes)).omega[1 : 1 + n_modes]


#: The time-optimal laws' settings and defaults: :func:`cancelled_modes`' keywords.
TIME_OPTIMAL_DEFAULTS = keyword_defaults(cancelled_modes, "design", "robust")
TIME_OPTIMAL_SETTINGS = frozenset(TIME_OPTIMAL_DEFAULTS)
#: The tracked law's settings and defaults: :class:`~spaceslew.control.tracked.
#: TrackedTimeOptimal`'s keywords.
TRACKED_DEFAULTS = keyword_defaults(TrackedTimeOptimal, "model", "control_dt")
TRACKED_SETTINGS = frozenset(TRACKED_DEFAULTS)


def _time_optimal(robust: bool) -> Builder:
    def build(
        design: SpacecraftParams,
        settings: Mapping[str, Any],
        control_dt: float,
        sensors: Any = IDEAL_SENSORS,
    ) -> Controller:
        omega = cancelled_modes(design, robust, **settings)
        law = TimeOptimalBangBang(
            design.total_inertia, design.max_torque, omega, robust, control_dt=control_dt
        )
        return with_estimator(law, design, sensors, control_dt)

    return build


def _tracked(
    design: SpacecraftParams,
    settings: Mapping[str, Any],
    control_dt: float,
    sensors: Any = IDEAL_SENSORS,
) -> Controller:
    law = TrackedTimeOptimal(build_modal_model(design), **settings, control_dt=control_dt)
    return with_estimator(law, design, sensors, control_dt)


def _adaptive(
    design: SpacecraftParams,
    settings: Mapping[str, Any],
    control_dt: float,
    sensors: Any = IDEAL_SENSORS,
) -> Controller:
    if not isinstance(design, SpacecraftParams):
        raise ParameterError(
            "adaptive-time-optimal batches runs of one design spacecraft (it identifies "
            f"each run against that design), got per-run designs: {type(design).__name__}"
        )
    law = AdaptiveTimeOptimal(design, control_dt, **settings)
    return with_estimator(law, design, sensors, control_dt)  # type: ignore[no-any-return]


def with_estimator(law: Any, design: Any, sensors: Any, control_dt: float) -> Any:
    """``law`` planning from the design estimator of ``sensors``
    (:func:`~spaceslew.control.design_estimator.design_estimator`) when they are not ideal; with
    ideal sensors it reads them raw, as in the paper."""
    runs = [sensors] if isinstance(sensors, SensorParams) else list(sensors)
    if not all(s.is_ideal for s in runs):
        law.attach_estimator(design_estimator(design, sensors, control_dt))
    return law


#: Every law by name.
LAWS: dict[str, Law] = {
    "bang-bang": _law(_bang_bang, {}, "arrays"),
    "smooth": _law(_smooth, SMOOTH_DEFAULTS, "arrays"),
    "lqr-modal": _law(_lqr, LQR_DEFAULTS, "shared-design", needs_modal_state=True),
    "time-optimal": _law(
        _time_optimal(robust=False),
        TIME_OPTIMAL_DEFAULTS,
        "shared-design",
        rest_to_rest=True,
        closed_loop=False,
    ),
    "robust-time-optimal": _law(
        _time_optimal(robust=True),
        TIME_OPTIMAL_DEFAULTS,
        "shared-design",
        rest_to_rest=True,
        closed_loop=False,
    ),
    "tracked-time-optimal": _law(_tracked, TRACKED_DEFAULTS, "shared-design", rest_to_rest=True),
    "adaptive-time-optimal": Law(_adaptive, ADAPTIVE_SETTINGS, "shared-design", rest_to_rest=True),
    **{
        kind: _law(
            _shaped_bang_bang(kind), shaper_defaults(kind), "shared-design", closed_loop=False
        )
        for kind in KINDS
    },
    **{
        f"smooth-{kind}": _law(
            _shaped_smooth(kind),
            SMOOTH_DEFAULTS | shaper_defaults(kind),
            "shared-design",
            per_run_settings=SMOOTH_SETTINGS,
        )
        for kind in KINDS
    },
}


def law_names() -> list[str]:
    """Every registered law, sorted."""
    return sorted(LAWS)


def takes_smooth_settings(law: str) -> bool:
    """Whether ``law`` is the smooth law or a variant of it (it takes its settings)."""
    return law in LAWS and SMOOTH_SETTINGS <= LAWS[law].settings


def build_controller(
    law: str,
    design: SpacecraftParams,
    settings: Mapping[str, Any] | None = None,
    control_dt: float = DEFAULT_CONTROL_DT,
    sensors: SensorParams = IDEAL_SENSORS,
) -> Controller:
    """The controller ``law`` designed on ``design`` with ``settings``, for a loop
    sampled every ``control_dt`` s (zero-order hold), reading ``sensors`` (the flown
    ones: a law that plans from an estimator builds it on them; default ideal).

    Raises:
        ParameterError: unknown law, or a setting the law does not take.
    """
    entry = law_entry(law, settings)
    return entry.builder(design, dict(settings or {}), control_dt, sensors)


def law_entry(law: str, settings: Mapping[str, Any] | None = None) -> Law:
    """The registered ``law``, after checking that it takes every key of ``settings``.

    A ``module:Class`` or ``path/to/file.py:Class`` is a user's law
    (:mod:`~spaceslew.control.user_law`), checked against the laws' contract when built.

    Raises:
        ParameterError: unknown law, or a setting the law does not take.
    """
    if is_user_law(law):
        entry = Law(**user_law_parts(law))
    elif law not in LAWS:
        raise ParameterError(
            f"unknown law {law!r}; available laws: {law_names()}, or a user law "
            "module:Class or path/to/file.py:Class"
        )
    else:
        entry = LAWS[law]
    unknown = sorted(set(settings or {}) - entry.settings)
    if unknown:
        raise ParameterError(
            f"law {law!r} takes no setting(s) {unknown}; its settings: {sorted(entry.settings)}"
        )
    return entry
