"""The package's exception hierarchy.

Every error raised on purpose by spaceslew is a :class:`SpaceslewError`, and also the
built-in exception a Python user would expect (``ValueError`` for bad input,
``RuntimeError`` for a simulation that went wrong), so callers can catch either.
Messages name the offending field or value and the rule it broke.
"""

from __future__ import annotations


class SpaceslewError(Exception):
    """Base class of every error raised on purpose by spaceslew."""


class ParameterError(SpaceslewError, ValueError):
    """A parameter, setting or input file is invalid (wrong type, range, key or path)."""


class TimestepError(ParameterError):
    """A simulation timestep is non-positive or above the integrator's stability limit."""


class UnreachableTargetError(ParameterError):
    """The target accelerates faster than the actuator can follow (|I a_target| >= u0)."""


class NotAtRestError(ParameterError):
    """A rest-to-rest law measured a start that is not at rest (beyond what a sensor's
    noise on a spacecraft at rest explains)."""


class ClusterError(ParameterError):
    """A Dask cluster cannot be used: unreachable, not a scheduler, without workers, or
    gone mid-campaign (one line, exit 2, naming its address)."""


class SimulationError(SpaceslewError, RuntimeError):
    """A simulation diverged (MuJoCo warning, non-finite state) or could not proceed."""


def require_positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float if it is a finite real number > 0 (or >= 0).

    Raises:
        ParameterError: naming ``name``, the value and the rule.
    """
    number = require_finite(name, value)
    if number < 0 or (number == 0 and not allow_zero):
        rule = "must be >= 0" if allow_zero else "must be > 0"
        raise ParameterError(f"{name} {rule}, got {value!r}")
    return number


def is_number(value: object) -> bool:
    """Whether ``value`` is a real number (an int or float; a bool is not)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def require_finite(name: str, value: object) -> float:
    """Return ``value`` as a float if it is a finite real number (bools are refused)."""
    if not is_number(value):
        raise ParameterError(
            f"{name} must be a real number, got {value!r} ({type(value).__name__})"
        )
    number = float(value)
    if number != number or number in (float("inf"), float("-inf")):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return number


def require_int(name: str, value: object, *, minimum: int) -> int:
    """Return ``value`` if it is an int >= ``minimum`` (bools and floats are refused)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if value < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {value!r}")
    return value


def require_in_unit_interval(name: str, value: object) -> float:
    """Return ``value`` if 0 <= value < 1 (the smoothing factors alpha and beta)."""
    number = require_finite(name, value)
    if not 0.0 <= number < 1.0:
        raise ParameterError(f"{name} must satisfy 0 <= {name} < 1, got {value!r}")
    return number
