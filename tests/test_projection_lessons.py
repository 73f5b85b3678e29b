"""The small particle sets and the geometric free-surface reference of the projection lessons
(isph_teach.studies.projection_lessons; notebooks 01 and 02)."""
import numpy as np
import pytest

from isph_teach.scenes.geometry import block
from isph_teach.sph import operators as op
from isph_teach.studies.projection_lessons import (compression_pressure, detection_report,
                                                   disordered_patch, exposed_particles,
                                                   lattice_disk)


def test_disordered_patch_is_reproducible_bounded_and_truncated():
    x, y, vol, pairs = disordered_patch(n=10, dx=0.1, jitter=0.3, seed=4)
    x2, y2, _, _ = disordered_patch(n=10, dx=0.1, jitter=0.3, seed=4)
    assert np.array_equal(x, x2) and np.array_equal(y, y2)
    lx, ly = block(0.0, 1.0, 0.0, 1.0, 0.1)
    assert x.size == 100 and np.allclose(vol, 0.01)
    assert np.max(np.abs(x - lx)) <= 0.03 + 1e-12 and np.max(np.abs(y - ly)) <= 0.03 + 1e-12
    assert np.max(np.abs(x - lx)) > 0.02                # it is disordered
    assert pairs.h == pytest.approx(0.13)
    div_r = op.position_divergence(pairs, vol)
    assert div_r.min() < 1.5 < div_r.max()             # free edges and a full interior


def test_adjointness_and_the_constant_on_the_patches():
    x, y, vol, pairs = disordered_patch(seed=2)
    rng = np.random.default_rng(0)
    p, ux, uy = rng.normal(size=(3, x.size))
    d = op.divergence_minus(pairs, vol, ux, uy)
    gx, gy = op.gradient_plus(pairs, vol, p)
    assert abs(np.sum(vol * p * d) + np.sum(vol * (ux * gx + uy * gy))) \
        < 1e-13 * np.sum(np.abs(vol * p * d))
    # without jitter: a lattice, G+{1} = 0 a support away from the edges, ~1/h on them
    xl, yl, vl, pl = disordered_patch(n=16, dx=0.1, jitter=0.0)
    g1 = np.hypot(*op.gradient_plus(pl, vl, np.ones(xl.size)))
    depth = np.minimum.reduce([xl, 1.6 - xl, yl, 1.6 - yl])
    assert g1[depth > 2 * pl.h].max() < 1e-12
    assert np.median(g1[depth < 0.1]) * pl.h > 0.5


def test_lattice_disk_and_its_compression_pressure():
    x, y, vol, pairs = lattice_disk(radius=1.0, dx=0.125)
    r = np.hypot(x, y)
    assert r.max() < 1.0 and r.max() > 1.0 - 0.125
    assert np.allclose(np.sort(x), np.sort(-x)) and np.allclose(np.sort(x), np.sort(y))
    rho, c, dt = 1000.0, 2.0, 1e-3
    assert compression_pressure(1.0, 0.0, 1.0, rho, c, dt) == 0.0
    assert compression_pressure(0.0, 0.0, 1.0, rho, c, dt) == pytest.approx(rho * c / (2 * dt))
    # Laplacian -2 rho c / dt (= (rho/dt) div u* for u* = -c r), by central differences
    e = 1e-3
    lap = sum(compression_pressure(0.3 + a, 0.2 + b, 1.0, rho, c, dt)
              for a, b in ((e, 0), (-e, 0), (0, e), (0, -e)))
    lap = (lap - 4 * compression_pressure(0.3, 0.2, 1.0, rho, c, dt)) / e**2
    assert lap == pytest.approx(-2 * rho * c / dt, rel=1e-6)


def test_exposed_particles_of_a_block_with_holes():
    dx = 0.1
    x, y = block(0.0, 1.0, 0.0, 1.0, dx)
    ring = (x < dx) | (x > 1 - dx) | (y < dx) | (y > 1 - dx)
    assert np.array_equal(exposed_particles(x, y, dx), ring)
    # one missing particle leaves a pocket too small to be air
    keep = np.hypot(x - 0.55, y - 0.55) > 1e-9
    assert np.array_equal(exposed_particles(x[keep], y[keep], dx), ring[keep])
    # a 2 x 2 hole is air: its four-neighbours are exposed, particles two rows away are not
    hole = (np.abs(x - 0.5) < dx) & (np.abs(y - 0.5) < dx)
    e = exposed_particles(x[~hole], y[~hole], dx)
    xs, ys = x[~hole], y[~hole]
    cx, cy = np.abs(xs - 0.5), np.abs(ys - 0.5)
    beside = ((cx < dx) & (cy < 2 * dx)) | ((cy < dx) & (cx < 2 * dx))
    assert np.all(e[beside & ~ring[~hole]])
    far = (np.maximum(cx, cy) > 2.5 * dx) & ~ring[~hole]
    assert not np.any(e[far])


def test_exposed_particles_ignore_air_behind_walls():
    dx = 0.1
    fx, fy = block(0.0, 1.0, 0.0, 1.0, dx)
    wx, wy = block(-0.3, 0.0, 0.0, 1.0, dx)            # a wall on the left, three layers
    x, y = np.concatenate([fx, wx]), np.concatenate([fy, wy])
    e = exposed_particles(x, y, dx)[: fx.size]
    assert not np.any(e[(fx < dx) & (fy > dx) & (fy < 1 - dx)])   # against the wall
    assert np.all(e[fx > 1 - dx]) and np.all(e[fy > 1 - dx])       # free sides


def test_disk_detection_agrees_with_the_geometry():
    x, y, vol, pairs = lattice_disk(radius=1.0, dx=1.0 / 16)
    flagged = op.position_divergence(pairs, vol) < 1.5
    exposed = exposed_particles(x, y, 1.0 / 16)
    rep = detection_report(flagged, exposed, np.ones(x.size, np.bool_))
    assert rep["flagged"] == rep["exposed"] == rep["agree"] > 0
    assert rep["false_positive"] == rep["false_negative"] == 0


def test_detection_report_counts_on_the_fluid_only():
    fluid = np.array([True, True, True, True, False])
    detected = np.array([True, True, False, False, True])
    exposed = np.array([True, False, True, False, True])
    assert detection_report(detected, exposed, fluid) == {
        "flagged": 2, "exposed": 2, "agree": 1, "false_positive": 1, "false_negative": 1}
