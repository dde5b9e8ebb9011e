"""Seeds for a batch's re-plans from its own certified plans, and their canonical polish.

The 3-mode time-optimal structure changes over a dispersion box (7, 9 or 11 interior
switches at 15 deg, with several arrangements of each), so one warm start does not reach
every run. But the runs of a batch are close to each other: a run no warm start certified
is solved by Newton on the fixed structure of its nearest certified neighbours' plans
(:func:`grow`; the problems' distance in their own inputs, scaled by the batch's spread),
round after round as the certified set grows. A structure no run of the batch has yet
comes from one run solved alone (:mod:`spaceslew.control.replan`'s fallback), which then
seeds its neighbours.

Batch equals scalar. The time-optimal plan is unique (the certificate's condition is
sufficient and the problem normal), so every path that certifies a run ends at the same
plan up to Newton's last rounding; :func:`canonical` removes that too: Newton again from
the plan rounded to ``CANONICAL_DECIMALS`` decimals (of the time unit and of ``|c| = 1``),
so that the plan flown is the same floating-point numbers whatever run seeded it (unless
two paths' plans straddle a rounding boundary: about 1e-13 apart against 1e-8).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.extremal import (
    SPARE_PAIRS,
    Shape,
    certified,
    continued,
    newton,
    null_vector,
    problem_rows,
    with_spares,
)

FloatArray = NDArray[np.float64]

#: Nearest certified neighbours tried per run and round, and rounds of growth.
NEIGHBOURS, ROUNDS = 4, 6
#: Decimals of the canonical start (dimensionless times and switching coefficients).
CANONICAL_DECIMALS = 8

#: A certified plan: step times (s, 0 first, ``T`` last), amplitudes (of ``u_max``),
#: certificate margin, ``u_max`` (N*m).
Row = tuple[FloatArray, FloatArray, float, float]


def features(end: Any, tau: FloatArray, robust: bool) -> FloatArray:
    """``(nsim, f)``: each run's dimensionless problem (in its own time unit): the modes'
    phases over the unit ``nu`` (rad), their gain ratios, the rigid error and rate and the
    modes' ``p``; a unit distance is a radian of phase or a unit of rigid motion."""
    pr = end.problem(tau, robust)
    return np.concatenate(  # type: ignore[no-any-return]
        [pr.nu, pr.g, pr.e[:, None], pr.r[:, None], pr.p.real, pr.p.imag], axis=1
    )


def _seed_groups(
    rows: NDArray[np.int64], seeds: list[Row], tau: FloatArray
) -> Iterator[tuple[NDArray[np.int64], FloatArray, FloatArray]]:
    """The seeds grouped by switch count: each group's indices into ``rows``, its seeds'
    switch times scaled by their run's ``tau`` and its seeds' first torque signs."""
    steps = [seed[0][1:][seed[1][1:] != 0.0] for seed in seeds]
    firsts = np.array([np.sign(seed[1][0]) for seed in seeds])
    sizes = np.array([s.size for s in steps])
    for size in np.unique(sizes):
        group = np.flatnonzero(sizes == size)
        times = np.array([steps[k] for k in group]) / tau[rows[group], None]
        yield group, times, firsts[group]


def solved_from(
    end: Any, rows: NDArray[np.int64], seeds: list[Row], tau: FloatArray, robust: bool
) -> list[Row | None]:
    """Newton on each run of ``rows`` from the structure and times of its seed (a
    certified plan of another run), grouped by switch count; the certified ones."""
    out: list[Row | None] = [None] * rows.size
    for group, times, first in _seed_groups(rows, seeds, tau):
        runs = rows[group]
        z, shape, pr = _start(end, runs, times, first, tau, robust)
        z, worst = newton(z, shape, pr)
        for k, row in zip(group, _rows_of(z, shape, pr, worst, tau[runs], end.u_max[runs]),
                          strict=True):  # fmt: skip
            out[k] = row
    return out


def _start(
    end: Any, runs: NDArray[np.int64], times: FloatArray, first: FloatArray, tau: FloatArray,
    robust: bool,
) -> tuple[FloatArray, Shape, Any]:  # fmt: skip
    pr = end.rows(runs).problem(tau[runs], robust)
    shape = Shape.free(first, times.shape[1] - 1, 0, np.ones(runs.size))
    c = null_vector(times[:, :-1], pr, first)
    return np.concatenate([times, c], axis=1), shape, pr


def _rows_of(
    z: FloatArray, shape: Shape, pr: Any, worst: FloatArray, tau: FloatArray, u_max: FloatArray
) -> list[Row | None]:
    full, amplitudes, margin, ok, _, _ = certified(z, shape, pr, worst)
    return [
        (full[k] * tau[k], amplitudes[k], float(margin[k]), float(u_max[k])) if ok[k] else None
        for k in range(z.shape[0])
    ]


