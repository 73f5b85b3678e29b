r"""Helpers of the lesson notebooks/10_walls_and_pairs: what the three wall and spray options
of delta-isph do, and what each costs.

The options (off unless asked for or recommended by the scene: SPHERIC Test 2 and the dam
break recommend them for delta-isph, ``Scene.recommended_treatment``; ``PAPER_ONLY`` switches
them off, the paper's scheme):

* ``wall_contact`` (:mod:`isph_teach.schemes.wall_contact`): no fluid particle ends a step
  closer than :math:`d_c` to a wall particle;
* ``pair_separation`` (:mod:`isph_teach.schemes.pair_separation`): particles closer than
  :math:`r_c` are pushed apart (Xu, Stansby & Laurence 2009);
* ``volume_correction`` (:mod:`isph_teach.pressure.volume_correction`): the pressure equation
  asks a spread-out particle's kernel sum back toward its initial value (Asai et al. 2012).

Here:

* :func:`kernel_push`: why pairs form, :math:`|W'(r)| / \max_r |W'(r)|`;
* :func:`outcome`: one row of numbers from a run (or from a run that failed);
* :func:`committed_outcomes`: the same rows from the committed H/dx 64 runs of
  ``data/spheric2`` (each folder's ``summary.json``);
* :func:`outcome_table`: rows as aligned text;
* :func:`impact_records`, :func:`impact_figure`: the committed wall-impact suite
  (``data/wall_impact``, ``isph-teach bench impact``), the smoothed pressure on the far wall;
  :func:`impact_suctions`: its suction at each probe, per configuration;
  :func:`impact_realisations`: the same of each run of ``--realisations`` (five equally valid
  runs of each configuration);
* :func:`impact_zone`: what a wall probe averages at one instant, and how much the pressure
  next to the wall varies from particle to particle.
"""
import csv
import math
import os

import numpy as np

from ..scenes.base import THREE_OPTIONS
from .spheric2_tables import load

OPTIONS = dict(THREE_OPTIONS)   # = bench.impact's

# committed SPHERIC Test 2 runs at H/dx 64 (folders of data/spheric2), in the lesson's order:
# the paper's scheme with the mirror (the scene's default until issue 16), the three options
# with the volume correction's per-step form, and the scene's default (per-time form)
COMMITTED_64 = (
    ("paper + mirror, Intel", "res64-mirror/delta-isph"),
    ("paper + mirror, AMD", "res64-mirror-amd"),
    ("options, per step, Intel", "res64-options"),
    ("options, per step, AMD", "res64-options-amd"),
    ("options, per time (default), AMD", "res64/delta-isph"),
)

COLUMNS = (("status", "{}"), ("t_reached", "{:.2f} s"), ("wall_corrections", "{:d}"),
           ("wall_contacts", "{:d}"), ("particles_separated", "{:d}"),
           ("min_fluid_distance_dx", "{:.2g} dx"), ("volume_change", "{:+.1%}"),
           ("P3_noise_index", "{:.0f} Pa"))


def kernel_push(r_over_dx, h_over_dx=1.3, kernel="wendland_c2"):
    r"""The pressure push between two particles at distance r, as a share of the largest:
    :math:`|W'(r)| / \max_r |W'(r)|`.

    A pair feels the pressure through :math:`\nabla W_{ij} = W'(r_{ij})\,\mathbf r_{ij}/r_{ij}`
    (the operators :math:`G^+` and :math:`D^-` of eqs. 4-5). For the Wendland C2 kernel,
    :math:`W'(r) \propto -q\,(1 - q/2)^3` with :math:`q = r/h`: largest at q = 1/2 and
    proportional to r near r = 0, so the closer two particles are, the less they push each
    other apart (0 for two on one point)."""
    from ..sph.kernels import kernel_code, kernel_dwdr
    code = kernel_code(kernel)
    r = np.atleast_1d(np.asarray(r_over_dx, dtype=float))
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError(f"r_over_dx must be distances >= 0 in dx, got {r_over_dx!r}")
    grid = np.linspace(0.0, 2.0 * h_over_dx, 4001)
    largest = max(abs(kernel_dwdr(g, h_over_dx, code)) for g in grid)
    push = np.array([abs(kernel_dwdr(v, h_over_dx, code)) for v in r]) / largest
    return push if np.ndim(r_over_dx) else float(push[0])


