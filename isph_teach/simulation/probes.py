"""Pressure probes and height gauges.

A pressure probe reports the Shepard average of fluid pressure within one kernel support of
its point, sum_f p_f W / sum_f W (0, the gauge pressure of air, when no fluid is in range).
A height gauge reads the fluid kernel sum c(y) = sum_f omega_f W along its vertical line and
gives two numbers:

* ``H`` (the gauge's name): the *wetted length*, the length of the line on which c >= 0.5,
  L = dy * #{k : c((k + 1/2) dy) >= 0.5}, from the floor y = 0 up. This is what a wire wave
  gauge responds to (the length of wire in water), so it is the reading compared with an
  experiment. For water that is continuous from the floor it is the depth; a cloud of
  droplets crossing the line above adds only the little length they cover.
* ``H_top`` (name + "_top"): the highest level where c >= 0.5 (the usual
  reading). One pair of airborne particles far above the water makes this jump to their
  height: on spheric2's H2 the unstabilised scheme's spray gave 1.29 m in a 1 m tank.

Both are 0 when the line is dry. Levels are dy = dx / 4 apart.
"""
import numpy as np
from numba import njit

from ..jit import JIT_FLAGS
from ..sph.kernels import SUPPORT_RADIUS, kernel_w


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


@njit(**JIT_FLAGS)
def _wetted_length(gx, x, y, vol, h, code, y_lo, y_hi, dy):
    """dy * number of levels y_lo + (k + 1/2) dy < y_hi where the fluid kernel sum >= 0.5."""
    n = int((y_hi - y_lo) / dy) + 1
    rc = SUPPORT_RADIUS * h
    c = np.zeros(n)
    for j in range(len(x)):
        ddx = x[j] - gx
        if abs(ddx) >= rc:
            continue
        k0 = max(0, int((y[j] - rc - y_lo) / dy - 0.5))
        k1 = min(n - 1, int((y[j] + rc - y_lo) / dy - 0.5) + 1)
        for k in range(k0, k1 + 1):
            ddy = y[j] - (y_lo + (k + 0.5) * dy)
            r = np.sqrt(ddx * ddx + ddy * ddy)
            if r < rc:
                c[k] += vol[j] * kernel_w(r, h, code)
    wet = 0
    for k in range(n):
        if c[k] >= 0.5:
            wet += 1
    return wet * dy


class ProbeSet:
    """Samples the named probes and gauges of a scene; ``sample`` returns one row (dict):
    each pressure probe, then for each gauge its wetted length (its name) and its highest wet
    level (name + "_top")."""

    def __init__(self, pressure_probes, height_gauges):
        self.pressure_probes = list(pressure_probes)
        self.height_gauges = list(height_gauges)

    @property
    def names(self):
        return ([p[0] for p in self.pressure_probes] + [g[0] for g in self.height_gauges]
                + [g[0] + "_top" for g in self.height_gauges])

    def sample(self, state, model):
        f = state.is_fluid
        x, y, p, vol = state.x[f], state.y[f], state.p[f], state.vol[f]
        out = {}
        for name, px, py in self.pressure_probes:
            out[name] = _pressure_probe(px, py, x, y, p, model.h, model.kernel_code)
        if self.height_gauges:
            band = SUPPORT_RADIUS * model.h
            y_hi = (float(y.max()) + band) if len(y) else 0.0
            dy = 0.25 * model.dx
            top = {}
            for name, gx in self.height_gauges:
                sel = np.abs(x - gx) < band
                if not sel.any():
                    out[name] = top[name + "_top"] = 0.0
                    continue
                args = (gx, x[sel], y[sel], vol[sel], model.h, model.kernel_code, 0.0, y_hi, dy)
                out[name] = _wetted_length(*args)
                top[name + "_top"] = _height_gauge(*args)
            out.update(top)
        return out
