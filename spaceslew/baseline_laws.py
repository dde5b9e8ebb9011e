"""The baseline laws in the law registry: the terminal LQR and the input-shaped laws.

Registered names (:func:`spaceslew.laws.build_controller`):

* ``"lqr-modal"``: :class:`~spaceslew.control.lqr.TerminalLQRModal`, the paper's
  terminally constrained LQR on the rigid and first flexible modes of the DESIGN
  spacecraft. It is the one law that reads privileged modal coordinates (the closed
  loop hands it a :class:`~spaceslew.control.lqr.ModalMeasurement`). Settings: the LQR
  weights ``q_rigid``, ``q_elastic``, ``r``, a fixed ``horizon`` (s; default: bisected
  so the peak torque just reaches u0), ``feedback_cutoff`` (s), ``bisect_tol``.
* ``"zv"``, ``"zvd"``, ``"ei"``: the rigid-body time-optimal bang-bang profile convolved
  with that input shaper, open loop (:class:`~spaceslew.control.shaping.ShapedBangBang`).
* ``"smooth-zv"``, ``"smooth-zvd"``, ``"smooth-ei"``: the smooth law (20)-(22) with its
  command passed through the shaper (:class:`~spaceslew.control.shaping.ShapedCommand`);
  the smooth-law settings are those of ``"smooth"`` (default: the paper's Fig 3).

The shapers are designed on the design spacecraft's modal model (undamped): settings
``n_modes`` (flexible modes cancelled, convolved; default 1, the first), ``zeta`` (design
damping ratio, default 0) and, for EI, ``tolerance`` (vibration tolerance V).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from spaceslew.control.base import Controller
from spaceslew.control.lqr import LQR_SETTINGS, TerminalLQRModal
from spaceslew.control.shaping import (
    KINDS,
    ShapedBangBang,
    ShapedCommand,
    Shaper,
    first_mode_shaper,
)
from spaceslew.control.smooth import SmoothSlew
from spaceslew.errors import require_int
from spaceslew.laws import SMOOTH_SETTINGS, register
from spaceslew.modal import build_modal_model
from spaceslew.params import SpacecraftParams

#: Prefix of the shaped smooth laws' names: ``smooth-zv``, ``smooth-zvd``, ``smooth-ei``.
SHAPED_SMOOTH_PREFIX = "smooth-"
_SHAPER_KEYS = {"n_modes", "zeta"}


def shaper_keys(kind: str) -> frozenset[str]:
    """The settings of a ``kind`` shaper (``tolerance`` only for EI)."""
    return frozenset(_SHAPER_KEYS | ({"tolerance"} if kind == "ei" else set()))


def design_shaper_for(kind: str, design: SpacecraftParams, settings: Mapping[str, Any]) -> Shaper:
    """The ``kind`` shaper of the design spacecraft's first flexible mode(s)."""
    keys = shaper_keys(kind)
    options = {key: value for key, value in settings.items() if key in keys}
    n_modes = require_int("n_modes", options.pop("n_modes", 1), minimum=1)
    model = build_modal_model(design, n_modes=max(2, 1 + n_modes))
    return first_mode_shaper(model, kind, n_modes=n_modes, **options)


def _lqr(design: SpacecraftParams, settings: Mapping[str, Any], control_dt: float) -> Controller:
    return TerminalLQRModal.from_params(design, **settings)  # type: ignore[return-value]


def _shaped_bang_bang(kind: str):  # noqa: ANN202 (returns a Builder)
    def build(
        design: SpacecraftParams, settings: Mapping[str, Any], control_dt: float
    ) -> Controller:
        shaper = design_shaper_for(kind, design, settings)
        return ShapedBangBang(design.total_inertia, design.max_torque, shaper)

    return build


def _shaped_smooth(kind: str):  # noqa: ANN202 (returns a Builder)
    def build(
        design: SpacecraftParams, settings: Mapping[str, Any], control_dt: float
    ) -> Controller:
        smooth = {key: value for key, value in settings.items() if key in SMOOTH_SETTINGS}
        law = SmoothSlew(design.total_inertia, design.max_torque, **smooth)
        return ShapedCommand(law, design_shaper_for(kind, design, settings))  # type: ignore[return-value]

    return build


register("lqr-modal", _lqr, LQR_SETTINGS)
for _kind in KINDS:
    register(_kind, _shaped_bang_bang(_kind), shaper_keys(_kind))
    register(
        SHAPED_SMOOTH_PREFIX + _kind, _shaped_smooth(_kind), SMOOTH_SETTINGS | shaper_keys(_kind)
    )
