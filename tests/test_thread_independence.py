"""Results do not depend on the number of numba threads: the same run with 1 and with 2
threads gives the same final particles, bit for bit (each parallel loop writes per-particle
results computed in a fixed order; reductions are serial)."""
import os
import subprocess
import sys

import numpy as np
import pytest

SCRIPT = """
import sys, numpy as np
from isph_teach import run
r = run(sys.argv[1], sys.argv[2], resolution=float(sys.argv[3]), t_end=float(sys.argv[4]))
s = r.state
np.savez(sys.argv[5], x=s.x, y=s.y, ux=s.ux, uy=s.uy, p=s.p, steps=len(r.history))
"""


CASES = [("dambreak", "delta-isph", 16, 0.1), ("spheric2", "brookshaw-isph", 10, 0.2),
         ("taylor-green", "isph", 20, 0.05),
         # 140k matrix entries: BiCGSTAB's products run in parallel (PARALLEL_MIN_ENTRIES)
         ("dambreak", "delta-isph", 32, 0.01)]


# OpenMP too: TBB's idle thread often wakes too late to take a share of a short loop, so a
# parallel reduction there gave the serial sum in 48 of 50 trials and would go unseen;
# OpenMP gives every thread its share every time
@pytest.mark.parametrize("layer", ["default", "omp"])
@pytest.mark.parametrize("scene, scheme, res, t_end", CASES)
def test_one_and_two_threads_give_the_same_run(tmp_path, scene, scheme, res, t_end, layer):
    out = {}
    for threads in (1, 2):
        path = tmp_path / f"t{threads}.npz"
        env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
        if layer != "default":
            env["NUMBA_THREADING_LAYER"] = layer
        subprocess.run([sys.executable, "-c", SCRIPT, scene, scheme, str(res), str(t_end),
                        str(path)], check=True, env=env, capture_output=True)
        out[threads] = np.load(path)
    for key in ("x", "y", "ux", "uy", "p", "steps"):
        assert np.array_equal(out[1][key], out[2][key]), key


def test_parallel_loops_run_on_tbb_when_it_is_installed():
    """jit.py makes the pip wheel's libtbb findable, so numba picks the TBB layer (its
    threads wake in microseconds; OpenMP's passive threads take tens)."""
    pytest.importorskip("importlib.metadata").distribution("tbb")   # raises if absent
    code = ("import isph_teach, numba\n"
            "from isph_teach.sph.operators import gradient_plus\n"
            "from isph_teach import run\n"
            "run('hydrostatic', 'delta-isph', resolution=8, t_end=0.002)\n"
            "print(numba.threading_layer())")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    out = subprocess.run([sys.executable, "-c", code], check=True, env=env,
                         capture_output=True, text=True).stdout.split()
    assert out[-1] == "tbb"


@pytest.mark.parametrize("nblocks", [1, 3, 64, 1000])
def test_work_blocks_cut_the_items_into_ranges_of_about_equal_work(nblocks):
    from isph_teach.jit import work_blocks
    rng = np.random.default_rng(1)
    counts = rng.integers(0, 40, 500)
    counts[:100] = 200                       # a heavy head, as the fluid is
    offsets = np.r_[0, np.cumsum(counts)]
    b = work_blocks(offsets, nblocks)
    assert b[0] == 0 and b[-1] == 500 and np.all(np.diff(b) >= 0)
    assert len(b) == min(nblocks, 500) + 1
    work = np.array([offsets[e] - offsets[s] + (e - s) for s, e in zip(b[:-1], b[1:])])
    assert work.sum() == offsets[-1] + 500
    # each range is within one item's work of the equal share
    assert np.all(np.abs(work - work.sum() / len(work)) <= counts.max() + 1)


ORDER_SCRIPT = """
import sys
if sys.argv[1] == "numpy-first":
    import numpy
import isph_teach
import numpy as np
from isph_teach import run
r = run("dambreak", "delta-isph", resolution=64, t_end=0.004)
np.savez(sys.argv[2], x=r.state.x, p=r.state.p)
"""


def test_importing_numpy_first_changes_no_result(tmp_path):
    """A notebook imports numpy before isph_teach: its BLAS then starts a thread per core,
    and the coarse matrix's inverse rounded differently (the H/dx 64 dam break's pressures
    moved in the last digits after 15 steps) unless isph_teach limits the loaded BLAS."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")}
    out = {}
    for order in ("isph-first", "numpy-first"):
        path = tmp_path / f"{order}.npz"
        subprocess.run([sys.executable, "-c", ORDER_SCRIPT, order, str(path)], check=True,
                       env=env, capture_output=True)
        out[order] = np.load(path)
    for key in ("x", "p"):
        assert np.array_equal(out["isph-first"][key], out["numpy-first"][key]), key
