"""Scenes: each builds only what it needs and carries its exact or reference answer."""
from .dambreak import DamBreakScene
from .elliptical_drop import EllipticalDropScene
from .hydrostatic import HydrostaticScene
from .spheric2 import Spheric2Scene
from .taylor_green import TaylorGreenScene

SCENES = {cls.name: cls for cls in (HydrostaticScene, DamBreakScene, TaylorGreenScene,
                                    EllipticalDropScene, Spheric2Scene)}


def make_scene(name, resolution, **params):
    """Build a scene by name, e.g. ``make_scene('hydrostatic', 24, depth=0.5)``."""
    try:
        cls = SCENES[name]
    except KeyError:
        raise ValueError(f"unknown scene {name!r}; choose one of {', '.join(SCENES)}") from None
    return cls(resolution, **params)
