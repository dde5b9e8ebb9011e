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

``DIR`` may be new, empty, or a previous spaceslew run; anything else is refused, so
``--out .`` can never swap away a user's directory. A directory is spaceslew's own when
it passes :func:`check_own_directory`: its ``manifest.json`` is a spaceslew manifest (a
JSON object whose ``files`` maps every name to its byte count and a 64-hex SHA-256, and
whose ``kind`` is ``"run"`` or ``"campaign"``), and every file in the directory is listed
there with that size and SHA-256. A name is never trusted alone: a user's own
``manifest.json`` is not one, a file added after the run is not listed, an edited one no
longer hashes the same. A run directory and a campaign directory (``kind``) are never
mistaken for each other. Paths are resolved first (``--out .``, a symlink): one lock per
directory, however it is named.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import hashlib
import json
import os
import re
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
    "check_own_directory",
    "file_entry",
    "is_temporary_name",
    "read_manifest",
    "resolve_out",
    "save_manifest",
    "lock_path",
    "output_lock",
    "run_directory",
    "stray_temporaries",
]

#: The file written last into every run directory: ``{"files": {name: {"bytes", "sha256"}}}``.
MANIFEST_FILE = "manifest.json"

#: The kinds of directory spaceslew writes (``kind`` in the manifest).
KINDS = ("run", "campaign")
_AT_FDCWD = -100
_SHA256_HEX = re.compile(r"^[0-9a-f]{64}$")
#: A temporary of :func:`spaceslew.io.atomic.staged_file` or :func:`tempfile.mkdtemp`:
#: ``.<name>.<8 random characters>[suffix]``.
_TEMPORARY = re.compile(r"^\.[^/]+\.[a-z0-9_]{8}(\.[A-Za-z0-9]+)?$")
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
            manifest may be replaced only if it holds nothing else (a run written without
            a manifest).

    Yields:
        The staging directory to write every file into.

    Raises:
        OutputBusyError: another process holds ``out``'s lock.
        ParameterError: ``out`` cannot be written, or holds files spaceslew did not write.
    """
    out = resolve_out(out)
    with output_lock(out):
        _remove_strays(out)
        check_own_directory(out, "run", frozenset(replaceable))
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
    out = resolve_out(out)
    _make_parent(out)
    with _locked(out):
        yield


def resolve_out(out: str | Path) -> Path:
    """``out`` as an absolute path with every symlink and ``.``/``..`` resolved: the one
    name its lock and staging use, however the user spelt it."""
    try:
        resolved = Path(out).expanduser().resolve()
    except (OSError, RuntimeError) as exc:
        raise ParameterError(f"cannot resolve --out {str(out)!r}: {exc}") from None
    if resolved.name in ("", "..") or resolved == resolved.parent:
        raise ParameterError(f"--out {str(out)!r} is a filesystem root; give a directory in one")
    return resolved


def file_entry(path: Path) -> dict[str, object]:
    """A manifest entry: ``{"bytes": size, "sha256": hex digest}`` of file ``path``."""
    return {"bytes": path.stat().st_size, "sha256": _sha256(path)}


def write_manifest(directory: Path, kind: str = "run") -> Path:
    """Write ``directory/manifest.json``: the size and SHA-256 of every other file, by
    its path relative to ``directory`` (subdirectories included), and its ``kind``."""
    files = {
        path.relative_to(directory).as_posix(): file_entry(path)
        for path in sorted(directory.rglob("*"))
        if path.is_file() and path != directory / MANIFEST_FILE
    }
    manifest = directory / MANIFEST_FILE
    manifest.write_text(json.dumps({"kind": kind, "files": files}, indent=2) + "\n", "utf-8")
    return manifest


def save_manifest(directory: Path, kind: str, files: dict[str, dict[str, object]]) -> None:
    """Replace ``directory/manifest.json`` atomically with ``files`` (name -> entry)."""
    from spaceslew.io.atomic import staged_file

    document = {"kind": kind, "files": dict(sorted(files.items()))}
    with staged_file(directory / MANIFEST_FILE) as staged:
        staged.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")


def read_manifest(directory: Path) -> dict[str, object] | None:
    """``directory``'s manifest (``kind``, ``files``), None if it has no manifest.json.

    Raises:
        ParameterError: a manifest.json that is not a spaceslew manifest (named, and why).
    """
    path = directory / MANIFEST_FILE
    if not path.exists() and not path.is_symlink():
        return None
    where = f"{str(path)!r}"
    if path.is_symlink() or not path.is_file():
        raise ParameterError(f"{where} is not a regular file, so not a spaceslew manifest")
    if path.stat().st_size > MAX_MANIFEST_BYTES:
        raise ParameterError(f"{where} is over {MAX_MANIFEST_BYTES} bytes: not a manifest")
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ParameterError(f"{where} is corrupt (not JSON: {exc})") from None
    problem = _manifest_problem(document)
    if problem:
        raise ParameterError(f"{where} is not a spaceslew manifest ({problem})")
    return {"kind": document.get("kind", "run"), "files": document["files"]}


#: bytes, the largest manifest read (a campaign of a million chunks is ~150 MB).
MAX_MANIFEST_BYTES = 256 << 20


def _manifest_problem(document: object) -> str:
    if not isinstance(document, dict) or not isinstance(document.get("files"), dict):
        return "no 'files' table"
    if document.get("kind", "run") not in KINDS:
        return f"kind must be one of {list(KINDS)}, got {document.get('kind')!r}"
    for name, entry in document["files"].items():
        ok = isinstance(entry, dict) and isinstance(entry.get("bytes"), int)
        if not ok or not _SHA256_HEX.match(str(entry.get("sha256"))):
            return f"entry {name!r} has no bytes and sha256"
    return ""


def is_temporary_name(name: str) -> bool:
    """Whether ``name`` is that of a temporary spaceslew writes beside a file or directory
    (a killed write leaves it; the next writer removes it)."""
    return bool(_TEMPORARY.match(name))


def check_own_directory(
    out: Path, kind: str, replaceable: frozenset[str] = frozenset()
) -> dict[str, object] | None:
    """``out``'s manifest if ``out`` is a spaceslew directory of ``kind`` (module
    docstring), None if it does not exist or is empty; else ParameterError naming the
    first file that is not spaceslew's (or the kind it is). ``replaceable``: the names a
    run writes, for the message about a directory that has them but no manifest."""
    if not out.exists():
        return None
    if not out.is_dir():
        raise ParameterError(f"--out {str(out)!r} is a file; expected a directory")
    names = sorted(p.name for p in out.iterdir())
    if not names:
        return None
    manifest = read_manifest(out)
    if manifest is None:
        ours = set(names) <= replaceable
        why = (
            "files but no manifest.json"
            if ours
            else f"files spaceslew did not write (e.g. {names[0]!r})"
        )
        raise ParameterError(
            f"--out {str(out)!r} holds {why}; a {kind} replaces or finishes only a directory "
            "spaceslew wrote whole: give a new or empty one"
        )
    if manifest["kind"] != kind:
        raise ParameterError(
            f"--out {str(out)!r} is a {manifest['kind']} directory, not a {kind} directory: "
            f"a {kind} never replaces it; give another --out"
        )
    if kind == "run":
        _check_listed(out, manifest)
    return manifest


def _check_listed(out: Path, manifest: dict[str, object]) -> None:
    """Every file of ``out`` is in ``manifest`` with its size and SHA-256."""
    files = manifest["files"]
    assert isinstance(files, dict)
    for path in sorted(out.rglob("*")):
        name = path.relative_to(out).as_posix()
        if path.is_dir() or name == MANIFEST_FILE:
            continue
        entry = files.get(name)
        if entry is None or not path.is_file() or file_entry(path) != entry:
            why = "not listed in" if entry is None else "changed since it was written to"
            raise ParameterError(
                f"--out {str(out)!r} holds {name!r}, {why} its {MANIFEST_FILE}: a file "
                "spaceslew did not write, so the directory is not replaced; give another --out"
            )


def check_manifest(directory: Path, name: str) -> None:
    """Raise ParameterError unless ``directory/name`` matches the directory's manifest.

    A directory without a manifest (a run written without one) passes.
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
