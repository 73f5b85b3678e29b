"""Dam break of a water column against a wall (Martin & Moyce 1952; Koshizuka & Oka 1996).

A column ``column_width`` (a) wide and ``aspect`` x a high stands against the left wall of a
tank of length ``tank_length``. The surge front is reported as Z = x_front / a against
T = t sqrt(2 g / a), x measured from the wall behind the column, Z(0) = 1. Resolution is
particles per column width (a / dx).

The tank is closed by a lid at ``tank_height`` unless ``lid`` is off. The lid matters only
once the run-up jet on the far wall reaches it (t of about 0.22 s for the default 2.25 in
column, T of about 4.1). Without it the tank is an *outflow* domain: a fluid particle that
passes a wall's outer face is removed and counted (``particles_removed``, per step in
history.csv and in the summary) instead of stopping the run. The jet goes over the far wall
and, worse, round its top corner: the fixed wall particles that the jet leaves behind look
like an expansion to D-{u*}, the pressure equation answers with suction (-8 kPa at
H/dx = 16), and G+ pulls the jet down the outside of the tank until it passes an outer face
(at resolution 32 one particle seems to have crawled on along the underside of the floor).
delta-isph as the paper gives it (``**PAPER_ONLY``) at resolution 32 to T = 8 completes with
11-16 particles removed (the count depends on the machine's rounding), some of them such
crawlers, which the removal cannot tell from a leak through a wall; with the options the scene
recommends (:meth:`DamBreakScene.recommended_treatment`), 11, the first at t = 0.289 s. With
the lid, a few particles hang from it instead, held by the same suction (G+ with a negative
pressure attracts, walls included). Neither scheme has a free-surface condition that would
let the jet separate from a wall.
"""
import math

import numpy as np

from ..sph.state import Model, make_state
from .base import THREE_OPTIONS, Param, Scene
from .geometry import block, tank_walls
from .reference import front_comparison