def _number(v, default=math.nan):
    return default if v is None else v


def outcome(summary):
    """One row from a run's ``summary()`` (or a committed ``summary.json``): status, the time
    reached, the mirror's corrections, the options' counts, the closest fluid pair, the
    volume change and the P3 noise index (Pa, over 0.5-5 s: the scene's ``metric_windows``).
    A failed run's time is its last good time (``t_end`` of a summary is the time reached)."""
    s = summary
    return dict(status=s.get("status"), t_reached=_number(s.get("t_end")),
                wall_corrections=int(s.get("wall_corrections", 0)),
                wall_contacts=int(s.get("wall_contacts", 0)),
                particles_separated=int(s.get("particles_separated", 0)),
                min_fluid_distance_dx=_number(s.get("min_fluid_distance_dx")),
                volume_change=_number(s.get("volume_change")),
                P3_noise_index=_number((s.get("P3") or {}).get("noise_index")))


def committed_outcomes(data_dir):
    """{label: row} of :func:`outcome` for the committed H/dx 64 runs (``COMMITTED_64``)
    under ``data_dir`` (the repository's ``data/spheric2``)."""
    return {label: outcome(load(os.path.join(data_dir, folder)))
            for label, folder in COMMITTED_64}


def outcome_table(rows):
    """Lines of text: one row per label of ``rows`` ({label: row of :func:`outcome`})."""
    width = max(len(k) for k in rows)
    heads = [name.replace("_", " ") for name, _ in COLUMNS]
    cells = {k: [fmt.format(r[name]) if not (isinstance(r[name], float)
                                              and math.isnan(r[name])) else "-"
                 for name, fmt in COLUMNS] for k, r in rows.items()}
    widths = [max(len(h), *(len(c[i]) for c in cells.values())) for i, h in enumerate(heads)]
    line = lambda first, parts: "  ".join([first.ljust(width)]
                                          + [p.rjust(w) for p, w in zip(parts, widths)])
    return [line("", heads)] + [line(k, c) for k, c in cells.items()]


def _suite_rows(path, h_over_dx):
    """The rows (dicts) of a wall-impact suite CSV at one resolution; '#' lines skipped."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(row for row in fh if not row.startswith("#")))
    return [r for r in rows if int(r["h_over_dx"]) == h_over_dx]


def impact_records(path, h_over_dx):
    """{config: (T, smoothed pressure at 0.2 H, at 0.05 H, of the panel 0.1-0.3 H)} of the
    committed wall-impact series (``data/wall_impact/impact_series.csv``) at one column-height
    resolution."""
    out = {}
    for r in _suite_rows(path, h_over_dx):
        out.setdefault(r["config"], []).append(
            (float(r["T"]), float(r["P_smoothed"]), float(r["low_P_smoothed"]),
             float(r["panel_P_smoothed"])))
    if not out:
        raise ValueError(f"{path}: no series at h_over_dx = {h_over_dx}")
    return {k: tuple(np.array(c) for c in zip(*v)) for k, v in out.items()}


def _suctions(row):
    """The suction at each probe and the status of one row of a wall-impact suite CSV."""
    return dict(wall=float(row["suction"]), low=float(row["low_suction"]),
                panel=float(row["panel_suction"]), status=row["status"])


def _suctions_by(paths, h_over_dx, key, what):
    """{key(row): :func:`_suctions` of the row} over the rows at ``h_over_dx`` of the suite
    CSVs ``paths``; a key found twice (``what`` names it in the message), or no row at all,
    is an error."""
    out = {}
    for path in paths:
        for r in _suite_rows(path, h_over_dx):
            k = key(r)
            if k in out:
                raise ValueError(f"{path}: {what(r)} found twice")
            out[k] = _suctions(r)
    if not out:
        raise ValueError(f"no rows at h_over_dx = {h_over_dx} in {list(paths)}")
    return out


def impact_suctions(paths, h_over_dx):
    """{config: {"wall": suction at 0.2 H, "low": at 0.05 H, "panel": of the panel 0.1-0.3 H,
    "status": ...}} in rho g H, from one or more ``impact.csv`` of the wall-impact suite
    (``isph-teach bench impact``, with or without ``--one-option-off``) at one column-height
    resolution; a configuration found twice is an error."""
    return _suctions_by(paths, h_over_dx, lambda r: r["config"],
                        lambda r: f"configuration {r['config']!r}")


def impact_realisations(path, h_over_dx):
    """{config: {variant: {"wall", "low", "panel": suctions in rho g H, "status"}}} of the
    suite's ``--realisations`` runs (``data/wall_impact/realisations/impact.csv``) at one
    column-height resolution; a (configuration, variant) found twice is an error."""
    runs = _suctions_by([path], h_over_dx, lambda r: (r["config"], r["variant"]),
                        lambda r: f"{r['config']!r} ({r['variant']})")
    out = {}
    for (config, variant), suctions in runs.items():
        out.setdefault(config, {})[variant] = suctions
    return out


def impact_figure(records, window=(2.0, 5.0), bound=-0.05):
    """Three panels (probe at 0.2 H, at 0.05 H, the panel sensor 0.1-0.3 H): the smoothed
    wall pressure in rho g H against T of each configuration of ``records``
    (:func:`impact_records`), with the suction bound as a dashed line."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharex=True, layout="constrained")
    kinds = ("point probe, y = 0.2 H", "point probe, y = 0.05 H", "panel, 0.1 H to 0.3 H")
    for ax, k, where in zip(axes, (1, 2, 3), kinds):
        for config, rec in records.items():
            keep = (rec[0] >= window[0]) & (rec[0] <= window[1])
            ax.plot(rec[0][keep], rec[k][keep], lw=1.0, label=config)
        ax.axhline(bound, color="k", ls="--", lw=0.7, label=f"{bound:g} ρgH")
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_xlabel("T = t √(g/H)")
        ax.set_title(f"far wall, {where}", fontsize=9)
    axes[0].set_ylabel("p / ρgH (smoothed over 0.1 T)")
    axes[0].legend(fontsize=8)
    return fig


