"""psi_ij of eq. (12), pair by pair, against the (L - D+G-) form the pressure matrix uses."""
import numpy as np
import scipy.sparse as sp

from isph_teach.pressure.delta_term import delta_diffusion, psi
from isph_teach.pressure.matrices import OperatorMatrices
from isph_teach.pressure.system import AdjointPressureEquation
from isph_teach.sph import operators as op


def test_psi_sum_equals_the_matrix_term_on_a_truncated_random_set(random_patch):
    x, y, vol, pairs, rng = random_patch
    p = rng.normal(size=x.size)
    # pair by pair, psi_ij from eq. (12) written out here in plain numpy
    gmx, gmy = op.gradient_minus(pairs, vol, p)
    i = np.repeat(np.arange(pairs.n), np.diff(pairs.start))
    j = pairs.nbr
    r2 = pairs.rx ** 2 + pairs.ry ** 2
    ref_x = 2 * (p[j] - p[i]) * (-pairs.rx) / r2 - (gmx[i] + gmx[j])
    ref_y = 2 * (p[j] - p[i]) * (-pairs.ry) / r2 - (gmy[i] + gmy[j])
    px, py = psi(pairs, vol, p)
    assert np.allclose(px, ref_x, rtol=1e-12, atol=1e-12 * np.abs(ref_x).max())
    assert np.allclose(py, ref_y, rtol=1e-12, atol=1e-12 * np.abs(ref_y).max())
    # summed: the Brookshaw Laplacian minus D+G-, as operators and as the matrices
    term = delta_diffusion(pairs, vol, p)
    by_operators = op.laplacian_brookshaw(pairs, vol, p) - op.divergence_plus(
        pairs, vol, gmx, gmy)
    ops = OperatorMatrices(pairs, vol)
    by_matrices = (ops.laplacian - ops.d_plus_g_minus()) @ p
    scale = np.abs(term).max()
    assert np.allclose(term, by_operators, atol=1e-10 * scale)
    assert np.allclose(term, by_matrices, atol=1e-10 * scale)


def test_the_assembled_delta_part_of_the_system_is_minus_delta_times_psi_sum(random_patch):
    # all fluid, no walls: A(delta) - A(0) = -delta sum_j omega_j psi_ij . grad W_ij
    x, y, vol, pairs, rng = random_patch
    fluid = np.ones(x.size, np.bool_)
    level = np.zeros(x.size, np.int64)
    p = rng.normal(size=x.size)
    args = (pairs, vol, fluid, level, np.zeros(x.size), np.zeros(x.size), 1000.0, 0.01,
            (0.0, -9.81))
    a0 = AdjointPressureEquation(delta=0.0).assemble(*args).A
    a1 = AdjointPressureEquation(delta=0.3).assemble(*args).A
    solved = np.diff(pairs.start) > 0
    got = sp.csr_matrix(a1 - a0) @ p
    want = -0.3 * delta_diffusion(pairs, vol, p)
    assert np.allclose(got[solved], want[solved], atol=1e-9 * np.abs(want).max())


def test_psi_vanishes_for_a_linear_field_with_an_exact_gradient():
    # on a full lattice interior G- of a linear field is exact: psi . grad W = 0 pair by pair
    from isph_teach.sph.neighbours import find_pairs
    dx = 0.1
    g = np.arange(14) * dx
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    vol = np.full(x.size, dx * dx)
    pairs = find_pairs(x, y, 1.3 * dx)
    p = 3.0 * x - 2.0 * y
    term = delta_diffusion(pairs, vol, p)
    inner = (x > 0.55) & (x < 0.75) & (y > 0.55) & (y < 0.75)
    assert np.abs(term[inner]).max() < 1e-8 * np.abs(op.laplacian_brookshaw(
        pairs, vol, np.where(x > 0.65, 1.0, 0.0))).max()
