"""Particle lattices of a scene: fluid blocks and fixed wall particles (geometry only; how
the pressure system treats walls is :mod:`isph_teach.pressure.wall_rows`)."""
import numpy as np


def block(x0, x1, y0, y1, dx):
    """Lattice points at cell centres of [x0, x1] x [y0, y1], spacing dx."""
    nx = max(int(round((x1 - x0) / dx)), 1)
    ny = max(int(round((y1 - y0) / dx)), 1)
    xs = x0 + dx * (np.arange(nx) + 0.5)
    ys = y0 + dx * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return gx.ravel().copy(), gy.ravel().copy()


def tank_walls(x0, x1, y0, top, dx, layers, lid=False):
    """Floor and two side walls of a tank [x0, x1] above y0, up to ``top``, ``layers`` deep;
    with ``lid``, also a roof above ``top``."""
    t = layers * dx
    xs = [(x0 - t, x1 + t), (x0 - t, x0), (x1, x1 + t)]
    ys = [(y0 - t, y0), (y0, top), (y0, top)]
    if lid:
        xs.append((x0 - t, x1 + t))
        ys.append((top, top + t))
    return lattice_walls(xs, ys, dx)


def lattice_walls(x_ranges, y_ranges, dx):
    """Wall particles on a dx lattice filling a union of rectangles.

    ``x_ranges[k], y_ranges[k]`` are the (lo, hi) limits of rectangle k; particle centres
    sit at lo + dx/2, lo + 3dx/2, ... Duplicate points where rectangles overlap are removed.
    """
    pts = []
    for (x0, x1), (y0, y1) in zip(x_ranges, y_ranges):
        nx = int(round((x1 - x0) / dx))
        ny = int(round((y1 - y0) / dx))
        if nx <= 0 or ny <= 0:
            continue
        xs = x0 + dx * (np.arange(nx) + 0.5)
        ys = y0 + dx * (np.arange(ny) + 0.5)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        pts.append(np.column_stack([gx.ravel(), gy.ravel()]))
    p = np.concatenate(pts)
    key = np.round(p / (1e-6 * dx)).astype(np.int64)
    _, idx = np.unique(key, axis=0, return_index=True)
    p = p[np.sort(idx)]
    return p[:, 0].copy(), p[:, 1].copy()
