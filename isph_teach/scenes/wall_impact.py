r"""A dam break hitting a vertical wall: the pressure on that wall near the floor.

The set-up of Colagrossi & Landrini (2003, J. Comput. Phys. 191, 448-475): a water
column ``2H`` wide and ``H`` high against the left wall of a tank ``5.366 H`` long. The surge
runs along the floor, hits the far wall, and turns into a jet that climbs it. A pressure probe
on the far wall at ``y = 0.2 H`` (:class:`isph_teach.scenes.dambreak.DamBreakScene`'s
``probes``: the Shepard average of the fluid pressure within one kernel support of the
point) records the impact; a second one, ``low``, at ``y = 0.05 H``, sits within the depth
of the arriving surge (in Ritter's solution the surge is about 0.05 H deep at the wall's
position at T = 2.6: :math:`h/H = (2 - X/T)^2/9` with X = 3.366 the distance from the
column's face, in H). A point probe averages the few particles within one kernel support
(2.6 dx) of its point, and at impact their pressures differ by several rho g H from one
particle to the next; the *panel* (:func:`probe_record` with ``name="panel"``) is a sensor of
finite size instead, the mean over the wall from 0.1 H to 0.3 H:

.. math::  P_{panel}(t) = \frac1n \sum_{k=0}^{n-1} P(y_k), \qquad
           y_k = 0.1 H + \frac{k}{n-1}\,0.2 H, \qquad n = \lceil 0.2\,H/\Delta x\rceil + 1,

with P(y) the point probe at the wall's face at height y (probes ``panel_00`` ...), so that the
points are at most dx apart (a dry point reads 0). The tank is ``4 H`` high with a lid: the
bulk of the jet stays below it, and at fine resolution the jet's tip, a few particles,
reaches it after T of about 4 (:mod:`isph_teach.bench.impact` reports when and how many); at
the dam-break scene's default wall height, 1.5 H, the jet itself would hit the lid, from T of
about 3.

Results are in the dam break's natural units: time :math:`T = t\sqrt{g/H}` and pressure
:math:`P = p/(\rho g H)`. A real wall sees a positive pressure that rises at impact; the
questions of :func:`impact_metrics` are whether the computed one dips below zero (*suction*:
the wall pulling on the water) and whether it rises to a first peak above the later plateau.
Resolution is stated as ``H/dx`` (particles per column height); the scene's own resolution
is particles per column width, ``2 H/dx``.
"""
import math
import numbers

import numpy as np

from .dambreak import DamBreakScene

HEIGHT = 0.3             # column height H [m] of the set-up (Colagrossi & Landrini: 0.6 m)
TANK_LENGTH = 5.366      # in H
TANK_HEIGHT = 4.0        # in H: only the run-up jet's tip reaches the lid
PROBE_HEIGHT = 0.2       # in H
LOW_PROBE_HEIGHT = 0.05  # in H: a second probe, within the surge's depth when it arrives
SMOOTHING = 0.1          # width in T of the centred moving average
RATE = 1000.0            # samples per unit T of the uniform grid the average runs on
PEAK_WINDOW = 1.0        # the first peak: the largest smoothed value within this T of arrival
SUCTION_WINDOW = (-0.2, 1.5)   # the suction: the lowest smoothed value in arrival + this
PLATEAU = (4.0, 5.0)     # T window of the plateau (after the impact, before the jet falls back)
PANEL = (0.1, 0.3)       # in H: the wall panel around the 0.2 H probe


def tank_geometry(height=HEIGHT):
    """The dam-break scene parameters of this set-up's column and tank for a column
    ``height`` H [m]: a 2H x H column in a tank 5.366 H long, its lid at 4 H."""
    H = float(height)
    return dict(column_width=2.0 * H, aspect=0.5, tank_length=TANK_LENGTH * H,
                tank_height=TANK_HEIGHT * H)


def wall_impact_scene(h_over_dx, height=HEIGHT, **params):
    """The dam-break scene of this set-up at ``h_over_dx`` particles per column height
    ``height`` [m]; ``params`` override the scene's other parameters (e.g. ``nu``)."""
    if isinstance(h_over_dx, bool) or not (isinstance(h_over_dx, numbers.Real)
                                          and h_over_dx >= 4):
        raise ValueError(f"h_over_dx must be a number of particles per column height >= 4, "
                         f"got {h_over_dx!r}")
    if not height > 0:
        raise ValueError(f"height must be a positive length in m, got {height!r}")
    H = float(height)
    panel = [[f"panel_{k:02d}", TANK_LENGTH * H, y * H]
             for k, y in enumerate(panel_heights(h_over_dx))]
    geometry = dict(tank_geometry(H),
                    probes=[["wall", TANK_LENGTH * H, PROBE_HEIGHT * H],
                            ["low", TANK_LENGTH * H, LOW_PROBE_HEIGHT * H]] + panel)
    clash = sorted(set(geometry) & set(params))
    if clash:
        raise ValueError(f"{', '.join(clash)} are fixed by the wall-impact set-up; "
                         f"choose height= instead")
    return DamBreakScene(2 * h_over_dx, **geometry, **params)


