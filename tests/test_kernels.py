import numpy as np
import pytest

from isph_teach.sph.kernels import KERNELS, kernel_dwdr, kernel_sigma, kernel_w


def _radial(fun, h, code, n=40001):
    r = np.linspace(0, 2 * h, n)
    return r, np.array([fun(x, h, code) for x in r])


@pytest.mark.parametrize("name", list(KERNELS))
def test_normalisation_and_derivative(name):
    code, h = KERNELS[name].code, 0.7
    r, w = _radial(kernel_w, h, code)
    assert np.trapezoid(w * 2 * np.pi * r, r) == pytest.approx(1.0, abs=1e-8)
    _, dw = _radial(kernel_dwdr, h, code)
    assert np.all(dw <= 0)
    assert np.allclose(np.gradient(w, r)[5:-5], dw[5:-5], atol=1e-4 * np.abs(dw).max())
    assert kernel_w(2 * h, h, code) == 0.0 and kernel_dwdr(2.5 * h, h, code) == 0.0


@pytest.mark.parametrize("name, ratio", [("wendland_c2", 0.52705), ("cubic_spline", 0.56243)])
def test_sigma_matches_method_notes(name, ratio):
    assert kernel_sigma(2.0, name) / 2.0 == pytest.approx(ratio, abs=2e-5)


def test_lattice_moments():
    # first moment vanishes by symmetry; second moment sum -omega f x^2 is 1 to 3 % at h = 1.3 dx
    code, h = 0, 1.3
    i, j = np.meshgrid(np.arange(-4, 5), np.arange(-4, 5))
    x, y = i.ravel().astype(float), j.ravel().astype(float)
    r = np.hypot(x, y)
    m = r > 0
    f = np.array([kernel_dwdr(v, h, code) / v for v in r[m]])
    assert abs(np.sum(f * x[m])) < 1e-12
    bxx = -np.sum(f * x[m] ** 2)
    assert 0.97 < bxx < 0.98


def test_unknown_kernel_is_a_clear_error():
    from isph_teach.sph.kernels import kernel_code
    with pytest.raises(ValueError, match="unknown kernel 'gauss'"):
        kernel_code("gauss")


def test_every_registered_kernel_has_its_compiled_branch_and_others_give_nan():
    # a kernel added to KERNELS without its branch in kernel_w / kernel_dwdr gives NaN,
    # never another kernel's values
    codes = [k.code for k in KERNELS.values()]
    assert len(set(codes)) == len(codes)
    for k in KERNELS.values():
        assert np.isfinite(kernel_w(0.5, 1.0, k.code)) and kernel_w(0.5, 1.0, k.code) > 0
        assert np.isfinite(kernel_dwdr(0.5, 1.0, k.code))
    unknown = max(codes) + 1
    assert np.isnan(kernel_w(0.5, 1.0, unknown)) and np.isnan(kernel_dwdr(0.5, 1.0, unknown))


def test_an_unknown_kernel_name_stops_a_scene_at_once():
    from isph_teach import make_scene
    with pytest.raises(ValueError, match="unknown kernel 'gauss'"):
        make_scene("hydrostatic", 8, kernel="gauss")