def paired(state, dx, below=0.1):
    """Mask over the fluid particles of ``state``: those with another fluid particle closer
    than ``below`` dx (a pair, in the sense of :mod:`isph_teach.schemes.pair_separation`)."""
    from ..sph.neighbours import find_pairs
    if not below > 0:
        raise ValueError(f"below must be a distance > 0 in dx, got {below!r}")
    f = state.is_fluid
    x, y = state.x[f], state.y[f]
    pairs = find_pairs(x, y, 0.5 * below * dx)        # support 2h = below dx; i not in its list
    i = np.repeat(np.arange(pairs.n), np.diff(pairs.start))
    close = np.hypot(pairs.rx, pairs.ry) < below * dx
    mask = np.zeros(pairs.n, np.bool_)
    mask[i[close]] = True
    return mask


def impact_zone(state, scene, probe="wall", depth=3.0, height=0.4):
    """At one instant of a :func:`isph_teach.scenes.wall_impact.wall_impact_scene` run: the
    fluid particles that probe ``probe`` averages (those within one kernel support, 2h, of
    its point: ``n_probe``, their pressures ``probe_min``, ``probe_max``), and the *impact
    zone*, the fluid within ``depth`` dx of the wall face and below ``height`` H: its size
    ``n_zone``, its pressure range ``zone_min``, ``zone_max`` and standard deviation
    ``zone_std``; pressures in rho g H."""
    names = [p[0] for p in scene.probes]
    if probe not in names:
        raise ValueError(f"probe must be one of {names}, got {probe!r}")
    _, px, py = scene.probes[names.index(probe)]
    s, dx = state, scene.dx
    p = s.p / (scene.rho * scene.g * scene.column_height)
    f = s.is_fluid
    near = f & (np.hypot(s.x - px, s.y - py) < 2.0 * scene.h_factor * dx)
    zone = f & (px - s.x < depth * dx) & (s.y < height * scene.column_height)
    span = lambda m: (float(p[m].min()), float(p[m].max())) if m.any() else (math.nan, math.nan)
    return dict(n_probe=int(near.sum()), probe_min=span(near)[0], probe_max=span(near)[1],
                n_zone=int(zone.sum()), zone_min=span(zone)[0], zone_max=span(zone)[1],
                zone_std=float(p[zone].std()) if zone.any() else math.nan)
