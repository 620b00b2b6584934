"""Atomic file writes: a crash leaves the old file or none, never half a file.

A full disk (or quota, or a file system turned read-only) while writing is an
:class:`OutputError` naming the file and what to do, with no temporary file left behind. HDF5
files are built in memory and written by Python (:func:`atomic_hdf5`): HDF5's own writer can
crash the process on a full disk (a segmentation fault while it frees its objects).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
import uuid
from pathlib import Path
from typing import Iterator

from glovla.errors import UserError

#: errno values that mean "the output location cannot take this file", not a bug
_FULL = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
         errno.EROFS: "the file system is read-only", errno.EFBIG: "the file is too large for the file system"}


class OutputError(UserError, OSError):
    """An output file that could not be written for a reason of the location (full disk, quota,
    read-only file system); the message names the file and what to do."""


def _output_error(path: Path, exc: BaseException, parent: Path) -> OutputError | None:
    """The :class:`OutputError` for a failed write of ``path``, or None if the location is not at fault."""
    code = getattr(exc, "errno", None)
    reason = _FULL.get(code)
    if reason is None:
        if code is not None:  # an OSError for another reason: not the location's capacity
            return None
        try:  # writers that wrap the OSError (safetensors, HDF5): ask the file system
            st = os.statvfs(parent)
        except OSError:
            return None
        if st.f_blocks == 0 or st.f_bavail > 0:  # a file system without blocks (/proc) is not "full"
            return None
        reason = _FULL[errno.ENOSPC]
    return OutputError(f"cannot write {path}: {reason} (free some space there or write somewhere else; "
                       f"nothing was left behind)")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it over ``path``.

    The temporary file lives in the same directory, so the final :func:`os.replace` is atomic.
    On any exception the temporary file is removed and ``path`` is left untouched; a full disk
    (or quota, or read-only file system) is raised as :class:`OutputError`.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"output directory does not exist or is not a directory: {parent}")
    if not os.access(parent, os.W_OK):
        raise PermissionError(f"output directory is not writable: {parent}")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or ".tmp", dir=parent)
    except OSError as exc:
        raise (_output_error(path, exc, parent) or exc) from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    mode = 0o666 & ~umask  # mkstemp makes 0600; give the file the usual permissions
    os.chmod(tmp, mode)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, mode)  # again: a writer may have replaced the file (safetensors writes 0600)
        with open(tmp_path, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp_path, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        if isinstance(exc, OutputError) or not isinstance(exc, Exception):
            raise
        err = _output_error(path, exc, parent)
        if err is None:
            raise
        raise err from exc


def write_bytes_atomic(path: str | os.PathLike, data: bytes, suffix: str | None = None) -> None:
    """Write ``data`` to ``path`` atomically (fsync'ed)."""
    with atomic_path(path, suffix=suffix) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)


@contextlib.contextmanager
def atomic_hdf5(path: str | os.PathLike) -> Iterator:
    """An ``h5py.File`` open for writing that lands at ``path`` atomically when the block ends.

    The file is built in memory (HDF5's ``core`` driver without a backing store) and its image
    written by :func:`write_bytes_atomic`, so HDF5 itself never writes to the disk: on a full
    disk this raises :class:`OutputError` instead of crashing, and leaves no temporary file.
    Memory: about the size of the finished file, twice for a moment while it is written.
    """
    import h5py

    f = h5py.File(f"glovla-{uuid.uuid4().hex}.hdf5", "w", driver="core", backing_store=False)
    try:
        yield f
        f.flush()
        image = f.id.get_file_image()
    finally:
        f.close()
    write_bytes_atomic(path, image, suffix=".hdf5.tmp")


def write_json_atomic(path: str | os.PathLike, obj) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    with atomic_path(path, suffix=".json.tmp") as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")


class StoreLockedError(UserError, RuntimeError):
    """Another process holds the store's lock (two runs writing one output directory)."""


