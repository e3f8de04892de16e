"""A run's output folder: the resolved scenario, the time history, the metrics and plots.

    DIR/scenario.yaml   the scenario as resolved (every default filled in, readings included)
    DIR/history.npz     the time history at the guidance rate (arrays named as in simulation)
    DIR/metrics.json    the metrics, status and readings (see metrics.compute_metrics)
    DIR/plots/*.png     the paper's figures for this run
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from uavform.sim import atomic
from uavform.sim.metrics import compute_metrics
from uavform.sim.loop import RunResult, object_labels


def history_arrays(result: RunResult) -> dict:
    sc = result.scenario
    arrays = dict(result.history)
    arrays["uav_ids"] = np.array([u.id for u in sc.uavs])
    arrays["object_labels"] = np.array(object_labels(sc))
    arrays["level"] = np.array(result.level)
    return arrays


def write_run_files(result: RunResult, folder: Path, plots: bool = True) -> dict:
    """Write a run into an existing (staging) folder; returns the metrics."""
    folder = Path(folder)
    metrics = compute_metrics(result)
    atomic.write_text(folder / "scenario.yaml", yaml.safe_dump(result.scenario.to_dict(), sort_keys=False))
    atomic.write_npz(folder / "history.npz", history_arrays(result))
    if plots and len(result.history["t"]) > 1:
        from uavform.reporting.figures import plot_run
        (folder / "plots").mkdir(exist_ok=True)
        plot_run(result.scenario, result.history, metrics, folder / "plots")
    atomic.write_json(folder / "metrics.json", metrics)
    return metrics


def write_run(result: RunResult, out_dir, plots: bool = True, force: bool = False) -> dict:
    with atomic.staged_folder(out_dir, force) as staging:
        return write_run_files(result, staging, plots)


def load_history(run_dir) -> dict[str, np.ndarray]:
    with np.load(Path(run_dir) / "history.npz") as data:
        return {k: data[k] for k in data.files}


def load_metrics(run_dir) -> dict:
    return json.loads((Path(run_dir) / "metrics.json").read_text())
