"""Keep the report of a large refine study without its full table: from the batch folder
SRC (flown and reported there: ``uavform batch STUDY --out SRC && uavform report SRC``) copy
into DST the report (``report.md``, ``report/``), ``summary.json``, ``refine.json`` and the
refine batch's tables (``refine/``), and write

- ``results_worst.csv``: the full rows of the runs flown again (``refine.json``'s pairs), in
  the order of the refine table;
- ``results_reduced.csv.gz``: every run's row, reduced to the columns a reader of the
  dispersion needs (index, seed and sample, inputs, status, clearances and separations, the
  escape bound of each obstacle's encounter, the formation errors), numbers to 4 significant
  digits (centimetres on a clearance of metres: the worst runs' full rows are the file above).

    python scripts/keep_refine_report.py runs/refine_paper_b reports/refine_paper_b
"""

from __future__ import annotations

import csv
import gzip
import json
import re
import shutil
import sys
from pathlib import Path

# the columns kept for every run (those of them the table has), in this order
REDUCED = [
    r"index", r"seed", r"param\.sample", r"input\..*", r"status", r"end_time_s",
    r"min_obstacle_distance_m", r"min_separation_m", r"formation_error_final_m", r"tracking_error_final_m",
    r"formation_settle_time_s",
    r"obstacle_distances_m\[\d+\]\.(clearance_m|uav|time_s|escape_bound_clearance_m|escape_bound_manoeuvre)",
]
COPIED = ["report.md", "summary.json", "refine.json"]
REFINE_TABLES = ["results.csv", "summary.json", "study.json", "timings.csv"]


def _short(text: str) -> str:
    """A float to 4 significant digits (a reduced table, ~0.3 MB for 10,000 runs); the rest as is."""
    if "." not in text and "e" not in text:
        return text
    try:
        return f"{float(text):.4g}"
    except ValueError:
        return text


def main(src: Path, dst: Path) -> None:
    dst.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        shutil.copy2(src / name, dst / name)
    if (dst / "report").exists():
        shutil.rmtree(dst / "report")
    shutil.copytree(src / "report", dst / "report")
    (dst / "refine").mkdir(exist_ok=True)
    for name in REFINE_TABLES:
        if (src / "refine" / name).is_file():
            shutil.copy2(src / "refine" / name, dst / "refine" / name)
    refined = [pair["run_id"] for pair in json.loads((src / "refine.json").read_text())["pairs"]]
    with open(src / "results.csv", newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        rows = list(reader)
    keep = [c for pattern in REDUCED for c in header if re.fullmatch(pattern, c)]
    keep = list(dict.fromkeys(keep))
    by_id = {row["run_id"]: row for row in rows}
    with open(dst / "results_worst.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, header)
        writer.writeheader()
        writer.writerows(by_id[r] for r in refined)
    with gzip.open(dst / "results_reduced.csv.gz", "wt", newline="") as f:
        writer = csv.DictWriter(f, keep, extrasaction="ignore")
        writer.writeheader()
        writer.writerows({c: _short(row[c]) for c in keep} for row in rows)
    print(f"{dst}: {len(rows)} runs, {len(keep)} of {len(header)} columns kept; {len(refined)} worst rows in full")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python scripts/keep_refine_report.py SRC_BATCH_FOLDER DST_REPORT_FOLDER")
    main(Path(sys.argv[1]), Path(sys.argv[2]))
