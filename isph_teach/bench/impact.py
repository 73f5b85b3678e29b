"""Wall-impact suite: the pressure on the far wall of a dam break at impact, over resolution.

Runs :func:`isph_teach.scenes.wall_impact.wall_impact_scene` under delta-isph in two
configurations, to T = t sqrt(g/H) = 6:

* ``paper``: the scheme as the paper gives it (every option off);
* ``three options``: ``wall_contact=0.75, pair_separation=0.5, volume_correction=0.02`` (per
  time, the default form)
  (:mod:`isph_teach.schemes.wall_contact`, :mod:`isph_teach.schemes.pair_separation`,
  :mod:`isph_teach.pressure.volume_correction`).

With ``--one-option-off`` (``points(one_off=True)``) it runs instead the three options with
one of them off (``no wall contact``, ``no pair separation``, ``no volume correction``)
at H/dx 40 and 80: which option the impact suction comes from.

With ``--realisations`` (``points(realisations=True)``) it runs the two configurations at
H/dx 40 and 80 to T = 4.2 under each variant of ``REALISATIONS``: the default, PPE tolerances
of 1e-9 and 1e-10 (tighter than the default 1e-8) and CFL numbers 0.28 and 0.32 (beside 0.3).
Each is as valid a run as the default; the spread of a reading over them says how much it
depends on the particular run rather than on the method.

For each run, the probe metrics of :func:`isph_teach.scenes.wall_impact.impact_metrics`
(arrival, suction, first peak, plateau, in rho g H; ``low_*``: the same of the probe at
0.05 H; ``panel_*``: of the wall panel from 0.1 to 0.3 H) and the run's status, volume
change and closest fluid pair, and how high the jet climbs and whether it reaches the lid at
4 H (:func:`jet_and_lid`, from 60 snapshots a run). Writes ``impact.csv`` (one row a run),
``impact_series.csv`` (the smoothed records of the three probes of each run, every 0.02 of
T), ``impact.png`` and ``machine.json``. A run that fails keeps the metrics of the record it
made.
"""
import math
import os
import sys
import time

import numpy as np

from ..scenes.base import THREE_OPTIONS
from ..schemes.base import PAPER_ONLY
from ..schemes.timestep import TimeStepRule
from ..solvers.linear import SolverSettings

OPTIONS = dict(THREE_OPTIONS)
CONFIGS = {
    "paper": dict(PAPER_ONLY),      # every option off, whatever a scene recommends
    "three options": OPTIONS,
    # one option off (0, not left out: a left-out option follows the scene's recommendation)
    **{f"no {k.replace('_', ' ')}": {**OPTIONS, k: 0.0} for k in OPTIONS},
}
MAIN = ("paper", "three options")
# other realisations of the same runs (--realisations), as run() options: a tighter PPE
# tolerance or a slightly different CFL number, each as valid as the default; what moves
# between them is how much a reading depends on the particular run
REALISATIONS = {
    "default": {},
    "rtol 1e-9": dict(solver=SolverSettings(rtol=1e-9)),
    "rtol 1e-10": dict(solver=SolverSettings(rtol=1e-10)),
    "cfl 0.28": dict(timestep=TimeStepRule(cfl=0.28)),
    "cfl 0.32": dict(timestep=TimeStepRule(cfl=0.32)),
}
REALISATION_H_OVER_DX = (40, 80)
REALISATION_T_END = 4.2        # past the suction window (1.5 after arrival at T = 2.4-2.5)
ONE_OFF = tuple(c for c in CONFIGS if c not in MAIN)
H_OVER_DX = (16, 40, 80)
ONE_OFF_H_OVER_DX = (40, 80)
T_END = 6.0
SERIES_STEP = 0.02
COLUMNS = ("config", "variant", "h_over_dx", "status", "arrival_T", "suction", "suction_T",
           "first_peak", "first_peak_T", "plateau", "peak_over_plateau", "volume_change",
           "min_fluid_distance_dx", "jet_top_H", "lid_particles", "lid_T", "wall_contacts",
           "particles_separated", "steps", "n_fluid", "elapsed_seconds", "error")