def grow(
    end: Any, rows: list[Row | None], tau: FloatArray, robust: bool, along: bool = True
) -> list[Row | None]:
    """``rows`` (each run's certified plan or None) with the missing ones solved from their
    nearest certified neighbours': Newton on a neighbour's structure, else (``along``)
    continuation from the neighbour's problem to the run's (switch pairs opening and
    closing), round after round while any new one certifies."""
    scaled = features(end, tau, robust)
    rows = list(rows)
    for _ in range(ROUNDS):
        done = np.array([row is not None for row in rows])
        if done.all() or not done.any():
            break
        found = 0
        for rank in range(min(NEIGHBOURS, int(done.sum()))):
            found += _attempt(end, rows, scaled, done, rank, tau, robust, False)
        if along:
            found += _attempt(end, rows, scaled, done, 0, tau, robust, True)
        if found == 0:
            break
    return rows


def _attempt(
    end: Any, rows: list[Row | None], scaled: FloatArray, done: NDArray[np.bool_], rank: int,
    tau: FloatArray, robust: bool, along: bool,
) -> int:  # fmt: skip
    """Solve the missing runs of ``rows`` (in place) from their ``rank``-th nearest of the
    ``done`` runs, by Newton or (``along``) by continuation; how many certified."""
    todo = np.flatnonzero([row is None for row in rows])
    if todo.size == 0:
        return 0
    near = _nearest(scaled, np.flatnonzero(done), todo, rank)
    seeds = [rows[j] for j in near]
    if along:
        new = continued_from(end, todo, near, seeds, tau, robust)  # type: ignore[arg-type]
    else:
        new = solved_from(end, todo, seeds, tau, robust)  # type: ignore[arg-type]
    found = 0
    for i, row in zip(todo, new, strict=True):
        if row is not None:
            rows[i], found = row, found + 1
    return found


def continued_from(
    end: Any, rows: NDArray[np.int64], near: NDArray[np.int64], seeds: list[Row],
    tau: FloatArray, robust: bool,
) -> list[Row | None]:  # fmt: skip
    """Each run of ``rows`` continued from run ``near``'s problem and certified plan
    (``seeds``), grouped by switch count; the certified ones."""
    out: list[Row | None] = [None] * rows.size
    for group, times, first in _seed_groups(rows, seeds, tau):
        runs, start = rows[group], end.rows(near[group])
        shape = Shape.free(first, times.shape[1] - 1, SPARE_PAIRS, np.ones(group.size))
        c = null_vector(times[:, :-1], start.problem(tau[runs], robust), first)
        z, worst = continued(start, end.rows(runs), with_spares(times, c), shape, tau[runs],
                             robust, 2)  # fmt: skip
        pr = end.rows(runs).problem(tau[runs], robust)
        for k, row in zip(group, _rows_of(z, shape, pr, worst, tau[runs], end.u_max[runs]),
                          strict=True):  # fmt: skip
            out[k] = row
    return out


def _nearest(
    scaled: FloatArray, solved: NDArray[np.int64], todo: NDArray[np.int64], rank: int
) -> NDArray[np.int64]:
    """Each of ``todo``'s ``rank``-th nearest run among ``solved``."""
    a, b = scaled[todo], scaled[solved]
    d2 = np.sum(a * a, 1)[:, None] + np.sum(b * b, 1)[None, :] - 2.0 * a @ b.T
    order = np.argsort(d2, axis=1, kind="stable")
    return solved[order[:, rank]]  # type: ignore[no-any-return]


def canonical(end: Any, rows: list[Row], tau: FloatArray, robust: bool) -> list[Row]:
    """Each certified plan re-solved from itself rounded (module docstring); a run whose
    polished plan would not certify keeps its own."""
    out = list(rows)
    steps = [row[0][1:][row[1][1:] != 0.0] for row in rows]
    sizes = np.array([s.size for s in steps])
    for size in np.unique(sizes):
        group = np.flatnonzero(sizes == size)
        times = np.array([steps[k] for k in group]) / tau[group, None]
        first = np.array([np.sign(rows[k][1][0]) for k in group])
        z, shape, pr = _start(end, group, times, first, tau, robust)
        z = np.round(z, CANONICAL_DECIMALS)
        z, worst = newton(z, shape, pr)
        for k, row in zip(group, _rows_of(z, shape, pr, worst, tau[group], end.u_max[group]),
                          strict=True):  # fmt: skip
            if row is not None:
                out[k] = row
    return out


__all__ = ["canonical", "features", "grow", "problem_rows", "solved_from"]
