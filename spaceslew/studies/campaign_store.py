"""A campaign's directory: every file listed, with its SHA-256, in ``manifest.json``.

A campaign writes its directory piece by piece (a chunk at a time, then the final table,
``campaign.json`` and the figures), so it cannot be swapped in whole like a run's
(:mod:`spaceslew.io.run_dir`). Instead, every file is written under a temporary name,
hashed, entered in the manifest (``kind = "campaign"``, replaced atomically), and only
then renamed into place. So at any kill:

* a file on disk that the manifest does not list was never written by spaceslew (only
  temporaries are, and those are removed by the next writer): it is foreign;
* a file the manifest lists that is missing or hashes differently was cut short between
  the manifest and the rename, or changed afterwards: a chunk is named and run again
  (never merged), a final output is written again.

The directory must be new, empty, or a campaign directory spaceslew wrote
(:func:`~spaceslew.io.run_dir.check_own_directory`): a run directory, a user's directory
or a campaign directory with a foreign file outside ``chunks/`` is refused. Under
``chunks/`` a file that is not named like a chunk is named and ignored.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from spaceslew.control.user_law import law_directory, law_of_directory
from spaceslew.errors import ParameterError
from spaceslew.io import temporaries
from spaceslew.io.run_dir import (
    MANIFEST_FILE,
    check_own_directory,
    file_entry,
    is_temporary_name,
    save_manifest,
)

__all__ = ["CHUNKS_DIR", "SPEC_FILE", "CampaignStore", "chunk_name"]

KIND = "campaign"
SPEC_FILE = "spec.json"
CHUNKS_DIR = "chunks"
_CHUNK = re.compile(r"^chunks/([^/]+)/(\d{9})-(\d{9})\.parquet$")


def chunk_name(law: str, start: int, stop: int) -> str:
    """The manifest name of the chunk of ``law``'s runs ``start`` .. ``stop - 1``."""
    return f"{CHUNKS_DIR}/{law_directory(law)}/{start:09d}-{stop:09d}.parquet"


def series_prefix(law: str, index: int) -> str:
    """The manifest names' prefix of run ``index``'s kept series."""
    return f"series/{law_directory(law)}/run_{index:09d}/"


