"""Helpers for the tests that stop commands: start the command line as a process, act when
an event is observed (a file appears, a line is printed), freeze a process group so that
what it has done is known at the moment a signal is sent, and check that the processes a
command started are gone. Nothing here waits a time chosen in advance: the loops poll an
observable condition and end when it holds or the process ends."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

POLL_S = 0.005  # how often a condition is looked at (not how long anything is given)


def start(args, **popen) -> subprocess.Popen:
    """``python -m uavform.cli ARGS`` in a session of its own (its group is its pid), so a
    signal can go to the whole group, as a Ctrl-C at a terminal does."""
    popen = {"stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE, "text": True, **popen}
    return subprocess.Popen([sys.executable, "-m", "uavform.cli", *map(str, args)], start_new_session=True,
                            **popen)


def wait_until(condition, proc: subprocess.Popen | None = None, what: str = "the condition"):
    """Poll ``condition()`` until it returns something true, and return that. Fails if
    ``proc`` ends first (with its stderr, when it was piped)."""
    while True:
        value = condition()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            err = proc.stderr.read() if proc.stderr else ""
            raise AssertionError(f"the command ended (exit {proc.returncode}) before {what}: {err}")
        time.sleep(POLL_S)


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()  # the fields after "(comm)": state, ppid, ...


def state(pid: int) -> str | None:
    fields = _stat(pid)
    return fields[0] if fields else None


def identity(pid: int) -> tuple[int, str] | None:
    """(pid, start time): a pid the system reuses later is another process."""
    fields = _stat(pid)
    return (pid, fields[19]) if fields else None


def descendants(pid: int) -> list[tuple[int, str]]:
    """Every live descendant of ``pid``, read from /proc (no psutil)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat(int(entry.name))
            if fields:
                parents.setdefault(int(fields[1]), []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            ident = identity(child)
            if ident:
                found.append(ident)
                todo.append(child)
    return found


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def is_gone(ident: tuple[int, str]) -> bool:
    """The process has exited (a zombie waiting for its exit status to be read has)."""
    pid, started = ident
    fields = _stat(pid)
    return fields is None or fields[19] != started or fields[0] in ("Z", "X")


def freeze(proc: subprocess.Popen) -> None:
    """Stop the whole process group and return once its leader is stopped: from then on
    nothing it does changes what the test observes."""
    os.killpg(proc.pid, signal.SIGSTOP)
    wait_until(lambda: state(proc.pid) in ("T", "t", "Z", None), what="the process stopped")


def thaw(proc: subprocess.Popen) -> None:
    os.killpg(proc.pid, signal.SIGCONT)


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the command's process group, unless it has ended (and been reaped: its id
    may then belong to another group)."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    if any(pipe is not None and not pipe.closed for pipe in (proc.stdin, proc.stdout, proc.stderr)):
        proc.communicate()  # drains what is left in its pipes and reaps it
    else:  # no pipes, or already read to the end by the caller
        proc.wait()


def signal_frozen(proc: subprocess.Popen, signum: int, group: bool) -> None:
    """Send ``signum`` to a frozen command (to its group, as a terminal's Ctrl-C does, or to
    the command alone, as ``kill`` does), then let it run: it receives the signal at once."""
    if group:
        os.killpg(proc.pid, signum)
    else:
        os.kill(proc.pid, signum)
    thaw(proc)


def staging_folders(out: Path) -> list[Path]:
    """The ``.OUT.*.partial`` folders a command builds ``out`` in."""
    if not out.parent.is_dir():
        return []
    return sorted(p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.") and p.is_dir())


def written_files(folder: Path) -> list[str]:
    """The finished files under ``folder`` (not the temporary siblings atomic writes use)."""
    try:
        return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                      if p.is_file() and not p.name.startswith("."))
    except OSError:  # the folder was renamed or removed while it was read
        return []


def staged_files(out: Path) -> int:
    """How many finished files the staging folders of ``out`` hold now."""
    return sum(len(written_files(f)) for f in staging_folders(out))


def run_files(out: Path) -> set[str]:
    """The run ids a batch in ``out`` has finished (each has its runs/<id>.json)."""
    return {p.stem for p in (out / "runs").glob("*.json")} if (out / "runs").is_dir() else set()
