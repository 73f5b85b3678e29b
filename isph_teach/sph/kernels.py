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

A kernel is chosen by name outside the compiled loops (:func:`get_kernel`, an error for an
unknown name); the loops receive its integer code. A factory of loops per kernel (a closure
over the kernel's compiled W) was tried and dropped: numba's on-disk cache misses every
time for such closures (the closed-over dispatcher pickles differently in each process), so
every new Python session would compile the neighbour search, the probes and the gauges
again.
"""
import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..jit import JIT_FLAGS

SUPPORT_RADIUS = 2.0  # in units of h, for both kernels
WENDLAND_C2 = 0
CUBIC_SPLINE = 1


@dataclass(frozen=True)
class Kernel:
    """A kernel as the compiled loops see it: its name and the code they branch on."""

    name: str
    code: int

    @property
    def sigma_over_h(self):
        """sigma / h of the kernel (quadrature, see :func:`kernel_sigma`)."""
        return _sigma_over_h(self.code)


# The registry. The compiled loops (neighbour search, probes) evaluate W and W' through
# kernel_w / kernel_dwdr below, which have one branch per code and return NaN for any other
# code: a kernel added here without its branch there fails (NaN pressure, and
# tests/test_kernels.py), it never silently computes another kernel. (Why codes and not a
# compiled function per kernel: numba's cache cannot store a loop that closes over, or is
# given, another compiled function, so every process would compile the neighbour search
# again; see the module docstring.)
KERNELS = {k.name: k for k in (Kernel("wendland_c2", WENDLAND_C2),
                                Kernel("cubic_spline", CUBIC_SPLINE))}


def get_kernel(name):
    """The :class:`Kernel` of a name, with a readable error for unknown names."""
    try:
        return KERNELS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown kernel {name!r}; choose one of {sorted(KERNELS)}"
        ) from None


def kernel_code(name):
    """Integer code of a kernel name (what the compiled loops take)."""
    return get_kernel(name).code


@njit(**JIT_FLAGS)
def kernel_w(r, h, code):
    """W(r, h) for kernel ``code`` (WENDLAND_C2, CUBIC_SPLINE); 0 outside 2h, NaN for an
    unknown code."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if code == WENDLAND_C2:
        a = 1.0 - 0.5 * q
        return 7.0 / (4.0 * math.pi * h * h) * a * a * a * a * (2.0 * q + 1.0)
    if code == CUBIC_SPLINE:
        s = 10.0 / (7.0 * math.pi * h * h)
        if q < 1.0:
            return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        b = 2.0 - q
        return s * 0.25 * b * b * b
    return math.nan


@njit(**JIT_FLAGS)
def kernel_dwdr(r, h, code):
    """dW/dr for kernel ``code``; it is <= 0 everywhere, 0 outside 2h, NaN for an unknown
    code."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if code == WENDLAND_C2:
        a = 1.0 - 0.5 * q
        return -35.0 / (4.0 * math.pi * h * h * h) * q * a * a * a
    if code == CUBIC_SPLINE:
        s = 10.0 / (7.0 * math.pi * h * h * h)
        if q < 1.0:
            return s * (-3.0 * q + 2.25 * q * q)
        b = 2.0 - q
        return -s * 0.75 * b * b
    return math.nan


def kernel_sigma(h, name="wendland_c2"):
    """Kernel standard deviation sigma = sqrt((1/2) * integral of r^2 W 2 pi r dr), 2D."""
    return h * get_kernel(name).sigma_over_h


@functools.lru_cache(maxsize=None)
def _sigma_over_h(code, n=20001):
    r = np.linspace(0.0, SUPPORT_RADIUS, n)
    w = np.array([kernel_w(ri, 1.0, code) for ri in r])
    return math.sqrt(0.5 * np.trapezoid(r**2 * w * 2.0 * np.pi * r, r))
