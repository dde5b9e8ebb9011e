"""Reading a TOML input file, every failure one :class:`~spaceslew.errors.ParameterError`
naming the file: absent, unreadable, not UTF-8, or not valid TOML."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from spaceslew.errors import ParameterError

__all__ = ["read_toml"]


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The document of TOML file ``path``; ``what`` names the kind of file in errors
    (``"parameter"``, ``"settings"``, ``"campaign"``)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"{what} file {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"cannot read {what} file {str(path)!r}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{str(path)!r} is not valid TOML: {exc}") from None
