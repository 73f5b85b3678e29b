"""SPHERIC Test 2 as a 2D section, the paper's case: the scene (:mod:`.scene`), its probe
metrics against the experiment (:mod:`.metrics`) and its figures, the paper's Figs. 1-5 in
2D (:mod:`.figures`, drawn by the output layer; importing this package loads no plotting)."""
from .scene import GAUGES, PROBES, Spheric2Scene

__all__ = ["Spheric2Scene", "PROBES", "GAUGES"]