LOW_COLUMNS = ("suction", "first_peak", "first_peak_T", "plateau", "peak_over_plateau")
COLUMNS = (COLUMNS[:11] + tuple(f"low_{k}" for k in LOW_COLUMNS)
           + tuple(f"panel_{k}" for k in LOW_COLUMNS) + COLUMNS[11:])
PROBES = (("wall", "", "y = 0.2 H"), ("low", "low_", "y = 0.05 H"),
          ("panel", "panel_", "panel 0.1-0.3 H"))


def jet_and_lid(snapshots, scene):
    """``jet_top_H``: the highest fluid particle of the snapshots, in H; ``lid_particles``:
    the most fluid particles within 2 dx of the lid in one snapshot, and ``lid_T``: the first
    snapshot's T with one there (nan if none)."""
    from ..scenes.wall_impact import time_scale
    H, top, s = scene.column_height, scene.wall_top, time_scale(scene)
    highest, most, first = -math.inf, 0, math.nan
    for sn in snapshots:
        y = sn["y"][sn["kind"] == 0]
        highest = max(highest, float(y.max()))
        near = int(np.count_nonzero(y > top - 2.0 * scene.dx))
        most = max(most, near)
        if near and math.isnan(first):
            first = float(sn["t"]) * s
    return dict(jet_top_H=highest / H, lid_particles=most, lid_T=first)


def points(quick=False, one_off=False, realisations=False):
    """The suite's runs: ``MAIN`` at ``H_OVER_DX``; with ``one_off`` the ``ONE_OFF``
    configurations at ``ONE_OFF_H_OVER_DX``; with ``realisations`` ``MAIN`` under every
    ``REALISATIONS`` variant at ``REALISATION_H_OVER_DX`` to ``REALISATION_T_END``;
    ``quick``: at H/dx 8 to T = 3."""
    variants, t_end = ("default",), T_END
    if one_off:
        configs, res = ONE_OFF, ONE_OFF_H_OVER_DX
    elif realisations:
        configs, res, variants, t_end = (MAIN, REALISATION_H_OVER_DX, tuple(REALISATIONS),
                                         REALISATION_T_END)
    else:
        configs, res = MAIN, H_OVER_DX
    if quick:
        res, t_end = (8,), 3.0
    return [dict(config=c, variant=v, h_over_dx=r, t_end_T=t_end)
            for c in configs for r in res for v in variants]


def impact_point(point):
    """One run of the suite (a module-level function: a process pool sends it). Never
    raises: a failed or broken run is a row with its ``status`` and ``error``."""
    from ..simulation.errors import SimulationError
    from ..simulation.loop import run
    from ..scenes.wall_impact import RATE, impact_metrics, moving_average, probe_record, \
        time_scale, wall_impact_scene
    row = dict(point)
    try:
        scene = wall_impact_scene(point["h_over_dx"])
        t_end = point["t_end_T"] / time_scale(scene)
        t0 = time.perf_counter()
        status = "completed"
        try:
            result = run(scene, "delta-isph", t_end=t_end, snapshot_every=t_end / 60,
                         **CONFIGS[point["config"]],
                         **REALISATIONS[point.get("variant", "default")])
        except SimulationError as exc:
            result, status = exc.result, "failed"
            row["error"] = str(exc).splitlines()[0]
        row["elapsed_seconds"] = time.perf_counter() - t0
        s = result.summary()
        row.update({k: s.get(k) for k in ("volume_change", "min_fluid_distance_dx",
                                          "wall_contacts", "particles_separated", "steps",
                                          "n_fluid")})
        row["status"] = status if status == "failed" else s.get("status", status)
        row.update(jet_and_lid(result.snapshots, scene))
        k = max(int(round(SERIES_STEP * RATE)), 1)
        for name, prefix, _ in PROBES:
            T, P = probe_record(result, scene, name)
            m = impact_metrics(T, P)
            row.update({prefix + key: m[key] for key in (LOW_COLUMNS if prefix else m)})
            grid, smooth = moving_average(T, P)
            row[prefix + "series"] = (grid[::k].tolist(), smooth[::k].tolist())
    except Exception as exc:  # keep the suite going; the row says what happened
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    return row


