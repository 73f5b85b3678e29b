"""Water at rest in a tank: the checkerboard test. Exact answer p = rho g (H - y).

The water starts at rest with that pressure, on one of two packings
(:mod:`isph_teach.scenes.geometry`) shared with the walls:

* ``hexagonal`` (the default) is a rest state: delta-isph at H/dx = 16 and 24 stays below
  1 % of sqrt(g H) over 20 s and no particle moves 0.2 dx from its start;
* ``square`` is the paper's lattice (and the one on which ISPH's checkerboard is an exact
  null mode of D-G+, the lessons' picture) but not a rest state: the particles set off
  from the top corners and the free surface, the motion grows (delta-isph, H/dx = 16:
  5 % of sqrt(g H) at t = 7.3 s) and the lattice rearranges by more than a spacing.

The summary's ``max_displacement_dx`` is the largest distance of a water particle from its
start at the end of the run, in dx (with ``max_speed_over_run``: is the water at rest?).

The water's depth is the built one, a whole number of rows (``depth_built``; with the
square lattice and a whole ``resolution`` it is ``depth``), so that the exact pressure
vanishes half a row above the top row.
"""
import numpy as np

from ..sph.state import Model, make_state
from .base import Param, Scene
from .geometry import PACKINGS, block, hexagonal_spacing, tank_walls


class HydrostaticScene(Scene):
    name = "hydrostatic"
    summary = "water at rest in a tank; exact p = rho g (H - y)"
    reference_length = "water depth H"
    width = Param(1.0, "m", "tank width", 1e-3, 1e3)
    depth = Param(1.0, "m", "water depth H", 1e-3, 1e3)
    rho = Param(1000.0, "kg/m^3", "density", 1e-3, 1e6)
    nu = Param(1e-6, "m^2/s", "kinematic viscosity (0: no viscous term)", 0.0, 10.0)
    g = Param(9.81, "m/s^2", "gravity (downwards)", 1e-3, 1e3)
    packing = Param("hexagonal", "-", "particle lattice of water and walls: hexagonal (a "
                    "rest state) or square (the paper's; not at rest)", kind="choice",
                    choices=PACKINGS)

    def reference_value(self):
        return self.depth

    def validate(self):
        if self.width / self.dx < 4:
            raise ValueError(f"tank width {self.width} m holds fewer than 4 particles at "
                             f"dx = {self.dx:g} m; widen it or raise the resolution")

    @property
    def _spacing(self):
        """(column spacing, row spacing) of the packing."""
        return hexagonal_spacing(self.dx) if self.packing == "hexagonal" else (self.dx, self.dx)

    @property
    def lattice_width(self):
        """The width actually built: ``width`` rounded to a whole number of columns."""
        s = self._spacing[0]
        return s * max(round(self.width / s), 1)

    @property
    def lattice_depth(self):
        """The depth actually built: ``depth`` rounded to a whole number of rows (``depth``
        itself on the square lattice)."""
        if self.packing == "square":
            return self.depth
        row = self._spacing[1]
        return row * max(round(self.depth / row), 1)

    def resolved_parameters(self):
        return dict(super().resolved_parameters(), width_built=self.lattice_width,
                    depth_built=self.lattice_depth)

    def exact_pressure(self, y):
        return self.rho * self.g * (self.lattice_depth - y)

    def pressure_deviation(self, state):
        """(p - rho g (H - y)) / (rho g H) on the fluid particles."""
        f = state.is_fluid
        return (state.p[f] - self.exact_pressure(state.y[f])) / (self.rho * self.g * self.depth)

    def _water(self):
        """x, y of the water's particles at the start."""
        return block(0.0, self.lattice_width, 0.0, self.lattice_depth, self.dx, self.packing)

    def build(self, wall_layers):
        dx, H = self.dx, self.depth
        # the tank is a whole number of particles wide (otherwise the fluid lattice would
        # overlap a side wall, found by the property tests); the change is below dx / 2
        W = self.lattice_width
        fx, fy = self._water()
        top = dx * np.ceil(1.25 * H / dx)
        wx, wy = tank_walls(0.0, W, 0.0, top, dx, wall_layers, packing=self.packing)
        state = make_state((fx, fy), (0 * fx, 0 * fy), self.exact_pressure(fy),
                           (wx, wy), self.exact_pressure(wy), dx)
        m = dx * wall_layers   # a fluid particle beyond the wall particles went through
        model = Model(dx=dx, h=self.h, kernel=self.kernel, rho=self.rho, nu=self.nu,
                      g=(0.0, -self.g), periodic=None, has_walls=True, no_slip=True,
                      closed_box=False, velocity_scale=0.0,
                      pressure_scale=self.rho * self.g * H,
                      domain=(-m, W + m, -m, top + 10 * H))
        return model, state

    def metrics(self, result):
        s = result.state
        f = s.is_fluid
        err = self.pressure_deviation(s)
        x0, y0 = self._water()
        if len(x0) != int(f.sum()):       # water the scene did not build (a changed build)
            x0 = y0 = np.full(int(f.sum()), np.nan)
        return {
            "hydrostatic_error": float(np.sqrt(np.mean(err**2))),
            "max_speed": float(np.max(np.hypot(s.ux[f], s.uy[f]))),
            # the water should not move: the largest distance of a particle from its start
            "max_displacement_dx": float(np.max(np.hypot(s.x[f] - x0, s.y[f] - y0)) / self.dx),
            "particles_below_floor": int(np.sum(s.y[f] < 0.0)),
            "particles_outside_walls": int(np.sum((s.x[f] < 0.0)
                                                  | (s.x[f] > self.lattice_width))),
        }
