"""What a compiled law would cost and save: numba's import, its first call (the compile) and
then each call, for a kernel of the paper's law's shape at n = 4 (consensus over the graph,
reference tracking, avoidance of every object in range with an arctangent per pair).

    python3 -m venv /tmp/compiled && /tmp/compiled/bin/pip install numba numpy
    /tmp/compiled/bin/python benchmarks/compiled_law_probe.py
    du -sh /tmp/compiled/lib/python3*/site-packages/{numba,llvmlite}

The kernel is not the law (no readings, no views, no inverse map): it bounds from below what
a compiled copy of the guidance tick would cost per call, and from below what compiling it
would cost per process. numba is not a dependency of the project; this probe is why
(reports/benchmarks.md, target 2). CPU times, the least-disturbed of three runs of 20000 calls.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np


def kernel(p, v, laplacian, offsets, ref_p, ref_v, centres, radii, detection, k_p, k_v, k_g):
    """Accelerations (n, 3): the three terms of the law's shape, loop by loop."""
    n, m = p.shape[0], centres.shape[0]
    accel = np.zeros((n, 3))
    for i in range(n):
        for j in range(n):
            if laplacian[i, j] != 0.0:
                for a in range(3):
                    accel[i, a] -= laplacian[i, j] * (k_p * (p[j, a] - offsets[j, a]) + k_v * v[j, a])
        for a in range(3):
            accel[i, a] -= k_g * (k_p * (p[i, a] - offsets[i, a] - ref_p[a]) + k_v * (v[i, a] - ref_v[a]))
        for k in range(m + n):
            if k < m:
                cx, cy, cz, r = centres[k, 0], centres[k, 1], centres[k, 2], radii[k]
            elif k - m == i:
                continue
            else:
                cx, cy, cz, r = p[k - m, 0], p[k - m, 1], p[k - m, 2], 1.0
            dx, dy, dz = p[i, 0] - cx, p[i, 1] - cy, p[i, 2] - cz
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            outer = detection + r
            if r < d < outer:
                gain = k_g * (outer * outer - d * d) / (d * d - r * r) ** 2
                side = math.atan2(dy, dx)
                accel[i, 0] += gain * (dx + 0.1 * math.cos(side))
                accel[i, 1] += gain * (dy + 0.1 * math.sin(side))
                accel[i, 2] += gain * dz
    return accel


def main() -> None:
    c0 = time.process_time()
    try:
        import numba
    except ImportError:
        sys.exit("numba is not installed here: run this in a scratch venv (see the module docstring)")
    imported = time.process_time() - c0
    compiled = numba.njit(kernel)
    n = 4
    rng = np.random.default_rng(0)
    args = (rng.normal(0.0, 100.0, (n, 3)), rng.normal(0.0, 5.0, (n, 3)) + [50.0, 0.0, 0.0],
            np.eye(n) * 2.0 - (np.ones((n, n)) - np.eye(n)) * (2.0 / 3.0), rng.normal(0.0, 20.0, (n, 3)),
            np.zeros(3), np.array([50.0, 0.0, 0.0]), rng.normal(0.0, 100.0, (2, 3)), np.array([20.0, 30.0]),
            100.0, 0.1, 0.5, 1.0)
    c0 = time.process_time()
    compiled(*args)
    first = time.process_time() - c0
    per_call = {}
    for name, call in (("compiled", compiled), ("the same loops in Python", kernel)):
        best = math.inf
        for _ in range(3):
            c0 = time.process_time()
            for _ in range(2000 if call is kernel else 20000):
                call(*args)
            best = min(best, (time.process_time() - c0) / (2000 if call is kernel else 20000))
        per_call[name] = best * 1e6
    np.testing.assert_allclose(compiled(*args), kernel(*args), rtol=1e-12)
    print(f"numba {numba.__version__}: import {imported:.2f} s CPU, first call (compile) {first:.2f} s CPU; "
          + ", ".join(f"{name} {us:.1f} us per call" for name, us in per_call.items()) + f" (n = {n})")


if __name__ == "__main__":
    main()
