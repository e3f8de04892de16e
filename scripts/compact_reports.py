"""Recompress the kept reports' figures losslessly, so that reports/ stays small in git.

    python scripts/compact_reports.py [FOLDER ...]     (default: reports/)

Each PNG is written again at zlib's highest level (same palette, same pixels: checked before
a file is replaced), about 12 % smaller than the level the report writer uses. The writer
keeps its faster level because a user's `compare` pays for every figure it draws; the kept
reports are written once, by scripts/regenerate_reports.sh, which ends with this step.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]


def compact(path: Path) -> int:
    """Rewrite ``path`` at zlib level 9 if that is smaller and its pixels are the same; the
    bytes saved."""
    data = path.read_bytes()
    with Image.open(io.BytesIO(data)) as image:
        image.load()
        buf = io.BytesIO()
        image.save(buf, format="PNG", compress_level=9)
    packed = buf.getvalue()
    if len(packed) >= len(data):
        return 0
    with Image.open(io.BytesIO(data)) as a, Image.open(io.BytesIO(packed)) as b:
        if not np.array_equal(np.asarray(a.convert("RGBA")), np.asarray(b.convert("RGBA"))):
            raise SystemExit(f"{path}: recompressed pixels differ; left as it was")
    tmp = path.with_suffix(".png.tmp")
    tmp.write_bytes(packed)
    tmp.replace(path)
    return len(data) - len(packed)


def main(argv: list[str]) -> None:
    folders = [Path(a) for a in argv] or [ROOT / "reports"]
    pngs = sorted(p for folder in folders for p in folder.rglob("*.png"))
    saved = sum(compact(p) for p in pngs)
    print(f"{len(pngs)} figures, {saved / 1e6:.2f} MB saved")


if __name__ == "__main__":
    main(sys.argv[1:])
