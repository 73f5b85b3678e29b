"""``delta-isph``: the scheme of De Leffe et al., eqs. (8)-(12).

The adjoint pressure equation with the implicit delta term of eqs. (11)-(12) in the matrix,
and the diffusive momentum term of eq. (8) (multiplied by dt: it is an acceleration).
"""
from dataclasses import dataclass

from ..pressure.system import AdjointPressureEquation
from ..sph import operators as op
from .base import Scheme


@dataclass(frozen=True)
class DeltaISPH(Scheme):
    name = "delta-isph"
    summary = "D-G+ with the implicit delta term (eqs. 11-12) and the eq. (8) momentum term"
    coefficients = ("delta", "alpha")
    default_delta = 0.02
    default_alpha = 0.02

    def pressure_equation(self):
        return AdjointPressureEquation(delta=self.delta, renormalise=self.renormalise)

    def momentum_diffusion(self, pairs, vol, ux, uy, p, model):
        """alpha sigma sum_j omega_j u~_ij pi_ij grad W_ij, eqs. (8)-(10)."""
        if self.alpha <= 0:
            return None
        return op.delta_momentum(pairs, vol, ux, uy, p, model.rho, self.alpha, model.sigma)

    @property
    def wall_reach(self):
        """2 with the delta term (its G- at a wall particle next to the fluid reads one
        kernel radius deeper), else 1."""
        return 2 if self.delta > 0 else 1

    def describe(self):
        base = super().describe()
        return f"delta-isph (delta={self.delta:g}, alpha={self.alpha:g})" + base[len(self.name):]
