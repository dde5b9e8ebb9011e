"""A user's own law, named ``module:Class`` or ``path/to/file.py:Class``.

The class follows the :class:`~spaceslew.control.base.Controller` protocol and is built
as ``Class(inertia=I, max_torque=u0, **settings)`` from the design spacecraft (I in
kg*m^2, u0 in N*m) and the law's settings (its constructor's other keyword parameters,
given in a ``[settings]`` table). It has

* ``name`` (str) and ``needs_modal_state`` (bool; ``True`` only if ``name`` ends in
  ``-modal``: hub-only sensing unless declared, as for a registered law);
* ``plan(t0, measurement, target)``, ``__call__(t, measurement) -> torque`` (N*m) and
  ``settings() -> dict``;
* optionally ``rest_to_rest = True`` (it plans only rest-to-rest slews to a fixed target)
  and ``closed_loop = False`` (it ignores the measurements after ``plan``).

Only the standard library and numpy are needed; see ``examples/my_law.py``.

Before a run, :func:`user_law_parts`' builder checks the contract a registered law meets
(:func:`check_contract`): the attributes above, and on probe slews a finite command
within +-u0 from a law that reads only the hub (a hub-only law is handed a plain
:class:`~spaceslew.control.base.Measurement`). In the run, :class:`CheckedLaw` keeps
checking every command against u0. A law that breaks a rule is refused in one line
(:class:`~spaceslew.errors.ParameterError`). A user law runs a batch looped (one
controller per run).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import math
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any
from urllib.parse import quote, unquote

from spaceslew.control.base import (
    Measurement,
    ModalMeasurement,
    Target,
    keyword_defaults,
    keyword_settings,
)
from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams

__all__ = [
    "CheckedLaw",
    "check_contract",
    "is_user_law",
    "law_directory",
    "law_of_directory",
    "load_law_class",
    "user_law_label",
    "user_law_parts",
]

#: Keyword parameters every user law's constructor takes from the design spacecraft.
DESIGN_KEYWORDS = ("inertia", "max_torque")
#: deg, the probe slews of :func:`check_contract` (rest to rest, both signs, a large one).
PROBE_SLEWS_DEG = (15.0, -15.0, 90.0)
#: s, the times after ``plan`` at which the probe calls the law.
PROBE_TIMES_S = (0.0, 0.1, 1.0, 10.0)
#: Relative slack on ``|torque| <= u0`` (rounding in a law that saturates at u0).
TORQUE_SLACK = 1e-9


def is_user_law(law: str) -> bool:
    """Whether ``law`` names a user's class (``module:Class`` or ``file.py:Class``)."""
    return ":" in law


def law_directory(law: str) -> str:
    """A file name for ``law``'s outputs: a registered name as it is, a user law's spec
    with its ``/`` and ``:`` quoted (:func:`law_of_directory` inverts it)."""
    return quote(law, safe="")


def law_of_directory(name: str) -> str:
    """The law whose :func:`law_directory` is ``name``."""
    return unquote(name)


def _split(spec: str) -> tuple[str, str]:
    where, _, class_name = spec.rpartition(":")
    if not where or not class_name.isidentifier():
        raise ParameterError(
            f"--law {spec!r}: a user law is module:Class or path/to/file.py:Class"
        )
    return where, class_name


def _module_from_file(spec: str, path: Path) -> Any:
    resolved = path.resolve()
    if not resolved.is_file():
        raise ParameterError(f"--law {spec!r}: no file {str(path)!r}")
    digest = hashlib.sha1(str(resolved).encode()).hexdigest()[:12]
    name = f"spaceslew_user_law_{resolved.stem}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    module_spec = importlib.util.spec_from_file_location(name, resolved)
    module = importlib.util.module_from_spec(module_spec)  # type: ignore[arg-type]
    sys.modules[name] = module
    try:
        module_spec.loader.exec_module(module)  # type: ignore[union-attr]
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load_law_class(spec: str) -> type:
    """The class named by ``spec`` (``module:Class`` or ``path/to/file.py:Class``).

    Raises:
        ParameterError: a malformed spec, a module that cannot be imported, no such class.
    """
    where, class_name = _split(spec)
    try:
        if where.endswith(".py"):
            module = _module_from_file(spec, Path(where))
        else:
            module = importlib.import_module(where)
    except ParameterError:
        raise
    except Exception as exc:
        raise ParameterError(
            f"--law {spec!r}: cannot import {where!r} ({type(exc).__name__}: {exc})"
        ) from None
    cls = getattr(module, class_name, None)
    if not inspect.isclass(cls):
        raise ParameterError(f"--law {spec!r}: {where!r} has no class {class_name!r}")
    return cls


