"""Atomic file and folder writes: a reader sees a complete file or none, never half of one.

Files are written to a temporary sibling and renamed over the target (``os.replace`` is
atomic on POSIX). A run's output folder is built under a temporary name and renamed into
place when complete, so an interrupted command leaves no folder a later command could
mistake for a finished one.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import UavformError


class OutputError(UavformError):
    """An output folder cannot be written (exists without --force, or not writable)."""


def _fsync_replace(tmp: Path, target: Path) -> None:
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, target)


def write_bytes(path, data: bytes) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        _fsync_replace(Path(tmp), path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> None:
    write_bytes(path, text.encode())


def write_json(path, obj) -> None:
    write_text(path, json.dumps(obj, indent=2, allow_nan=True) + "\n")


def write_npz(path, arrays: dict) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp.npz")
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
    parent = path.resolve().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{parent}: cannot create the output folder's parent ({exc.strerror})") from None
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{parent}: output folder is not writable")
    return path


@contextmanager
def staged_folder(path, force: bool):
    """Yield a temporary folder beside ``path``; on success it replaces ``path`` atomically."""
    path = prepare_output(path, force)
    try:
        staging = Path(tempfile.mkdtemp(dir=path.resolve().parent, prefix=f".{path.name}.", suffix=".partial"))
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the output folder ({exc.strerror})") from None
    try:
        yield staging
        if path.exists():
            old = path.with_name(f".{path.name}.old-{os.getpid()}")
            os.replace(path, old)
            os.replace(staging, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
