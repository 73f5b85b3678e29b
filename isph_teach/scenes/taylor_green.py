"""Taylor-Green vortex in a periodic unit box (Taylor & Green 1937): no walls, no gravity.

u = -U e^{bt} cos(2 pi x/L) sin(2 pi y/L), v = U e^{bt} sin(2 pi x/L) cos(2 pi y/L),
p = -(rho U^2 / 4) e^{2bt} [cos(4 pi x/L) + cos(4 pi y/L)], b = -8 pi^2 nu / L^2,
nu = U L / Re. The box has no free surface, so the pressure gauge is fixed (zero mean).

Particle shifting is this scene's recommended default (``recommended_shifting``; it applies
whenever the user leaves ``shifting`` unset): A = 10 with the Taylor velocity correction.
Without it the Lagrangian lattice is torn apart by the stagnation-point strain (rate
2 pi U / L), as Xu, Stansby & Laurence (2009) found for unshifted ISPH on this flow. The
recommendation was chosen by measurement; the sensitivity to A, CFL and resolution is in
data/bench/README.md. It is a known-good point, not a converged method: the error depends on
A, on the time step and on the pressure solver's tolerance and starting point, so quote the
settings with any Taylor-Green number.
"""
import math

import numpy as np

from ..sph.state import Model, make_state
from .base import Param, Scene
from .geometry import block


class TaylorGreenScene(Scene):
    name = "taylor-green"
    summary = "periodic decaying vortex; exact max|u| = U exp(-8 pi^2 nu t / L^2)"
    reference_length = "box side L"
    L = Param(1.0, "m", "box side", 1e-3, 1e3)
    U = Param(1.0, "m/s", "velocity amplitude", 1e-6, 1e3)
    Re = Param(100.0, "-", "Reynolds number U L / nu (0 would be inviscid)", 0.0, 1e7)
    rho = Param(1.0, "kg/m^3", "density", 1e-3, 1e6)

    def reference_value(self):
        return self.L

    def recommended_shifting(self):
        """Shifting on, A = 10, velocity Taylor-corrected (see the module docstring)."""
        return {"shifting": True, "shifting_coefficient": 10.0,
                "shifting_correct_velocity": True}

    @property
    def nu(self):
        return self.U * self.L / self.Re if self.Re > 0 else 0.0

    @property
    def decay_rate(self):
        return -8.0 * math.pi**2 * self.nu / self.L**2

    def exact_velocity(self, x, y, t):
        k = 2 * math.pi / self.L
        e = self.U * math.exp(self.decay_rate * t)
        return -e * np.cos(k * x) * np.sin(k * y), e * np.sin(k * x) * np.cos(k * y)

    def exact_pressure(self, x, y, t):
        k = 4 * math.pi / self.L
        return -0.25 * self.rho * self.U**2 * math.exp(2 * self.decay_rate * t) * (
            np.cos(k * x) + np.cos(k * y))

    def build(self, wall_layers):
        dx, L = self.dx, self.L
        x, y = block(0.0, L, 0.0, L, dx)
        u = self.exact_velocity(x, y, 0.0)
        state = make_state((x, y), u, self.exact_pressure(x, y, 0.0),
                           (np.zeros(0), np.zeros(0)), np.zeros(0), dx)
        model = Model(dx=dx, h=self.h, kernel=self.kernel, rho=self.rho, nu=self.nu,
                      g=(0.0, 0.0), periodic=(0.0, L, 0.0, L, True, True), has_walls=False,
                      no_slip=True, closed_box=True, velocity_scale=self.U,
                      pressure_scale=self.rho * self.U**2, domain=(0.0, L, 0.0, L))
        return model, state

    def step_series(self, state, model):
        f = state.is_fluid
        return {"max_speed": float(np.max(np.hypot(state.ux[f], state.uy[f])))}

    def metrics(self, result):
        s = result.state
        f = s.is_fluid
        exact = self.U * math.exp(self.decay_rate * s.t)
        vmax = float(np.max(np.hypot(s.ux[f], s.uy[f])))
        ue, ve = self.exact_velocity(s.x[f], s.y[f], s.t)
        # least-squares amplitude of the computed field on the exact mode shape
        amp = float(np.sum(s.ux[f] * ue + s.uy[f] * ve) / np.sum(ue * ue + ve * ve)) * exact
        return {
            "decay_error": abs(vmax / exact - 1.0),
            "max_speed": vmax,
            "max_speed_exact": exact,
            "amplitude_error": abs(amp / exact - 1.0),
        }