def _setting_names(spec: str, cls: type) -> frozenset[str]:
    """The constructor's keyword parameters other than the design's ``inertia``, ``max_torque``."""
    try:
        parameters = inspect.signature(cls).parameters
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"--law {spec!r}: unreadable constructor ({exc})") from None
    missing = [key for key in DESIGN_KEYWORDS if key not in parameters]
    if missing:
        raise ParameterError(
            f"--law {spec!r}: the constructor must take {' and '.join(DESIGN_KEYWORDS)} "
            f"(kg*m^2, N*m) as keywords; it lacks {missing}"
        )
    return keyword_settings(cls, *DESIGN_KEYWORDS)


def user_law_label(spec: str) -> str:
    """A short label for ``spec``'s law (table rows, directory names): the class's ``name``
    if it is a class attribute, else the class's name in lower case."""
    cls = load_law_class(spec)
    name = getattr(cls, "name", None)
    return name if isinstance(name, str) and name else cls.__name__.lower()


def user_law_parts(spec: str) -> dict[str, Any]:
    """The fields of a :class:`~spaceslew.control.registry.Law` for the user law ``spec``:
    ``builder``, ``settings`` (the names it takes), ``defaults`` (of those that have
    one), ``batch`` (looped), and the facts its
    class declares (``rest_to_rest``, ``closed_loop``, ``needs_modal_state``)."""
    cls = load_law_class(spec)
    facts = {}
    for fact, default in (
        ("rest_to_rest", False),
        ("closed_loop", True),
        ("needs_modal_state", False),
    ):
        facts[fact] = getattr(cls, fact, default)
        if not isinstance(facts[fact], bool):
            raise ParameterError(f"--law {spec!r}: {fact} must be a bool, got {facts[fact]!r}")
    return {
        "builder": _builder(spec, cls),
        "settings": _setting_names(spec, cls),
        "defaults": {
            key: value
            for key, value in keyword_defaults(cls, *DESIGN_KEYWORDS).items()
            if value is not inspect.Parameter.empty
        },
        "batch": "looped",
        **facts,
    }


def _builder(spec: str, cls: type) -> Callable[..., CheckedLaw]:
    def build(
        design: SpacecraftParams,
        settings: Mapping[str, Any],
        control_dt: float,
        sensors: Any = None,
    ) -> CheckedLaw:
        # A user's law reads the sensors it is handed, as its protocol says: the flown
        # sensor spec is not part of its constructor.
        make = _constructor(spec, cls, design, settings)
        check_contract(spec, make, design)
        return CheckedLaw(spec, make(), design.max_torque)

    return build


def _constructor(
    spec: str, cls: type, design: SpacecraftParams, settings: Mapping[str, Any]
) -> Callable[[], Any]:
    def make() -> Any:
        try:
            return cls(inertia=design.total_inertia, max_torque=design.max_torque, **settings)
        except Exception as exc:
            raise ParameterError(
                f"--law {spec!r}: {cls.__name__}(inertia={design.total_inertia!r}, "
                f"max_torque={design.max_torque!r}, **{dict(settings)!r}) failed "
                f"({type(exc).__name__}: {exc})"
            ) from None

    return make


# --- the contract ----------------------------------------------------------------------


