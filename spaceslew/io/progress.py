"""Progress bars: tqdm on stderr, with one policy for every long-running command.

A bar appears only once its work has lasted :data:`SHOW_AFTER_S` (shorter work stays
silent), redraws at most every :data:`REDRAW_LOG_S` when stderr is a log file rather
than a terminal, and is removed from the terminal when it closes, so stdout (tables,
JSON) is never interleaved with it. ``enabled=False`` (``--quiet``, tests, worker processes)
draws nothing.
"""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

__all__ = ["SHOW_AFTER_S", "progress_bar", "simulated_time_bar"]

#: s, how long work runs before its bar appears.
SHOW_AFTER_S = 2.0
#: s, least time between two redraws: on a terminal, and into a log file or pipe (where
#: each redraw is kept, so they are spaced out).
REDRAW_TERMINAL_S = 0.1
REDRAW_LOG_S = 10.0


def progress_bar(
    total: float, desc: str, enabled: bool = True, unit: str = "run", **options: Any
) -> tqdm:
    """A tqdm bar counting ``total`` ``unit``\\ s (use it as a context manager)."""
    terminal = sys.stderr.isatty()
    settings = {
        "delay": SHOW_AFTER_S,
        "dynamic_ncols": True,
        "leave": False,
        "mininterval": REDRAW_TERMINAL_S if terminal else REDRAW_LOG_S,
    }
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
