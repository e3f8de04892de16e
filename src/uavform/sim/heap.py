"""Where a process's large temporaries come from: glibc's heap rather than fresh mappings.

glibc's malloc maps a block above its mmap threshold afresh (every page zeroed by the kernel as
it is first touched) and gives it back when freed; the threshold starts at 128 KiB and rises to
the largest mapped block freed so far (at most 32 MiB on 64-bit), its heap's trim threshold to
twice that (mallopt(3), "dynamic mmap threshold"). A process that frees large arrays as it goes
gets there by itself. One that keeps its large arrays (an ensemble flying into kept histories, a
compiled kernel writing over its spare ones) frees nothing large, and every record's ~10-20 MB of
temporaries then grows the heap and is trimmed back at each group: hundreds of page faults and
0.5-1 ms of system time per run (reports/benchmarks.md). :func:`heap_for_temporaries` frees one
large untouched block once, which raises the thresholds as those frees would have.
"""

from __future__ import annotations

import numpy as np

# just under glibc's DEFAULT_MMAP_THRESHOLD_MAX (32 MiB on 64-bit)
HEAP_BLOCK_BYTES = 31 << 20
_ready = False


def heap_for_temporaries() -> None:
    """Free one large untouched block, once per process (module docstring). Elsewhere than
    glibc, or with ``$MALLOC_MMAP_THRESHOLD_`` set, it is an allocation and a free of untouched
    memory, as any large numpy temporary is; it changes no setting."""
    global _ready
    if not _ready:
        _ready = True
        np.empty(HEAP_BLOCK_BYTES, dtype=np.uint8)  # never touched: only its address space is mapped
