"""Elliptical drop (Monaghan 1994): an inviscid circular drop under pure strain, no walls,
no gravity, free surface all round.

u = -A(t) x, v = A(t) y; the drop stays an ellipse x^2/a^2 + y^2/b^2 = 1 with a b = R^2 and
dA/dt = A^2 (a^4 - R^4) / (a^4 + R^4), da/dt = -a A (derived from the Euler equations with
p = p0 (1 - x^2/a^2 - y^2/b^2)); p0 = (rho/2) a^2 (A^2 - dA/dt). Solved here by scipy.
"""
import numpy as np

from ..sph.state import Model, make_state
from .base import Param, Scene
from .geometry import block


class EllipticalDropScene(Scene):
    name = "elliptical-drop"
    summary = "inviscid drop under strain (Monaghan 1994); exact semi-axes from an ODE"
    reference_length = "drop radius R"
    R = Param(1.0, "m", "initial radius", 1e-3, 1e3)
    A0 = Param(100.0, "1/s", "initial strain rate (u = -A0 x, v = A0 y)", 1e-3, 1e5)
    rho = Param(1.0, "kg/m^3", "density", 1e-3, 1e6)

    def reference_value(self):
        return self.R

    def exact(self, t):
        """(a, b, A, p0) at time t from the ODE."""
        from scipy.integrate import solve_ivp   # imported here: it costs 0.2 s at start-up
        R = self.R

        def rhs(_, z):
            a, A = z
            return [-a * A, A * A * (a**4 - R**4) / (a**4 + R**4)]
        if t == 0:
            a, A = R, self.A0
        else:
            sol = solve_ivp(rhs, (0, t), [R, self.A0], rtol=1e-11, atol=1e-12)
            a, A = sol.y[:, -1]
        dA = A * A * (a**4 - R**4) / (a**4 + R**4)
        return a, R * R / a, A, 0.5 * self.rho * a * a * (A * A - dA)

    def build(self, wall_layers):
        dx, R = self.dx, self.R
        x, y = block(-R, R, -R, R, dx)
        keep = x * x + y * y < R * R
        x, y = x[keep], y[keep]
        p0 = 0.5 * self.rho * self.A0**2 * R * R
        p = p0 * (1.0 - (x * x + y * y) / (R * R))
        state = make_state((x, y), (-self.A0 * x, self.A0 * y), p,
                           (np.zeros(0), np.zeros(0)), np.zeros(0), dx)
        big = 50.0 * R
        model = Model(dx=dx, h=self.h, kernel=self.kernel, rho=self.rho, nu=0.0,
                      g=(0.0, 0.0), periodic=None, has_walls=False, no_slip=True,
                      closed_box=False, velocity_scale=self.A0 * R, pressure_scale=p0,
                      domain=(-big, big, -big, big))
        return model, state

    def semi_axes(self, state):
        """Semi-axes from second moments: <x^2> = a^2/4 for a filled ellipse; each particle
        stands for a dx-square cell, whose own moment dx^2/12 is removed."""
        f = state.is_fluid
        dx2 = self.dx**2 / 12.0
        xc, yc = state.x[f].mean(), state.y[f].mean()
        a = 2.0 * np.sqrt(max(np.mean((state.x[f] - xc) ** 2) - dx2, 0.0))
        b = 2.0 * np.sqrt(max(np.mean((state.y[f] - yc) ** 2) - dx2, 0.0))
        return a, b

    def step_series(self, state, model):
        a, b = self.semi_axes(state)
        return {"semi_axis_a": a, "semi_axis_b": b}

    def metrics(self, result):
        s = result.state
        a_num, b_num = self.semi_axes(s)
        a, b, _, p0 = self.exact(s.t)
        f = s.is_fluid
        ymax = float(np.max(np.abs(s.y[f]))) + 0.5 * self.dx * b / self.R
        return {
            "semi_axis_error": abs(b_num / b - 1.0),
            "semi_axis_b": b_num,
            "semi_axis_b_exact": b,
            "semi_axis_error_max_y": abs(ymax / b - 1.0),
            "centre_pressure_exact": p0,
        }
