"""Particle state and the numerical model (physics + discretisation) of a run."""
import math
from dataclasses import dataclass

import numpy as np

from .kernels import kernel_code, kernel_sigma, kernel_w


@dataclass
class State:
    """Flat float64 arrays over all particles (fluid first, then walls)."""

    x: np.ndarray
    y: np.ndarray
    ux: np.ndarray
    uy: np.ndarray
    p: np.ndarray
    is_fluid: np.ndarray
    vol: np.ndarray
    t: float = 0.0
    step: int = 0

    @property
    def n(self):
        return len(self.x)

    @property
    def n_fluid(self):
        return int(self.is_fluid.sum())

    def copy(self):
        return State(self.x.copy(), self.y.copy(), self.ux.copy(), self.uy.copy(),
                     self.p.copy(), self.is_fluid.copy(), self.vol.copy(), self.t, self.step)

    def keep(self, mask):
        """Keep only the particles where ``mask`` is True (in place, order preserved)."""
        for name in ("x", "y", "ux", "uy", "p", "is_fluid", "vol"):
            setattr(self, name, getattr(self, name)[mask])

    def arrays(self):
        """Arrays for a snapshot file: positions, velocities, pressure, particle kind."""
        return dict(x=self.x, y=self.y, ux=self.ux, uy=self.uy, p=self.p,
                    kind=np.where(self.is_fluid, 0, 1).astype(np.int8),
                    t=np.float64(self.t), step=np.int64(self.step))


def make_state(fluid_xy, fluid_u, fluid_p, wall_xy, wall_p, dx):
    fx, fy = fluid_xy
    wx, wy = wall_xy
    nf, nw = len(fx), len(wx)
    return State(
        x=np.concatenate([fx, wx]).astype(np.float64),
        y=np.concatenate([fy, wy]).astype(np.float64),
        ux=np.concatenate([fluid_u[0], np.zeros(nw)]).astype(np.float64),
        uy=np.concatenate([fluid_u[1], np.zeros(nw)]).astype(np.float64),
        p=np.concatenate([fluid_p, wall_p]).astype(np.float64),
        is_fluid=np.concatenate([np.ones(nf, np.bool_), np.zeros(nw, np.bool_)]),
        vol=np.full(nf + nw, dx * dx),
    )


@dataclass
class Model:
    """What the time step needs to know besides the particles."""

    dx: float
    h: float
    kernel: str
    rho: float
    nu: float
    g: tuple
    periodic: tuple | None     # (x0, x1, y0, y1, per_x, per_y) or None
    has_walls: bool
    no_slip: bool
    closed_box: bool
    velocity_scale: float
    pressure_scale: float
    domain: tuple              # (xmin, xmax, ymin, ymax): leaving it is an error ...
    outflow: bool = False      # ... unless True: then the particle is removed and counted
    kernel_sum_reference: float | None = None   # C_0 of the volume correction (run() sets it)

    def __post_init__(self):
        self.kernel_code = kernel_code(self.kernel)
        self.sigma = kernel_sigma(self.h, self.kernel)
        self.w0 = kernel_w(0.0, self.h, self.kernel_code)
        self.g_abs = math.hypot(*self.g)

    @property
    def speed_scale(self):
        """U of the run's checks: the larger of the scene's velocity scale and the pressure
        velocity sqrt(pressure_scale / rho) of eq. (9) (sqrt(g H) for a tank at rest)."""
        return max(self.velocity_scale, math.sqrt(self.pressure_scale / self.rho))

    def wrap(self, state):
        if self.periodic is None:
            return
        x0, x1, y0, y1, px, py = self.periodic
        if px:
            state.x[:] = x0 + np.mod(state.x - x0, x1 - x0)
        if py:
            state.y[:] = y0 + np.mod(state.y - y0, y1 - y0)
