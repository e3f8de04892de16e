"""The main job's speed: ``uavform compare scenarios/paper_b.yaml`` with every figure, against
the whole-process time of ``uavform run scenarios/paper_b.yaml --model jsbsim --no-plots``.

    python benchmarks/compare_speed.py [--repeat 5] [--scenario scenarios/paper_b.yaml]

Whole-process wall and CPU times (the children's user + system time, so the figure workers
count) of each command, interleaved so that both see the same machine load; medians and the
spread over ``--repeat`` rounds; then the ratio of the medians, the target being at most 6.
``compare --no-plots`` and ``compare --no-run-plots`` are measured too, to show where the
time goes. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
UAVFORM = [sys.executable, "-m", "uavform.cli"]
TARGET_RATIO = 6.0


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall, CPU of the children) of one run of ``cmd``, in seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def commands(scenario: Path, out: Path) -> dict[str, list[str]]:
    """The measured commands by name."""
    run = [*UAVFORM, "run", str(scenario), "--model", "jsbsim", "--no-plots", "--force", "--out", str(out / "run")]
    compare = [*UAVFORM, "compare", str(scenario), "--force", "--out", str(out / "compare")]
    return {"run jsbsim --no-plots": run,
            "compare (every figure)": compare,
            "compare --no-run-plots": [*compare, "--no-run-plots"],
            "compare --no-plots": [*compare, "--no-plots"]}


def measure(scenario: Path, repeat: int) -> dict[str, list[tuple[float, float]]]:
    """Interleaved rounds of every command: name -> [(wall, cpu)] per round."""
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(scenario, Path(tmp))
        for cmd in cmds.values():  # warm the file cache and the bytecode once
            timed(cmd)
        samples: dict[str, list] = {name: [] for name in cmds}
        for _ in range(repeat):
            for name, cmd in cmds.items():
                samples[name].append(timed(cmd))
    return samples


def markdown(samples: dict, scenario: Path, repeat: int) -> str:
    """The result table and the ratio to the target."""
    def med(name, k):
        return statistics.median(s[k] for s in samples[name])

    lines = [f"`{scenario.relative_to(ROOT) if scenario.is_relative_to(ROOT) else scenario}`, "
             f"{repeat} interleaved rounds, {os.cpu_count()} cores:\n",
             "| command | wall median [s] | wall min–max [s] | CPU median [s] |", "|---|---|---|---|"]
    for name, s in samples.items():
        walls = [w for w, _ in s]
        lines.append(f"| {name} | {med(name, 0):.2f} | {min(walls):.2f}–{max(walls):.2f} | {med(name, 1):.2f} |")
    ratio = med("compare (every figure)", 0) / med("run jsbsim --no-plots", 0)
    lines.append(f"\ncompare with every figure / run --no-plots: **{ratio:.1f}×** (target ≤ {TARGET_RATIO:g}×)\n")
    return "\n".join(lines)


def main() -> None:
    """Measure and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "paper_b.yaml")
    args = parser.parse_args()
    print(markdown(measure(args.scenario.resolve(), args.repeat), args.scenario.resolve(), args.repeat))


if __name__ == "__main__":
    main()
