"""``brookshaw-isph``: the "usual ISPH" (Cummins & Rudman 1999; Shao & Lo 2003; Lind et al.
2012), the baseline the paper compares with.

Brookshaw's compact Laplacian in the pressure equation, p = 0 on detected free-surface
particles, Neumann wall rows, particle shifting on by default, and the symmetric gradient G+
in the velocity correction (Shao & Lo 2003), except in a closed box, where the pressure
has no absolute level and the gauge-free renormalised G- is used.

Why G+ and not the renormalised G-: at a particle just inside the detected surface, with
most neighbours at p = 0, the renormalised G- is a one-sided difference that pushes the
particle into those neighbours, and in violent flows its pressure then grew about 1.6x a
step; G+ there is p_i sum_j omega_j grad W_ij, which pushes it out instead. G+ needs an
absolute pressure, which the free surface (p = 0) gives; in a closed box the gauge is
arbitrary, and G+ ran away (the measurements are in data/bench/README.md).
"""
from dataclasses import dataclass

from ..pressure.system import BrookshawPressureEquation
from ..sph import operators as op
from .base import Scheme


@dataclass(frozen=True)
class BrookshawISPH(Scheme):
    name = "brookshaw-isph"
    summary = ("Brookshaw Laplacian, p = 0 on detected free-surface particles, shifting "
               "(the usual ISPH)")
    default_shifting = True

    def pressure_equation(self):
        return BrookshawPressureEquation()

    def needs_free_surface(self, model):
        """Always (its p = 0 condition), except in a closed box, which has no surface."""
        return not model.closed_box

    def velocity_gradient(self, pairs, vol, p, model):
        """G+ with a free surface; the renormalised G- in a closed box (module docstring)."""
        if model.closed_box:
            return op.gradient_minus_renormalised(pairs, vol, p)
        return op.gradient_plus(pairs, vol, p)
