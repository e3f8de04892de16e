"""Keep the report of a large refine study without its full table: from the batch folder
SRC (flown and reported there: ``uavform batch STUDY --out SRC && uavform report SRC``) copy
into DST the report (``report.md``, ``report/``), ``summary.json``, ``refine.json`` and the
refine batch's tables (``refine/``), and write

- ``results_worst.csv``: the full rows of the runs flown again (``refine.json``'s pairs), in
  the order of the refine table.

The full table (~24 MB for 10,000 runs) stays in SRC: the report's figures and tables show the
dispersion, and the command above flies it again.

    python scripts/keep_refine_report.py runs/refine_paper_b reports/refine_paper_b
"""

from __future__ import annotations

import csv
import json
import shutil
import sys
from pathlib import Path

COPIED = ["report.md", "summary.json", "refine.json"]
REFINE_TABLES = ["results.csv", "summary.json", "study.json", "timings.csv"]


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
    by_id = {row["run_id"]: row for row in rows}
    with open(dst / "results_worst.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, header)
        writer.writeheader()
        writer.writerows(by_id[r] for r in refined)
    print(f"{dst}: {len(rows)} runs; {len(refined)} worst rows in full")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python scripts/keep_refine_report.py SRC_BATCH_FOLDER DST_REPORT_FOLDER")
    main(Path(sys.argv[1]), Path(sys.argv[2]))
