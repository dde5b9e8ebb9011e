"""A tiny progress bar on stderr, with no dependencies.

``with ProgressBar(total=5, label="figures") as bar: ... bar.advance("fig3")`` draws
``figures [######------] 3/5 fig3`` and redraws it in place on a terminal. When the
stream is not a terminal (a log file, CI), each step is one plain line instead, so
the log stays readable.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO

from spaceslew.errors import require_int

#: Characters of the bar itself (the counts and the note come after it).
BAR_WIDTH = 24


class ProgressBar:
    """Counts ``total`` steps and shows them on ``stream`` (stderr by default).

    Args:
        total: number of steps (>= 1).
        label: text in front of the bar.
        stream: where to draw; ``None`` means ``sys.stderr`` at draw time.
        enabled: ``False`` draws nothing (for ``--quiet`` callers and tests).
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool = True,
    ) -> None:
        self.total = require_int("total", total, minimum=1)
        self.label = label
        self.done = 0
        self._stream = stream
        self._enabled = enabled
        self._start = time.perf_counter()

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stderr

    def _interactive(self) -> bool:
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    def render(self, note: str = "") -> str:
        """The bar's text for the current count, e.g. ``label [###---] 1/2 note (3 s)``."""
        filled = round(BAR_WIDTH * self.done / self.total)
        bar = "#" * filled + "-" * (BAR_WIDTH - filled)
        elapsed = time.perf_counter() - self._start
        head = f"{self.label} " if self.label else ""
        tail = f" {note}" if note else ""
        return f"{head}[{bar}] {self.done}/{self.total}{tail} ({elapsed:.0f} s)"

    def show(self, note: str = "") -> None:
        """Draw the bar (in place on a terminal, as a new line otherwise)."""
        if not self._enabled:
            return
        if self._interactive():
            self.stream.write("\r\033[K" + self.render(note))
        else:
            self.stream.write(self.render(note) + "\n")
        self.stream.flush()

    def advance(self, note: str = "", steps: int = 1) -> None:
        """Count ``steps`` more done (never past ``total``) and redraw."""
        self.done = min(self.total, self.done + require_int("steps", steps, minimum=0))
        self.show(note)

    def close(self) -> None:
        """End the bar's line on a terminal."""
        if self._enabled and self._interactive():
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> ProgressBar:
        self.show()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
