"""isph_teach: ISPH and delta-ISPH side by side, in 2D, for teaching and comparison.

The method is that of De Leffe, Hermange, Bourgoin & Chiron, "delta-SPH stabilization for
ISPH scheme". Quick start::

    from isph_teach import run
    r = run("hydrostatic", "delta-isph", resolution=24, t_end=1.0)
    r.summary()
"""
import os as _os

# Our BLAS calls are vector operations inside the Krylov solvers (length = particles) and
# the inverse of the small coarse matrix: on them a multi-threaded BLAS never pays and, on
# a busy machine, waits for a free core; and its threads round the inverse differently,
# so the results would depend on the number of cores (data/bench/README.md). So the BLAS
# is single-threaded unless the user said otherwise (OPENBLAS_NUM_THREADS, MKL_NUM_THREADS,
# OMP_NUM_THREADS): through the environment for a BLAS loaded later, and through
# threadpoolctl for one already loaded (numpy imported first, as in a notebook). numba's
# own threads are separate (isph_teach.jit).
_BLAS_VARS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
_USER_BLAS_THREADS = any(v in _os.environ for v in _BLAS_VARS)
for _var in _BLAS_VARS[:2]:
    _os.environ.setdefault(_var, "1")
if not _USER_BLAS_THREADS:
    from threadpoolctl import threadpool_limits as _threadpool_limits
    _threadpool_limits(limits=1, user_api="blas")
# numba's parallel loops run on TBB where it is installed (isph_teach.jit); where they fall
# back to OpenMP, its threads would spin after each loop and slow the serial work in
# between, so they sleep unless the user said otherwise.
_os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from .scenes import SCENES, make_scene
from .schemes import PAPER_ONLY, SCHEMES, Scheme, TimeStepRule, make_scheme, register
from .simulation.loop import resume, run
from .simulation.result import Result
from .solvers.linear import SolverSettings, solve_linear

__all__ = ["run", "resume", "Result", "make_scene", "SCENES", "SCHEMES", "PAPER_ONLY", "Scheme",
           "make_scheme", "register", "SolverSettings", "solve_linear", "TimeStepRule"]
__version__ = "0.1.0"
