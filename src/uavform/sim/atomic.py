"""Atomic file and folder writes: a reader sees a complete file or none, never half of one.

Files are written to a temporary sibling and renamed over the target (``os.replace`` is
atomic on POSIX). A run's output folder is built under a temporary name and renamed into
place when complete, so an interrupted command leaves no folder a later command could
mistake for a finished one. A staging folder is locked (``flock``) by the process building
it; a killed process leaves its ``.NAME.*.partial`` folder behind unlocked, and the next
command writing NAME removes it.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import sys
import tempfile
from concurrent.futures import wait
from contextlib import contextmanager
from pathlib import Path

from uavform.errors import UavformError


class OutputError(UavformError):
    """An output folder cannot be written (exists without --force, or not writable)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp/mkdtemp create 0600/0700; outputs get the modes an ordinary open()/mkdir() gives
_UMASK = _umask()
FILE_MODE = 0o666 & ~_UMASK
FOLDER_MODE = 0o777 & ~_UMASK


def _fsync_replace(tmp: Path, target: Path) -> None:
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, target)


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (a temporary file renamed into place)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        _fsync_replace(Path(tmp), path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, UTF-8."""
    write_bytes(path, text.encode())


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    write_text(path, json_text(obj))


# the slices a batch of files is flushed in (write_many): concurrent flushes share the file
# system's journal commits, one file's flush after the other waits for a commit each
FLUSH_SLICES = 16


def write_many(files, executor=None) -> None:
    """Write each ``(path, data)`` of ``files`` atomically, as :func:`write_bytes` does, each
    flushed to disk before it is renamed into place (once there, it is whole and on disk).
    All are written first, their write-back started, then flushed in up to
    :data:`FLUSH_SLICES` slices at once in the threads of ``executor`` (one after the other
    without one), then renamed: flushed so, a file costs about a third of the CPU that a
    file written and flushed alone does, and its flush's wait is shared.
    On an error or an interruption the temporary files not renamed yet are removed; the
    ones renamed stay."""
    staged = []  # [fd (None once closed), temporary path, target]
    futures = []
    renamed = 0
    try:
        for path, data in files:
            path = Path(path)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            staged.append([fd, tmp, path])
            os.fchmod(fd, FILE_MODE)
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            if _START_WRITEBACK is not None:  # (Linux: the page cache starts writing it out)
                os.posix_fadvise(fd, 0, 0, _START_WRITEBACK)
        fds = [entry[0] for entry in staged]
        if executor is None or len(fds) == 1:
            _fsync_each(fds)
        else:
            k = min(FLUSH_SLICES, len(fds))
            try:
                futures = [executor.submit(_fsync_each, fds[j::k]) for j in range(k)]
            finally:
                wait(futures)
            for future in futures:
                future.result()
        for entry in staged:
            os.close(entry[0])
            entry[0] = None
        for _, tmp, path in staged:
            os.replace(tmp, path)
            renamed += 1
    except BaseException:
        wait(futures)  # (interrupted while they flush: no file is closed under them)
        for fd, tmp, _ in staged[renamed:]:
            if fd is not None:
                os.close(fd)
            Path(tmp).unlink(missing_ok=True)
        raise


# POSIX_FADV_DONTNEED on a file being written starts its write-back (Linux; the dirty pages
# stay cached): the flushes that follow find the data on its way
_START_WRITEBACK = getattr(os, "POSIX_FADV_DONTNEED", None) if sys.platform.startswith("linux") else None


def _fsync_each(fds: list[int]) -> None:
    for fd in fds:
        os.fsync(fd)


# json.dumps(indent=2) encodes in Python; the C encoder has no indent, but its separators can
# lay out a container whose items are all scalars as indent=2 does at a given depth (each item
# on a line of its own, indented): one encoder per depth
_FLAT_ENCODERS: dict = {}
_PLAIN = frozenset((str, int, float, bool, type(None)))
_encode_str = json.encoder.encode_basestring_ascii


class _Unusual(Exception):
    """What json_text leaves to json.dumps: a non-str key beside containers, a cycle."""


def _flat_encoder(depth: int):
    encode = _FLAT_ENCODERS.get(depth)
    if encode is None:
        separator = ",\n" + "  " * (depth + 1)
        encode = _FLAT_ENCODERS.setdefault(depth, json.JSONEncoder(separators=(separator, ": ")).encode)
    return encode


def json_text(obj) -> str:
    """What :func:`write_json` writes: ``json.dumps(obj, indent=2, allow_nan=True)`` and a
    newline, the same text, formed by json's C encoder (with an indent json.dumps encodes in
    Python: ~2x the time on a batch run's record, ~130 metrics in one flat dict)."""
    try:
        return _indented(obj, 0, set()) + "\n"
    except _Unusual:
        return json.dumps(obj, indent=2, allow_nan=True) + "\n"


def _indented(obj, depth: int, path: set) -> str:
    if type(obj) is str:
        return _encode_str(obj)
    if isinstance(obj, dict):
        values = obj.values()
    elif isinstance(obj, (list, tuple)):
        values = obj
    else:  # a scalar (a float or int subclass as its base), or what json.dumps refuses, as it does
        return _flat_encoder(0)(obj)
    if not obj:
        return "{}" if isinstance(obj, dict) else "[]"
    if set(map(type, values)) <= _PLAIN:  # every item a scalar: the C encoder lays them out
        text = _flat_encoder(depth)(obj)
        return text[0] + "\n" + "  " * (depth + 1) + text[1:-1] + "\n" + "  " * depth + text[-1]
    if id(obj) in path:  # a cycle: json.dumps says so
        raise _Unusual
    path.add(id(obj))
    inner = "\n" + "  " * (depth + 1)
    if isinstance(obj, dict):
        if not all(type(k) is str for k in obj):
            raise _Unusual
        body = ("," + inner).join([_encode_str(k) + ": " + _indented(v, depth + 1, path) for k, v in obj.items()])
        text = "{" + inner + body + "\n" + "  " * depth + "}"
    else:
        body = ("," + inner).join([_indented(v, depth + 1, path) for v in obj])
        text = "[" + inner + body + "\n" + "  " * depth + "]"
    path.discard(id(obj))
    return text


def prepare_output(path, force: bool) -> Path:
    """Check that ``path`` may be (re)written: refuse an existing one unless ``force``."""
    path = Path(path)
    if path.exists() and not force:
        raise OutputError(f"{path}: output folder exists (use --force to replace it)")
    if path.exists() and Path.cwd().resolve().is_relative_to(path.resolve()):
        raise OutputError(f"{path}: refusing to replace the current folder or one that holds it")
    parent = path.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        blocker = next((p for p in (parent, *parent.parents) if p.exists() and not p.is_dir()), None)
        why = f"{blocker} is a file, not a folder" if blocker else exc.strerror
        raise OutputError(f"{path}: cannot create the output folder ({why})") from None
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{parent}: output folder is not writable")
    return path


def _locked_folder(parent: Path, name: str) -> tuple[Path, int | None]:
    """A new staging folder ``.NAME.XXXXXXXX.partial`` in ``parent``, locked by this process."""
    folder = Path(tempfile.mkdtemp(dir=parent, prefix=f".{name}.", suffix=".partial"))
    os.chmod(folder, FOLDER_MODE)
    return folder, _try_lock(folder)


def _try_lock(folder: Path) -> int | None:
    """An fd holding an exclusive lock on ``folder``, or None if another process holds it
    (or the file system cannot lock). The lock dies with the process that holds it."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def _unlock(fd: int | None) -> None:
    if fd is not None:
        os.close(fd)


def remove_stale_staging(path) -> None:
    """Remove the staging folders of ``path`` left by killed processes (unlocked ones);
    a folder another live process is building stays."""
    path = Path(path)
    pattern = re.compile(rf"\.{re.escape(path.name)}\.[^.]+\.partial")
    try:
        entries = [e for e in path.resolve().parent.iterdir() if pattern.fullmatch(e.name)]
    except OSError:
        return
    for entry in entries:
        if entry.is_symlink() or not entry.is_dir():
            continue
        fd = _try_lock(entry)
        if fd is not None:
            try:
                shutil.rmtree(entry, ignore_errors=True)
            finally:
                _unlock(fd)


@contextmanager
def staged_folder(path, force: bool):
    """Yield a temporary folder beside ``path``; on success it replaces ``path`` atomically."""
    path = prepare_output(path, force)
    parent = path.resolve().parent
    remove_stale_staging(path)
    try:
        staging, lock = _locked_folder(parent, path.name)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the output folder ({exc.strerror})") from None
    except BaseException:  # Ctrl-C inside mkdtemp: a folder whose name never reached us
        remove_stale_staging(path)
        raise
    try:
        yield staging
        if path.exists():
            # the old output goes into a locked folder of its own, so a kill between the two
            # renames leaves a stale staging folder (removed next time), not a stray copy
            trash, trash_lock = _locked_folder(parent, path.name)
            try:
                os.replace(path, trash / path.name)
                try:
                    os.replace(staging, path)
                except BaseException:
                    os.replace(trash / path.name, path)
                    raise
                shutil.rmtree(trash, ignore_errors=True)
            finally:
                _unlock(trash_lock)
        else:
            os.replace(staging, path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        _unlock(lock)
