"""``isph``: the adjoint pressure equation D-G+ of eq. (3) with no stabilisation.

Its free surface is intrinsic (G+ of a constant does not vanish on a truncated support, so
p -> 0 there without detection), and its wide D-G+ stencil cannot see the odd/even
(checkerboard) pressure modes, which it therefore shows.
"""
from dataclasses import dataclass

from ..pressure.system import AdjointPressureEquation
from .base import Scheme


@dataclass(frozen=True)
class ISPH(Scheme):
    name = "isph"
    summary = "D-G+ pressure equation (eqs. 3-7), no stabilisation: shows the checkerboard"

    def pressure_equation(self):
        return AdjointPressureEquation(delta=0.0)

    def default_preconditioner(self, model):
        """Jacobi: its slow modes are the checkerboard, not the smooth modes that the
        two-level coarse space represents (so two-level does not pay; data/bench/README.md)."""
        return "jacobi"
