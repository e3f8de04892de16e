"""Ctrl-C on a running batch: how long it takes to stop, and what it keeps.

    python benchmarks/interrupt_batch.py [--study scenarios/studies/dispersion_mc_a.yaml]
        [--workers 2] [--after 20] [--signal INT|TERM] [--executor local|dask] [--out DIR]

Starts ``uavform batch STUDY --workers N`` in a session of its own, waits until ``--after``
runs/<id>.json files exist, sends the signal to the whole process group (what a Ctrl-C at a
terminal does; ``--signal TERM`` sends SIGTERM to the batch alone, as ``kill PID`` does) and
reports: the exit code, the seconds from the signal to the exit, the lines on stderr, the
runs finished when the signal was sent and the runs kept, how many rows results.csv holds,
and which of the batch's processes were still alive after it exited (with a LocalCluster,
multiprocessing's resource tracker, which runs nothing, may still be leaving). The output
folder is removed first (default: a temporary folder).
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                text = (entry / "stat").read_text()
            except OSError:
                continue
            if int(text[text.rindex(")") + 2:].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return text[text.rindex(")") + 2] not in "ZX"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--study", default="scenarios/studies/dispersion_mc_a.yaml")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--after", type=int, default=20, help="runs finished before the signal")
    p.add_argument("--signal", choices=("INT", "TERM"), default="INT")
    p.add_argument("--executor", choices=("local", "dask"), default="local")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="interrupt_batch.")) / "batch"
    shutil.rmtree(out, ignore_errors=True)
    runs = out / "runs"

    proc = subprocess.Popen([sys.executable, "-m", "uavform.cli", "batch", args.study, "--out", str(out),
                             "--workers", str(args.workers), "--executor", args.executor],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while not (runs.is_dir() and len(list(runs.glob("*.json"))) >= args.after):
        if proc.poll() is not None:
            print(f"the batch ended (exit {proc.returncode}) before {args.after} runs: {proc.stderr.read()}")
            return 1
        time.sleep(0.01)
    children = _children(proc.pid)
    commands = {}
    for pid in children:
        try:
            commands[pid] = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            pass
    finished = len(list(runs.glob("*.json")))
    sent = time.monotonic()
    if args.signal == "INT":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate()
    took = time.monotonic() - sent
    alive = [c for c in children if _alive(c)]
    kept = len(list(runs.glob("*.json")))
    rows = 0
    if (out / "results.csv").is_file():
        with open(out / "results.csv", newline="") as fh:
            rows = sum(1 for _ in csv.DictReader(fh))
    lines = err.strip().splitlines()
    print(f"SIG{args.signal} after {finished} runs: exit {proc.returncode} {took:.2f} s after the signal; "
          f"{len(lines)} stderr line(s); runs kept {kept} (finished at the signal {finished}); "
          f"results.csv rows {rows}; batch processes alive after the exit: {len(alive)} of {len(children)}")
    for pid in alive:
        print(f"  alive after the exit: {pid} {commands.get(pid, '')[:120]}")
    for line in lines[-3:]:
        print("  stderr:", line[:300])
    print(f"  folder: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
