"""Stability scan: where each scheme stays bounded, one parameter at a time at its extremes.

One parameter moves at a time away from the defaults (CFL 0.3, delta = alpha = 0.02 for
delta-isph, the case's resolution and viscosity). A point is **bounded** when the run
reaches t_end with no SimulationError (no NaN, no particle through a wall or out of the
domain, no runaway speed, fewer than ``max_ppe_failures`` unconverged pressure solves) and
its kinetic energy never exceeds the case's energy scale
``E = rho * fluid area * U^2`` (U the scene's velocity scale, or sqrt(p_scale / rho)).
Each row also carries the case's error against its exact or reference answer.

The ``wall-impact`` case scans only the resolution, from 16 to 128 particles per column width,
of the dam break that hits a wall (:mod:`isph_teach.scenes.wall_impact`'s set-up) to T = 8:
the surge, the jet up the far wall, its fall and re-entry, where a runaway shows.
"""
import csv
import math
import os

from ..scenes.dambreak import DamBreakScene
from ..scenes.wall_impact import HEIGHT, tank_geometry

CASES = {
    # scene, base resolution, t_end, the error metric in summary.json, viscosity key
    "hydrostatic": dict(scene="hydrostatic", resolution=16, t_end=1.0,
                        error="hydrostatic_error"),
    "dambreak": dict(scene="dambreak", resolution=16, t_end=0.15,   # T = 2.8
                     error="front_vs_mps_max_abs_dZ"),
    "taylor-green": dict(scene="taylor-green", resolution=25, t_end=0.5, error="decay_error"),
    # the dam break of isph_teach.scenes.wall_impact (its tank, without its probes) to
    # T = t sqrt(g/H) = 8, past the jet's fall and re-entry where the paper's scheme ran
    # away: the resolution axis only (column width / dx), and without isph, whose pressure
    # solves take ten times the iterations (an hour at 128)
    "wall-impact": dict(scene="dambreak", resolution=16,
                        t_end=8.0 * math.sqrt(HEIGHT / DamBreakScene.g.default),
                        error="volume_change",   # no reference answer: the volume error
                        schemes=("delta-isph", "brookshaw-isph"),
                        scans={"resolution": [16, 24, 32, 48, 64, 96, 128]},
                        params=tank_geometry()),
}
SCANS = {
    "cfl": [0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0],
    "delta": [0.0, 0.005, 0.02, 0.05, 0.1, 0.3, 1.0],
    "alpha": [0.0, 0.02, 0.1, 0.3, 1.0],
    "resolution": [8, 16, 32],
    "nu": [0.0, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1],
    # delta again, at CFL 2: the one-at-a-time scan never combines the two extremes
    "delta_at_cfl2": [0.0, 0.02, 0.1, 0.3, 1.0],
}
DELTA_ONLY = ("delta", "alpha", "delta_at_cfl2")
FULL_RESOLUTIONS = [8, 16, 32, 64, 128]   # --full: hours on 2 cores (res 64 isph
                                          # hydrostatic alone: 12 min)
SCHEMES = ("isph", "delta-isph", "brookshaw-isph")


def points(cases=None, schemes=SCHEMES, scans=None, full=False):
    """The scan as a list of sweep points (dicts)."""
    scans = dict(scans or SCANS)
    if full:
        scans["resolution"] = FULL_RESOLUTIONS
    out = []
    for case in cases or CASES:
        c = CASES[case]
        for scheme in schemes:
            if scheme not in c.get("schemes", SCHEMES):
                continue
            for param, values in c.get("scans", scans).items():
                if param in DELTA_ONLY and scheme != "delta-isph":
                    continue
                for v in values:
                    pt = dict(case=case, scheme=scheme, parameter=param, value=v,
                              scene=c["scene"], resolution=c["resolution"], t_end=c["t_end"])
                    if "params" in c:
                        pt["params"] = dict(c["params"])
                    if param == "cfl":
                        pt["timestep"] = {"cfl": v}
                    elif param in ("delta", "alpha"):
                        pt["scheme_options"] = {param: v}
                    elif param == "delta_at_cfl2":
                        pt["scheme_options"] = {"delta": v}
                        pt["timestep"] = {"cfl": 2.0}
                    elif param == "resolution":
                        pt["resolution"] = v
                    elif param == "nu":
                        pt.setdefault("params", {}).update(
                            {"Re": 0.0 if v == 0 else 1.0 / v} if case == "taylor-green"
                            else {"nu": v})
                    out.append(pt)
    return out


def classify(row):
    """Add ``bounded`` (bool), ``reason`` and ``error_value`` to a sweep row."""
    case = CASES[row["case"]]
    if row.get("status") != "completed":
        row["bounded"] = False
        row["reason"] = row.get("error", row.get("status", "?"))
        row["error_value"] = math.nan
        return row
    from ..scenes import make_scene
    from ..simulation.diagnostics import energy_scale
    scene = make_scene(row["scene"], row["resolution"], **row.get("params", {}))
    model, state = scene.build(1)
    row["energy_ratio"] = row["max_kinetic_energy"] / energy_scale(model, state.n_fluid)
    row["bounded"] = bool(row["energy_ratio"] <= 1.0)
    row["reason"] = "" if row["bounded"] else f"kinetic energy {row['energy_ratio']:.3g} E"
    row["error_value"] = row.get(case["error"], math.nan)
    return row


COLUMNS = ("case", "scheme", "parameter", "value", "resolution", "t_end", "bounded", "reason",
           "error_value", "steps", "ppe_iterations_mean", "ppe_failures", "energy_ratio",
           "pressure_noise", "volume_change", "wall_seconds")


