r"""Small particle sets and a geometric reference for the lessons on the projection
(notebooks 01 and 02): what the lessons need that the package does not already offer.

* :func:`disordered_patch` -- a jittered square of particles with free edges all round
  (no walls): the set on which the adjointness of G+ and D- (De Leffe et al., eqs. 4-5) is
  checked, since it holds for *any* particle set, truncated supports included;
* :func:`lattice_disk` -- a disk of lattice particles with a free edge, and
  :func:`compression_pressure`, the exact answer of the continuous projection for a
  uniform compression ``u* = -c r`` of that disk (p = 0 on its edge);
* :func:`exposed_particles` -- which particles touch a large empty region (the air), found
  from the geometry alone; a reference against which the free-surface detection of the
  usual ISPH (``div r < 1.5``) can be scored with :func:`detection_report`.
"""
import numpy as np
from scipy import ndimage

from ..scenes.geometry import block
from ..sph.neighbours import find_pairs


def disordered_patch(n=16, dx=0.1, jitter=0.3, h_factor=1.3, seed=1):
    """An ``n x n`` lattice of spacing ``dx`` (cell centres of [0, n dx]^2), each particle
    moved by a uniform random offset of up to ``jitter * dx`` in x and in y.

    Returns ``(x, y, vol, pairs)``: volumes dx^2, neighbour pairs for h = h_factor dx. No
    walls and no periodicity: the particles near the edges have truncated supports.
    """
    rng = np.random.default_rng(seed)
    x, y = block(0.0, n * dx, 0.0, n * dx, dx)
    x = x + rng.uniform(-jitter, jitter, x.size) * dx
    y = y + rng.uniform(-jitter, jitter, y.size) * dx
    vol = np.full(x.size, dx * dx)
    return x, y, vol, find_pairs(x, y, h_factor * dx)


def lattice_disk(radius=1.0, dx=1.0 / 16, h_factor=1.3):
    """Lattice particles (spacing ``dx``, cell centres) inside a circle of ``radius`` about
    the origin. Returns ``(x, y, vol, pairs)`` as :func:`disordered_patch`."""
    x, y = block(-radius, radius, -radius, radius, dx)
    keep = x * x + y * y < radius * radius
    x, y = x[keep].copy(), y[keep].copy()
    vol = np.full(x.size, dx * dx)
    return x, y, vol, find_pairs(x, y, h_factor * dx)


def compression_pressure(x, y, radius, rho, c, dt):
    r"""The pressure that makes ``u* = -c (x, y)`` divergence-free in a disk with p = 0 on
    its edge, from the continuous projection :math:`\nabla^2 p = (\rho/\Delta t)\nabla\cdot
    \mathbf u^* = -2\rho c/\Delta t`:

    .. math:: p = \frac{\rho c}{2\Delta t}\,(R^2 - x^2 - y^2).
    """
    return rho * c / (2.0 * dt) * (radius * radius - x * x - y * y)


def exposed_particles(x, y, dx, occupied_radius=0.75, min_air_area=2.0, cells_per_dx=4):
    """Particles that touch the air, from the positions alone.

    Every particle (fluid or wall) occupies a disk of ``occupied_radius * dx``; on a grid
    of ``cells_per_dx`` cells per dx, the empty cells that are connected (4-neighbour) into
    a region of at least ``min_air_area * dx^2`` are the air (smaller empty pockets, such
    as the gap a single missing particle leaves, are not). A particle is exposed when an
    air cell lies within ``(occupied_radius + 0.5) * dx`` of it: the first layer of a
    lattice is (its nearest air is ``occupied_radius * dx`` away), the second is not
    (``(1 + occupied_radius) * dx``). Returns a boolean array over all particles.

    With the default radius 0.75 dx the disks of a square lattice overlap (the largest gap
    is sqrt(2)/2 dx = 0.71 dx from a particle), so a lattice's interior has no empty cell.
    """
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    cell = dx / cells_per_dx
    rad = occupied_radius * dx
    pad = 3.0 * dx
    x0, y0 = x.min() - pad, y.min() - pad
    nx = int(np.ceil((x.max() + pad - x0) / cell)) + 1
    ny = int(np.ceil((y.max() + pad - y0) / cell)) + 1
    # distance from every grid cell centre to the nearest particle: rasterise the particles
    # as seeds, then an exact Euclidean distance transform (in cell units)
    seeds = np.ones((nx, ny), np.bool_)
    ix = np.clip(np.round((x - x0) / cell - 0.5).astype(np.int64), 0, nx - 1)
    iy = np.clip(np.round((y - y0) / cell - 0.5).astype(np.int64), 0, ny - 1)
    seeds[ix, iy] = False
    dist = ndimage.distance_transform_edt(seeds) * cell
    empty = dist > rad
    labels, count = ndimage.label(empty)
    if count == 0:
        return np.zeros(x.size, np.bool_)
    sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, count + 1))
    big = np.zeros(count + 1, np.bool_)
    big[1:] = sizes * cell * cell >= min_air_area * dx * dx
    air = big[labels]
    to_air = ndimage.distance_transform_edt(~air) * cell
    return to_air[ix, iy] <= rad + 0.5 * dx


def detection_report(detected, exposed, is_fluid):
    """Counts, over the fluid particles, of a free-surface detection against a reference:
    ``flagged``, ``exposed``, ``agree`` (both), ``false_positive`` (flagged, not exposed)
    and ``false_negative`` (exposed, not flagged)."""
    d = np.asarray(detected, np.bool_) & is_fluid
    e = np.asarray(exposed, np.bool_) & is_fluid
    return {"flagged": int(d.sum()), "exposed": int(e.sum()), "agree": int((d & e).sum()),
            "false_positive": int((d & ~e).sum()), "false_negative": int((e & ~d).sum())}
