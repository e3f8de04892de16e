"""The main job's speed: ``uavform compare scenarios/paper_b.yaml`` with every figure, against
the whole-process time of ``uavform run scenarios/paper_b.yaml --model jsbsim --no-plots``.

    python benchmarks/compare_speed.py [--repeat 5] [--scenario scenarios/paper_b.yaml] [--against DIR]

Whole-process wall and CPU times (the children's user + system time, so the figure workers
count) of each command, interleaved so that both see the same machine load; medians and the
spread over ``--repeat`` rounds; then the ratio of the medians, the target being at most 6.
``compare --no-plots`` and ``compare --no-run-plots`` are measured too, to show where the
time goes. ``--against DIR`` adds ``compare`` and ``compare --no-plots`` of another checkout
(its ``src/`` first on the path, run from DIR: e.g. ``git worktree add /tmp/before COMMIT``),
interleaved with the rest, for a before/after under the same load. Prints a Markdown table.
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


def timed(cmd: list[str], cwd: Path = ROOT, env: dict | None = None) -> tuple[float, float]:
    """(wall, CPU of the children) of one run of ``cmd``, in seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=cwd, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def commands(scenario: Path, out: Path, against: Path | None = None) -> dict[str, tuple]:
    """The measured commands by name: (argv, working directory, environment)."""
    run = [*UAVFORM, "run", str(scenario), "--model", "jsbsim", "--no-plots", "--force", "--out", str(out / "run")]
    compare = [*UAVFORM, "compare", str(scenario), "--force", "--out", str(out / "compare")]
    cmds = {"run jsbsim --no-plots": (run, ROOT, None),
            "compare (every figure)": (compare, ROOT, None),
            "compare --no-run-plots": ([*compare, "--no-run-plots"], ROOT, None),
            "compare --no-plots": ([*compare, "--no-plots"], ROOT, None)}
    if against is not None:
        env = {**os.environ, "PYTHONPATH": str(against / "src")}
        other = [*UAVFORM, "compare", str(scenario), "--force", "--out", str(out / "against")]
        cmds[f"compare (every figure), {against}"] = (other, against, env)
        cmds[f"compare --no-plots, {against}"] = ([*other, "--no-plots"], against, env)
    return cmds


def measure(scenario: Path, repeat: int, against: Path | None = None) -> dict[str, list[tuple[float, float]]]:
    """Interleaved rounds of every command: name -> [(wall, cpu)] per round."""
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(scenario, Path(tmp), against)
        for cmd in cmds.values():  # warm the file cache and the bytecode once
            timed(*cmd)
        samples: dict[str, list] = {name: [] for name in cmds}
        for _ in range(repeat):
            for name, cmd in cmds.items():
                samples[name].append(timed(*cmd))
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
    parser.add_argument("--against", type=Path, default=None, help="another checkout to measure alongside")
    args = parser.parse_args()
    against = args.against.resolve() if args.against else None
    print(markdown(measure(args.scenario.resolve(), args.repeat, against), args.scenario.resolve(), args.repeat))


if __name__ == "__main__":
    main()
