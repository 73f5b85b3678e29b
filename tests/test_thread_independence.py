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


@pytest.mark.parametrize("scene, scheme, res, t_end", [
    ("dambreak", "delta-isph", 16, 0.1), ("spheric2", "brookshaw-isph", 10, 0.2),
    ("taylor-green", "isph", 20, 0.05)])
def test_one_and_two_threads_give_the_same_run(tmp_path, scene, scheme, res, t_end):
    out = {}
    for threads in (1, 2):
        path = tmp_path / f"t{threads}.npz"
        env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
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
