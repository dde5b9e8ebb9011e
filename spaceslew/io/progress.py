"""Progress bars: tqdm on stderr, with one policy for every long-running command.

A bar appears only once its work has lasted :data:`SHOW_AFTER_S` (shorter work stays
silent) and is removed from the terminal when it closes, so stdout (tables, JSON) is
never interleaved with it. ``enabled=False`` (``--quiet``, tests, worker processes)
draws nothing.
"""

from __future__ import annotations

from typing import Any

from tqdm import tqdm

__all__ = ["SHOW_AFTER_S", "progress_bar", "simulated_time_bar"]

#: s, how long work runs before its bar appears.
SHOW_AFTER_S = 2.0


def progress_bar(
    total: float, desc: str, enabled: bool = True, unit: str = "run", **options: Any
) -> tqdm:
    """A tqdm bar counting ``total`` ``unit``\\ s (use it as a context manager)."""
    settings = {"delay": SHOW_AFTER_S, "dynamic_ncols": True, "leave": False}
    return tqdm(total=total, desc=desc, unit=unit, disable=not enabled, **(settings | options))


def simulated_time_bar(duration_s: float, desc: str, enabled: bool = True) -> tqdm:
    """A bar over a run's ``duration_s`` s of simulated time (update it in s)."""
    return progress_bar(
        duration_s,
        desc,
        enabled,
        unit="s",
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated "
        "[{elapsed}<{remaining}]",
    )