def _check_attributes(spec: str, law: Any) -> None:
    name = getattr(law, "name", None)
    if not isinstance(name, str) or not name:
        raise ParameterError(f"--law {spec!r}: name must be a non-empty str, got {name!r}")
    modal = getattr(law, "needs_modal_state", None)
    if not isinstance(modal, bool):
        raise ParameterError(f"--law {spec!r}: needs_modal_state must be a bool, got {modal!r}")
    if modal != name.endswith("-modal"):
        raise ParameterError(
            f"--law {spec!r}: a law that reads modal coordinates says so in its name and "
            f"only then: needs_modal_state = {modal} but name = {name!r}"
        )
    for method in ("plan", "__call__", "settings"):
        if not callable(getattr(law, method, None)):
            raise ParameterError(f"--law {spec!r}: the law has no method {method}()")


def _probe_measurement(law: Any, design: SpacecraftParams, angle: float) -> Measurement:
    measurement = Measurement(angle, 0.0)
    if not law.needs_modal_state:
        return measurement
    from spaceslew.reference.modal import build_modal_model

    n = len(build_modal_model(design).omega)
    return ModalMeasurement.of(measurement, [0.0] * n, [0.0] * n)


def check_contract(spec: str, make: Callable[[], Any], design: SpacecraftParams) -> None:
    """Refuse the law ``make()`` builds unless it meets the contract of a registered law
    (module docstring): its attributes, and on each probe slew of :data:`PROBE_SLEWS_DEG`
    (a fresh law, at rest, to a fixed target at 0) a finite command within +-u0 at each
    of :data:`PROBE_TIMES_S`, reading only what it declares.

    Raises:
        ParameterError: naming the law and the rule it broke.
    """
    _check_attributes(spec, make())
    for slew_deg in PROBE_SLEWS_DEG:
        law = CheckedLaw(spec, make(), design.max_torque)
        measurement = _probe_measurement(law, design, -math.radians(slew_deg))
        law.plan(0.0, measurement, Target.fixed(0.0))
        for t in PROBE_TIMES_S:
            law(t, measurement)
        if not isinstance(law.settings(), Mapping):
            raise ParameterError(f"--law {spec!r}: settings() must return a dict")


class CheckedLaw:
    """A user's law behind the contract's runtime checks: every command finite and within
    +-``max_torque`` (N*m), and a hub-only law reading nothing but the hub, each broken
    rule one :class:`~spaceslew.errors.ParameterError`. Other attributes (e.g.
    ``max_stable_step``) are the law's own."""

    def __init__(self, spec: str, law: Any, max_torque: float) -> None:
        self.spec = spec
        self.law = law
        self.max_torque = max_torque
        self.name: str = law.name
        self.needs_modal_state: bool = law.needs_modal_state

    def __getattr__(self, attribute: str) -> Any:
        if "law" not in self.__dict__:
            raise AttributeError(attribute)
        return getattr(self.__dict__["law"], attribute)

    def _refuse(self, what: str, exc: Exception) -> ParameterError:
        hint = (
            "; a law with needs_modal_state = False sees only the hub's angle and rate"
            if isinstance(exc, AttributeError) and not self.needs_modal_state
            else ""
        )
        return ParameterError(
            f"--law {self.spec!r}: {what} raised {type(exc).__name__}: {exc}{hint}"
        )

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        try:
            self.law.plan(t0, measurement, target)
        except ParameterError:
            raise
        except Exception as exc:
            raise self._refuse("plan()", exc) from None

    def __call__(self, t: float, measurement: Measurement) -> float:
        try:
            torque = float(self.law(t, measurement))
        except ParameterError:
            raise
        except Exception as exc:
            raise self._refuse(f"the law at t = {t!r} s", exc) from None
        if not abs(torque) <= self.max_torque * (1.0 + TORQUE_SLACK):  # False for NaN
            raise ParameterError(
                f"--law {self.spec!r}: commanded {torque!r} N*m at t = {t!r} s; a law's "
                f"command must be finite and within +-u0 = {self.max_torque!r} N*m"
            )
        return torque

    def settings(self) -> dict[str, float | str | bool]:
        return {"law": self.name, "user_law": self.spec, **dict(self.law.settings())}
