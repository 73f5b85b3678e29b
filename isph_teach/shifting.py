r"""Particle shifting (Lind et al. 2012; in the form of Skillen et al. 2013).

.. math:: \delta \mathbf r_i = -A\, h\, |\mathbf u_i|\, \Delta t\, \nabla C_i, \qquad
          \nabla C_i = \sum_j \omega_j \nabla W_{ij}

(fluid and wall neighbours), so particles drift from crowded to sparse regions. On a
free-surface particle only the tangential part is kept (the normal is
:math:`-\nabla C/|\nabla C|`), so the surface is not smeared outward. Each shift is capped at
0.2 dx. The velocity is not re-interpolated to the shifted position (a simplification
of Lind et al.'s Taylor correction).
"""
import numpy as np

from .operators import gradient_plus


def shift_positions(state, pairs, model, scheme, dt, surface):
    f = state.is_fluid
    ones = np.ones(state.n)
    # sum_j omega_j grad W_ij = G+{1/2}
    cx, cy = gradient_plus(pairs, state.vol, 0.5 * ones)
    speed = np.hypot(state.ux, state.uy)
    d = scheme.shifting_coefficient * model.h * speed * dt
    sx, sy = -d * cx, -d * cy
    norm = np.hypot(cx, cy)
    s = surface & (norm > 0)
    nx = np.where(s, -cx / np.where(norm > 0, norm, 1.0), 0.0)
    ny = np.where(s, -cy / np.where(norm > 0, norm, 1.0), 0.0)
    dn = sx * nx + sy * ny
    sx -= dn * nx
    sy -= dn * ny
    cap = 0.2 * model.dx
    mag = np.hypot(sx, sy)
    scale = np.where(mag > cap, cap / np.where(mag > 0, mag, 1.0), 1.0)
    state.x[f] += (sx * scale)[f]
    state.y[f] += (sy * scale)[f]
