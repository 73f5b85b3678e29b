"""SPHERIC Test 2 (Kleefsman et al. 2005) as a 2D mid-plane section.

A 3.22 m x 1 m tank, open top; a water column x in [1.992, 3.22], 0.55 m deep, against the
right wall; a box (in 2D a step across the section) x in [0.6635, 0.8245], 0.161 m high, on
the floor. Pressure probes P1-P4 on the face toward the water (x = 0.8245) at
z = 0.021, 0.061, 0.101, 0.141; P5-P8 on the top (z = 0.161) at x = 0.8035, 0.7635, 0.7235,
0.6835. Height gauges H1-H4 at x = 0.496, 0.992, 1.488, 2.638 (each reports its wetted length
and, as H1_top..H4_top, its highest wet level: :mod:`isph_teach.simulation.probes`). Resolution = H / dx
with H = 0.55 m.

Discretisation. One dx lattice whose cell faces pass exactly through the box's front face
(x = 0.8245) and the floor (y = 0); the box is a *solid* block of wall particles on that
lattice in x; vertically its rows are evenly spaced by dy = 0.161 / floor(0.161 / dx)
(>= dx; 1.04 dx at H/dx = 32) from the floor, so that its top face is exactly z = 0.161
and its lowest row is (dx + dy)/2 above the floor's top row (no gap, no overlap); its
particles keep the volume dx^2 like every other particle.
The tank's end walls and the box's back face sit on the nearest lattice face to their
nominal position (within dx/2); ``geometry()`` gives the positions actually used.

The top is open (the end walls are ``wall_height`` high): water thrown over an end wall
leaves the tank. A fluid particle that passes an end wall's outer face is removed and
counted (``particles_removed``, per step in history.csv and in the summary) instead of
stopping the run (as in the open dam break: where it passes the face is not checked).

The 2D caveat: in the experiment the box is 0.403 m wide in a 1 m wide tank and water flows
round it; the section blocks the whole width, so it overestimates the blockage (more run-up
on the face, more water over the top, later and weaker flow behind the box).
"""
import math

import numpy as np

from ...sph.state import Model, make_state
from ..base import THREE_OPTIONS, Param, Scene
from ..geometry import lattice_walls
from .metrics import probe_metrics

PROBES = (("P1", 0.8245, 0.021), ("P2", 0.8245, 0.061), ("P3", 0.8245, 0.101),
          ("P4", 0.8245, 0.141), ("P5", 0.8035, 0.161), ("P6", 0.7635, 0.161),
          ("P7", 0.7235, 0.161), ("P8", 0.6835, 0.161))
GAUGES = (("H1", 0.496), ("H2", 0.992), ("H3", 1.488), ("H4", 2.638))


