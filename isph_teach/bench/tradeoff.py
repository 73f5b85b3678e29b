"""Trade-off suite: error against the exact or experimental answer versus wall time.

For each case and scheme, one setting moves at a time away from the base point
(resolution, CFL, PPE tolerance); every run gives (wall seconds, error). The Pareto front of
a case is the set of runs no other run beats on both time and error.

Errors: taylor-green ``decay_error`` (t = 1); elliptical-drop ``semi_axis_error``
(t = 0.0076); dambreak the largest |relative| front difference from Martin & Moyce 2.25 in
for T <= 2.8 (default geometry; note that accurate solvers run ~15 % ahead of that
experiment, so this error has a floor well above zero); spheric2 (t = 5 s) two cases from
the same runs, "spheric2 H2" (RMS error of gauge H2 against the experiment over
[0.2, 4.5] s, metres) and "spheric2 P3" (RMS error of probe P3 over [0.3, 5] s, pascals),
see :mod:`isph_teach.scenes.spheric2.metrics`. A run that fails has no error and is listed with
its status.
"""
import math
import os

CASES = {
    "taylor-green": dict(scene="taylor-green", t_end=1.0, base=25, resolutions=[25, 50]),
    "elliptical-drop": dict(scene="elliptical-drop", t_end=0.0076, base=20,
                            resolutions=[10, 20, 40]),
    "dambreak": dict(scene="dambreak", t_end=0.16, base=16, resolutions=[8, 16, 32]),
    # no isph on spheric2: after the impact its time step collapses to ~1e-5 s (the rule's
    # sqrt(max|p| / rho) with checkerboard pressures of 3e5 Pa), a run to 5 s would take days
    # (data/spheric2/README.md); it neither finishes nor fails
    "spheric2": dict(scene="spheric2", t_end=5.0, base=16, resolutions=[16, 24, 32],
                     probes=("H2", "P3"), schemes=("delta-isph", "brookshaw-isph")),
}
CFLS = [0.15, 0.3, 0.5]
RTOLS = [1e-4, 1e-6, 1e-8]
SCHEMES = ("isph", "delta-isph", "brookshaw-isph")
COLUMNS = ("case", "scheme", "setting", "resolution", "cfl", "rtol", "status", "error",
           "wall_seconds", "steps", "n_fluid", "ppe_iterations_mean")


def points(cases=None, schemes=SCHEMES, quick=False):
    out = []
    for case in cases or CASES:
        c = CASES[case]
        grid = [("resolution", r, 0.3, 1e-8) for r in c["resolutions"]]
        grid += [("cfl", c["base"], v, 1e-8) for v in CFLS if v != 0.3]
        grid += [("rtol", c["base"], 0.3, v) for v in RTOLS if v != 1e-8]
        if quick:
            grid = [("resolution", min(c["resolutions"]) // 2, 0.3, 1e-6)]
        for scheme in schemes:
            if scheme not in c.get("schemes", SCHEMES):
                continue
            for setting, res, cfl, rtol in grid:
                out.append(dict(case=case, setting=setting, scene=c["scene"], scheme=scheme,
                                resolution=res, t_end=c["t_end"] / (10 if quick else 1),
                                cfl=cfl, rtol=rtol, timestep={"cfl": cfl},
                                solver={"rtol": rtol}))
    return out


def expand(rows):
    """One row per (run, measured probe) for the cases that score several probes."""
    out = []
    for r in rows:
        probes = CASES.get(r["case"], {}).get("probes")
        if not probes:
            out.append(r)
            continue
        for name in probes:
            m = r.get(name) if isinstance(r.get(name), dict) else {}
            out.append(dict(r, case=f"{r['case']} {name}", probe_error=m.get("rms_error",
                                                                              math.nan)))
    return out


def error_of(row):
    case = row["case"]
    if row.get("status") != "completed":
        return math.nan
    if "probe_error" in row:
        return row["probe_error"]
    if case == "taylor-green":
        return row.get("decay_error", math.nan)
    if case == "elliptical-drop":
        return row.get("semi_axis_error", math.nan)
    rel = row.get("front_vs_martin_moyce_relative")
    return max(abs(r) for _, r in rel) if rel else math.nan


def pareto(rows):
    """Rows on the (wall_seconds, error) Pareto front, fastest first."""
    ok = sorted((r for r in rows if math.isfinite(r["error"])),
                key=lambda r: (r["wall_seconds"], r["error"]))
    front, best = [], math.inf
    for r in ok:
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def plot(rows, path):
    import matplotlib.pyplot as plt
    cases = list(dict.fromkeys(r["case"] for r in rows))
    fig, axes = plt.subplots(1, len(cases), figsize=(4.8 * len(cases), 4.0), squeeze=False)
    marks = {"isph": "s", "delta-isph": "o", "brookshaw-isph": "^"}
    for ax, case in zip(axes[0], cases):
        q = [r for r in rows if r["case"] == case and math.isfinite(r["error"])
             and r["error"] > 0 and r["wall_seconds"] > 0]
        ax.set_title(case, fontsize=10)
        if not q:
            ax.text(0.5, 0.5, "no finished run with an error", ha="center",
                    transform=ax.transAxes)
            continue
        for scheme in dict.fromkeys(r["scheme"] for r in q):
            s = [r for r in q if r["scheme"] == scheme]
            ax.plot([r["wall_seconds"] for r in s], [r["error"] for r in s], marks.get(scheme, "o"),
                    label=scheme, alpha=0.8)
        front = pareto(q)
        ax.plot([r["wall_seconds"] for r in front], [r["error"] for r in front], "k--", lw=1,
                label="Pareto front")
        for r in front:
            ax.annotate(f"{r['scheme'].split('-')[0]} {r['setting']}\nres {r['resolution']:g} "
                        f"cfl {r['cfl']:g} tol {r['rtol']:g}", (r["wall_seconds"], r["error"]),
                        fontsize=5, xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("error")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(args):
    from .machine import describe
    from .results import header, write_csv, write_machine
    from .sweep import RUN_THREADS, sweep
    os.makedirs(args.out, exist_ok=True)
    machine = describe(RUN_THREADS)     # before the runs: the code they ran
    pts = points(args.cases, args.schemes, quick=args.quick)

    def progress(i, n, row):
        print(f"[{i}/{n}] {row['case']} {row['scheme']} {row['setting']} res "
              f"{row['resolution']:g} cfl {row['cfl']:g} rtol {row['rtol']:g}: "
              f"{row.get('status')}", flush=True)
    rows = expand(sweep(pts, max_workers=args.workers, progress=progress))
    for r in rows:
        r["error"] = error_of(r)
        r.setdefault("wall_seconds", math.nan)
    path = write_csv(os.path.join(args.out, "tradeoff.csv"), COLUMNS, rows,
                     header("tradeoff suite", machine, args.argv,
                            f"workers {args.workers}, one thread each"))
    plot(rows, os.path.join(args.out, "tradeoff.png"))
    write_machine(args.out, machine)
    for case in dict.fromkeys(r["case"] for r in rows):
        front = pareto([r for r in rows if r["case"] == case])
        print(f"{case}: Pareto front " + "; ".join(
            f"{r['scheme']} res {r['resolution']:g} cfl {r['cfl']:g} tol {r['rtol']:g} -> "
            f"{r['error']:.3g} in {r['wall_seconds']:.1f} s" for r in front))
    print(f"wrote {path} and tradeoff.png")
    return 0
