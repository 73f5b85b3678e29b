"""isph_teach: ISPH and delta-ISPH side by side, in 2D, for teaching and comparison.

The method is that of De Leffe, Hermange, Bourgoin & Chiron, "delta-SPH stabilization for
ISPH scheme". Quick start::

    from isph_teach import run
    r = run("hydrostatic", "delta-isph", resolution=24, t_end=1.0)
    r.summary()
"""
import os as _os

# Our BLAS calls are vector operations inside the Krylov solvers (length = particles): on
# them a multi-threaded BLAS never pays and, on a busy machine, waits for a free core
# (data/bench/README.md). So the BLAS is single-threaded unless the user said otherwise
# (this only takes effect when isph_teach is imported before numpy, as in the CLI; numba's
# own threads are separate).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
# numba's parallel loops (neighbour search, matrix assembly) run on OpenMP threads, which by
# default spin after each loop and then slow the serial work in between; so the threads
# sleep between loops unless the user said otherwise.
_os.environ.setdefault("OMP_WAIT_POLICY", "passive")

from .scenes import SCENES, make_scene
from .schemes import SCHEMES, Scheme, TimeStepRule, make_scheme, register
from .simulation.loop import resume, run
from .simulation.result import Result
from .solvers.linear import SolverSettings, solve_linear

__all__ = ["run", "resume", "Result", "make_scene", "SCENES", "SCHEMES", "Scheme",
           "make_scheme", "register", "SolverSettings", "solve_linear", "TimeStepRule"]
__version__ = "0.1.0"
