r"""Particle shifting (Lind et al. 2012; in the form of Skillen et al. 2013).

.. math:: \delta \mathbf r_i = -A\, h\, |\mathbf u_i|\, \Delta t\, \nabla C_i, \qquad
          \nabla C_i = \sum_j \omega_j \nabla W_{ij}

(fluid and wall neighbours), so particles drift from crowded to sparse regions. On a
free-surface particle only the tangential part is kept (the normal is
:math:`-\nabla C/|\nabla C|`), so the surface is not smeared outward. Each shift is capped at
0.2 dx.

With ``correct_velocity`` the velocity is carried to the shifted position by a first-order
Taylor step, as Lind et al. (2012) do for all flow variables:

.. math:: \mathbf u_i \leftarrow \mathbf u_i + (\delta \mathbf r_i \cdot \nabla)\, \mathbf u_i,
          \qquad \nabla \mathbf u_i = \mathbf L_i\, G^-\{\mathbf u\}_i

with the renormalised (first-order exact) gradient. Without it, a shifted particle keeps the
velocity of the place it left; in a sheared flow that mixes momentum across the shear and
acts like an extra viscosity (measured on Taylor-Green, see the scene's docstring).
"""
import numpy as np

from ..sph.operators import gradient_minus_renormalised, gradient_plus, renormalisation_matrices


def shift_positions(state, pairs, model, coefficient, dt, surface, correct_velocity):
    """Shift the fluid particles of ``state`` in place; ``pairs`` are those of the current
    positions. Returns the largest shift divided by dx."""
    f = state.is_fluid
    ones = np.ones(state.n)
    # sum_j omega_j grad W_ij = G+{1/2}
    cx, cy = gradient_plus(pairs, state.vol, 0.5 * ones)
    speed = np.hypot(state.ux, state.uy)
    d = coefficient * model.h * speed * dt
    sx, sy = -d * cx, -d * cy
    if surface is not None:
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
    sx = np.where(f, sx * scale, 0.0)
    sy = np.where(f, sy * scale, 0.0)
    if correct_velocity:
        L = renormalisation_matrices(pairs, state.vol)
        for u in (state.ux, state.uy):
            gx, gy = gradient_minus_renormalised(pairs, state.vol, u, L)
            u[f] += (sx * gx + sy * gy)[f]
    state.x[f] += sx[f]
    state.y[f] += sy[f]
    return float(np.max(np.hypot(sx, sy))) / model.dx if f.any() else 0.0
