"""Pressure probes and height gauges (METHOD-NOTES §8).

A pressure probe reports the Shepard average of fluid pressure within one kernel support of
its point, sum_f p_f W / sum_f W (0, the gauge pressure of air, when no fluid is in range).
A height gauge reports the highest level along its vertical line where the fluid kernel sum
sum_f omega_f W crosses 0.5 (0 when dry).
"""
import numpy as np
from numba import njit

from .jit import JIT_FLAGS
from .kernels import SUPPORT_RADIUS, kernel_w


@njit(**JIT_FLAGS)
def _pressure_probe(px, py, x, y, p, h, code):
    rc2 = (SUPPORT_RADIUS * h) ** 2
    num = 0.0
    den = 0.0
    for j in range(len(x)):
        dx = x[j] - px
        dy = y[j] - py
        r2 = dx * dx + dy * dy
        if r2 < rc2:
            w = kernel_w(np.sqrt(r2), h, code)
            num += w * p[j]
            den += w
    return num / den if den > 0 else 0.0


@njit(**JIT_FLAGS)
def _height_gauge(gx, x, y, vol, h, code, y_lo, y_hi, dy):
    n = int((y_hi - y_lo) / dy) + 1
    rc = SUPPORT_RADIUS * h
    for k in range(n):
        yy = y_hi - k * dy
        c = 0.0
        for j in range(len(x)):
            ddx = x[j] - gx
            if abs(ddx) >= rc:
                continue
            ddy = y[j] - yy
            r = np.sqrt(ddx * ddx + ddy * ddy)
            if r < rc:
                c += vol[j] * kernel_w(r, h, code)
        if c >= 0.5:
            return yy
    return 0.0


class ProbeSet:
    """Samples the named probes and gauges of a scene; ``sample`` returns one row (dict)."""

    def __init__(self, pressure_probes, height_gauges):
        self.pressure_probes = list(pressure_probes)
        self.height_gauges = list(height_gauges)

    @property
    def names(self):
        return [p[0] for p in self.pressure_probes] + [g[0] for g in self.height_gauges]

    def sample(self, state, model):
        f = state.is_fluid
        x, y, p, vol = state.x[f], state.y[f], state.p[f], state.vol[f]
        out = {}
        for name, px, py in self.pressure_probes:
            out[name] = _pressure_probe(px, py, x, y, p, model.h, model.kernel_code)
        if self.height_gauges:
            band = SUPPORT_RADIUS * model.h
            y_hi = (float(y.max()) + band) if len(y) else 0.0
            for name, gx in self.height_gauges:
                sel = np.abs(x - gx) < band
                if not sel.any():
                    out[name] = 0.0
                    continue
                out[name] = _height_gauge(gx, x[sel], y[sel], vol[sel], model.h,
                                          model.kernel_code, 0.0, y_hi, 0.25 * model.dx)
        return out
