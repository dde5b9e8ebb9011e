"""The temporary files and directories this process is writing, for an exit that skips
``finally``: the CLI's stop-signal handler removes them before it leaves.

:mod:`spaceslew.io.atomic` and :mod:`spaceslew.io.run_dir` register each temporary
while it exists; nothing else needs to.
"""

from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["forget", "register", "remove_all"]

_ACTIVE: set[Path] = set()


def register(path: Path) -> Path:
    """Note ``path`` (a file or directory) as a temporary of this process."""
    _ACTIVE.add(path)
    return path


def forget(path: Path) -> None:
    """``path`` is gone or no longer temporary."""
    _ACTIVE.discard(path)


def remove_all() -> None:
    """Remove every registered temporary now."""
    for path in list(_ACTIVE):
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        _ACTIVE.discard(path)
