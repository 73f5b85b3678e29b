"""isph_teach: ISPH and delta-ISPH side by side, in 2D, for teaching and comparison.

The method is that of De Leffe, Hermange, Bourgoin & Chiron, "delta-SPH stabilization for
ISPH scheme". Quick start::

    from isph_teach import run
    r = run("hydrostatic", "delta-isph", resolution=24, t_end=1.0)
    r.summary()
"""
import os as _os

# Our BLAS calls are vector operations inside the Krylov solvers (length = particles). On
# them a multi-threaded BLAS never pays, and on a busy 2-core machine every call waits for a
# free core: measured 2.4 ms per dot product of 12k numbers, 5x the whole run time. So the
# BLAS is single-threaded unless the user said otherwise (this only takes effect when
# isph_teach is imported before numpy, as in the CLI; numba's own threads are separate).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
# numba's parallel loops (neighbour search, matrix assembly) run on OpenMP threads, which by
# default spin after each loop and then slow the serial work in between: measured on the
# 2-core machine of data/bench, dambreak H/dx = 64, 27.7 us per particle-step with 2
# spinning threads, 23.0 with OMP_WAIT_POLICY=passive, 22.5 with one thread. So the
# threads sleep between loops unless the user said otherwise.
_os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from .scenes import SCENES, make_scene
from .schemes import SCHEMES, Scheme, TimeStepRule, make_scheme, register
from .simulation.loop import resume, run
from .simulation.result import Result
from .solvers.linear import SolverSettings, solve_linear

__all__ = ["run", "resume", "Result", "make_scene", "SCENES", "SCHEMES", "Scheme",
           "make_scheme", "register", "SolverSettings", "solve_linear", "TimeStepRule"]
__version__ = "0.1.0"