class Spheric2Scene(Scene):
    name = "spheric2"
    summary = ("SPHERIC Test 2 dam break against a box, 2D mid-plane section; probes P1-P8, "
               "gauges H1-H4 vs the Kleefsman et al. 2005 experiment")
    reference_length = "initial water depth H = 0.55 m"
    # the scene's figures need the fields at t = 0.9 s etc.: snapshot every 0.1 s
    snapshot_every = 0.1
    figures = "isph_teach.scenes.spheric2.figures:write_run_figures"
    rho = Param(1000.0, "kg/m^3", "density", 1e-3, 1e6)
    nu = Param(1e-6, "m^2/s", "kinematic viscosity (0: no viscous term)", 0.0, 10.0)
    g = Param(9.81, "m/s^2", "gravity (downwards)", 1e-3, 1e3)
    wall_height = Param(1.5, "m", "height of the end walls (experiment: 1 m; in 2D the "
                         "run-up on the left wall reaches 1 m at t = 0.93 s)",
                         0.6, 10.0)
    wall_safeguard = Param(False, "-", "mirror a fluid particle found inside a solid back "
                           "out (not the paper's method, counted as wall_corrections; the "
                           "scene's default before the recommended options held the run)",
                           kind="bool")
    TANK_LENGTH = 3.22
    DEPTH = 0.55
    COLUMN_X0 = 1.992
    BOX = (0.6635, 0.8245, 0.161)       # x0, x1, height

    # the options the scene recommends (Scene.recommended_treatment): what holds the run
    # without the mirror, measured in data/spheric2/README.md
    TREATMENT = {"delta-isph": dict(THREE_OPTIONS),
                 "brookshaw-isph": dict(THREE_OPTIONS),
                 "*": {k: THREE_OPTIONS[k] for k in ("wall_contact", "pair_separation")}}

    def reference_value(self):
        return self.DEPTH

    def recommended_treatment(self, scheme):
        """The wall contact (0.75 dx) and the pair separation (0.5 dx) for every scheme, and
        the volume correction (beta = 0.02, per time) for delta-isph and brookshaw-isph.

        Why: the jet that overtops the box lands as a sheet one or two particles thick, all
        free surface (p = 0), so the wall particles get no pressure to stop it and
        particles enter the floor (``wall_contact``); in the splash particles pair up, and two
        particles on one point get no kernel gradient from each other (``pair_separation``);
        and the water of delta-isph and brookshaw-isph spreads without the correction
        (delta-isph by 3-4 % over 6 s at H/dx 32, brookshaw-isph by 8 % at 64).
        Without them (``wall_contact=0, pair_separation=0, volume_correction=0``, the
        paper's scheme) delta-isph runs away after the impact unless the mirror
        (``wall_safeguard=on``) puts the particles back. The volume correction is left off
        for isph: it has not been measured with it here. For isph the
        separation has a price: at H/dx 16 its spatial pressure noise spiked to 6.6e4 rho g H
        at one step after the impact (1.3 with the contact alone, as with the mirror): a
        droplet of four spray particles, alone over the box and held 0.48 dx apart by the
        separation, at -39 MPa in the middle and +8.8 MPa around it; but
        with the contact alone its fixed-step run at H/dx 32 (0.5 ms, ILU) stopped at 1.14 s
        with the pressure NaN, and with both it completes (data/spheric2/README.md).
        """
        return super().recommended_treatment(scheme)

    def validate(self):
        if self.resolution < 6:
            raise ValueError(f"resolution {self.resolution:g} is too coarse for spheric2: the "
                             "box (0.161 m) must hold at least one particle; use >= 6")

    # ---- geometry on the lattice --------------------------------------------------------
    def _snap(self, x):
        """Nearest lattice face to x (faces at box front + k dx)."""
        x1 = self.BOX[1]
        return x1 + self.dx * round((x - x1) / self.dx)

    def geometry(self):
        """Faces actually used (m): tank ends, column start, box back/front/top."""
        return dict(tank_x0=self._snap(0.0), tank_x1=self._snap(self.TANK_LENGTH),
                    column_x0=self._snap(self.COLUMN_X0), box_x0=self._snap(self.BOX[0]),
                    box_x1=self.BOX[1], box_top=self.BOX[2], floor=0.0,
                    column_height=self.dx * round(self.DEPTH / self.dx))

    def resolved_parameters(self):
        out = super().resolved_parameters()
        out["geometry_used"] = self.geometry()
        return out

    def probe_locations(self):
        return list(PROBES), list(GAUGES)

    def wall_particles(self, layers):
        """Tank floor + end walls ``layers`` deep and the solid box (no duplicates)."""
        geo, dx = self.geometry(), self.dx
        x0, x1 = geo["tank_x0"], geo["tank_x1"]
        t = layers * dx
        top = dx * math.ceil(self.wall_height / dx)
        tx, ty = lattice_walls([(x0 - t, x1 + t), (x0 - t, x0), (x1, x1 + t)],
                               [(-t, 0.0), (0.0, top), (0.0, top)], dx)
        # box: columns of the lattice; rows evenly spaced by dy = top / floor(top / dx) >= dx
        # from the floor to the exact top face (a larger gap between the box's lowest row
        # and the floor was a tunnel: at H/dx = 32 delta-isph particles entered it at the
        # back corner and crossed the box, t = 1.2-1.3 s)
        bx0, bx1, btop = geo["box_x0"], geo["box_x1"], geo["box_top"]
        nx = int(round((bx1 - bx0) / dx))
        ny = max(int(np.floor(btop / dx + 1e-9)), 1)
        xs = bx0 + dx * (np.arange(nx) + 0.5)
        ys = (btop / ny) * (np.arange(ny) + 0.5)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        return np.r_[tx, gx.ravel()], np.r_[ty, gy.ravel()]

    def fluid_particles(self):
        geo, dx = self.geometry(), self.dx
        nx = int(round((geo["tank_x1"] - geo["column_x0"]) / dx))
        ny = int(round(geo["column_height"] / dx))
        xs = geo["column_x0"] + dx * (np.arange(nx) + 0.5)
        ys = dx * (np.arange(ny) + 0.5)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        return gx.ravel().copy(), gy.ravel().copy()

    def build(self, wall_layers):
        dx = self.dx
        fx, fy = self.fluid_particles()
        wx, wy = self.wall_particles(wall_layers)
        H = self.geometry()["column_height"]
        hyd = self.rho * self.g * np.maximum(H - fy, 0.0)
        state = make_state((fx, fy), (0 * fx, 0 * fy), hyd, (wx, wy), 0 * wx, dx)
        m = dx * wall_layers     # the outer faces of the end walls and of the floor
        geo = self.geometry()
        model = Model(dx=dx, h=self.h, kernel=self.kernel, rho=self.rho, nu=self.nu,
                      g=(0.0, -self.g), periodic=None, has_walls=True, no_slip=True,
                      closed_box=False, velocity_scale=math.sqrt(2.0 * self.g * self.DEPTH),
                      pressure_scale=self.rho * self.g * self.DEPTH,
                      domain=(geo["tank_x0"] - m, geo["tank_x1"] + m, -m, 10.0),
                      outflow=True)
        return model, state

    def after_step(self, state):
        """Safeguard against wall penetration; returns how many particles it moved.

        The wall rows do not stop every fast particle: at H/dx = 32 (delta-isph) the jet
        that overtops the box lands behind it at 4-6 m/s and single particles sank into the
        floor's particle layers, where their pressure exploded (1e9 Pa, dt -> 1e-6 s, then
        the particle left the domain; t = 1.08 s). A fluid particle found inside a solid
        (floor y < 0, end walls, box) is mirrored back across the nearest exposed face and
        loses its velocity component into the solid. (Mirrored, not put *on* the face:
        two particles put on the same corner coincide, and a zero distance makes the
        pressure system NaN - measured at t = 2.01 s.) Not part of the paper's method and off
        by default since the recommended options (:meth:`recommended_treatment`) hold the run;
        ``wall_safeguard=on`` switches it on, and the run's summary counts the corrections
        (``wall_corrections``) so that one sees how often it acts. Without it and without the
        options (the paper's scheme) delta-isph runs away before 6 s at
        H/dx 16 and 32 (when it does depends on the machine's rounding: t = 1.26 s and 2.06 s on an
        Intel Xeon, 2.50 s and 1.12 s on an AMD EPYC, with the same code); with
        ``pair_separation=0.5`` and ``volume_correction=0.02`` it reaches 6 s at 16 and 32,
        but not at 64 (1.19 s: a thin sheet landing behind the box, pressures of 75 MPa). The
        scheme option ``wall_contact`` (:mod:`isph_teach.schemes.wall_contact`) is the general
        form of this safeguard, which needs no geometry: with it alone delta-isph reaches 6 s
        at 16 (at 32 on an Intel Xeon; on an AMD EPYC two particles meet at 2.54 s, a pairing
        the contact does not treat); with all three options, at 16, 32 and 64.
        """
        if not self.wall_safeguard:
            return 0
        g = self.geometry()
        f = np.nonzero(state.is_fluid)[0]
        x, y = state.x[f], state.y[f]
        moved = np.zeros(len(f), np.bool_)
        m = y < 0.0                                           # floor
        y[m] = -y[m]
        state.uy[f[m]] = np.maximum(state.uy[f[m]], 0.0)
        moved |= m
        for face, side in ((g["tank_x0"], -1), (g["tank_x1"], 1)):   # end walls
            m = (x - face) * side > 0
            x[m] = 2.0 * face - x[m]
            ux = state.ux[f[m]]
            state.ux[f[m]] = np.minimum(ux, 0.0) if side > 0 else np.maximum(ux, 0.0)
            moved |= m
        bx0, bx1, bt = g["box_x0"], g["box_x1"], g["box_top"]
        m = (x > bx0) & (x < bx1) & (y < bt)                  # box: nearest of 3 faces
        if m.any():
            d = np.stack([x[m] - bx0, bx1 - x[m], bt - y[m]])
            k = np.argmin(d, axis=0)
            idx = f[m]
            xm, ym = x[m], y[m]
            xm[k == 0] = 2.0 * bx0 - xm[k == 0]
            xm[k == 1] = 2.0 * bx1 - xm[k == 1]
            ym[k == 2] = 2.0 * bt - ym[k == 2]
            x[m], y[m] = xm, ym
            state.ux[idx[k == 0]] = np.minimum(state.ux[idx[k == 0]], 0.0)
            state.ux[idx[k == 1]] = np.maximum(state.ux[idx[k == 1]], 0.0)
            state.uy[idx[k == 2]] = np.maximum(state.uy[idx[k == 2]], 0.0)
            moved |= m
        state.x[f], state.y[f] = x, y
        return int(moved.sum())

    def metrics(self, result):
        out = {"wall_corrections": int(result.scene_corrections)}
        out.update(probe_metrics(result.probes, result.history_arrays()))
        return out