def panel_heights(h_over_dx):
    """The heights y_k / H of the panel's points: n = ceil(0.2 H/dx) + 1 from 0.1 to 0.3,
    at most dx apart."""
    lo, hi = PANEL
    n = int(math.ceil((hi - lo) * h_over_dx - 1e-9)) + 1
    return np.linspace(lo, hi, n)


def moving_average(T, P, width=SMOOTHING, rate=RATE):
    """(grid, smoothed): ``P`` sampled at the (irregular) times ``T`` is interpolated on a
    uniform grid of spacing 1/``rate`` and averaged over a centred window of ``width``;
    the window is cut at both ends of the record."""
    T = np.asarray(T, float)
    P = np.asarray(P, float)
    if T.ndim != 1 or T.shape != P.shape or len(T) < 2:
        raise ValueError(f"T and P must be 1-D arrays of one length >= 2, got {T.shape} and "
                         f"{P.shape}")
    if np.any(np.diff(T) < 0):
        raise ValueError("T must not decrease")
    n = int(np.floor((T[-1] - T[0]) * rate + 1e-9)) + 1
    grid = T[0] + np.arange(n) / rate
    v = np.interp(grid, T, P)
    half = max(int(round(0.5 * width * rate)), 0)
    c = np.r_[0.0, np.cumsum(v)]
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return grid, (c[hi] - c[lo]) / (hi - lo)


def impact_metrics(T, P, width=SMOOTHING):
    """What the probe says about the impact, from its record ``P`` (in rho g H) at ``T``.

    * ``arrival_T``: the first T at which the probe is wet (reads a non-zero pressure);
    * ``suction``, ``suction_T``: the lowest smoothed P from 0.2 before to 1.5 after arrival;
    * ``first_peak``, ``first_peak_T``: the highest smoothed P within 1 of arrival;
    * ``plateau``: the mean smoothed P over T in [4, 5] (nan if the record ends sooner);
    * ``peak_over_plateau``: first_peak / plateau (> 1: the pressure peaks before it
      settles).

    "Smoothed" is :func:`moving_average` over ``width`` of T. All nan if the probe never
    gets wet.
    """
    T = np.asarray(T, float)
    P = np.asarray(P, float)
    out = dict.fromkeys(("arrival_T", "suction", "suction_T", "first_peak", "first_peak_T",
                         "plateau", "peak_over_plateau"), math.nan)
    wet = np.nonzero(P != 0.0)[0]
    if not len(wet):
        return out
    Ta = float(T[wet[0]])
    grid, s = moving_average(T, P, width)
    out["arrival_T"] = Ta

    def extreme(a, b, pick):
        m = (grid >= a) & (grid <= b)
        if not m.any():
            return math.nan, math.nan
        k = pick(s[m])
        return float(s[m][k]), float(grid[m][k])
    out["suction"], out["suction_T"] = extreme(Ta + SUCTION_WINDOW[0], Ta + SUCTION_WINDOW[1],
                                               np.argmin)
    out["first_peak"], out["first_peak_T"] = extreme(Ta, Ta + PEAK_WINDOW, np.argmax)
    m = (grid >= PLATEAU[0]) & (grid <= PLATEAU[1])
    if grid[-1] >= PLATEAU[1] and m.any():
        out["plateau"] = float(s[m].mean())
        if out["plateau"] > 0:
            out["peak_over_plateau"] = out["first_peak"] / out["plateau"]
    return out


def time_scale(scene):
    """sqrt(g/H) [1/s] of a :func:`wall_impact_scene`: T = t * time_scale(scene)."""
    return math.sqrt(scene.g / scene.column_height)


def probe_record(result, scene, name="wall"):
    """(T, P) of probe ``name`` ('wall' at 0.2 H, 'low' at 0.05 H, or 'panel', the mean of
    the ``panel_*`` points from 0.1 to 0.3 H) of a run of :func:`wall_impact_scene`, in T and
    rho g H."""
    T = np.asarray(result.probes["t"], float) * time_scale(scene)
    if name == "panel":
        points = [k for k in result.probes if k.startswith("panel_")]
        if not points:
            raise ValueError("this run has no panel probes (panel_00 ...): "
                             "not a wall_impact_scene run")
        raw = np.mean([np.asarray(result.probes[k], float) for k in points], axis=0)
    else:
        raw = np.asarray(result.probes[name], float)
    return T, raw / (scene.rho * scene.g * scene.column_height)
