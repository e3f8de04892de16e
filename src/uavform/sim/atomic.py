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
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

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
    write_text(path, json.dumps(obj, indent=2, allow_nan=True) + "\n")


def write_npz(path, arrays: dict) -> None:
    """Write ``arrays`` as a compressed npz to ``path`` atomically."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp.npz")
    os.fchmod(fd, FILE_MODE)
    os.close(fd)
    try:
        np.savez_compressed(tmp, **arrays)
        _fsync_replace(Path(tmp), path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
