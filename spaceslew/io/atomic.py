"""Output files are written completely or not at all.

:func:`staged_file` gives a temporary path beside the destination; the file is renamed
onto the destination only when the block completes, so an interrupted or failed write
leaves the destination as it was (absent, or the previous file).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from spaceslew.errors import ParameterError
from spaceslew.io import temporaries

__all__ = ["current_umask", "staged_file"]


@contextmanager
def staged_file(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed onto it if the block completes.

    An interrupted write leaves ``path`` as it was (absent or the previous file). The
    file gets the permissions of a plain ``open`` (0o666 minus the umask), not the
    0o600 of a temporary file. The temporary is created on entry, so a destination that
    cannot be written is found before the block's work.

    Raises:
        ParameterError: ``path``'s directory cannot be created or written (naming ``path``).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = tempfile.NamedTemporaryFile(
            dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix, delete=False
        )
    except OSError as exc:
        raise ParameterError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    handle.close()
    temporary = temporaries.register(Path(handle.name))
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~current_umask())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
        temporaries.forget(temporary)


def current_umask() -> int:
    """The process's umask (read without changing it for longer than a call)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
