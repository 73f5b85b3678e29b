r"""An optional short-range separation of particle pairs (after Xu, Stansby & Laurence 2009).

Without it, fluid particles pair up: two particles much closer than dx feel almost no
pressure force from each other, since the kernel's gradient vanishes at r = 0 (Wendland C2:
:math:`W'(r) \propto r` near 0), so nothing pushes them apart, and pairs form wherever the
flow squeezes the particles (the surge front of a dam break, the run-up jets; in SPHERIC
Test 2 at H/dx 32 the closest fluid pair, ``min_fluid_distance_dx``, is below 0.01 dx within
0.5 s). A pair carries one particle's worth of resolution for two, and three particles on one
point make the pressure system singular.

After each step every fluid particle closer than :math:`r_c` (``pair_separation`` times dx) to
another particle, fluid or wall, is moved away from it, with the inverse-square law of Xu et
al. (2009), cut off at :math:`r_c` so that it vanishes for a particle at a normal distance:

.. math::  \delta\mathbf r_i = C\, U_{max}\,\Delta t \sum_{j:\ r_{ij} < r_c}
           \Big(\frac{r_c^2}{r_{ij}^2} - 1\Big)\,\frac{\mathbf r_{ij}}{r_{ij}}

with Xu et al.'s C = 0.04, :math:`U_{max}` the largest fluid speed, each shift capped at
0.2 dx (the cap of :mod:`isph_teach.schemes.shifting`). The distances are those of the step's
neighbour list (at r*, eq. 1). Two particles exactly on one point are pushed apart along x,
the lower index to the right. Velocities are not changed. Not part of the paper's method.
"""
import numpy as np
from numba import njit

from ..jit import JIT_FLAGS

XU_COEFFICIENT = 0.04
MAX_SHIFT_DX = 0.2


@njit(**JIT_FLAGS)
def _separation(start, nbr, rx, ry, is_fluid, rc):
    n = len(start) - 1
    sx = np.zeros(n)
    sy = np.zeros(n)
    rc2 = rc * rc
    for i in range(n):
        if not is_fluid[i]:
            continue
        for k in range(start[i], start[i + 1]):
            r2 = rx[k] * rx[k] + ry[k] * ry[k]
            if r2 >= rc2:
                continue
            if r2 < 1e-24 * rc2:          # on one point: push apart along x, by index
                sx[i] += 1e12 if i < nbr[k] else -1e12
                continue
            r = np.sqrt(r2)
            c = (rc2 / r2 - 1.0) / r
            sx[i] += c * rx[k]
            sy[i] += c * ry[k]
    return sx, sy


def separate_pairs(state, pairs, model, separation, dt):
    """Move the fluid particles of ``state`` that are closer than ``separation`` dx to another
    particle (module docstring); in place. Returns how many particles moved."""
    f = state.is_fluid
    if not f.any():
        return 0
    sx, sy = _separation(pairs.start, pairs.nbr, pairs.rx, pairs.ry, f, separation * model.dx)
    umax = float(np.max(np.hypot(state.ux[f], state.uy[f])))
    sx *= XU_COEFFICIENT * umax * dt
    sy *= XU_COEFFICIENT * umax * dt
    cap = MAX_SHIFT_DX * model.dx
    mag = np.hypot(sx, sy)
    scale = np.where(mag > cap, cap / np.where(mag > 0, mag, 1.0), 1.0)
    state.x += sx * scale
    state.y += sy * scale
    return int(np.count_nonzero(mag))
