"""Bounded Nelder-Mead searches run side by side, their trial points evaluated as batches.

:func:`nelder_mead` runs one search per initial simplex, each step for step the method of
``scipy.optimize.minimize(method="Nelder-Mead", bounds=..., options={"initial_simplex",
"maxfev", "xatol", "fatol"})`` (SciPy's ``_minimize_neldermead``, non-adaptive:
reflection 1, expansion 2, contraction 1/2, shrink 1/2; every trial point clipped to the
bounds). A search's next function values depend only on its simplex, so every point a
step may need is known before any is evaluated: the reflection, expansion, outside and
inside contraction of every active search, or the shrunk vertices, go to ``evaluate`` in
one call. Each search then takes SciPy's branch with those values and counts only the
evaluations SciPy makes (``maxfev`` included), so it visits exactly SciPy's points; the
speculative values it does not use are dropped.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence

import numpy as np

__all__ = ["nelder_mead"]

#: SciPy's non-adaptive coefficients: reflection, expansion, contraction, shrink.
RHO, CHI, PSI, SIGMA = 1.0, 2.0, 0.5, 0.5

Points = list[np.ndarray]
Search = Generator[Points, list[float], None]


class _Budget:
    """SciPy's ``maxfev``: the evaluations a search makes, in order, at most ``maxfev``."""

    def __init__(self, maxfev: int) -> None:
        self.maxfev = maxfev
        self.visited: list[tuple[np.ndarray, float]] = []

    def call(self, point: np.ndarray, value: float) -> bool:
        """Record the evaluation of ``point``; False if the budget was already spent."""
        if len(self.visited) >= self.maxfev:
            return False
        self.visited.append((point.copy(), value))
        return True

    @property
    def spent(self) -> bool:
        return len(self.visited) >= self.maxfev


def _search(
    simplex: np.ndarray, low: np.ndarray, high: np.ndarray, xatol: float, fatol: float,
    budget: _Budget,
) -> Search:  # fmt: skip
    """One search as a generator: yields the points it may need, receives their values."""
    sim = np.clip(np.where(simplex > high, 2.0 * high - simplex, simplex), low, high)
    n = sim.shape[1]
    fsim = np.full(n + 1, np.inf)
    values = yield [row.copy() for row in sim]
    for k in range(n + 1):
        if not budget.call(sim[k], values[k]):
            break
        fsim[k] = values[k]
    order = np.argsort(fsim)
    sim, fsim = np.take(sim, order, 0), np.take(fsim, order, 0)
    while not budget.spent:
        if (np.max(np.ravel(np.abs(sim[1:] - sim[0]))) <= xatol
                and np.max(np.abs(fsim[0] - fsim[1:])) <= fatol):  # fmt: skip
            return
        xbar = np.add.reduce(sim[:-1], 0) / n
        trials = [
            (1 + RHO) * xbar - RHO * sim[-1],
            (1 + RHO * CHI) * xbar - RHO * CHI * sim[-1],
            (1 + PSI * RHO) * xbar - PSI * RHO * sim[-1],
            (1 - PSI) * xbar + PSI * sim[-1],
        ]
        trials = [np.clip(x, low, high) for x in trials]
        values = yield trials
        if _step(sim, fsim, trials, values, budget):
            for j in range(1, n + 1):
                sim[j] = np.clip(sim[0] + SIGMA * (sim[j] - sim[0]), low, high)
            values = yield [sim[j].copy() for j in range(1, n + 1)]
            for j in range(1, n + 1):
                if not budget.call(sim[j], values[j - 1]):
                    break
                fsim[j] = values[j - 1]
        order = np.argsort(fsim)
        sim, fsim = np.take(sim, order, 0), np.take(fsim, order, 0)


def _step(
    sim: np.ndarray, fsim: np.ndarray, trials: Points, values: list[float], budget: _Budget
) -> bool:
    """SciPy's reflect / expand / contract branch on ``sim`` in place; True: shrink."""
    (xr, xe, xc, xcc), (fxr, fxe, fxc, fxcc) = trials, values
    if not budget.call(xr, fxr):
        return False
    if fxr < fsim[0]:
        if not budget.call(xe, fxe):
            return False
        sim[-1], fsim[-1] = (xe, fxe) if fxe < fxr else (xr, fxr)
    elif fxr < fsim[-2]:
        sim[-1], fsim[-1] = xr, fxr
    elif fxr < fsim[-1]:
        if not budget.call(xc, fxc):
            return False
        if not fxc <= fxr:
            return True
        sim[-1], fsim[-1] = xc, fxc
    else:
        if not budget.call(xcc, fxcc):
            return False
        if not fxcc < fsim[-1]:
            return True
        sim[-1], fsim[-1] = xcc, fxcc
    return False


def nelder_mead(
    simplices: Sequence[np.ndarray],
    evaluate: Callable[[Points], list[float]],
    bounds: tuple[float, float],
    maxfev: int,
    xatol: float,
    fatol: float,
) -> list[list[tuple[np.ndarray, float]]]:
    """Run one search per initial simplex (``(n + 1, n)`` each) within ``bounds`` (the
    same for every coordinate), each stopping as SciPy's does; ``evaluate(points)`` gets
    every active search's trial points of a step in one call and returns their values.

    Returns, per search, the points SciPy's search evaluates and their values, in order.
    """
    budgets = [_Budget(maxfev) for _ in simplices]
    low, high = float(bounds[0]), float(bounds[1])
    searches = []
    for simplex, budget in zip(simplices, budgets, strict=True):
        array = np.array(simplex, dtype=float)
        searches.append(_search(array, np.full(array.shape[1], low),
                                np.full(array.shape[1], high), xatol, fatol, budget))  # fmt: skip
    asked: list[Points | None] = [next(search) for search in searches]
    while any(points is not None for points in asked):
        active = [k for k, points in enumerate(asked) if points is not None]
        flat = [x for k in active for x in asked[k]]  # type: ignore[union-attr]
        values = list(evaluate(flat))
        for k in active:
            count = len(asked[k])  # type: ignore[arg-type]
            mine, values = values[:count], values[count:]
            try:
                asked[k] = searches[k].send(mine)
            except StopIteration:
                asked[k] = None
    return [budget.visited for budget in budgets]
