"""Law settings files: a TOML ``[settings]`` table with ``law`` and the law's settings.

Written by ``spaceslew tune``, read by ``spaceslew slew --settings FILE``::

    [settings]
    law = "smooth"
    T1 = 0.5
    alpha = 0.9
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import tomli_w

from spaceslew.errors import ParameterError
from spaceslew.io.toml_file import read_toml

TABLE = "settings"


def load_settings(path: str | Path, law: str) -> dict[str, Any]:
    """The settings of ``law`` stored in ``path`` (its ``law`` key must match)."""
    path = Path(path)
    document = read_toml(path, "settings")
    table = document.get(TABLE)
    if not isinstance(table, dict):
        raise ParameterError(f"{str(path)!r} has no [{TABLE}] table")
    stored_law = table.pop("law", None)
    if stored_law != law:
        raise ParameterError(f"{str(path)!r} holds settings for law {stored_law!r}, not {law!r}")
    return table


def settings_toml(law: str, settings: dict[str, Any]) -> str:
    """The TOML text of a settings file (tomli-w: floats written exactly).

    Raises:
        ParameterError: a setting TOML cannot hold (e.g. None or an object).
    """
    try:
        return tomli_w.dumps({TABLE: {"law": law, **settings}})
    except TypeError as exc:
        raise ParameterError(f"settings {settings!r} cannot be written to TOML: {exc}") from None
