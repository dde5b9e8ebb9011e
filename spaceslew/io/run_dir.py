"""A run's output directory is one run or nothing: staged, locked, swapped in whole.

:func:`run_directory` is what ``--out DIR`` of a run goes through:

1. **Lock.** ``DIR``'s parent holds ``.DIR.lock``; a second writer to the same ``DIR`` is
   refused at once (``OutputBusyError``, naming the holder's PID). The lock is an
   ``flock``: the kernel drops it when its holder dies, however it dies.
2. **Probe.** The staging directory ``.DIR.staging-*`` is created beside ``DIR`` *before*
   the run, so an unwritable ``--out`` is found in the first millisecond, and the error
   names ``DIR``, not a temporary.
3. **Swap.** The run writes every file into the staging directory; when the block
   completes, a manifest (every file's size and SHA-256) is written last and the staging
   directory replaces ``DIR`` in one ``renameat2(RENAME_EXCHANGE)`` on Linux (the old
   run, now at the staging name, is then removed). Elsewhere two renames are used, and a
   kill between them leaves no ``DIR`` (nothing) rather than a mixed one.

A run killed with SIGKILL (which Python cannot see) leaves its staging directory; the next
writer to ``DIR``, holding the lock, removes it. Every exit Python sees (an exception, and
the CLI's handler of Ctrl-C, SIGTERM and SIGHUP: :mod:`spaceslew.io.temporaries`)
removes it at once.

``DIR`` may be new, empty, or a previous spaceslew run (it has a manifest, or holds only
file names spaceslew writes there); anything else is refused, so ``--out .`` can never
swap away a user's directory.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from spaceslew.errors import ParameterError
from spaceslew.io import temporaries
from spaceslew.io.atomic import current_umask

__all__ = [
    "MANIFEST_FILE",
    "OutputBusyError",
    "check_manifest",
    "lock_path",
    "output_lock",
    "run_directory",
    "stray_temporaries",
]

#: The file written last into every run directory: ``{"files": {name: {"bytes", "sha256"}}}``.
MANIFEST_FILE = "manifest.json"

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
_HASH_CHUNK_BYTES = 1 << 20


class OutputBusyError(ParameterError):
    """Another process is writing the same output directory."""


def lock_path(out: Path) -> Path:
    """The lock file of output directory ``out`` (beside it, hidden)."""
    return out.parent / f".{out.name}.lock"


def stray_temporaries(out: Path) -> list[Path]:
    """Staging or superseded directories of ``out`` left by a killed run."""
    if not out.parent.is_dir():
        return []
    prefixes = (f".{out.name}.staging-", f".{out.name}.old-")
    return sorted(p for p in out.parent.iterdir() if p.name.startswith(prefixes))


@contextmanager
def run_directory(out: str | Path, replaceable: Iterable[str] = ()) -> Iterator[Path]:
    """Stage a run's output for ``out``; swap it in whole if the block completes.

    Args:
        out: the run's output directory (``--out``).
        replaceable: file names this kind of run writes; an existing ``out`` without a
            manifest may be replaced only if it holds nothing else (runs written before
            manifests existed).

    Yields:
        The staging directory to write every file into.

    Raises:
        OutputBusyError: another process holds ``out``'s lock.
        ParameterError: ``out`` cannot be written, or holds files spaceslew did not write.
    """
    out = Path(out)
    with output_lock(out):
        _remove_strays(out)
        _check_replaceable(out, frozenset(replaceable) | {MANIFEST_FILE})
        staging = temporaries.register(_new_staging(out))
        try:
            yield staging
            write_manifest(staging)
            _swap_in(staging, out)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
            temporaries.forget(staging)


@contextmanager
def output_lock(out: str | Path) -> Iterator[None]:
    """Hold ``out``'s lock (its parent created if needed) for the block: a second writer
    gets :class:`OutputBusyError` naming this process. For outputs that are not swapped
    in whole (a campaign finishes its directory chunk by chunk)."""
    out = Path(out)
    _make_parent(out)
    with _locked(out):
        yield


def write_manifest(directory: Path) -> Path:
    """Write ``directory/manifest.json``: the size and SHA-256 of every other file, by
    its path relative to ``directory`` (subdirectories included)."""
    files = {
        path.relative_to(directory).as_posix(): {
            "bytes": path.stat().st_size,
            "sha256": _sha256(path),
        }
        for path in sorted(directory.rglob("*"))
        if path.is_file() and path != directory / MANIFEST_FILE
    }
    manifest = directory / MANIFEST_FILE
    manifest.write_text(json.dumps({"files": files}, indent=2) + "\n", encoding="utf-8")
    return manifest


def check_manifest(directory: Path, name: str) -> None:
    """Raise ParameterError unless ``directory/name`` matches the directory's manifest.

    A directory without a manifest (written before manifests existed) passes.
    """
    manifest = directory / MANIFEST_FILE
    if not manifest.is_file():
        return
    try:
        entry = json.loads(manifest.read_text(encoding="utf-8"))["files"][name]
    except (OSError, ValueError, KeyError, TypeError):
        raise ParameterError(
            f"{str(directory)!r}: {MANIFEST_FILE} is unreadable or does not list {name!r}"
        ) from None
    path = directory / name
    if path.stat().st_size != entry.get("bytes") or _sha256(path) != entry.get("sha256"):
        raise ParameterError(
            f"{str(path)!r} does not match {MANIFEST_FILE} (truncated or changed after the run)"
        )


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for chunk in iter(lambda: handle.read(_HASH_CHUNK_BYTES), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _make_parent(out: Path) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"cannot create --out {str(out)!r}: {exc.strerror}") from None


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock file (flock, non-blocking; refused if another process holds it)."""
    path = lock_path(out)
    while True:
        try:
            handle = path.open("a+")
        except OSError as exc:
            raise ParameterError(f"cannot write --out {str(out)!r}: {exc.strerror}") from None
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            handle.close()
            raise OutputBusyError(
                f"--out {str(out)!r} is being written by another spaceslew process "
                f"(PID {holder}); wait for it or choose another directory"
            ) from None
        if _same_file(handle, path):
            break
        handle.close()  # the holder removed that lock file as we opened it: retry
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        yield
    finally:
        path.unlink(missing_ok=True)  # while still holding it: see _same_file
        handle.close()


