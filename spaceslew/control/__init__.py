"""Control laws, numpy/scipy only (no MuJoCo, no dm_control): the flight software.

A law sees the hub's rigid-body measurement and the target's motion, nothing else
(``base``: Measurement, Target, the Controller protocol with its declared capabilities).
``rigid`` (minimum time, bang-bang, eqs 6-10), ``smooth`` (the tanh-smoothed law, eqs
11-22), ``tracking`` (moving and accelerating targets, eqs 23-48), ``intercept`` (the
exact rigid-body references), the baselines ``lqr`` and ``shaping``, ``time_optimal``
(the flexible time-optimal limit), ``tracked`` (its closed-loop, hub-only tracking law),
``multibody`` (the two-body actuator limits, eqs 49-57), ``identify`` (the in-flight
grey-box identification of the flown spacecraft, on ``beam_family``, ``held_response``,
``identify_model`` and ``identify_fit``), and ``registry``: every law by
name, one table. Every law also runs a batch of runs at once (``arrays``: the float and
the numpy namespaces one law is written against; ``batch``: :func:`build_batch_controller`).
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "Controller": "spaceslew.control.base",
    "Measurement": "spaceslew.control.base",
    "ModalMeasurement": "spaceslew.control.base",
    "Target": "spaceslew.control.base",
    "DEFAULT_CONTROL_DT": "spaceslew.control.base",
    "BangBang": "spaceslew.control.rigid",
    "minimum_time": "spaceslew.control.rigid",
    "rest_to_rest_time": "spaceslew.control.rigid",
    "SmoothSlew": "spaceslew.control.smooth",
    "RigidIntercept": "spaceslew.control.intercept",
    "TerminalLQRModal": "spaceslew.control.lqr",
    "ShapedBangBang": "spaceslew.control.shaping",
    "TimeOptimalBangBang": "spaceslew.control.time_optimal",
    "time_optimal_profile": "spaceslew.control.time_optimal",
    "TrackedTimeOptimal": "spaceslew.control.tracked",
    "TwoBodySlew": "spaceslew.control.multibody",
    "Identification": "spaceslew.control.identify",
    "LAWS": "spaceslew.control.registry",
    "build_controller": "spaceslew.control.registry",
    "law_names": "spaceslew.control.registry",
    "build_batch_controller": "spaceslew.control.batch",
    "LoopedBatch": "spaceslew.control.batch",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
