"""``delta-isph``: the scheme of De Leffe et al., eqs. (8)-(12).

The adjoint pressure equation with the implicit delta term of eqs. (11)-(12) in the matrix,
and the diffusive momentum term of eq. (8) (multiplied by dt: it is an acceleration).

Walls and pairs in a violent flow. The paper's equations hold a wall through the wall rows
of the pressure system alone, and give two close particles a push that goes as |W'(r)|,
which vanishes at r = 0. In SPHERIC Test 2 both fail: the jet that overtops the box lands
as a sheet of free-surface particles (p = 0, so the wall has no pressure to stop it with)
and goes into the floor, and particles pair up in the jet; without help the run stops after
the impact. Three options outside the paper hold it, each documented with its formula and
reference in its module: the wall contact (``wall_contact``,
:mod:`isph_teach.schemes.wall_contact`, after Koshizuka, Nobe & Oka 1998), the pair
separation (``pair_separation``, :mod:`isph_teach.schemes.pair_separation`, after Xu,
Stansby & Laurence 2009) and the volume correction (``volume_correction``,
:mod:`isph_teach.pressure.volume_correction`, after Asai et al. 2012). All three are off
unless asked for or recommended by the scene (``Scene.recommended_treatment``): SPHERIC Test
2 recommends all three for this scheme, in place of the mirror safeguard it used before
(``Spheric2Scene.after_step``, now off by default), and so does the dam break, where without
them this scheme runs away at some resolutions; ``PAPER_ONLY`` gives the paper's scheme.
What they cost: the contact changes the velocity after the projection (a contacted
particle's divergence is no longer the solved one), the separation moves particles without
changing their velocity, and the volume correction adds a pressure that grows as 1/dt at a
given volume error (as 1/dt^2 in its per-step form, which the adaptive step can amplify: its
module says how). The measurements are in
``data/spheric2/README.md`` and ``data/wall_impact/README.md``; notebook
``10_walls_and_pairs`` switches them on and off.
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
