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

from .linear_solvers import SolverSettings, solve_linear
from .scenes import SCENES, make_scene
from .schemes import SCHEMES, SchemeConfig
from .simulation import Result, resume, run
from .timestep import TimeStepRule

__all__ = ["run", "resume", "Result", "make_scene", "SCENES", "SCHEMES", "SchemeConfig",
           "SolverSettings", "solve_linear", "TimeStepRule"]
__version__ = "0.1.0"