def _same_file(handle: object, path: Path) -> bool:
    """Whether the open lock file is still the one at ``path`` (not unlinked meanwhile)."""
    try:
        return os.fstat(handle.fileno()).st_ino == path.stat().st_ino  # type: ignore[attr-defined]
    except FileNotFoundError:
        return False


def _remove_strays(out: Path) -> None:
    for stray in stray_temporaries(out):
        shutil.rmtree(stray, ignore_errors=True)


def _check_replaceable(out: Path, replaceable: frozenset[str]) -> None:
    if not out.exists():
        return
    if not out.is_dir():
        raise ParameterError(f"--out {str(out)!r} is a file; expected a directory")
    names = {p.name for p in out.iterdir()}
    if MANIFEST_FILE in names:
        return
    foreign = sorted(names - replaceable)
    if foreign:
        raise ParameterError(
            f"--out {str(out)!r} holds files spaceslew did not write (e.g. {foreign[0]!r}); "
            "a run replaces its whole directory: give a new or empty one"
        )


def _new_staging(out: Path) -> Path:
    try:
        return Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.parent))
    except OSError as exc:
        raise ParameterError(f"cannot write --out {str(out)!r}: {exc.strerror}") from None


def _swap_in(staging: Path, out: Path) -> None:
    """Make ``staging`` be ``out`` in one step; the old ``out`` ends at ``staging``'s name."""
    os.chmod(staging, 0o777 & ~current_umask())
    if not out.exists():
        os.rename(staging, out)
        return
    if _exchange(staging, out):
        return
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
    os.replace(out, old / out.name)  # a kill here leaves no `out`: nothing, never mixed
    os.rename(staging, out)
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths (Linux renameat2); False where unsupported."""
    renameat2 = getattr(_libc(), "renameat2", None)
    if renameat2 is None:
        return False
    status = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if status == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False  # a filesystem or kernel without RENAME_EXCHANGE
    raise OSError(code, os.strerror(code), str(b))


def _libc() -> ctypes.CDLL | None:
    """The C library's symbols (those of the running process: no ldconfig lookup)."""
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None