class DamBreakScene(Scene):
    name = "dambreak"
    summary = "collapsing water column; surge front vs Martin & Moyce / Koshizuka & Oka"
    reference_length = "column width a"
    column_width = Param(0.05715, "m", "column width a (Martin & Moyce: 2.25 in)", 1e-3, 1e3)
    aspect = Param(2.0, "-", "column height / width (n^2)", 0.1, 10.0)
    tank_length = Param(None, "m", "tank length (default 4 a)", 1e-3, 1e4)
    tank_height = Param(None, "m", "wall height (default 1.5 x column height)", 1e-3, 1e4)
    lid = Param(True, "-", "a roof on the tank at tank_height (off: open top; the water "
                 "that goes over a wall is removed and counted as particles_removed)",
                 kind="bool")
    rho = Param(1000.0, "kg/m^3", "density", 1e-3, 1e6)
    nu = Param(1e-6, "m^2/s", "kinematic viscosity (0: no viscous term)", 0.0, 10.0)
    g = Param(9.81, "m/s^2", "gravity (downwards)", 1e-3, 1e3)
    probes = Param(None, "m", "pressure probes [[name, x, y], ...] "
                    "(default: P1 on the far wall at y = 0.1 a)", kind="probes")
    gauges = Param(None, "m", "height gauges [[name, x], ...] (default: H1 at x = 2 a)",
                    kind="gauges")

    # the options the scene recommends (Scene.recommended_treatment)
    TREATMENT = {"delta-isph": dict(THREE_OPTIONS)}

    def recommended_treatment(self, scheme):
        """For delta-isph: the wall contact (0.75 dx), the pair separation (0.5 dx) and the
        volume correction (beta = 0.02, per time); nothing for the other schemes.

        Why: where the surge hits the far wall and climbs it, and where the jet falls back,
        the paper's scheme (``**PAPER_ONLY``) lets particles into a wall (the wall rows push
        only on a particle whose neighbours give it pressure) and lets pairs form (two
        particles on one point get no kernel gradient from each other), and delta-isph then
        runs away late in some runs: at some resolutions, not the same ones on every machine.
        With the three options the dam breaks of the stability scan complete at every
        resolution, the surge front is closer to the MPS one and the water spreads less; at a
        step far above the rule's they hold a run that is wrong (lesson 07), and at CFL 2 the
        contact doubles the front error. brookshaw-isph completes without them, and its front
        and volume are worse with them. The measurements: ``data/bench/README.md`` ("The dam
        break: the recommended options").
        """
        return super().recommended_treatment(scheme)

    def reference_value(self):
        return self.column_width

    @property
    def length(self):
        return self.tank_length if self.tank_length is not None else 4.0 * self.column_width

    @property
    def column_height(self):
        return self.aspect * self.column_width

    @property
    def wall_height(self):
        return self.tank_height if self.tank_height is not None else 1.5 * self.column_height

    @property
    def wall_top(self):
        """Height of the walls' lattice top (and of the lid): ``wall_height`` rounded up to
        a whole number of dx."""
        return self.dx * math.ceil(self.wall_height / self.dx)

    def validate(self):
        if self.length < self.column_width + 4 * self.dx:
            raise ValueError(f"tank_length {self.length:g} m must exceed column_width "
                             f"{self.column_width:g} m by a few particles")
        if self.wall_height < self.column_height:
            raise ValueError(f"tank_height {self.wall_height:g} m is below the column height "
                             f"{self.column_height:g} m")
        for name, x, y in self.probes or ():
            if not (0.0 <= x <= self.length and 0.0 <= y <= self.wall_height):
                raise ValueError(f"probe {name} at ({x:g}, {y:g}) m is outside the tank "
                                 f"[0, {self.length:g}] x [0, {self.wall_height:g}] m")
        for name, x in self.gauges or ():
            if not 0.0 <= x <= self.length:
                raise ValueError(f"gauge {name} at x = {x:g} m is outside the tank "
                                 f"[0, {self.length:g}] m")

    def probe_locations(self):
        a = self.column_width
        pp = self.probes
        gg = self.gauges
        pp = [("P1", self.length, 0.1 * a)] if pp is None else pp
        gg = [("H1", 2.0 * a)] if gg is None else gg
        return pp, gg

    def build(self, wall_layers):
        dx, a = self.dx, self.column_width
        fx, fy = block(0.0, a, 0.0, self.column_height, dx)
        top = self.wall_top
        wx, wy = tank_walls(0.0, self.length, 0.0, top, dx, wall_layers, lid=self.lid)
        top_fluid = dx * round(self.column_height / dx)     # the lattice column's top
        hyd = lambda y: self.rho * self.g * np.maximum(top_fluid - y, 0.0)  # noqa: E731
        state = make_state((fx, fy), (0 * fx, 0 * fy), hyd(fy), (wx, wy), 0 * wx, dx)
        m = dx * wall_layers   # a fluid particle beyond the wall particles went through
        model = Model(dx=dx, h=self.h, kernel=self.kernel, rho=self.rho, nu=self.nu,
                      g=(0.0, -self.g), periodic=None, has_walls=True, no_slip=True,
                      closed_box=False,
                      velocity_scale=math.sqrt(2.0 * self.g * self.column_height),
                      pressure_scale=self.rho * self.g * self.column_height,
                      domain=(-m, self.length + m, -m, top + 10 * self.column_height),
                      outflow=not self.lid)
        return model, state

    def front(self, state):
        """Leading edge x of the fluid touching the floor region, + dx/2 (so Z(0) = 1)."""
        f = state.is_fluid & (state.y < 0.5 * self.column_width)
        if not f.any():
            return float("nan")
        return float(np.max(state.x[f])) + 0.5 * self.dx

    def step_series(self, state, model):
        a = self.column_width
        return {"T": state.t * math.sqrt(2 * self.g / a), "Z": self.front(state) / a}

    def metrics(self, result):
        T = np.asarray(result.series["T"])
        Z = np.asarray(result.series["Z"])
        # one sample per 0.1 of T (and the last one)
        keep = np.r_[True, np.diff(np.floor(T / 0.1)) > 0]
        keep[-1] = True
        out = {"front_positions": [[round(float(t), 4), round(float(z), 4)]
                                   for t, z in zip(T[keep], Z[keep])]}
        if self.aspect == 2.0:
            out.update(self._reference_fronts(T, Z))
        return out

    @staticmethod
    def _reference_fronts(T, Z):
        """Front against K&O's MPS computation and Martin & Moyce (T <= 2.8), if found."""
        out = {}
        for key, name, field in (("front_vs_mps_max_abs_dZ", "koshizuka-oka-mps", "difference"),
                                 ("front_vs_martin_moyce_relative",
                                  "martin-moyce-2.25in", "relative")):
            try:
                cmp = front_comparison(T, Z, name, t_max=2.8)
            except FileNotFoundError:
                continue
            if len(cmp["T"]):
                v = cmp[field]
                out[key] = (float(np.max(np.abs(v))) if field == "difference"
                            else [[round(float(t), 3), round(float(x), 4)]
                                  for t, x in zip(cmp["T"], v)])
        return out
