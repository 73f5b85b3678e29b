import numpy as np
import pytest

from isph_teach.sph import operators as op
from isph_teach.pressure.matrices import OperatorMatrices


def test_adjointness_on_a_truncated_disordered_set(random_patch):
    x, y, vol, pairs, rng = random_patch
    p = rng.normal(size=x.size)
    ux, uy = rng.normal(size=x.size), rng.normal(size=x.size)
    gpx, gpy = op.gradient_plus(pairs, vol, p)
    gmx, gmy = op.gradient_minus(pairs, vol, p)
    lhs1 = np.sum(vol * p * op.divergence_minus(pairs, vol, ux, uy))
    rhs1 = -np.sum(vol * (ux * gpx + uy * gpy))
    lhs2 = np.sum(vol * p * op.divergence_plus(pairs, vol, ux, uy))
    rhs2 = -np.sum(vol * (ux * gmx + uy * gmy))
    scale = np.sum(np.abs(vol * p * op.divergence_minus(pairs, vol, ux, uy)))
    assert abs(lhs1 - rhs1) < 1e-13 * scale
    assert abs(lhs2 - rhs2) < 1e-13 * scale


def test_consistency_on_linear_and_constant_fields(random_patch):
    x, y, vol, pairs, _ = random_patch
    # interior particles: full support
    inner = (x > 0.35) & (x < 0.75) & (y > 0.35) & (y < 0.75)
    gx, gy = op.gradient_minus(pairs, vol, 3.0 * x - 2.0 * y)
    L = op.renormalisation_matrices(pairs, vol)
    gxr = L[:, 0] * gx + L[:, 1] * gy
    gyr = L[:, 2] * gx + L[:, 3] * gy
    active = ~((L[:, 0] == 1) & (L[:, 1] == 0) & (L[:, 3] == 1))  # det B > 0.1
    assert active.mean() > 0.95
    # renormalised: exact wherever it is active, free edges included
    assert np.allclose(gxr[active], 3.0) and np.allclose(gyr[active], -2.0)
    assert np.median(np.abs(gx[inner] - 3.0)) < 0.5   # plain, disordered: approximate
    # plain G- on a regular lattice interior: the lattice second moment (0.974 at h = 1.3 dx)
    from isph_teach.sph.neighbours import find_pairs
    g = np.arange(12) * 0.1
    lx, ly = (a.ravel() for a in np.meshgrid(g, g))
    lp = find_pairs(lx, ly, 0.13)
    lgx, lgy = op.gradient_minus(lp, vol, 3.0 * lx - 2.0 * ly)
    mid = (lx > 0.35) & (lx < 0.75) & (ly > 0.35) & (ly < 0.75)
    assert np.allclose(lgx[mid], 3.0 * 0.9739, rtol=1e-3)
    assert np.allclose(lgy[mid], -2.0 * 0.9739, rtol=1e-3)
    d = op.divergence_minus(pairs, vol, np.full(x.size, 2.0), np.full(x.size, -1.0))
    assert np.max(np.abs(d)) < 1e-12
    lap = op.laplacian_brookshaw(pairs, vol, x * x + y * y)  # exact Laplacian 4
    assert np.median(lap[inner]) == pytest.approx(4.0, rel=0.15)


def test_matrices_equal_pair_operators(random_patch):
    x, y, vol, pairs, rng = random_patch
    p = rng.normal(size=x.size)
    m = OperatorMatrices(pairs, vol)
    gx, gy = op.gradient_plus(pairs, vol, p)
    assert np.allclose(m.gx_plus @ p, gx) and np.allclose(m.gy_plus @ p, gy)
    gx, gy = op.gradient_minus(pairs, vol, p)
    assert np.allclose(m.gx_minus @ p, gx) and np.allclose(m.gy_minus @ p, gy)
    assert np.allclose(m.laplacian @ p, op.laplacian_brookshaw(pairs, vol, p))
    # G- = -(G+)^T for equal volumes: D- G+ is symmetric
    assert abs(m.gx_minus + m.gx_plus.T).max() < 1e-12 * abs(m.gx_plus).max()
