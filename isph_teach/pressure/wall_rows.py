r"""The pressure system's wall rows: how deep they reach, and how wall pressure follows the fluid.

Wall particles never move. Their pressure is an unknown of the pressure system, tied to the
fluid by the extrapolation of Adami, Hu & Adams (2012, J. Comput. Phys. 231, eq. 27) for a
wall at rest:

.. math::  p_w \sum_f W_{wf} - \sum_f W_{wf}\, p_f = \rho\, \mathbf g \cdot \sum_f \mathbf r_{wf} W_{wf}

(rows divided by :math:`\sum_f W_{wf}` so that their diagonal is 1). Wall particles with a
fluid neighbour are *level 1*. The delta term of delta-ISPH also needs G- at level-1 wall
particles, whose support reaches one kernel radius deeper: those *level 2* wall particles
take the same extrapolation from their level-1 neighbours. The rule is exact for a
hydrostatic field ``p = rho g (H - y)`` whatever the weights. All other wall particles get
``p = 0`` and do not touch the fluid.
"""
import numpy as np
from numba import njit

from ..jit import JIT_FLAGS


@njit(**JIT_FLAGS)
def wall_levels(start, nbr, is_fluid, need_level2):
    """0 for fluid or unused wall particles, 1 next to fluid, 2 next to level 1."""
    n = len(start) - 1
    level = np.zeros(n, np.int64)
    for i in range(n):
        if is_fluid[i]:
            continue
        for k in range(start[i], start[i + 1]):
            if is_fluid[nbr[k]]:
                level[i] = 1
                break
    if need_level2:
        for i in range(n):
            if is_fluid[i] or level[i] == 1:
                continue
            for k in range(start[i], start[i + 1]):
                if level[nbr[k]] == 1:
                    level[i] = 2
                    break
    return level


@njit(**JIT_FLAGS)
def _wall_rows(start, nbr, rx, ry, w, level, is_fluid, rho, gx, gy, ax, ay):
    n = len(start) - 1
    count = 0
    for i in range(n):
        if level[i] > 0:
            count += start[i + 1] - start[i] + 1
    rows = np.empty(count, np.int64)
    cols = np.empty(count, np.int64)
    vals = np.empty(count)
    rhs = np.zeros(n)
    m = 0
    for i in range(n):
        if level[i] == 0:
            continue
        wsum = 0.0
        s = 0.0
        first = m
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            use = is_fluid[j] if level[i] == 1 else level[j] == 1
            if use:
                rows[m] = i
                cols[m] = j
                vals[m] = -w[k]
                m += 1
                wsum += w[k]
                if level[i] == 1:
                    s += w[k] * (ax[j] * rx[k] + ay[j] * ry[k])
                else:
                    s += w[k] * (gx * rx[k] + gy * ry[k])
        for q in range(first, m):
            vals[q] /= wsum
        rows[m] = i
        cols[m] = i
        vals[m] = 1.0
        m += 1
        rhs[i] = rho * s / wsum
    return rows[:m], cols[:m], vals[:m], rhs


def wall_pressure_rows(pairs, level, is_fluid, rho, g, accel=None):
    """COO triplets (rows, cols, values) and right-hand side of the wall rows.

    ``accel`` (ax, ay per particle) replaces g in the level-1 rows by a per-fluid-particle
    vector: the Brookshaw scheme passes u*/dt, which makes the row the discrete Neumann
    condition dp/dn = (rho/dt) u*.n of the projection (it reduces to Adami's g at rest).
    """
    gx, gy = float(g[0]), float(g[1])
    if accel is None:
        accel = (np.full(pairs.n, gx), np.full(pairs.n, gy))
    return _wall_rows(pairs.start, pairs.nbr, pairs.rx, pairs.ry, pairs.w, level,
                      is_fluid, rho, gx, gy, np.ascontiguousarray(accel[0], dtype=np.float64),
                      np.ascontiguousarray(accel[1], dtype=np.float64))


def wall_layers_needed(h, dx, reach):
    """Number of wall layers so that every support that the scheme evaluates is full.

    ``reach`` is how many kernel radii (2h) the scheme's stencil reaches into a wall:
    1 for D-G+ with fluid-only correction and for Brookshaw, 2 with the delta term.
    """
    return int(np.ceil(reach * 2.0 * h / dx - 1e-9))
