"""Reading input files, every failure one :class:`~spaceslew.errors.ParameterError`
naming the file: absent, not a regular file (a FIFO, a device, a directory would block
or never end), over :data:`MAX_INPUT_BYTES`, unreadable, not UTF-8, or not valid TOML."""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from spaceslew.errors import ParameterError

__all__ = ["MAX_INPUT_BYTES", "read_input_text", "read_toml"]

#: bytes, the largest input file read (a spacecraft, settings or campaign file is a few kB;
#: a campaign.json of many laws a few tens of kB).
MAX_INPUT_BYTES = 1 << 20


def read_input_text(path: str | Path, what: str, limit: int = MAX_INPUT_BYTES) -> str:
    """The text of input file ``path`` (a regular file of at most ``limit`` bytes, UTF-8);
    ``what`` names the kind of file in errors."""
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ParameterError(f"{what} file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ParameterError(f"cannot read {what} file {str(path)!r}: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ParameterError(f"{what} file {str(path)!r} is not a regular file")
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as exc:
        raise ParameterError(f"cannot read {what} file {str(path)!r}: {exc.strerror}") from None
    if len(data) > limit:
        raise ParameterError(f"{what} file {str(path)!r} is over {limit} bytes: not one")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{what} file {str(path)!r} is not UTF-8 text: {exc}") from None


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The document of TOML file ``path``; ``what`` names the kind of file in errors
    (``"parameter"``, ``"settings"``, ``"campaign"``)."""
    text = read_input_text(path, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{str(path)!r} is not valid TOML: {exc}") from None