def read_csv(path):
    with open(path) as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    rows = list(csv.DictReader(lines))
    for r in rows:
        r["value"] = float(r["value"])
        r["bounded"] = r["bounded"] == "True"
        r["error_value"] = float(r["error_value"]) if r["error_value"] not in ("", "nan") \
            else math.nan
    return rows


def limits(rows):
    """Per (case, scheme): the largest bounded CFL and delta of the scan, and whether every
    smaller value was bounded too."""
    out = []
    for case in dict.fromkeys(r["case"] for r in rows):
        for scheme in dict.fromkeys(r["scheme"] for r in rows if r["case"] == case):
            entry = {"case": case, "scheme": scheme}
            for param in SCANS:
                pts = sorted((r["value"], r["bounded"]) for r in rows
                             if r["case"] == case and r["scheme"] == scheme
                             and r["parameter"] == param)
                if not pts:
                    continue
                ok = [v for v, b in pts if b]
                entry[f"max_bounded_{param}"] = max(ok) if ok else None
                entry[f"unbounded_{param}"] = [v for v, b in pts if not b]
            out.append(entry)
    return out


def plot(rows, path=None):
    """The stability map (one panel per case and parameter); saved to ``path`` if given,
    returned as a figure otherwise."""
    import matplotlib.pyplot as plt
    cases = list(dict.fromkeys(r["case"] for r in rows))
    params = list(dict.fromkeys(r["parameter"] for r in rows))
    schemes = list(dict.fromkeys(r["scheme"] for r in rows))
    fig, axes = plt.subplots(len(cases), len(params), figsize=(3.2 * len(params),
                             1.6 + 1.1 * len(cases)), squeeze=False)
    for i, case in enumerate(cases):
        for j, param in enumerate(params):
            ax = axes[i][j]
            for k, scheme in enumerate(schemes):
                pts = [r for r in rows if r["case"] == case and r["parameter"] == param
                       and r["scheme"] == scheme]
                for r in pts:
                    x = r["value"] if r["value"] > 0 else _zero_position(param)
                    ax.plot(x, k, "o" if r["bounded"] else "x",
                            color="tab:green" if r["bounded"] else "tab:red", ms=7)
                    if r["bounded"] and math.isfinite(r["error_value"]):
                        ax.annotate(f"{r['error_value']:.2g}", (x, k), fontsize=6,
                                    xytext=(0, 6), textcoords="offset points", ha="center")
            ax.set_xscale("log")
            ax.set_yticks(range(len(schemes)))
            ax.set_yticklabels(schemes if j == 0 else [], fontsize=7)
            ax.set_ylim(-0.6, len(schemes) - 0.3)
            ax.tick_params(axis="x", labelsize=7)
            if i == 0:
                ax.set_title(param + (" (0 at far left)" if param in ("delta", "alpha", "nu",
                                                                     "delta_at_cfl2")
                                      else ""), fontsize=9)
            if j == len(params) - 1:
                ax.yaxis.set_label_position("right")
                ax.set_ylabel(case, fontsize=9)
    fig.suptitle("stability scan: o bounded (number: error), x unbounded", fontsize=10)
    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _zero_position(param):
    return {"delta": 1e-3, "alpha": 5e-3, "nu": 1e-7, "delta_at_cfl2": 1e-3}.get(param, 1e-3)


def main(args):
    import json
    from .machine import describe
    from .results import header, write_csv, write_machine
    from .sweep import RUN_THREADS, sweep
    os.makedirs(args.out, exist_ok=True)
    machine = describe(RUN_THREADS)     # before the runs: the code they ran
    pts = points(cases=args.cases, schemes=args.schemes, full=args.full)
    if args.quick:
        pts = [dict(p, resolution=min(p["resolution"], 8), t_end=p["t_end"] / 10) for p in pts
               if p["parameter"] == "cfl" and p["value"] in (0.3, 2.0)]
    if args.only:
        pts = [p for p in pts if p["parameter"] in args.only]

    partial = os.path.join(args.out, "stability.partial.jsonl")
    if os.path.exists(partial):
        os.remove(partial)

    def progress(i, n, row):
        print(f"[{i}/{n}] {row['case']} {row['scheme']} {row['parameter']}={row['value']:g}: "
              f"{row.get('status')} ({row.get('elapsed_seconds', 0):.1f} s)", flush=True)
        with open(partial, "a") as fh:      # rows so far, should the scan be stopped
            fh.write(json.dumps(classify(dict(row)), default=str) + "\n")
    rows = [classify(r) for r in sweep(pts, max_workers=args.workers, progress=progress)]
    write_csv(os.path.join(args.out, "stability.csv"), COLUMNS, rows,
              header("stability scan", machine, args.argv))
    plot(rows, os.path.join(args.out, "stability.png"))
    lim = limits(rows)
    with open(os.path.join(args.out, "stability_limits.json"), "w") as fh:
        json.dump({"machine": machine, "limits": lim}, fh, indent=1)
    write_machine(args.out, machine)
    for e in lim:
        print(f"{e['case']:<13} {e['scheme']:<15} largest bounded CFL "
              f"{e.get('max_bounded_cfl', '-')}, delta {e.get('max_bounded_delta', '-')}, "
              f"resolution {e.get('max_bounded_resolution', '-')}")
    os.remove(partial)
    print(f"wrote {os.path.join(args.out, 'stability.csv')} and stability.png")
    return 0
