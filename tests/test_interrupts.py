"""Killing a command loses nothing: after a SIGKILL at a random moment its output folder is
either complete and valid or absent, what a killed command leaves beside it is only
``.NAME.*.partial`` staging folders, and running the same command again completes and
removes them.

For ``uavform run`` (point-mass, 10 s of flight, with figures) and ``uavform compare``:
each trial starts the command (``--force``, so a trial also replaces the previous trial's
output) and kills it after a seeded random delay of 0.2 s up to most of the command's
duration on this machine (5 s, 8 s); then the command runs to the end, and the output each
trial left must equal that one (for ``compare``, which draws no figure with --no-plots, the
delays go up to most of the duration of one complete run measured first). The ``run`` trials
start over a finished output, so they also check that --force keeps the old output whole until a finished one replaces it. Five trials for
``run`` and two for ``compare`` (a slower command) by default, N of each with
``UAVFORM_INTERRUPT_TRIALS=N``. (``uavform batch`` is killed and resumed in test_batch.py.)
A staging folder that a running command holds is never taken for a stale one, and Ctrl-C
cleans up after itself.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import paper_dict, write_yaml

TRIALS = os.environ.get("UAVFORM_INTERRUPT_TRIALS")
RUN_FILES = ["history.npz", "metrics.json", "scenario.yaml"]


def start(args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "uavform.cli", *map(str, args)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def run_to_end(args) -> None:
    proc = start(args)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err


def files_of(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def run_folders(out: Path) -> list[Path]:
    return sorted(p.parent for p in out.rglob("metrics.json"))


def histories(out: Path) -> dict[str, dict]:
    loaded = {}
    for run in run_folders(out):
        with np.load(run / "history.npz") as data:
            loaded[str(run.relative_to(out))] = {k: data[k] for k in data.files}
    return loaded


def assert_complete(out: Path, reference: Path) -> None:
    """Every file of the reference output, every run folder readable, the histories equal."""
    assert files_of(out) == files_of(reference)
    assert run_folders(out)
    for run in run_folders(out):
        metrics = json.loads((run / "metrics.json").read_text())
        with np.load(run / "history.npz") as data:
            assert data["t"][-1] == metrics["end_time_s"]
    want = histories(reference)
    for run, hist in histories(out).items():
        for key, value in hist.items():
            np.testing.assert_array_equal(value, want[run][key], err_msg=f"{run}: {key}")


def leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


def kill_trials(tmp_path: Path, command: list, required: list[str], max_delay_s: float, default_trials: int,
                seed: int, complete_first: bool) -> None:
    """The killed trials, then the run to the end, which is the reference the output left by
    each trial is held to (outcomes printed, see -s). With ``complete_first`` the trials
    start over a finished output."""
    out = tmp_path / "out"
    if complete_first:
        run_to_end([*command, "--out", out])
    if max_delay_s is None:  # most of the command's own duration, observed on this machine
        started = time.perf_counter()
        run_to_end([*command, "--out", tmp_path / "timed"])
        max_delay_s = 0.9 * (time.perf_counter() - started)
        shutil.rmtree(tmp_path / "timed")
    rng = random.Random(seed)
    outcomes, snapshots = [], []
    for k in range(int(TRIALS or default_trials)):
        proc = start([*command, "--out", out, "--force"])
        delay = rng.uniform(0.2, max_delay_s)
        try:
            proc.wait(timeout=delay)
            finished = True
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            finished = False
        if out.exists():
            snapshots.append(shutil.copytree(out, tmp_path / f"trial{k}"))
        stray = leftovers(out)
        assert all(name.endswith(".partial") and (out.parent / name).is_dir() for name in stray), stray
        # a later command removes a killed one's staging: at most the last trial's is left (its
        # staging folder and, killed amid a --force replacement, the one holding the old output)
        assert len(stray) <= 2, stray
        outcomes.append(f"{'finished' if finished else f'killed at {delay:.1f} s'}: "
                        f"{'complete' if out.exists() else 'absent'}, {len(stray)} staging folder(s)")
    run_to_end([*command, "--out", out, "--force"])
    assert leftovers(out) == []  # the stale staging folders are gone
    for name in required:
        assert any(f == name or f.startswith(name + "/") for f in files_of(out)), name
    for snapshot in snapshots:
        assert_complete(snapshot, out)
    print(f"\n{command[0]}:", "; ".join(outcomes))
    assert any(o.startswith("killed") for o in outcomes)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    data = paper_dict("paper_a")
    data["timing"]["duration_s"] = 10.0
    return write_yaml(tmp_path_factory.mktemp("interrupts") / "paper_a_10s.yaml", data)


def test_killed_run_leaves_a_complete_run_or_none(scenario, tmp_path):
    kill_trials(tmp_path, ["run", scenario, "--model", "point-mass"], RUN_FILES + ["plots"],
                max_delay_s=5.0, default_trials=5, seed=1, complete_first=True)


def test_killed_compare_leaves_a_complete_comparison_or_none(scenario, tmp_path):
    levels = ["double-integrator", "point-mass"]
    required = [f"{lvl}/{f}" for lvl in levels for f in RUN_FILES] + ["report.md", "comparison.csv"]
    kill_trials(tmp_path, ["compare", scenario, "--levels", *levels, "--no-plots"], required,
                max_delay_s=None, default_trials=2, seed=2, complete_first=False)


def test_staging_of_a_live_command_is_kept(tmp_path):
    """Only unlocked staging folders are stale: one a running command holds stays."""
    from uavform.sim import atomic

    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; from uavform.sim import atomic; "
         "folder, lock = atomic._locked_folder(Path(sys.argv[1]), 'out'); print(folder.name, flush=True); "
         "time.sleep(60)", str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        live = holder.stdout.readline().strip()
        (tmp_path / ".out.deadbeef.partial").mkdir()  # a killed command's
        (tmp_path / ".other.deadbeef.partial").mkdir()  # another output's
        atomic.remove_stale_staging(tmp_path / "out")
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live, ".other.deadbeef.partial"])
    finally:
        holder.kill()
        holder.wait()
    atomic.remove_stale_staging(tmp_path / "out")  # its holder is gone: now it is stale
    assert [p.name for p in tmp_path.iterdir()] == [".other.deadbeef.partial"]


def test_ctrl_c_while_writing_cleans_up_and_says_so(scenario, tmp_path):
    """SIGINT (Ctrl-C) while the run is being written: exit 130, one line, nothing left."""
    out = tmp_path / "out"
    proc = start(["run", scenario, "--model", "point-mass", "--out", out])
    try:
        while not leftovers(out):  # the figures are being drawn into the staging folder
            assert proc.poll() is None, proc.stderr.read()
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert err.strip().splitlines() == ["uavform: interrupted"]
    assert list(tmp_path.iterdir()) == []