def plot(rows, path):
    import matplotlib.pyplot as plt
    configs = list(dict.fromkeys(r["config"] for r in rows))
    probes = [(prefix + "series", where) for _, prefix, where in PROBES]
    fig, axes = plt.subplots(len(probes), len(configs), figsize=(5.2 * len(configs), 9.9),
                             sharex=True, sharey=True, squeeze=False)
    for (key, where), line in zip(probes, axes):
        for ax, config in zip(line, configs):
            for r in rows:
                if r["config"] != config or key not in r:
                    continue
                variant = "" if r.get("variant", "default") == "default" else f", {r['variant']}"
                ax.plot(*r[key], lw=1,
                        label=f"H/dx {r['h_over_dx']:g}{variant} ({r['status']})")
            ax.axhline(0.0, color="k", lw=0.5)
            ax.axhline(-0.05, color="k", lw=0.5, ls=":")
            ax.set_title(f"delta-isph, {config}: wall at {where}", fontsize=9)
            ax.set_xlim(1.5, None)
            ax.legend(fontsize=7)
        line[0].set_ylabel("smoothed over 0.1 T [rho g H]")
    for ax in axes[-1]:
        ax.set_xlabel("T = t sqrt(g/H)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(args):
    from .machine import describe
    from .results import header, write_csv, write_machine
    from .sweep import RUN_THREADS, sweep
    if args.one_option_off and args.realisations:
        print("isph-teach bench impact: error: --one-option-off and --realisations are two "
              "different suites; give one", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    machine = describe(RUN_THREADS)     # before the runs: the code they ran

    def progress(i, n, row):
        print(f"[{i}/{n}] {row['config']} ({row['variant']}) H/dx {row['h_over_dx']:g}: "
              f"{row.get('status')}"
              + (f", suction {row['suction']:.3f}, first peak {row['first_peak']:.3f}, "
                 f"plateau {row['plateau']:.3f}" if row.get("status") != "error" else
                 f" ({row.get('error')})"), flush=True)
    rows = sweep(points(quick=args.quick, one_off=args.one_option_off,
                        realisations=args.realisations),
                 max_workers=args.workers, progress=progress,
                 worker=impact_point)
    lines = header("wall-impact suite", machine, args.argv,
                   f"workers {args.workers}, one thread each; T = t sqrt(g/H), pressures in "
                   f"rho g H; probes on the far wall at y = 0.2 H, (low_*) 0.05 H and "
                   f"(panel_*) the mean over 0.1-0.3 H")
    path = write_csv(os.path.join(args.out, "impact.csv"), COLUMNS, rows, lines)
    series = [dict(config=r["config"], variant=r["variant"], h_over_dx=r["h_over_dx"], T=t,
                   P_smoothed=p, low_P_smoothed=q, panel_P_smoothed=w)
              for r in rows if "series" in r
              for t, p, q, w in zip(*r["series"], r["low_series"][1], r["panel_series"][1])]
    write_csv(os.path.join(args.out, "impact_series.csv"),
              ("config", "variant", "h_over_dx", "T", "P_smoothed", "low_P_smoothed",
               "panel_P_smoothed"),
              series, lines)
    plot(rows, os.path.join(args.out, "impact.png"))
    write_machine(args.out, machine)
    print(f"wrote {path}, impact_series.csv and impact.png")
    return 0 if all(r.get("status") != "error" for r in rows) else 1
