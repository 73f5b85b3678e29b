"""The one place that holds numba's compilation flags and its threads.

Every kernel in the package is compiled with ``@njit(**JIT_FLAGS)`` (serial loops) or
``@njit(**PARALLEL_JIT_FLAGS)`` (loops over particles or blocks written with
``numba.prange``). ``cache=True`` stores the machine code next to the sources, so a second
Python session does not compile again.

Threads: numba's parallel loops use ``NUMBA_NUM_THREADS`` threads (default: every core);
set that variable before starting Python, or call ``numba.set_num_threads(k)``. That is
the only setting. Results do not depend on it: every parallel loop writes per-particle (or
per-block) results, each computed by one thread in a fixed order, and sums over particles
are serial (tested bit for bit with 1 and 2 threads, on TBB and on OpenMP).

Threading layer: Intel TBB when it is installed (the ``tbb`` wheel, a dependency on x86-64),
otherwise OpenMP. TBB wakes its threads in about 2 µs per parallel loop and lets idle ones
sleep; OpenMP either sleeps (``OMP_WAIT_POLICY=passive``: 5-70 µs to wake, up to a third
of a sparse product) or spins (then slows the serial work between loops on a 2-core
machine); data/bench/README.md has the measurements. The pip wheel puts ``libtbb`` in
``<prefix>/lib``, off the loader's path, where numba does not find it; :func:`_load_tbb`
loads it from there first, so numba's own lookup by name succeeds.
"""
import ctypes
import os
import sys

import numpy as np
from numba import njit

JIT_FLAGS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")
PARALLEL_JIT_FLAGS = dict(JIT_FLAGS, parallel=True)
# work items of a parallel loop: numba hands each thread an equal number of them, so they
# are ranges of equal work (:func:`work_blocks`), not of equal numbers of particles (the
# fluid, numbered first, holds most of the neighbours: 1.2x on 2 threads instead of 1.7x)
BLOCKS = 64


@njit(**JIT_FLAGS)
def work_blocks(offsets, nblocks):
    """Bounds of ``nblocks`` contiguous ranges of the items 0..n-1 (n = len(offsets) - 1)
    of about equal work, item i costing ``offsets[i+1] - offsets[i] + 1`` (its pairs, or
    its matrix entries, plus one). ``offsets`` is non-decreasing (a CSR row pointer); a
    binary search per bound, so O(nblocks log n)."""
    n = len(offsets) - 1
    nb = max(min(nblocks, n), 1)
    bounds = np.empty(nb + 1, np.int64)
    bounds[0] = 0
    bounds[nb] = n
    base = np.int64(offsets[0])
    total = np.int64(offsets[n]) - base + n
    for b in range(1, nb):
        target = (total * b) // nb
        lo = bounds[b - 1]
        hi = n
        while lo < hi:          # smallest i with (work of the items before i) >= target
            mid = (lo + hi) // 2
            if np.int64(offsets[mid]) - base + mid < target:
                lo = mid + 1
            else:
                hi = mid
        bounds[b] = lo
    return bounds


_TBB_NAMES = {"linux": "libtbb.so.12", "darwin": "libtbb.12.dylib"}


def _load_tbb():
    """Load the TBB runtime of this Python's prefix (a venv's or the base one) globally;
    True if it is loaded. Does nothing where the user chose a threading layer."""
    if os.environ.get("NUMBA_THREADING_LAYER"):
        return False
    name = _TBB_NAMES.get("darwin" if sys.platform == "darwin" else sys.platform[:5])
    if name is None:
        return False
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix)):
        path = os.path.join(prefix, "lib", name)
        if os.path.exists(path):
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
                return True
            except OSError:
                return False
    return False


TBB_LOADED = _load_tbb()
