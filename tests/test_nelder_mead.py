"""Side-by-side Nelder-Mead (spaceslew.studies.nelder_mead): every search visits exactly
the points SciPy's bounded Nelder-Mead visits, with each step's trial points evaluated in
one call."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from spaceslew.studies.nelder_mead import nelder_mead

EDGE, XATOL, FATOL = 0.08, 2e-3, 1e-3


def _valley(u: np.ndarray) -> float:
    """A curved valley in the unit 4-cube with its floor outside the box on one side,
    and an infinite (refused) corner, as the tuner's objective has."""
    if u[0] > 0.9 and u[1] > 0.9:
        return np.inf
    return float((u[0] - 0.3) ** 2 + 5 * (u[1] - u[0] ** 2) ** 2 + (u[2] + 0.2) ** 2 + u[3])


def _simplex(start: np.ndarray) -> np.ndarray:
    return np.array([start] + [np.clip(start + EDGE * e, 0, 1) for e in np.eye(start.size)])


def _scipy_visits(start: np.ndarray, maxfev: int) -> list[tuple[np.ndarray, float]]:
    visits = []

    def cost(u):
        value = _valley(u)
        visits.append((u.copy(), value))
        return value

    scipy.optimize.minimize(
        cost, start, method="Nelder-Mead", bounds=[(0.0, 1.0)] * 4,
        options={"maxfev": maxfev, "initial_simplex": _simplex(start), "xatol": XATOL,
                 "fatol": FATOL},
    )  # fmt: skip
    return visits


@pytest.mark.parametrize("maxfev", [3, 20, 61, 400])
def test_searches_visit_scipys_points_with_each_step_in_one_call(maxfev):
    starts = [np.array([0.7, 0.1, 0.5, 0.4]), np.array([0.95, 0.85, 0.05, 0.9])]
    calls = []

    def evaluate(points):
        calls.append(len(points))
        return [_valley(p) for p in points]

    found = nelder_mead([_simplex(s) for s in starts], evaluate, (0.0, 1.0), maxfev, XATOL, FATOL)
    for start, visits in zip(starts, found, strict=True):
        expected = _scipy_visits(start, maxfev)
        assert len(visits) == len(expected) <= maxfev
        for (point, value), (their_point, their_value) in zip(visits, expected, strict=True):
            np.testing.assert_array_equal(point, their_point)
            assert value == their_value
    # both searches share each call; a step asks for 4 trial points (or 4 shrunk vertices)
    assert calls[0] == 2 * 5 and all(n in (4, 8) for n in calls[1:])
    assert len(calls) < sum(len(v) for v in found)
