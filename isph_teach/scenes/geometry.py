r"""Particle lattices of a scene: fluid blocks and fixed wall particles (geometry only; how
the pressure system treats walls is :mod:`isph_teach.pressure.wall_rows`).

Two packings, both with one particle per area :math:`\Delta x^2` (the volume every particle
carries):

* ``square``: centres on a :math:`\Delta x` grid, at the cell centres of a rectangle;
* ``hexagonal``: rows :math:`\ell = \sqrt3/2\, s` apart, each particle :math:`s` from its
  six neighbours, alternate rows shifted by :math:`s/2`, with
  :math:`s\,\ell = \Delta x^2`, i.e. :math:`s = (2/\sqrt3)^{1/2}\Delta x \approx 1.075
  \Delta x`, :math:`\ell \approx 0.931 \Delta x`. The lattice is anchored at an
  ``origin`` (row :math:`k` at :math:`y_0 + (k + 1/2)\ell`, particle :math:`i` at
  :math:`x_0 + (i + 1/2 \pm 1/4) s`, + on even rows), so fluid and walls built from the
  same origin are one lattice, and a wall face at :math:`x_0 + n s` lies between rows'
  particles :math:`s/4` and :math:`3s/4` from it on either side.

The square lattice under gravity is not a rest state of the schemes: a tank of water on it
starts to move and rearranges (:mod:`isph_teach.scenes.hydrostatic`); the hexagonal one,
the closest packing in the plane, stays at rest.
"""
import numpy as np

PACKINGS = ("hexagonal", "square")


def hexagonal_spacing(dx):
    """(s, row spacing) of the hexagonal lattice with one particle per area dx^2."""
    s = dx * np.sqrt(2.0 / np.sqrt(3.0))
    return s, dx * dx / s


def check_packing(packing):
    if packing not in PACKINGS:
        raise ValueError(f"packing must be one of {', '.join(PACKINGS)}, got {packing!r}")
    return packing


def hexagonal_points(x0, x1, y0, y1, dx, origin=(0.0, 0.0)):
    """Centres of the hexagonal lattice anchored at ``origin`` inside [x0, x1) x [y0, y1)."""
    s, row = hexagonal_spacing(dx)
    ox, oy = origin
    k = np.arange(int(np.floor((y0 - oy) / row)) - 1, int(np.ceil((y1 - oy) / row)) + 1)
    i = np.arange(int(np.floor((x0 - ox) / s)) - 1, int(np.ceil((x1 - ox) / s)) + 1)
    gi, gk = np.meshgrid(i, k, indexing="ij")
    x = ox + s * (gi + 0.5 + np.where(gk % 2 == 0, 0.25, -0.25))
    y = oy + row * (gk + 0.5)
    keep = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    return x[keep].copy(), y[keep].copy()


def block(x0, x1, y0, y1, dx, packing="square"):
    """Fluid particles filling [x0, x1] x [y0, y1]: the cell centres of a dx grid, or with
    ``packing`` 'hexagonal' the hexagonal lattice anchored at (x0, y0) (whole rows and
    columns only: make x1 - x0 and y1 - y0 whole numbers of s and of the row spacing)."""
    if check_packing(packing) == "hexagonal":
        return hexagonal_points(x0, x1, y0, y1, dx, origin=(x0, y0))
    nx = max(int(round((x1 - x0) / dx)), 1)
    ny = max(int(round((y1 - y0) / dx)), 1)
    xs = x0 + dx * (np.arange(nx) + 0.5)
    ys = y0 + dx * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return gx.ravel().copy(), gy.ravel().copy()


def tank_walls(x0, x1, y0, top, dx, layers, lid=False, packing="square"):
    """Floor and two side walls of a tank [x0, x1] above y0, up to ``top``, ``layers`` deep
    (``layers`` x dx thick); with ``lid``, also a roof above ``top``. ``packing``
    'hexagonal': the lattice anchored at (x0, y0), which a fluid block of the same packing
    anchored there continues."""
    t = layers * dx
    xs = [(x0 - t, x1 + t), (x0 - t, x0), (x1, x1 + t)]
    ys = [(y0 - t, y0), (y0, top), (y0, top)]
    if lid:
        xs.append((x0 - t, x1 + t))
        ys.append((top, top + t))
    return lattice_walls(xs, ys, dx, packing, origin=(x0, y0))


def lattice_walls(x_ranges, y_ranges, dx, packing="square", origin=(0.0, 0.0)):
    """Wall particles filling a union of rectangles.

    ``x_ranges[k], y_ranges[k]`` are the (lo, hi) limits of rectangle k. On the square
    lattice particle centres sit at lo + dx/2, lo + 3dx/2, ... of each rectangle; with
    ``packing`` 'hexagonal', at the points of the hexagonal lattice anchored at ``origin``
    inside it. Duplicate points where rectangles overlap are removed.
    """
    check_packing(packing)
    pts = []
    for (x0, x1), (y0, y1) in zip(x_ranges, y_ranges):
        if packing == "hexagonal":
            pts.append(np.column_stack(hexagonal_points(x0, x1, y0, y1, dx, origin)))
        elif round((x1 - x0) / dx) > 0 and round((y1 - y0) / dx) > 0:   # not an empty one
            pts.append(np.column_stack(block(x0, x1, y0, y1, dx)))
    return _unique(np.concatenate(pts), dx)


def _unique(p, dx):
    """x, y of the points p (n x 2), duplicates (closer than 1e-6 dx) removed, in order."""
    key = np.round(p / (1e-6 * dx)).astype(np.int64)
    _, idx = np.unique(key, axis=0, return_index=True)
    p = p[np.sort(idx)]
    return p[:, 0].copy(), p[:, 1].copy()
