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