class JsonlStore:
    """An append-only JSON-lines file: one fsync'ed line per row, safe against crashes.

    - :meth:`append` ends a torn last line (a crash mid-write) before writing, so no row is glued
      to it and lost with it;
    - :meth:`load` ignores a torn last line, passes every other line through ``reader`` (which
      may upgrade or validate it and raises ``ValueError`` for a line it refuses) and lists the
      lines it could not read in :attr:`unreadable` as ``(line number, reason)``;
    - :meth:`locked` holds an exclusive advisory lock (``flock``, released if the process dies)
      for the duration of a run, so that two runs cannot write the same episodes twice.

    Args:
        path: the ``.jsonl`` file (its directory is created).
        reader: ``dict -> dict`` applied to each row on load (default: rows as parsed).
    """

    def __init__(self, path: str | os.PathLike, reader=None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.reader = reader
        self.unreadable: list[tuple[int, str]] = []

    def load(self) -> list[dict]:
        self.unreadable = []
        if not self.path.is_file():
            return []
        rows = []
        with open(self.path, encoding="utf-8", errors="replace") as fh:
            for i, line in enumerate(fh, start=1):
                if not line.endswith("\n") or not line.strip():
                    continue  # a torn last line, or a blank one
                try:
                    row = json.loads(line)
                except json.JSONDecodeError as exc:
                    self.unreadable.append((i, f"not JSON ({exc.msg})"))
                    continue
                try:
                    rows.append(self.reader(row) if self.reader else row)
                except ValueError as exc:
                    self.unreadable.append((i, str(exc)))
        return rows

    def append(self, row: dict) -> None:
        """Append one row (fsync'ed). A full disk raises :class:`OutputError`; the part of the line
        that made it to the disk is a torn line, which the next :meth:`append` ends and
        :meth:`load` skips."""
        line = json.dumps(row, sort_keys=True) + "\n"
        try:
            with open(self.path, "a+b") as fh:
                if fh.seek(0, os.SEEK_END) > 0:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        line = "\n" + line
                fh.write(line.encode("utf-8"))
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            err = _output_error(self.path, exc, self.path.parent)
            if err is None:
                raise
            raise err from None

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Hold ``.<name>.lock`` beside the file; raise :class:`StoreLockedError` if another process does."""
        with exclusive_lock(self.path.parent / f".{self.path.name}.lock", str(self.path)):
            yield


@contextlib.contextmanager
def exclusive_lock(lock: str | os.PathLike, subject: str) -> Iterator[None]:
    """Hold an exclusive advisory lock on ``lock`` (``flock``; the kernel releases it if the
    process dies, so a killed run never leaves a stale lock). ``lock`` is a lock file (created; it
    records the holder's pid for the message) or an existing directory (locked in place, nothing
    written into it). Raises :class:`StoreLockedError` naming ``subject`` when another process
    holds it."""
    import fcntl

    is_dir = Path(lock).is_dir()
    fd = os.open(lock, os.O_RDONLY) if is_dir else os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = "?" if is_dir else os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise StoreLockedError(f"{subject} is being written by another glovla process (pid {other}); "
                                   f"wait for it to finish or write to another directory") from None
        if not is_dir:
            with contextlib.suppress(OSError):  # the pid is for the message only (a full disk must not stop here)
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def remove_stale_temporaries(directory: str | os.PathLike, names) -> list[Path]:
    """Delete the temporary files that :func:`atomic_path` left for ``names`` in ``directory``.

    A writer killed with SIGKILL (or by power loss) between creating its temporary file and the
    rename cannot remove it; the finished file is untouched, so the temporary is pure debris.
    Call this only while holding the directory's lock (:func:`exclusive_lock`), so that no live
    writer's temporary is taken. Returns the paths removed.
    """
    directory = Path(directory)
    removed = []
    for name in names:
        for p in directory.glob(f".{name}.*"):
            if p.is_file() and not p.name.endswith(".lock"):
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
                    removed.append(p)
    return sorted(removed)


def missing_dirs(path: str | os.PathLike) -> tuple[list[Path], Path]:
    """The directories a ``mkdir -p path`` would create (deepest first), and the nearest existing one."""
    created, p = [], Path(path).absolute()
    while not p.exists() and p != p.parent:
        created.append(p)
        p = p.parent
    return created, p


@contextlib.contextmanager
def output_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Create ``path`` (and missing parents) for a job's outputs; if the job fails, remove the
    directories this call created, when they are still empty (no debris from a failed run)."""
    path = Path(path)
    created, _ = missing_dirs(path)
    path.mkdir(parents=True, exist_ok=True)
    try:
        yield path
    except BaseException:
        for d in created:  # deepest first
            try:
                d.rmdir()
            except OSError:  # not empty (a partial result worth keeping) or gone
                break
        raise