class CampaignStore:
    """The files of one campaign directory (module docstring); the caller holds its lock.

    ``notice(line)`` reports a chunk that is run again or a file that is ignored.
    """

    def __init__(self, out: Path, notice: Callable[[str], None]) -> None:
        self.out, self.notice = out, notice
        manifest = check_own_directory(out, KIND)
        self.files: dict[str, Any] = dict(manifest["files"]) if manifest else {}
        self._remove_temporaries()
        self._check_foreign()

    # --- the campaign's identity ----------------------------------------------------------

    def claim(self, identity: dict[str, Any]) -> None:
        """Record ``identity`` in spec.json, or check it is the one recorded."""
        path = self.out / SPEC_FILE
        if SPEC_FILE in self.files:
            if not self._matches(SPEC_FILE):
                raise ParameterError(
                    f"{str(path)!r} does not match {MANIFEST_FILE} (changed after it was "
                    "written): the campaign in this directory cannot be identified; use "
                    "another --out"
                )
            if json.loads(path.read_text(encoding="utf-8")) != identity:
                raise ParameterError(
                    f"{str(self.out)!r} holds a different campaign ({SPEC_FILE} differs): use "
                    "another --out, or the same spec and overrides to finish it"
                )
            return
        self.out.mkdir(parents=True, exist_ok=True)
        self.place_file(SPEC_FILE, lambda p: p.write_text(json.dumps(identity, indent=2)))

    # --- chunks -----------------------------------------------------------------------------

    def done_runs(self, keep: int) -> dict[str, set[int]]:
        """Law -> indices of the runs in chunks that match the manifest (with their kept
        series, runs below ``keep``); every other chunk is named and forgotten."""
        done: dict[str, set[int]] = {}
        for name in sorted(n for n in list(self.files) if _CHUNK.match(n)):
            law, start, stop = _parse_chunk(name)
            problem = self._chunk_problem(name, law, start, stop, keep)
            if problem:
                self.notice(f"{str(self.out / name)!r} is {problem}: running it again")
                self._forget_chunk(name, law, start, stop)
                continue
            done.setdefault(law, set()).update(range(start, stop))
        return done

    def write_chunk(
        self, law: str, start: int, stop: int, rows: Any, kept: Iterable[tuple[int, Any]]
    ) -> None:
        """Chunk ``law`` ``start`` .. ``stop - 1``: its kept results (index, SlewResult),
        then its rows (the rows last: a chunk counts as done only with its series)."""
        from spaceslew.sim.results import save_result

        for index, result in kept:
            self.place_directory(series_prefix(law, index), lambda d, r=result: save_result(r, d))
        self.place_file(chunk_name(law, start, stop), lambda p: rows.to_parquet(p, index=False))

    def chunk_paths(self) -> list[Path]:
        """The chunk files the manifest lists."""
        return [self.out / name for name in sorted(self.files) if _CHUNK.match(name)]

    # --- writing: temporary, hash, manifest, rename ---------------------------------------

    def place_file(self, name: str, write: Callable[[Path], Any]) -> None:
        """Write file ``name`` through ``write(path)`` (module docstring's order)."""
        final = self.out / name
        final.parent.mkdir(parents=True, exist_ok=True)
        handle = tempfile.NamedTemporaryFile(
            dir=final.parent, prefix=f".{final.name}.", suffix=final.suffix, delete=False
        )
        handle.close()
        temporary = temporaries.register(Path(handle.name))
        try:
            write(temporary)
            os.chmod(temporary, 0o644)
            self.files[name] = file_entry(temporary)
            save_manifest(self.out, KIND, self.files)
            os.replace(temporary, final)
        finally:
            temporary.unlink(missing_ok=True)
            temporaries.forget(temporary)

    def place_directory(self, prefix: str, write: Callable[[Path], Any]) -> None:
        """Write directory ``prefix`` (``a/b/``) whole through ``write(directory)``,
        replacing the one there (its entries too)."""
        final = self.out / prefix.rstrip("/")
        final.parent.mkdir(parents=True, exist_ok=True)
        staging = temporaries.register(
            Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
        )
        try:
            write(staging)
            for name in [n for n in self.files if n.startswith(prefix)]:
                del self.files[name]
            for path in sorted(staging.rglob("*")):
                if path.is_file():
                    os.chmod(path, 0o644)
                    self.files[prefix + path.relative_to(staging).as_posix()] = file_entry(path)
            save_manifest(self.out, KIND, self.files)
            shutil.rmtree(final, ignore_errors=True)
            os.chmod(staging, 0o755)
            os.rename(staging, final)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
            temporaries.forget(staging)

    def matches(self, name: str) -> bool:
        """Whether ``name`` is listed and its file has the listed size and SHA-256."""
        return name in self.files and self._matches(name)

    # --- checks ------------------------------------------------------------------------------

    def _matches(self, name: str) -> bool:
        path = self.out / name
        return path.is_file() and not path.is_symlink() and file_entry(path) == self.files[name]

    def _chunk_problem(self, name: str, law: str, start: int, stop: int, keep: int) -> str:
        if not (self.out / name).exists():
            return f"missing (listed in {MANIFEST_FILE})"
        if not self._matches(name):
            return f"corrupt or changed (it does not match {MANIFEST_FILE})"
        for index in range(start, min(stop, keep)):
            prefix = series_prefix(law, index)
            listed = [n for n in self.files if n.startswith(prefix)]
            if not listed or not all(self._matches(n) for n in listed):
                return f"without its kept series {prefix!r} (missing or changed)"
        return ""

    def _forget_chunk(self, name: str, law: str, start: int, stop: int) -> None:
        (self.out / name).unlink(missing_ok=True)
        del self.files[name]
        save_manifest(self.out, KIND, self.files)

    def _remove_temporaries(self) -> None:
        """What killed writes left: hidden temporaries anywhere in the directory."""
        if not self.out.is_dir():
            return
        for path in sorted(self.out.rglob(".*"), reverse=True):
            if is_temporary_name(path.name):
                if path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    path.unlink(missing_ok=True)

    def _check_foreign(self) -> None:
        """Refuse a file no manifest lists outside chunks/; under chunks/, a file named
        like a chunk but not listed is removed (run again), any other is named and
        ignored."""
        if not self.out.is_dir():
            return
        for path in sorted(self.out.rglob("*")):
            name = path.relative_to(self.out).as_posix()
            if path.is_dir() or name == MANIFEST_FILE or name in self.files:
                continue
            if name.startswith(f"{CHUNKS_DIR}/"):
                if _CHUNK.match(name):
                    self.notice(f"{str(path)!r} is not in {MANIFEST_FILE}: running it again")
                    path.unlink()
                else:
                    self.notice(f"{str(path)!r} is not a chunk spaceslew wrote: ignored")
                continue
            raise ParameterError(
                f"--out {str(self.out)!r} holds {name!r}, which its {MANIFEST_FILE} does not "
                "list: a file spaceslew did not write; move it away or give another --out"
            )


def _parse_chunk(name: str) -> tuple[str, int, int]:
    match = _CHUNK.match(name)
    assert match is not None
    return law_of_directory(match.group(1)), int(match.group(2)), int(match.group(3))
