"""uavform.sim.heap: a process's record temporaries kept on glibc's heap once a large block was freed."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

_HEAP_PROBE = """
import resource, sys
import numpy as np
from uavform.sim import heap

def faults():  # a group's records: ~20 MB of temporaries of at most the largest block freed yet
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    a = [np.ones((2 << 20) // 8) for _ in range(10)]
    del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

b = np.ones((5 << 20) // 8)  # the largest block a batch of kernel calls frees: a ~5 MB history array
del b
if sys.argv[1] == "1":
    heap.heap_for_temporaries()
rounds = [faults() for _ in range(4)]
print(sum(rounds[1:]))
"""


def _huge_pages_always() -> bool:  # the heap then faults in 2 MB pages: its faults do not count its pages
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
            return "[always]" in f.read()
    except OSError:
        return False


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's malloc thresholds")
@pytest.mark.skipif(_huge_pages_always(), reason="transparent huge pages always on: page faults do not count pages")
def test_after_heap_for_temporaries_the_heap_keeps_the_records_temporaries(tmp_path):
    """heap_for_temporaries: a process that has freed nothing larger than a compiled kernel
    call's history arrays (or nothing at all, its ensembles' histories kept) gives ~20 MB of
    temporaries back to the kernel and faults their pages in again each time; after it, the
    heap keeps them (a fresh process each, its page faults counted by getrusage)."""
    import resource  # (POSIX only)

    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    probe = tmp_path / "probe.py"
    probe.write_text(_HEAP_PROBE)
    pages = (20 << 20) // resource.getpagesize()
    again = [int(subprocess.run([sys.executable, str(probe), flag], env=env, capture_output=True, text=True,
                                check=True).stdout) for flag in ("0", "1")]
    assert again[0] >= 3 * pages * 0.9  # without it: every later round faults its pages in anew
    assert again[1] <= 3 * pages * 0.02
