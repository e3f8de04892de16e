"""Figures drawn in parallel across cores.

A figure is a job: a module-level function, its arguments and the path it writes. Each job
depends on its arguments only, so the files are the same whatever the order, the number of
workers or the machine. :class:`FigurePool` sends the jobs to worker processes (forked where
the platform allows, so they start with matplotlib already imported) and collects the paths in
submission order; with one worker, or one job, it draws in the calling process.

The workers ignore Ctrl-C: the command that owns them handles it, stops the pool and then
removes its staging folder, so no worker writes into a folder that is being removed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

WORKERS_ENV = "UAVFORM_FIGURE_WORKERS"


def default_workers() -> int:
    """The cores this process may use, or ``$UAVFORM_FIGURE_WORKERS`` when set."""
    if os.environ.get(WORKERS_ENV):
        return max(1, int(os.environ[WORKERS_ENV]))
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Done:
    """A finished result in the shape of a Future (the serial path)."""

    def __init__(self, value):
        self._value = value

    def result(self):
        """The job's return value (the path it wrote)."""
        return self._value


class FigurePool:
    """Draw figure jobs on ``workers`` processes; use as a context manager.

    ``submit(draw, *args)`` queues ``draw(*args)``; :meth:`results` returns, in submission
    order, what each job returned (the path it wrote).
    """

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else max(1, workers)
        self._executor: ProcessPoolExecutor | None = None
        self._futures: list = []

    def __enter__(self) -> "FigurePool":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._executor is not None:
            # on an error or Ctrl-C the queued jobs are dropped; the running ones finish first
            self._executor.shutdown(wait=True, cancel_futures=exc_type is not None)
            self._executor = None

    def _pool(self) -> ProcessPoolExecutor:
        if self._executor is None:
            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context("fork" if "fork" in methods else None)
            self._executor = ProcessPoolExecutor(self.workers, mp_context=context, initializer=_ignore_sigint)
        return self._executor

    def submit(self, draw, *args) -> Future | _Done:
        """Queue ``draw(*args)`` (drawn at once in this process when there is one worker)."""
        if self.workers == 1:
            future = _Done(draw(*args))
        else:
            future = self._pool().submit(draw, *args)
        self._futures.append(future)
        return future

    def results(self) -> list:
        """Every job's result, in submission order (re-raises a job's error)."""
        out = [f.result() for f in self._futures]
        self._futures = []
        return out


def draw_all(jobs, workers: int | None = None) -> list[Path]:
    """Draw ``jobs`` ((draw, *args) tuples) and return their results in order."""
    jobs = list(jobs)
    with FigurePool(1 if len(jobs) < 2 else workers) as pool:
        for draw, *args in jobs:
            pool.submit(draw, *args)
        return pool.results()
