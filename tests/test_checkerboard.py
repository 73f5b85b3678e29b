"""The checkerboard mode of the pressure matrix on a periodic lattice
(isph_teach.studies.checkerboard, used by notebooks/03_checkerboarding.ipynb)."""
import numpy as np
import pytest

from isph_teach.sph.operators import gradient_plus, laplacian_brookshaw
from isph_teach.studies import checkerboard as cb


@pytest.fixture(scope="module")
def lat():
    return cb.periodic_lattice(24)


def test_checkerboard_is_an_eigenvector_of_the_package_matrix(lat):
    p = cb.checkerboard(lat)
    wide, compact = cb.lattice_symbols(lat, np.pi / lat.dx, np.pi / lat.dx)
    for delta in (0.0, 0.02, 0.3):
        A = cb.pressure_matrix(lat, delta)
        lam = cb.rayleigh_quotient(A, p)
        # an eigenvector: A p = lambda p everywhere, with the symbol's eigenvalue
        assert np.allclose(A @ p, lam * p, atol=1e-9 * max(compact, 1.0))
        assert lam == pytest.approx((1 - delta) * wide + delta * compact, rel=1e-9,
                                    abs=1e-9)


def test_the_wide_stencil_does_not_see_the_checkerboard(lat):
    p = cb.checkerboard(lat)
    gx, gy = gradient_plus(lat.pairs, lat.vol, p)
    scale = np.abs(cb.gradient_plus_pairs(lat, p, 0)[1]).max()
    assert scale > 0
    assert np.abs(gx).max() < 1e-12 * scale and np.abs(gy).max() < 1e-12 * scale
    # while the compact Laplacian sees it at full strength
    lap = laplacian_brookshaw(lat.pairs, lat.vol, p)
    wide, compact = cb.lattice_symbols(lat, np.pi / lat.dx, np.pi / lat.dx)
    assert wide < 1e-20 * compact
    assert np.allclose(-lap, compact * p, rtol=1e-10)


def test_rayleigh_quotient_ratio_checkerboard_over_smooth(lat):
    cbd, sm = cb.checkerboard(lat), cb.smooth_mode(lat)
    A0 = cb.pressure_matrix(lat, 0.0)
    A2 = cb.pressure_matrix(lat, 0.02)
    r_smooth = cb.rayleigh_quotient(A0, sm)
    # the smooth mode costs about (2 pi / L)^2 = 39.5 (the wide stencil says 36)
    assert 30.0 < r_smooth < 40.0
    assert cb.rayleigh_quotient(A0, cbd) / r_smooth < 1e-10
    # with delta = 0.02 at n = 24 the checkerboard costs more than the smooth mode, which
    # barely moves
    assert cb.rayleigh_quotient(A2, cbd) / cb.rayleigh_quotient(A2, sm) > 1.0
    assert cb.rayleigh_quotient(A2, sm) == pytest.approx(r_smooth, rel=0.01)


def test_both_assembly_paths_give_the_same_matrix(lat):
    for delta in (0.0, 0.1):
        a = cb.pressure_matrix(lat, delta, method="direct-numba")
        b = cb.pressure_matrix(lat, delta, method="products")
        assert abs(a - b).max() < 1e-10 * abs(b).max()


def test_on_the_lattice_the_delta_matrix_blends_wide_and_compact(lat):
    from isph_teach.pressure.matrices import OperatorMatrices
    ops = OperatorMatrices(lat.pairs, lat.vol)
    A0 = cb.pressure_matrix(lat, 0.0)
    delta = 0.2
    blend = (1 - delta) * A0 - delta * ops.laplacian
    assert abs(cb.pressure_matrix(lat, delta) - blend).max() < 1e-10 * abs(blend).max()


def test_low_end_of_the_spectrum(lat):
    A0 = cb.pressure_matrix(lat, 0.0)
    w, V = cb.lowest_modes(A0, 30)
    smooth = cb.rayleigh_quotient(A0, cb.smooth_mode(lat))
    # four null modes (constant, two stripes, checkerboard), then odd/even modes only
    assert np.all(np.abs(w[:4]) < 1e-10 * smooth)
    assert w[4] > 1e-6 * smooth
    fractions = [cb.odd_even_fraction(lat, V[:, k]) for k in range(4, 30)]
    assert min(fractions) > 0.99 and w[29] < 0.1 * smooth
    # the null space holds the three odd/even modes exactly
    for mode in (cb.checkerboard(lat), cb.stripes(lat, "x"), cb.stripes(lat, "y")):
        proj = V[:, :4] @ (V[:, :4].T @ mode)
        assert np.allclose(proj, mode, atol=1e-8)
    # with delta the only null mode left is the constant
    w2, V2 = cb.lowest_modes(cb.pressure_matrix(lat, 0.02), 2)
    assert abs(w2[0]) < 1e-10 * smooth and w2[1] > 0.9 * smooth
    assert np.allclose(np.abs(V2[:, 0]), 1 / np.sqrt(lat.size))


def test_odd_even_fraction_and_lattice_checks(lat):
    assert cb.odd_even_fraction(lat, cb.smooth_mode(lat)) < 1e-12
    assert cb.odd_even_fraction(lat, cb.checkerboard(lat) * np.cos(2 * np.pi * lat.y)) \
        > 1 - 1e-12
    with pytest.raises(ValueError, match="even"):
        cb.periodic_lattice(15)
    off, terms = cb.gradient_plus_pairs(lat, cb.smooth_mode(lat), 5)
    gx, gy = gradient_plus(lat.pairs, lat.vol, cb.smooth_mode(lat))
    assert np.allclose(terms.sum(axis=0), [gx[5], gy[5]], atol=1e-12)
    assert np.allclose(np.abs(off), np.round(np.abs(off)), atol=1e-9)


def test_pressure_fluctuation_finds_a_checkerboard_in_the_tank():
    from isph_teach import make_scene
    from isph_teach.pressure.wall_rows import wall_layers_needed
    scene = make_scene("hydrostatic", 16, packing="square")
    model, state = scene.build(wall_layers_needed(scene.h, scene.dx, 1))
    smooth = cb.pressure_fluctuation(state, model)
    assert np.sqrt(np.mean(smooth ** 2)) < 0.01
    f = state.is_fluid
    a = np.round(state.x / scene.dx - 0.5).astype(int)
    b = np.round(state.y / scene.dx - 0.5).astype(int)
    state.p[f] += 0.05 * model.pressure_scale * (-1.0) ** (a[f] + b[f])
    rough = cb.pressure_fluctuation(state, model)
    assert np.sqrt(np.mean(rough ** 2)) > 0.03
