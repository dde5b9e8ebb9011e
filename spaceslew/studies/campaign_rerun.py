"""A finished campaign read back for ``campaign rerun``: :func:`finished_campaign`.

The directory must be a campaign directory spaceslew wrote whole
(:mod:`spaceslew.studies.campaign_store`): its ``campaign.json`` and ``runs.parquet``
listed in ``manifest.json`` with the SHA-256 they have now, so an edited
``campaign.json`` (its seed, say) is found before a different run is flown; every key
the rerun reads present; and the run's ``seed`` column is checked against the seed the
spec gives (the caller).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.io.run_dir import MANIFEST_FILE, check_own_directory, file_entry, resolve_out

__all__ = ["finished_campaign"]

#: The keys of campaign.json a rerun reads.
REQUIRED_KEYS = ("spec", "plant", "laws", "samples", "duration")


def finished_campaign(directory: Path) -> tuple[Any, float, Callable[[str, int], int]]:
    """(spec, duration s, ``seed(law, index)`` of runs.parquet) of the finished
    campaign in ``directory``; ParameterError naming the file and what is wrong."""
    from spaceslew.studies.campaign import CAMPAIGN_FILE, RUNS_FILE
    from spaceslew.studies.campaign_spec import spec_from_document

    where = resolve_out(directory)
    if not where.is_dir():
        raise ParameterError(f"campaign directory {str(directory)!r} does not exist")
    manifest = check_own_directory(where, "campaign")
    if manifest is None:
        raise ParameterError(f"{str(directory)!r} is empty: not a campaign directory")
    files = manifest["files"]
    assert isinstance(files, dict)
    for name in (CAMPAIGN_FILE, RUNS_FILE):
        path = where / name
        if name not in files or not path.is_file():
            raise ParameterError(f"{str(directory)!r} is not a finished campaign (no {name})")
        if file_entry(path) != files[name]:
            raise ParameterError(
                f"{str(path)!r} does not match {MANIFEST_FILE} (changed after the campaign "
                "wrote it): a rerun would not fly the campaign's run"
            )
    document = _document(where / CAMPAIGN_FILE)
    try:
        spec = spec_from_document(document["spec"]).with_overrides(
            plant=document["plant"], laws=tuple(document["laws"]), samples=document["samples"]
        )
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{str(where / CAMPAIGN_FILE)!r} is corrupt: {exc}") from None
    return spec, float(document["duration"]), _seeds(where / RUNS_FILE)


def _document(path: Path) -> dict[str, Any]:
    from spaceslew.io.toml_file import read_input_text

    try:
        document = json.loads(read_input_text(path, "campaign"))
    except ValueError as exc:
        raise ParameterError(f"{str(path)!r} is corrupt (not JSON: {exc})") from None
    if not isinstance(document, dict):
        raise ParameterError(f"{str(path)!r} is corrupt (not a JSON object)")
    missing = [k for k in REQUIRED_KEYS if k not in document]
    if missing:
        raise ParameterError(f"{str(path)!r} is corrupt: it has no {missing}")
    return document


def _seeds(path: Path) -> Callable[[str, int], int]:
    import pandas as pd

    try:
        runs = pd.read_parquet(path, columns=["law", "index", "seed"])
    except (OSError, ValueError, KeyError) as exc:
        raise ParameterError(f"{str(path)!r} is corrupt ({type(exc).__name__})") from None

    def seed(law: str, index: int) -> int:
        found = runs[(runs["law"] == law) & (runs["index"] == index)]
        if len(found) != 1:
            raise ParameterError(f"{str(path)!r} has no single row for {law!r} run {index}")
        return int(found["seed"].iloc[0])

    return seed
