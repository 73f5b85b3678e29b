r"""Smoothing kernels W(r, h) in two dimensions.

Two kernels are offered, both with compact support of radius :math:`2h`:

* Wendland C2 (default):
  :math:`W(q) = \frac{7}{4\pi h^2}\,(1-q/2)^4\,(2q+1)`, :math:`q = r/h \le 2`,
  :math:`\mathrm{d}W/\mathrm{d}r = -\frac{35}{4\pi h^3}\, q\,(1-q/2)^3`.
* cubic B-spline: :math:`W = \frac{10}{7\pi h^2}(1 - \tfrac32 q^2 + \tfrac34 q^3)` for
  :math:`q<1`, :math:`\frac{10}{7\pi h^2}\tfrac14 (2-q)^3` for :math:`1 \le q < 2`.

The kernel standard deviation (Violeau & Leroy 2015), used by the time-step rule and by the
diffusive term of eq. (8) of De Leffe et al., is
:math:`\sigma^2 = \frac{1}{d}\int r^2 W(r)\,\mathrm{d}V` with :math:`d = 2`; it is computed
by quadrature in :func:`kernel_sigma` (Wendland C2: :math:`\sigma/h = 0.52705`; cubic
spline: :math:`0.56243`).
"""
import functools
import math

import numpy as np
from numba import njit

from .jit import JIT_FLAGS

KERNELS = {"wendland_c2": 0, "cubic_spline": 1}
SUPPORT_RADIUS = 2.0  # in units of h, for both kernels


def kernel_code(name):
    """Integer code of a kernel name, with a readable error for unknown names."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(
            f"unknown kernel {name!r}; choose one of {sorted(KERNELS)}"
        ) from None


@njit(**JIT_FLAGS)
def kernel_w(r, h, code):
    """W(r, h) for kernel ``code`` (0: Wendland C2, 1: cubic spline); 0 outside 2h."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if code == 0:
        a = 1.0 - 0.5 * q
        return 7.0 / (4.0 * math.pi * h * h) * a * a * a * a * (2.0 * q + 1.0)
    s = 10.0 / (7.0 * math.pi * h * h)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    b = 2.0 - q
    return s * 0.25 * b * b * b


@njit(**JIT_FLAGS)
def kernel_dwdr(r, h, code):
    """dW/dr for kernel ``code``; it is <= 0 everywhere and 0 outside 2h."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if code == 0:
        a = 1.0 - 0.5 * q
        return -35.0 / (4.0 * math.pi * h * h * h) * q * a * a * a
    s = 10.0 / (7.0 * math.pi * h * h * h)
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    b = 2.0 - q
    return -s * 0.75 * b * b


def kernel_sigma(h, name="wendland_c2"):
    """Kernel standard deviation sigma = sqrt((1/2) * integral of r^2 W 2 pi r dr), 2D."""
    return h * _sigma_over_h(name)


@functools.lru_cache(maxsize=None)
def _sigma_over_h(name, n=20001):
    code = kernel_code(name)
    r = np.linspace(0.0, SUPPORT_RADIUS, n)
    w = np.array([kernel_w(ri, 1.0, code) for ri in r])
    return math.sqrt(0.5 * np.trapezoid(r**2 * w * 2.0 * np.pi * r, r))
