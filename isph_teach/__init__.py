"""isph_teach: ISPH and delta-ISPH side by side, in 2D, for teaching and comparison.

The method is that of De Leffe, Hermange, Bourgoin & Chiron, "delta-SPH stabilization for
ISPH scheme". Quick start::

    from isph_teach import run
    r = run("hydrostatic", "delta-isph", resolution=24, t_end=1.0)
    r.summary()
"""
from .linear_solvers import SolverSettings, solve_linear
from .scenes import SCENES, make_scene
from .schemes import SCHEMES, SchemeConfig
from .simulation import Result, resume, run
from .timestep import TimeStepRule

__all__ = ["run", "resume", "Result", "make_scene", "SCENES", "SCHEMES", "SchemeConfig",
           "SolverSettings", "solve_linear", "TimeStepRule"]
__version__ = "0.1.0"
